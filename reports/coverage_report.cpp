#include "reports/coverage_report.h"

#include <algorithm>
#include <cmath>

#include "reports/plot.h"
#include "reports/tables.h"

namespace vnmpc::reports {

std::string coverage_table(const std::vector<CoverageRow>& rows, bool horizon) {
  std::vector<std::vector<std::string>> cells;
  for (const auto& r : rows) {
    cells.push_back(
        {r.source, std::to_string(r.n_t) + " of " + std::to_string(r.samples),
         std::to_string(r.n_q), fmt(r.coverage_percent, 4) + " %",
         horizon ? "-" : fmt(r.t_reached - r.t_start, 4) + " of " + fmt(r.t_end - r.t_start, 4),
         horizon ? fmt(r.horizon, 3) : std::to_string(r.pieces), fmt(r.seconds, 3)});
  }
  return markdown_table({"recording", "N_t (of the samples)", "N_q", "coverage", "tube span (s)",
                         horizon ? "horizon (s)" : "pieces", "seconds"},
                        cells);
}

std::vector<unsigned char> coverage_figure(const CoverageRow& first, const CoverageRow& second,
                                           const std::string& title, const std::string& first_label,
                                           const std::string& second_label) {
  Figure f;
  f.title = title;
  f.x_label = "t (s)";
  f.y_label = "y3 (rad)";
  f.width = 1000;
  f.height = 520;
  double lo = INFINITY, hi = -INFINITY;
  auto band = [&](const CoverageRow& row, const std::string& label, Color c) {
    for (const auto& s : row.series) {
      Band b{label, {}, {}, {}, c};
      for (std::size_t i = 0; i < s.t.size(); ++i) {
        if (s.tube[i].is_empty() || !s.tube[i].is_bounded()) {
          if (!b.x.empty()) {
            f.bands.push_back(b);
            b.x.clear(), b.lo.clear(), b.hi.clear();
            b.label.clear();
          }
          continue;
        }
        b.x.push_back(s.t[i]);
        b.lo.push_back(s.tube[i].lo());
        b.hi.push_back(s.tube[i].hi());
      }
      if (!b.x.empty()) f.bands.push_back(b);
    }
  };
  if (!second.series.empty()) band(second, second_label, {214, 39, 40});
  band(first, first_label, {31, 119, 180});
  for (const auto& s : first.series) {
    Series m{"measured y3", {}, {}, {0, 0, 0}, 1};
    for (std::size_t i = 0; i < s.t.size(); ++i) {
      m.x.push_back(s.t[i]);
      m.y.push_back(s.reading[i].mid());
      lo = std::min(lo, s.reading[i].lo());
      hi = std::max(hi, s.reading[i].hi());
    }
    f.series.push_back(m);
  }
  // Keep only the first label of each kind in the legend.
  bool seen_first = false, seen_second = false, seen_m = false;
  for (auto& b : f.bands) {
    bool& seen = b.label == first_label ? seen_first : seen_second;
    if (b.label.empty()) continue;
    if (seen) b.label.clear();
    seen = true;
  }
  for (auto& s : f.series) {
    if (seen_m) s.label.clear();
    seen_m = true;
  }
  const double pad = 0.2 * std::max(hi - lo, 1e-3);
  f.y_min = lo - pad;
  f.y_max = hi + pad;
  return render_png(f);
}

}  // namespace vnmpc::reports
