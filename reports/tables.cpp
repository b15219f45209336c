#include "reports/tables.h"

#include <cstdio>
#include <sstream>

namespace vnmpc::reports {

std::string tube_csv(const OdeModel& model, const Tube& tube) {
  std::ostringstream out;
  out << "t_lo,t_hi";
  for (const auto& s : model.states()) out << ',' << s.name << "_lo," << s.name << "_hi";
  for (const auto& s : model.states()) out << ',' << s.name << "_end_lo," << s.name << "_end_hi";
  out << '\n';
  for (const auto& step : tube.steps) {
    // Times are the doubles of the tube (17 digits read back to them exactly); state bounds
    // are printed outward.
    out << fmt(step.t_lo, 17) << ',' << fmt(step.t_hi, 17);
    for (const auto& box : step.all) {
      out << ',' << format_bound(box.lo(), false) << ',' << format_bound(box.hi(), true);
    }
    for (std::size_t i = 0; i < step.all.size(); ++i) {
      const Interval& box = i < step.end.size() ? step.end[i] : step.all[i];
      out << ',' << format_bound(box.lo(), false) << ',' << format_bound(box.hi(), true);
    }
    out << '\n';
  }
  return out.str();
}

std::string markdown_table(const std::vector<std::string>& header,
                           const std::vector<std::vector<std::string>>& rows) {
  std::ostringstream out;
  out << '|';
  for (const auto& h : header) out << ' ' << h << " |";
  out << "\n|";
  for (std::size_t i = 0; i < header.size(); ++i) out << "---|";
  out << '\n';
  for (const auto& row : rows) {
    out << '|';
    for (const auto& cell : row) out << ' ' << cell << " |";
    out << '\n';
  }
  return out.str();
}

std::string fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace vnmpc::reports
