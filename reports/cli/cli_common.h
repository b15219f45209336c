#pragma once
// Shared pieces of the vnmpc command-line program. Only the CLI prints and chooses exit codes.

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "filters/derivative_pipeline.h"
#include "filters/recording.h"
#include "model/interval.h"
#include "model/validated_integrator.h"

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
Subcommand add_simulate(CLI::App& root);
Subcommand add_bench(CLI::App& root);
Subcommand add_filter(CLI::App& root);
Subcommand add_dsp(CLI::App& root);
Subcommand add_generate(CLI::App& root);
Subcommand add_identify(CLI::App& root);
Subcommand add_control(CLI::App& root);
Subcommand add_coverage(CLI::App& root);

/// The model-error torques (arm, pendulum; N*m) for tubes of a parameter set: `given`
/// ("a" or "a,b") if not empty, else the ones recorded in the parameter file by identify,
/// else 0. With `held_input`, the torques identify recorded for recordings whose filtered bounds
/// the input refutes, where it recorded them (else the same). Throws UsageError for a malformed
/// `given`.
std::vector<double> model_error_of(const std::string& params_spec, const std::string& given,
                                   bool held_input = false);

/// The validated integrator's options shared by `simulate` and `bench`: --order, --flow,
/// --thin-order, --abs-tol, --rel-tol (writing into `options`, which must outlive `app`).
void add_integrator_options(CLI::App& app, vnmpc::ValidatedIntegratorOptions& options);

/// Makes every floating-point option of `app` and of its subcommands refuse a value that is not
/// a finite number (nan, inf): a parse error naming the option, before any command runs.
void require_finite_options(CLI::App& app);

/// For options whose default is a sentinel (0 or -1: "from the sidecar", "off", "automatic"):
/// a value given must be a positive number, or a number >= 0.
const CLI::Validator& positive_value();
const CLI::Validator& non_negative_value();
/// A value given must be a number >= lo, or within [lo, hi] (the message names the option).
CLI::Validator at_least(double lo);
CLI::Validator within(double lo, double hi);
/// --encoder-cpr: at least kMinEncoderCpr counts per revolution (a quadrature encoder's fewest),
/// as a recording's sidecar must state.
const CLI::Validator& encoder_counts();
/// A value given must be a number that `accept` takes; otherwise "--flag: expected <expected>,
/// got '<value>'".
CLI::Validator accepting(std::function<bool(double)> accept, std::string expected);

/// Parses "a,b:c,..." into `count` intervals: each component a decimal number or lo:hi, both
/// enclosed outward. Throws UsageError naming `flag` on bad syntax or a wrong count.
std::vector<vnmpc::Interval> parse_box(const std::string& text, std::size_t count,
                                       const std::string& flag);

/// Parses "a,b,..." into finite numbers (at least `min_count`, at most `max_count`). Throws
/// UsageError naming `flag` otherwise.
std::vector<double> parse_numbers(const std::string& text, const std::string& flag,
                                  std::size_t min_count, std::size_t max_count);

/// Refuses filtered estimates whose q bound misses a reading's own interval (the band
/// assumption of the filters' bounds is then false, and nothing built on them is guaranteed):
/// throws UsageError naming the recording's file:line:column of the widest miss, the count of
/// misses and the cut-off to raise.
void require_band_check(const Recording& rec, const DerivativeEstimate& est);

/// A progress or status line on standard error (suppressed by --quiet).
void status(const std::string& line);
/// The same, rewriting the current terminal line (for a progress bar); status_inline_end() ends
/// it with a newline.
void status_inline(const std::string& line);
void status_inline_end();

/// The folder of the bundled recordings: $VNMPC_DATA if set, else <prefix>/share/vnmpc/data
/// beside the installed program, else the source tree's data/ (a build-tree run).
std::string bundled_data_dir();
void set_quiet(bool quiet);

}  // namespace vnmpc::cli
