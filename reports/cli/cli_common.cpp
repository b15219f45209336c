#include "reports/cli/cli_common.h"

#include <iostream>

namespace vnmpc::cli {

namespace {
bool g_quiet = false;  // the CLI's own presentation setting, never read by library code
}

void status(const std::string& line) {
  if (!g_quiet) std::cerr << line << '\n';
}

void set_quiet(bool quiet) { g_quiet = quiet; }

}  // namespace vnmpc::cli
