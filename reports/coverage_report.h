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
  /// Paper mode: the samples past the tube that the storage function's level set bounded, those
  /// it covered (apart from n_t and n_q), how far, and its widest y3 box
  /// (CoverageResult::bounded_*).
  long bounded_t = 0, bounded_q = 0;
  double bounded_to = 0.0, bounded_width = 0.0;
  std::vector<CoverageResult> series;
  /// Adds a series' counts (the first sets the start and t_reached, the last the end).
  void add(const CoverageResult& c);
};

/// What the tube and the level set past it cover: "100 % of 106 in the tube; 1894 more to 4 s
/// in the energy's level set (y3 width <= 3.49 rad), 100 %"; "- (no sample reached)" for none.
std::string coverage_text(const CoverageRow& row);

/// A Markdown table of rows.
std::string coverage_table(const std::vector<CoverageRow>& rows, bool horizon);

/// Fig. 3 analog: the measured y3 (black) and the tubes of one or two parameter sets (blue: the
/// first, red: the second; `second` may be empty) for one recording. PNG bytes.
std::vector<unsigned char> coverage_figure(const CoverageRow& first, const CoverageRow& second,
                                           const std::string& title,
                                           const std::string& first_label = "IA tube",
                                           const std::string& second_label = "LSMI tube");

}  // namespace vnmpc::reports
