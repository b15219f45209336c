#pragma once
// A strict reader for numeric CSV tables with one header line (the recording format of SPEC §7).
// Every malformed input is reported as "file:line:column: what is wrong".

#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <stdexcept>

namespace vnmpc {

class CsvError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct CsvTable {
  std::string source;                ///< file name, for messages
  std::vector<std::string> columns;  ///< header names, in order
  std::vector<std::vector<double>> rows;
  std::vector<int> lines;  ///< 1-based line number of each row

  /// Index of the column `name`, or -1.
  int column(const std::string& name) const;
  /// Index of the column `name`; throws CsvError naming the file if it is missing.
  int require(const std::string& name) const;
};

/// Parses `text`. With `has_header` false, columns are named c0, c1, ...
/// Throws CsvError on: empty input, a header without data rows, a row with too few or too many
/// fields, an empty field, text or junk in a number, NaN or infinity, overflow, and a number
/// above `max_abs` in magnitude.
CsvTable parse_csv(std::string_view text, const std::string& source, bool has_header = true,
                   double max_abs = std::numeric_limits<double>::infinity());

/// Reads and parses a file (CsvError "file:1:1: cannot open" if it cannot be read).
CsvTable read_csv(const std::string& path, bool has_header = true,
                  double max_abs = std::numeric_limits<double>::infinity());

}  // namespace vnmpc
