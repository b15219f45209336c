#include "reports/cli/cli_common.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "reports/tables.h"

namespace vnmpc::cli {

namespace {
bool g_quiet = false;  // the CLI's own presentation setting, never read by library code
}

void status(const std::string& line) {
  if (!g_quiet) std::cerr << line << '\n';
}

void set_quiet(bool quiet) { g_quiet = quiet; }

namespace {

// The input's check (InputCheck), said once the readings' check passed.
void report_input_check(const Recording& rec, const DerivativeEstimate& est) {
  if (const InputCheck& ic = est.input_check; ic.refuted > 0 || ic.refuted_dq > 0) {
    const std::size_t n = est.t.size(), left = ic.unheld();
    status(rec.source + ": the input has content above the filters' band (as an acceleration, " +
           reports::fmt(ic.worst_miss, 3) + " beyond the bound's allowance, the input reaching " +
           reports::fmt(ic.scale, 3) + "), so the speed and acceleration bounds do not hold at " +
           std::to_string(left) + " of " + std::to_string(n) +
           " samples (misses and their neighbours): no row or tube that needs the filters' "
           "bounds starts there (identify builds integrated rows from the readings instead); "
           "least squares keeps them");
  }
}

}  // namespace

void require_band_check(const Recording& rec, const DerivativeEstimate& est) {
  struct Joint {
    const JointEstimate* estimate;
    const char* name;
    int column;  // the angle's column in both formats (SPEC: t,y1,y3; QUBE: V,theta,alpha)
    double count;
  };
  const double two_pi = 2.0 * std::numbers::pi;
  const Joint joints[] = {{&est.y1, "y1", 2, two_pi / rec.meta.encoder_cpr_y1},
                          {&est.y3, "y3", 3, two_pi / rec.meta.encoder_cpr_y3}};
  const Joint* worst = nullptr;
  for (const Joint& j : joints) {
    if (j.estimate->check.refuted == 0) continue;
    if (!worst ||
        j.estimate->check.worst_miss / j.count > worst->estimate->check.worst_miss / worst->count)
      worst = &j;
  }
  std::string refuted;
  for (double f : est.refuted_cutoffs)
    refuted += (refuted.empty() ? "" : ", ") + reports::fmt(f, 3);
  if (!worst) {
    if (!refuted.empty()) {
      status(rec.source + ": the readings refute the filters' bounds at cut-off " + refuted +
             " Hz; using " + reports::fmt(est.cutoff_hz, 3) + " Hz");
    }
    report_input_check(rec, est);
    return;
  }
  const BandCheck& c = worst->estimate->check;
  const int i = est.index[static_cast<std::size_t>(c.worst)];
  const int line = rec.lines.empty() ? i + 1 : rec.lines[static_cast<std::size_t>(i)];
  const int misses = est.y1.check.refuted + est.y3.check.refuted;
  throw UsageError(rec.source + ":" + std::to_string(line) + ":" + std::to_string(worst->column) +
                   ": the filtered " + worst->name + " misses the reading by " +
                   reports::fmt(c.worst_miss / worst->count, 3) + " counts beyond its bound (" +
                   std::to_string(misses) + " samples): the motion has content above " +
                   reports::fmt(est.cutoff_hz / 2.0, 3) + " Hz (half the " +
                   reports::fmt(est.cutoff_hz, 3) +
                   " Hz cut-off), so the filters' bounds do not hold; " +
                   (refuted.empty() ? std::string("raise --cutoff")
                                    : "the automatic cut-off tried " + refuted +
                                          " Hz, up to 0.4 fs: the recording has motion (or a "
                                          "glitch) no cut-off here can bound"));
}

void status_inline(const std::string& line) {
  if (!g_quiet) std::cerr << '\r' << line << "\x1b[K" << std::flush;
}

void status_inline_end() {
  if (!g_quiet) std::cerr << '\n';
}

std::string bundled_data_dir() {
  if (const char* env = std::getenv("VNMPC_DATA"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed =
        exe.parent_path().parent_path() / "share" / "vnmpc" / "data";
    if (std::filesystem::exists(installed / "identification.csv", ec)) return installed.string();
  }
#ifdef VNMPC_SOURCE_DIR
  return std::string(VNMPC_SOURCE_DIR) + "/data";
#else
  return "data";
#endif
}

std::vector<Interval> parse_box(const std::string& text, std::size_t count,
                                const std::string& flag) {
  std::vector<Interval> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string part =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t colon = part.find(':');
    try {
      if (colon == std::string::npos) {
        out.push_back(Interval::decimal(part));
      } else {
        const Interval lo = Interval::decimal(part.substr(0, colon));
        const Interval hi = Interval::decimal(part.substr(colon + 1));
        if (lo.lo() > hi.hi()) {
          throw UsageError(flag + ": component " + std::to_string(out.size() + 1) +
                           " has lo > hi ('" + part + "')");
        }
        out.push_back(hull(lo, hi));
      }
    } catch (const std::invalid_argument&) {
      throw UsageError(flag + ": component " + std::to_string(out.size() + 1) +
                       ": expected a number or lo:hi, got '" + part + "'");
    }
    if (!out.back().is_bounded()) throw UsageError(flag + ": components must be finite");
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (out.size() != count) {
    throw UsageError(flag + ": expected " + std::to_string(count) +
                     " comma-separated components, got " + std::to_string(out.size()));
  }
  return out;
}

namespace {

// The number a value of a floating-point option spells, if all of it is one (else CLI11's own
// conversion reports it): beyond double's range it is +-inf, below it 0 or a subnormal number.
std::optional<double> option_number(const std::string& text) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text[0]))) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return std::nullopt;
  return v;
}

