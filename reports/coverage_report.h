#pragma once
// Coverage tables (Table 2) and tube figures (Fig. 3 analog).

#include <string>
#include <vector>

#include "identify/coverage.h"

namespace vnmpc::reports {

struct CoverageRow {
  std::string source;
  long n_t = 0, n_q = 0, samples = 0;
  double coverage_percent = 0.0;
  double t_start = 0.0, t_reached = 0.0, t_end = 0.0, horizon = 0.0, seconds = 0.0;
  int pieces = 0;
  std::vector<CoverageResult> series;
};

/// A Markdown table of rows.
std::string coverage_table(const std::vector<CoverageRow>& rows, bool horizon);

/// Fig. 3 analog: the measured y3 (black) and the tubes of one or two parameter sets (blue: the
/// first, red: the second; `second` may be empty) for one recording. PNG bytes.
std::vector<unsigned char> coverage_figure(const CoverageRow& first, const CoverageRow& second,
                                           const std::string& title,
                                           const std::string& first_label = "IA tube",
                                           const std::string& second_label = "LSMI tube");

}  // namespace vnmpc::reports
