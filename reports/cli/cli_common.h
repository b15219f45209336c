#pragma once
// Shared pieces of the vnmpc command-line program. Only the CLI prints and chooses exit codes.

#include <functional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace vnmpc::cli {

/// Bad usage or bad input: exit status 2. The message names file:line:column where it applies.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The request was understood but could not be done (validation failed, infeasible, empty set):
/// exit status 1.
class CannotDo : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A registered subcommand: its CLI11 app and what to run once it parsed.
struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Subcommand add_demo(CLI::App& root);

/// A progress or status line on standard error (suppressed by --quiet).
void status(const std::string& line);
void set_quiet(bool quiet);

}  // namespace vnmpc::cli