CLI::Validator number_check(const char* name, std::function<bool(double)> accept,
                            std::string expected) {
  return CLI::Validator(
      [accept = std::move(accept), expected = std::move(expected)](std::string& text) {
        const std::optional<double> v = option_number(text);
        if (!v || accept(*v)) return std::string();
        return "expected " + expected + ", got '" + text + "'";
      },
      "", name);
}

// "2", "0.5", "1e+06": a bound as a user would write it.
std::string bound_text(double v) { return reports::fmt(v, 6); }

}  // namespace

void require_finite_options(CLI::App& app) {
  static const CLI::Validator finite = number_check(
      "FINITE", [](double v) { return std::isfinite(v); }, "a finite number");
  for (CLI::Option* opt : app.get_options()) {
    if (opt->get_type_name() == "FLOAT") opt->check(finite);
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    require_finite_options(*sub);
}

const CLI::Validator& positive_value() {
  static const CLI::Validator v = number_check(
      "POSITIVE", [](double x) { return x > 0.0; }, "a positive number");
  return v;
}

const CLI::Validator& non_negative_value() {
  static const CLI::Validator v = number_check(
      "NONNEGATIVE", [](double x) { return x >= 0.0; }, "a number >= 0");
  return v;
}

const CLI::Validator& encoder_counts() {
  static const CLI::Validator v = at_least(kMinEncoderCpr);
  return v;
}

CLI::Validator at_least(double lo) {
  return number_check(
      "ATLEAST", [lo](double x) { return x >= lo; }, "a number >= " + bound_text(lo));
}

CLI::Validator accepting(std::function<bool(double)> accept, std::string expected) {
  return number_check("ACCEPTING", std::move(accept), std::move(expected));
}

CLI::Validator within(double lo, double hi) {
  return number_check(
      "WITHIN", [lo, hi](double x) { return x >= lo && x <= hi; },
      "a number in [" + bound_text(lo) + ", " + bound_text(hi) + "]");
}

std::vector<double> parse_numbers(const std::string& text, const std::string& flag,
                                  std::size_t min_count, std::size_t max_count) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    // (strtod, not stod: an underflow such as 1e-320 is a number, 0 or subnormal.)
    const std::optional<double> v = option_number(part);
    if (!v) throw UsageError(flag + ": expected a number, got '" + part + "'");
    if (!std::isfinite(*v))
      throw UsageError(flag + ": expected a finite number, got '" + part + "'");
    out.push_back(*v);
  }
  if (out.size() < min_count || out.size() > max_count) {
    throw UsageError(flag + ": expected " +
                     (min_count == max_count
                          ? std::to_string(min_count)
                          : std::to_string(min_count) + " to " + std::to_string(max_count)) +
                     " comma-separated numbers, got " + std::to_string(out.size()));
  }
  return out;
}

