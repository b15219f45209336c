// vnmpc: the command-line program. Parses, dispatches, and maps outcomes to exit statuses:
// 0 done, 1 could not do it (with the reason), 2 bad usage or bad input.

#include <exception>
#include <iostream>
#include <new>
#include <vector>

#include <glog/logging.h>

#include "reports/cli/cli_common.h"

int main(int argc, char** argv) {
  using namespace vnmpc::cli;
  // Ceres logs through glog to standard error (a residual that is not finite, a covariance it
  // cannot factor), whatever its solver's logging options say. This program reports outcomes
  // itself, one line each, so only glog's fatal messages get through.
  FLAGS_minloglevel = google::GLOG_FATAL;
  CLI::App app{"vnmpc: guaranteed identification and validated nonlinear model predictive control",
               "vnmpc"};
  app.set_version_flag("--version", std::string("vnmpc ") + VNMPC_VERSION);
  app.require_subcommand(1);
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "No progress messages on standard error");

  std::vector<Subcommand> commands;
  try {
    commands.push_back(add_demo(app));
    commands.push_back(add_simulate(app));
    commands.push_back(add_bench(app));
    commands.push_back(add_filter(app));
    commands.push_back(add_dsp(app));
    commands.push_back(add_generate(app));
    commands.push_back(add_identify(app));
    commands.push_back(add_control(app));
    commands.push_back(add_coverage(app));
    require_finite_options(app);
  } catch (const std::exception& e) {
    std::cerr << "vnmpc: internal error while setting up: " << e.what() << '\n';
    return 1;
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::string what = e.what();
    if (what.empty()) what = "bad usage";
    std::cerr << "vnmpc: " << what << " (see 'vnmpc --help')\n";
    return 2;
  }
  set_quiet(quiet);

  for (const auto& command : commands) {
    if (!command.app->parsed()) continue;
    try {
      return command.run();
    } catch (const UsageError& e) {
      std::cerr << "vnmpc " << command.app->get_name() << ": " << e.what() << '\n';
      return 2;
    } catch (const CannotDo& e) {
      std::cerr << "vnmpc " << command.app->get_name() << ": " << e.what() << '\n';
      return 1;
    } catch (const std::invalid_argument& e) {
      std::cerr << "vnmpc " << command.app->get_name() << ": bad input: " << e.what() << '\n';
      return 2;
    } catch (const std::bad_alloc&) {
      std::cerr << "vnmpc " << command.app->get_name() << ": out of memory\n";
      return 1;
    } catch (const std::exception& e) {
      std::cerr << "vnmpc " << command.app->get_name() << ": " << e.what() << '\n';
      return 1;
    } catch (...) {
      std::cerr << "vnmpc " << command.app->get_name() << ": unknown internal error\n";
      return 1;
    }
  }
  std::cerr << "vnmpc: no command given (see 'vnmpc --help')\n";
  return 2;
}
