// The synthetic plant, and the derivative pipeline on its recordings (several seeds, ideal and
// with every effect on): the truth must lie in the bounds for at least 99.9 % of the samples.

#include "filters/synthetic_plant.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "filters/derivative_pipeline.h"
#include "model/parameter_set.h"

namespace vnmpc {
namespace {

TEST(SyntheticPlant, TrueParametersLieInTheTable1BoxesAndDependOnTheSeed) {
  PlantOptions a, b;
  b.seed = 2;
  const auto ra = generate_recording("a", a), rb = generate_recording("a", b);
  const auto boxes = paper_parameters().values;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    EXPECT_TRUE(boxes[i].contains(ra.truth.params[i]));
    EXPECT_NE(ra.truth.params[i], rb.truth.params[i]);
  }
  EXPECT_EQ(recording_csv(ra.recording),
            recording_csv(generate_recording("a", a).recording));  // deterministic
  EXPECT_THROW(generate_recording("z", a), std::invalid_argument);
}

TEST(SyntheticPlant, RefusesSamplingRatesOutsideItsRange) {
  // At 20 kHz the jittered time stamps still increase; a rate that is not a number, negative or
  // beyond it is refused instead of giving one sample (or a vector of a negative size).
  PlantOptions o;
  o.fs_hz = PlantOptions::kMaxFsHz;
  const Recording r = generate_recording("b", o).recording;
  ASSERT_EQ(r.t.size(), 80001u);
  for (std::size_t i = 1; i < r.t.size(); ++i) ASSERT_GT(r.t[i], r.t[i - 1]) << i;
  for (double fs : {-1.0, 0.0, 0.5, 20000.5, 1e300, std::nan("")}) {
    o.fs_hz = fs;
    EXPECT_THROW(generate_recording("a", o), std::invalid_argument) << fs;
  }
}

TEST(SyntheticPlant, PipelineBoundsHoldTheTruth) {
  for (bool ideal : {true, false}) {
    for (std::uint64_t seed : {1, 2, 3}) {
      for (const std::string scenario : {"identification", "b"}) {
        PlantOptions o;
        o.seed = seed;
        o.ideal = ideal;
        const SyntheticRecording r = generate_recording(scenario, o);
        const DerivativeEstimate e = estimate_derivatives(r.recording);
        long total = 0, inside = 0;
        for (std::size_t k = 0; k < e.t.size(); ++k) {
          const int i = e.index[k];
          const auto& y = r.truth.states[i];
          const double truth[6] = {y[0], y[1], r.truth.ddy1[i], y[2], y[3], r.truth.ddy3[i]};
          const Interval* est[6] = {&e.y1.q[k], &e.y1.dq[k], &e.y1.ddq[k],
                                    &e.y3.q[k], &e.y3.dq[k], &e.y3.ddq[k]};
          for (int c = 0; c < 6; ++c) {
            ++total;
            inside += est[c]->contains(truth[c]);
          }
        }
        const double coverage = 100.0 * inside / total;
        std::printf(
            "[figure] plant %-14s seed %llu %-5s: truth inside %.3f %% of %ld bounds (%zu samples, "
            "%d dropped)\n",
            scenario.c_str(), static_cast<unsigned long long>(seed), ideal ? "ideal" : "rich",
            coverage, total, e.t.size(), e.dropped);
        EXPECT_GE(coverage, 99.9) << scenario << " seed " << seed << (ideal ? " ideal" : " rich");
      }
    }
  }
}

}  // namespace
}  // namespace vnmpc