void add_integrator_options(CLI::App& app, vnmpc::ValidatedIntegratorOptions& options) {
  app.add_option("--order", options.order, "Taylor order (wide sets)")
      ->capture_default_str()
      ->check(within(2, 40));
  app.add_option("--min-order", options.min_order,
                 "Wide steps take the least order from this one up to --order whose step-size "
                 "rule allows the step the input grid allows, or --order where a reduced order's "
                 "step is rejected (0: always --order)")
      ->capture_default_str()
      ->check(accepting([](double x) { return x == 0.0 || (x >= 2.0 && x <= 40.0); },
                        "0 (off) or a number in [2, 40]"));
  app.add_option_function<std::string>(
         "--flow", [&options](const std::string& flow) { options.affine = flow == "affine"; },
         "Flow over wide sets: affine (affine forms in the symbols) or mean-value (interval "
         "Jacobian over sub-boxes)")
      ->check(CLI::IsMember({"affine", "mean-value"}))
      ->default_str(options.affine ? "affine" : "mean-value");
  app.add_option("--thin-order", options.thin_order,
                 "Taylor order for point-like steps (set, parameters and input all thinner than "
                 "1e-6)")
      ->capture_default_str()
      ->check(within(2, 40));
  app.add_option("--abs-tol", options.abs_tol, "Local error target per step")
      ->capture_default_str()
      ->check(positive_value());
  app.add_option("--rel-tol", options.rel_tol, "Local error target relative to width")
      ->capture_default_str()
      ->check(non_negative_value());
  app.add_option("--max-step", options.max_step,
                 "Largest step (s); smaller steps carry wide sets further (B4: 0.1 -> 0.002 s "
                 "reaches 0.095 s instead of 0.085 s)")
      ->capture_default_str()
      ->check(positive_value());
  app.add_option("--remainder-symbols", options.remainder_symbol_steps,
                 "Keep this many wide steps' worth of remainder as symbols of their own instead "
                 "of wrapping it (0: off; each step adds one symbol per state)")
      ->capture_default_str()
      ->check(within(0, 64));
  app.add_option_function<std::string>(
         "--product-symbols",
         [&options](const std::string& v) { options.product_symbols = v == "on"; },
         "Carry the bilinear terms of the uncertain parameters with each other, the inputs and "
         "the remainder on symbols of their own (second order in the parameters; B4 reaches "
         "0.085 s instead of 0.068 s, at 8x the time per integration)")
      ->check(CLI::IsMember({"on", "off"}))
      ->default_str(options.product_symbols ? "on" : "off");
  app.add_option("--input-symbols", options.max_input_symbols,
                 "Keep at most this many input symbols (one per control step with an uncertain "
                 "input); beyond, one is folded into the remainder box")
      ->capture_default_str()
      ->check(at_least(1));
  app.add_option_function<std::string>(
         "--fold", [&options](const std::string& v) { options.fold_smallest = v == "smallest"; },
         "Which input or remainder symbol to fold when there are too many: the one with the "
         "least share of the set's width, or the oldest (a long tube of a narrow box: scenario "
         "(a) under the LSMI point reaches 3.27 s instead of 2.10 s with smallest)")
      ->check(CLI::IsMember({"smallest", "oldest"}))
      ->default_str(options.fold_smallest ? "smallest" : "oldest");
}

}  // namespace vnmpc::cli
