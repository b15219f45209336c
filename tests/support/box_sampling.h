#pragma once
// Sampling parameter vectors of a box for the soundness tests.

#include <random>
#include <vector>

#include "model/interval.h"

namespace vnmpc::testing {

/// Sample k of a box: its corner k for k < 2^7 (bit j: the upper end of component j), else a
/// random point.
inline std::vector<double> sample_point(const std::vector<Interval>& box, int k,
                                        std::mt19937& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<double> p;
  for (std::size_t j = 0; j < box.size(); ++j) {
    const double f = k < 128 ? static_cast<double>((k >> j) & 1) : u01(rng);
    p.push_back(box[j].lo() + f * box[j].width());
  }
  return p;
}

}  // namespace vnmpc::testing
