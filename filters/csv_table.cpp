#include "filters/csv_table.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace vnmpc {

namespace {

[[noreturn]] void fail(const std::string& source, int line, int column, const std::string& what) {
  throw CsvError(source + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + what);
}

std::string printable(std::string_view field) {
  std::string out;
  for (char c : field) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 32 && u < 127) {
      out.push_back(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    }
    if (out.size() > 40) {
      out += "...";
      break;
    }
  }
  return out;
}

std::string printable_limit(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return std::string(s.substr(a, b - a));
}

}  // namespace

int CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return static_cast<int>(i);
  }
  return -1;
}

int CsvTable::require(const std::string& name) const {
  const int c = column(name);
  if (c < 0) {
    std::string have;
    for (const auto& col : columns) have += (have.empty() ? "" : ", ") + col;
    fail(source, 1, 1, "missing column '" + name + "' (columns: " + have + ")");
  }
  return c;
}

CsvTable parse_csv(std::string_view text, const std::string& source, bool has_header,
                   double max_abs) {
  CsvTable table;
  table.source = source;
  if (text.empty()) fail(source, 1, 1, "empty file");
  std::size_t pos = 0;
  int line = 0;
  std::size_t width = 0;
  while (pos < text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string_view raw = text.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    if (trim(raw).empty()) {
      if (line == 1) fail(source, 1, 1, "empty first line (expected the header)");
      continue;  // blank lines are allowed between and after rows
    }
    // Split into fields, tracking the column of each.
    std::vector<std::pair<std::string_view, int>> fields;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= raw.size(); ++i) {
      if (i == raw.size() || raw[i] == ',') {
        fields.emplace_back(raw.substr(start, i - start), static_cast<int>(start) + 1);
        start = i + 1;
      }
    }
    if (line == 1 && has_header) {
      for (const auto& [f, col] : fields) {
        const std::string name = trim(f);
        if (name.empty()) fail(source, line, col, "empty column name in the header");
        for (char c : name) {
          const auto u = static_cast<unsigned char>(c);
          if (u < 32 || u >= 127) fail(source, line, col, "unreadable header (binary data?)");
        }
        if (table.column(name) >= 0) fail(source, line, col, "duplicate column '" + name + "'");
        table.columns.push_back(name);
      }
      width = table.columns.size();
      continue;
    }
    if (width == 0) {
      width = fields.size();
      for (std::size_t i = 0; i < width; ++i) table.columns.push_back("c" + std::to_string(i));
    }
    if (fields.size() < width) {
      fail(source, line, static_cast<int>(raw.size()) + 1,
           "expected " + std::to_string(width) + " fields, got " + std::to_string(fields.size()));
    }
    if (fields.size() > width) {
      fail(source, line, fields[width].second,
           "expected " + std::to_string(width) + " fields, got " + std::to_string(fields.size()));
    }
    std::vector<double> row(width);
    for (std::size_t i = 0; i < width; ++i) {
      const std::string f = trim(fields[i].first);
      const int col = fields[i].second;
      if (f.empty()) fail(source, line, col, "empty field in column '" + table.columns[i] + "'");
      errno = 0;
      char* endp = nullptr;
      const double v = std::strtod(f.c_str(), &endp);
      if (endp != f.c_str() + f.size()) {
        fail(source, line, col,
             "expected a number in column '" + table.columns[i] + "', got '" + printable(f) + "'");
      }
      if (std::isnan(v)) fail(source, line, col, "NaN in column '" + table.columns[i] + "'");
      if (std::isinf(v) || (errno == ERANGE && std::fabs(v) > 1.0)) {
        fail(source, line, col, "number out of range in column '" + table.columns[i] + "'");
      }
      if (std::fabs(v) > max_abs) {
        fail(source, line, col,
             "expected a number within +-" + printable_limit(max_abs) + " in column '" +
                 table.columns[i] + "', got '" + printable(f) + "'");
      }
      row[i] = v;
    }
    table.rows.push_back(std::move(row));
    table.lines.push_back(line);
  }
  if (table.rows.empty()) fail(source, line + 1, 1, "no data rows (only a header)");
  return table;
}

CsvTable read_csv(const std::string& path, bool has_header, double max_abs) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, 1, 1, "cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_csv(text.str(), path, has_header, max_abs);
}

}  // namespace vnmpc
