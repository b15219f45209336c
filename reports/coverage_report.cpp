#include "reports/coverage_report.h"

#include <algorithm>
#include <cmath>

#include "reports/plot.h"
#include "reports/tables.h"

namespace vnmpc::reports {

void CoverageRow::add(const CoverageResult& c) {
  if (series.empty()) {
    t_start = c.t_start;
    t_reached = c.t_reached;
  }
  t_end = c.t_end;
  n_t += c.n_t;
  n_q += c.n_q;
  samples += c.samples;
  pieces = std::max(pieces, c.pieces);
  seconds += c.seconds;
  bounded_t += c.bounded_t;
  bounded_q += c.bounded_q;
  bounded_to = std::max(bounded_to, c.bounded_to);
  bounded_width = std::max(bounded_width, c.bounded_width);
  series.push_back(c);
  coverage_percent = n_t > 0 ? 100.0 * static_cast<double>(n_q) / static_cast<double>(n_t) : 0.0;
}

std::string coverage_text(const CoverageRow& row) {
  auto pct = [](long q, long t) {
    return fmt(100.0 * static_cast<double>(q) / static_cast<double>(t), 4) + " %";
  };
  if (row.n_t == 0 && row.bounded_t == 0) return "- (no sample reached)";
  std::string text =
      row.n_t > 0 ? pct(row.n_q, row.n_t) + " of " + std::to_string(row.n_t) : "none";
  if (row.bounded_t > 0)
    text += " in the tube; " + std::to_string(row.bounded_t) + " more to " +
            fmt(row.bounded_to - row.t_start, 3) +
            " s in the energy's level set (y3 width <= " + fmt(row.bounded_width, 3) + " rad), " +
            pct(row.bounded_q, row.bounded_t);
  return text;
}

std::string coverage_table(const std::vector<CoverageRow>& rows, bool horizon) {
  std::vector<std::vector<std::string>> cells;
  for (const auto& r : rows) {
    std::vector<std::string> row{r.source,
                                 std::to_string(r.n_t) + " of " + std::to_string(r.samples),
                                 std::to_string(r.n_q), fmt(r.coverage_percent, 4) + " %"};
    if (!horizon) {
      row.push_back(fmt(r.t_reached - r.t_start, 4) + " of " + fmt(r.t_end - r.t_start, 4));
      row.push_back(r.bounded_t > 0 ? std::to_string(r.bounded_t) + " samples to " +
                                          fmt(r.bounded_to - r.t_start, 4) + " s, " +
                                          std::to_string(r.bounded_q) + " covered, y3 width <= " +
                                          fmt(r.bounded_width, 3) + " rad"
                                    : "-");
    }
    row.push_back(horizon ? fmt(r.horizon, 3) : std::to_string(r.pieces));
    row.push_back(fmt(r.seconds, 3));
    cells.push_back(std::move(row));
  }
  std::vector<std::string> head{"recording", "N_t (of the samples)", "N_q", "coverage"};
  if (!horizon) {
    head.push_back("tube span (s)");
    head.push_back("past it: the energy's level set");
  }
  head.push_back(horizon ? "horizon (s)" : "pieces");
  head.push_back("seconds");
  return markdown_table(head, cells);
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
  // The tube past t_reached is the storage function's level set (paper mode): a lighter band of
  // its own, drawn under every tube.
  std::vector<Band> levels;
  auto band = [&](const CoverageRow& row, const std::string& label, Color c) {
    for (const auto& s : row.series) {
      Band b{label, {}, {}, {}, c};
      if (s.bounded_t > 0) {
        const auto light = [](unsigned char v) {
          return static_cast<unsigned char>((v + 510) / 3);
        };
        Band level{
            label + ": energy bound past it", {}, {}, {}, {light(c.r), light(c.g), light(c.b)}};
        for (std::size_t i = 0; i < s.t.size(); ++i) {
          if (s.t[i] < s.t_reached || s.tube[i].is_empty() || !s.tube[i].is_bounded()) continue;
          level.x.push_back(s.t[i]);
          level.lo.push_back(s.tube[i].lo());
          level.hi.push_back(s.tube[i].hi());
        }
        if (!level.x.empty()) levels.push_back(level);
      }
      for (std::size_t i = 0; i < s.t.size(); ++i) {
        if (s.bounded_t > 0 && s.t[i] > s.t_reached) break;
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
  f.bands.insert(f.bands.begin(), levels.begin(), levels.end());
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
  // Keep only the first band of each label in the legend.
  std::vector<std::string> seen_labels;
  bool seen_m = false;
  for (auto& b : f.bands) {
    if (b.label.empty()) continue;
    if (std::find(seen_labels.begin(), seen_labels.end(), b.label) != seen_labels.end())
      b.label.clear();
    else
      seen_labels.push_back(b.label);
  }
  for (auto& s : f.series) {
    if (seen_m) s.label.clear();
    seen_m = true;
  }
  double pad = 0.2 * std::max(hi - lo, 1e-3);
  // The energy's level sets in full: their width is the point of drawing them.
  for (const Band& b : levels) {
    for (std::size_t i = 0; i < b.x.size(); ++i) {
      lo = std::min(lo, b.lo[i]);
      hi = std::max(hi, b.hi[i]);
    }
    pad = 0.05 * std::max(hi - lo, 1e-3);
  }
  f.y_min = lo - pad;
  f.y_max = hi + pad;
  return render_png(f);
}

}  // namespace vnmpc::reports
