// vnmpc identify: SIVIA and LSMI on one or more recordings (jointly), SPEC §4.

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "filters/derivative_pipeline.h"
#include "filters/recording.h"
#include "identify/idm_data.h"
#include "identify/lsmi.h"
#include "identify/output_error.h"
#include "identify/polytope_hull.h"
#include "identify/sivia.h"
#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "reports/cli/cli_common.h"
#include "reports/identification.h"
#include "reports/output_files.h"
#include "reports/plot.h"
#include "reports/tables.h"

namespace vnmpc::cli {

using reports::IdentificationResult;
using reports::IdentificationSettings;
using reports::identify_pendulum;
using reports::inconsistency;

namespace {

struct IdentifyOptions {
  std::vector<std::string> recordings;
  std::string out;
  std::string format = "spec";
  double encoder_cpr = 0.0;
  std::string method = "both";
  std::string model_error_text = "auto";
  double model_error_margin = 1.5;
  bool varying_model_error = false;
  std::vector<double> model_error{0.002, 0.0005};
  OutputErrorOptions oe;
  std::string prior;
  std::string contractor = "lp";
  SiviaOptions sivia;
  DerivativePipelineOptions pipeline;
  std::string integral_windows = "0.2,0.3,0.4,0.6,0.8,1.2";
  std::string held_acceleration = "auto";
  double arm_spring = 0.0;  ///< the prior's largest ks (N*m/rad); 0: the model has no spring
};

int run_identify(IdentifyOptions o) {
  const auto t_start = std::chrono::steady_clock::now();
  if (o.method != "oe" && o.method != "idm" && o.method != "both")
    throw UsageError("--method: expected oe, idm or both, got '" + o.method + "'");
  const bool auto_error = o.model_error_text == "auto";
  if (!auto_error) {
    o.model_error = parse_numbers(o.model_error_text, "--model-error", 1, 2);
    if (o.model_error.size() == 1) o.model_error.push_back(o.model_error[0]);
    if (!(o.model_error[0] >= 0) || !(o.model_error[1] >= 0))
      throw UsageError("--model-error: expected auto or values >= 0 (N*m), arm and pendulum");
  }
  if (!(o.model_error_margin >= 1.0)) throw UsageError("--model-error-margin: expected >= 1");
  if (const std::string why = o.oe.validate(); !why.empty()) throw UsageError(why);
  IntegralRowOptions integral;
  integral.windows = o.integral_windows == "none"
                         ? std::vector<double>{}
                         : parse_numbers(o.integral_windows, "--integral-windows", 1, 16);
  if (const std::string why = integral.validate(); !why.empty())
    throw UsageError("--integral-windows: expected none or lengths > 0 (s), e.g. 0.2,0.4,0.8");
  if (o.held_acceleration == "off") {
    integral.held_rows = false;
  } else if (o.held_acceleration != "auto") {
    const std::vector<double> a = parse_numbers(o.held_acceleration, "--held-acceleration", 2, 2);
    if (!(a[0] > 0.0) || !(a[1] > 0.0))
      throw UsageError(
          "--held-acceleration: expected auto, off or two bounds > 0 (rad/s^2), arm "
          "and pendulum, e.g. 400,600");
    integral.held_acceleration = {a[0], a[1]};
  }
  if (o.contractor != "lp" && o.contractor != "rows") {
    throw UsageError("--contractor: expected lp or rows, got '" + o.contractor + "'");
  }
  o.sivia.polytope_hull = o.contractor == "lp";
  if (const std::string why = o.sivia.validate(); !why.empty()) throw UsageError(why);
  // Prior: all parameters are physically non-negative; default [0, 10 x the paper's upper bounds].
  // With --arm-spring (or a prior of the spring model) the model is furuta-pendulum+spring: ks in
  // [0, MAX] joins the prior.
  ParamBox prior = o.prior.empty() ? default_identification_prior()
                                   : load_pendulum_parameter_set(o.prior).values;
  if (o.arm_spring > 0.0) {
    if (prior.size() == FurutaPendulumSpringDynamics::params().size())
      throw UsageError("--arm-spring: the prior " + o.prior +
                       " already gives ks; give its range there or here, not both");
    prior.push_back(Interval(0.0, o.arm_spring));
  }
  std::vector<Recording> recs;
  std::vector<DerivativeEstimate> ests;
  for (const auto& path : o.recordings) {
    Recording rec = load_recording(path, o.format);
    if (o.encoder_cpr > 0.0) rec.meta.encoder_cpr_y1 = rec.meta.encoder_cpr_y3 = o.encoder_cpr;
    DerivativeEstimate est = estimate_derivatives(rec, o.pipeline);
    require_band_check(rec, est);
    // A given acceleration bound of the held-input rows must not be one the readings refute.
    if (integral.held_rows && integral.held_acceleration[0] > 0.0 && !integral.windows.empty())
      if (const auto miss = refute_held_acceleration(rec, est, integral.held_acceleration)) {
        const std::size_t i = miss->sample;
        const int line = rec.lines.empty() ? static_cast<int>(i) + 1 : rec.lines[i];
        throw UsageError(
            rec.source + ":" + std::to_string(line) + ":" +
            std::to_string(miss->joint == 0 ? 2 : 3) +
            ": --held-acceleration: the readings' second difference here proves a mean |" +
            (miss->joint == 0 ? "ddq1" : "ddq2") + "| of at least " +
            reports::fmt(miss->at_least, 4) + " rad/s^2 around this sample, above the " +
            reports::fmt(integral.held_acceleration[static_cast<std::size_t>(miss->joint)], 4) +
            " given; raise it, or give auto");
      }
    status("identify: " + path + ": " + std::to_string(est.t.size()) + " samples (" +
           reports::fmt(est.fs, 4) + " Hz, " + std::to_string(est.differentiator.size()) +
           "-tap differentiator)");
    recs.push_back(std::move(rec));
    ests.push_back(std::move(est));
  }
  IdentificationSettings settings;
  settings.method = o.method;
  settings.auto_error = auto_error;
  settings.model_error = o.model_error;
  settings.margin = o.model_error_margin;
  settings.varying_model_error = o.varying_model_error;
  settings.contractor = o.contractor;
  settings.sivia = o.sivia;
  settings.oe = o.oe;
  settings.integral = integral;
  const IdentificationResult r =
      identify_pendulum(recs, ests, prior, settings, [](const std::string& line) { status(line); });
  nlohmann::json sj = r.sivia_json;
  sj["seconds_total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  std::vector<std::filesystem::path> inputs(o.recordings.begin(), o.recordings.end());
  if (!o.prior.empty() && o.prior != "paper") inputs.push_back(o.prior);
  reports::OutputSet out(inputs);
  const std::filesystem::path dir(o.out);
  for (const auto& [name, png] : r.figures)
    out.add(dir / name, std::string(png.begin(), png.end()));
  out.add(dir / "sivia.json", reports::sivia_text(r, sj));
  out.add(dir / "lsmi.json", r.lsmi_json.dump(2) + "\n");
  out.add(dir / "table1.md", r.table1_md);
  out.add(dir / "table1.csv", r.table1_csv);
  out.commit();
  status("identify: " + o.method + " -> " + (dir / "sivia.json").string());
  if (const std::string why = inconsistency(r); !why.empty()) throw CannotDo(why);
  return 0;
}
}  // namespace

Subcommand add_identify(CLI::App& root) {
  auto o = std::make_shared<IdentifyOptions>();
  // The hull is exact after the first box (polytope contractor); the rest refines the paving.
  o->sivia.max_seconds = 5.0;
  o->oe.max_seconds = 30.0;
  CLI::App* app =
      root.add_subcommand("identify", "Guaranteed (SIVIA) and least-squares (LSMI) identification");
  app->add_option("recordings", o->recordings, "Recordings, identified jointly")->required();
  app->add_option("--out", o->out, "Output folder: sivia.json, lsmi.json, table1.md, table1.csv")
      ->required();
  app->add_option("--format", o->format, "spec | qube-servo2")->capture_default_str();
  app->add_option("--encoder-cpr", o->encoder_cpr,
                  "Encoder counts per revolution (overrides the sidecar)")
      ->check(encoder_counts());
  app->add_option("--arm-spring", o->arm_spring,
                  "Identify the model with a spring on the arm (furuta-pendulum+spring: the torque "
                  "-ks y1), ks in [0, MAX] N*m/rad; default: no spring (SPEC's model)")
      ->check(positive_value());
  app->add_option("--model-error", o->model_error_text,
                  "Model-error allowance (N*m): auto (the smallest consistent one times "
                  "--model-error-margin), one value, or arm,pendulum")
      ->capture_default_str();
  app->add_option("--model-error-margin", o->model_error_margin,
                  "Margin on the automatic model error")
      ->capture_default_str()
      ->check(at_least(1));
  app->add_flag("--varying-model-error", o->varying_model_error,
                "Output error: the model-error torques may vary within each sample period (any "
                "function within the bounds); default: held per period, like the input");
  app->add_option("--method", o->method,
                  "oe (output error on the angles), idm (inverse dynamics) or both (intersection)")
      ->capture_default_str();
  app->add_option("--oe-seconds", o->oe.max_seconds, "Output-error time limit (s)")
      ->capture_default_str()
      ->check(positive_value());
  app->add_option("--oe-windows", o->oe.windows, "Output-error window lengths (s), in order")
      ->delimiter(',')
      ->check(positive_value());
  app->add_option("--integral-windows", o->integral_windows,
                  "Tent-kernel lengths (s) of the integrated equations of motion, rows from the "
                  "angles joined to the IDM rows, or none")
      ->capture_default_str();
  app->add_option("--held-acceleration", o->held_acceleration,
                  "Windows whose filtered bounds the recorded input refutes (a voltage held per "
                  "sample above the band) give integrated rows from the readings alone, sound "
                  "if between samples |ddq1| <= A1 and |ddq2| <= A2 (rad/s^2): auto (twice the "
                  "largest second difference the readings allow), A1,A2, or off (no such rows)")
      ->capture_default_str();
  app->add_option("--prior", o->prior,
                  "Prior parameter box (JSON or 'paper'); default [0, 10 x paper upper bounds]");
  app->add_option("--contractor", o->contractor,
                  "lp: every box contracted to its exact polytope hull; rows: row projections "
                  "and the preconditioned system only")
      ->capture_default_str();
  app->add_option("--cutoff", o->pipeline.cutoff_hz,
                  "Butterworth cut-off of the filters (Hz); default automatic: min(fs/5, 15), "
                  "raised while the readings refute it")
      ->check(non_negative_value());
  app->add_option("--precision", o->sivia.precision,
                  "Relative box size below which SIVIA stops bisecting")
      ->capture_default_str()
      ->check(accepting([](double x) { return x > 0.0 && x < 1.0; }, "a number in (0, 1)"));
  app->add_option("--max-boxes", o->sivia.max_boxes, "SIVIA box limit")
      ->capture_default_str()
      ->check(at_least(1));
  app->add_option("--max-seconds", o->sivia.max_seconds, "SIVIA time limit (s)")
      ->capture_default_str()
      ->check(positive_value());
  return {app, [o] { return run_identify(*o); }};
}

}  // namespace vnmpc::cli
