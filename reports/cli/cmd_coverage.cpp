// vnmpc coverage: Table 2 rows (SPEC §5), coverage of recordings by the validated tubes of an
// identified model.

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "filters/derivative_pipeline.h"
#include "filters/recording.h"
#include "identify/coverage.h"
#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "reports/cli/cli_common.h"
#include "reports/coverage_report.h"
#include "reports/output_files.h"
#include "reports/tables.h"

namespace vnmpc::cli {

namespace {

struct CoverageCliOptions {
  std::string params = "paper";
  std::vector<std::string> recordings;
  std::string format = "spec";
  double encoder_cpr = 0.0;
  double horizon = 0.0;
  bool json = false;
  std::string png;
  std::string model_error;
  std::string y0;
  bool varying_model_error = false;
  bool constraints = true;
  CoverageOptions coverage;
};

int run_coverage(const CoverageCliOptions& o) {
  FurutaPendulum model;
  const ParameterSet params = load_parameter_set(o.params, model);
  const std::vector<double> error = model_error_of(o.params, o.model_error);
  CoverageOptions copt = o.coverage;
  copt.horizon = o.horizon;
  // The identified set within the box (the parameter file's constraints): pieces of the box are
  // contracted to it.
  const IdmData set_rows = constraint_data(params.constraints, params.names);
  const PolytopeHull set(set_rows, {0.0, 0.0});
  if (o.constraints && !params.constraints.empty()) {
    copt.parameter_set = &set;
    const ParamBox hull = set.hull(params.values);
    if (hull.empty() || hull[0].is_empty())
      throw UsageError(o.params +
                       ": its constraints refute every parameter of its box (or give "
                       "--constraints off)");
  }
  if (const std::string why = copt.validate(); !why.empty()) throw UsageError(why);
  std::vector<Interval> y0;
  if (!o.y0.empty()) {
    y0 = parse_box(o.y0, 4, "--y0");
    // Horizon mode from a known start: the restarts start from a guaranteed observer's boxes.
    copt.observer = o.horizon > 0.0;
  }
  std::vector<Recording> recs;
  std::vector<DerivativeEstimate> ests;
  for (const auto& path : o.recordings) {
    Recording rec = load_recording(path, o.format);
    if (o.encoder_cpr > 0.0) rec.meta.encoder_cpr_y1 = rec.meta.encoder_cpr_y3 = o.encoder_cpr;
    if (o.y0.empty()) {
      ests.push_back(estimate_derivatives(rec));
      require_band_check(rec, ests.back());
    }
    recs.push_back(std::move(rec));
  }
  std::vector<reports::CoverageRow> rows;
  nlohmann::json out = {{"recordings", nlohmann::json::array()}};
  for (std::size_t r = 0; r < recs.size(); ++r) {
    const bool vary = o.varying_model_error;
    const OeProblem problem = y0.empty()
                                  ? pendulum_oe_problem({&recs[r]}, {&ests[r]}, error, vary)
                                  : pendulum_oe_problem_from_start({&recs[r]}, y0, error, vary);
    status("coverage: " + recs[r].source +
           (o.horizon > 0 ? " (horizon " + reports::fmt(o.horizon, 4) + " s)" : "") + " ...");
    // Progress: on a terminal one line rewritten in place; in a log a line every 30 s.
    const bool tty = isatty(2) != 0;
    bool shown = false;
    auto last_line = std::chrono::steady_clock::now();
    copt.progress = [&](const CoverageProgress& p) {
      const auto now = std::chrono::steady_clock::now();
      if (!tty && now - last_line < std::chrono::seconds(30)) return;
      last_line = now;
      const std::string line =
          "coverage: " + recs[r].source + ": " +
          (o.horizon > 0
               ? std::to_string(p.restarts_done) + " of " + std::to_string(p.restarts) + " restarts"
               : std::to_string(p.pieces) + " piece(s), tube to " + reports::fmt(p.t_reached, 4) +
                     " of " + reports::fmt(p.t_end, 4) + " s") +
          ", " + std::to_string(std::lround(p.seconds)) + " s";
      if (tty) {
        status_inline(line);
        shown = true;
      } else {
        status(line);
      }
    };
    const std::vector<CoverageResult> res = coverage(problem, params.values, copt);
    if (shown) status_inline_end();
    for (const auto& c : res) {
      if (copt.observer && !c.observer_stop.empty())
        status("coverage: " + recs[r].source + ": the observer stopped (" + c.observer_stop +
               "): no restart after it");
    }
    // One row per recording: its series joined.
    reports::CoverageRow row;
    row.source = recs[r].source;
    for (const auto& c : res) row.add(c);
    row.horizon = o.horizon;
    out["recordings"].push_back({{"file", row.source},
                                 {"n_t", row.n_t},
                                 {"n_q", row.n_q},
                                 {"samples", row.samples},
                                 {"coverage_percent", row.coverage_percent},
                                 {"t_start", row.t_start},
                                 {"t_reached", row.t_reached},
                                 {"t_end", row.t_end},
                                 {"pieces", row.pieces},
                                 {"horizon", o.horizon},
                                 {"seconds", row.seconds}});
    if (o.horizon <= 0.0)
      out["recordings"].back()["energy_bound"] = {{"n_t", row.bounded_t},
                                                  {"n_q", row.bounded_q},
                                                  {"t_to", row.bounded_to},
                                                  {"y3_width", row.bounded_width}};
    if (copt.observer && !res.empty()) {
      out["recordings"].back()["observed_to"] = res.front().observed_to;
      out["recordings"].back()["observer_stop"] = res.front().observer_stop;
    }
    rows.push_back(std::move(row));
  }
  if (o.json) {
    std::cout << out.dump(2) << '\n';
  } else {
    std::cout << reports::coverage_table(rows, o.horizon > 0.0);
  }
  if (!o.png.empty()) {
    std::vector<std::filesystem::path> inputs(o.recordings.begin(), o.recordings.end());
    inputs.push_back(o.params);
    reports::OutputSet files(inputs);
    for (const auto& row : rows) {
      const std::string stem = std::filesystem::path(row.source).stem().string();
      const auto png = reports::coverage_figure(
          row, {}, stem + ": measured y3 and the tube of '" + o.params + "'", "tube");
      files.add(std::filesystem::path(o.png) / ("coverage_" + stem + ".png"),
                std::string(png.begin(), png.end()));
    }
    files.commit();
  }
  return 0;
}

}  // namespace

std::vector<double> model_error_of(const std::string& params_spec, const std::string& given) {
  if (!given.empty()) {
    std::vector<double> e = parse_numbers(given, "--model-error", 1, 2);
    if (e.size() == 1) e.push_back(e[0]);
    if (!(e[0] >= 0.0) || !(e[1] >= 0.0))
      throw UsageError("--model-error: expected values >= 0 (N*m)");
    return e;
  }
  // The disturbance torques identify states for tubes of its box, else those of its output
  // error, else its IDM allowance, else 0.
  if (params_spec == "paper") return {0.0, 0.0};
  std::ifstream in(params_spec);
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return {0.0, 0.0};
  auto pair_of = [](const nlohmann::json& x) -> std::vector<double> {
    if (x.is_object() && x.contains("arm") && x.contains("pendulum") && x["arm"].is_number() &&
        x["pendulum"].is_number())
      return {x["arm"].get<double>(), x["pendulum"].get<double>()};
    return {};
  };
  if (j.contains("disturbance_torque")) {
    auto v = pair_of(j["disturbance_torque"]);
    if (!v.empty()) return v;
  }
  if (j.contains("output_error") && j["output_error"].contains("disturbance_torque")) {
    auto v = pair_of(j["output_error"]["disturbance_torque"]);
    if (!v.empty()) return v;
  }
  if (j.contains("model_error")) {
    auto v = pair_of(j["model_error"]);
    if (!v.empty()) return v;
  }
  return {0.0, 0.0};
}

Subcommand add_coverage(CLI::App& root) {
  auto o = std::make_shared<CoverageCliOptions>();
  CLI::App* app = root.add_subcommand(
      "coverage", "Coverage of recordings by the validated tubes of a parameter set (Table 2)");
  app->add_option("--params", o->params, "Parameter set: JSON file or 'paper'")
      ->capture_default_str();
  app->add_option("recordings", o->recordings, "Recordings")->required();
  app->add_option("--format", o->format, "spec | qube-servo2")->capture_default_str();
  app->add_option("--encoder-cpr", o->encoder_cpr, "Encoder counts per revolution");
  app->add_option("--horizon", o->horizon,
                  "Restart a tube of this length (s) from the measured state every H seconds "
                  "(0: one tube over the recording)")
      ->capture_default_str();
  app->add_flag("--json", o->json, "JSON instead of the Markdown table");
  app->add_option("--png", o->png, "Folder for one figure per recording");
  app->add_option("--model-error", o->model_error,
                  "Disturbance torques arm,pendulum (N*m); default: from the parameter file");
  app->add_option_function<std::string>(
         "--constraints", [o](const std::string& v) { o->constraints = v == "on"; },
         "Cut the box into pieces of the identified set: each half of a cut is contracted by "
         "the parameter file's constraints (identify writes them) and dropped where they refute "
         "it; off: pieces of the whole box")
      ->check(CLI::IsMember({"on", "off"}))
      ->default_str("on");
  app->add_option_function<std::string>(
         "--energy-bound", [o](const std::string& v) { o->coverage.storage_bound = v == "on"; },
         "One tube: past where the tube stops, bound y3 by the level set of the model's energy "
         "(no integration; as wide as the swing the energy allows; reported apart from N_t and "
         "N_q, which stay the tube's); off: nothing past the tube")
      ->check(CLI::IsMember({"on", "off"}))
      ->default_str("on");
  app->add_flag("--varying-model-error", o->varying_model_error,
                "Prove the tubes for disturbance torques that vary within each sample period "
                "(any function within the bounds); default: held per period, like the input");
  app->add_option(
      "--y0", o->y0,
      "The state box at the first sample (e.g. released at rest: "
      "0,0,-1.7453:-1.7443,0), intersected with the first readings: one tube from it, "
      "or with --horizon the restarts from a guaranteed observer run from it (no filter "
      "bound needed: for inputs above the filters' band); default: from the first "
      "filtered sample, speeds from the filters' bounds");
  app->add_option("--max-pieces", o->coverage.max_pieces,
                  "One tube: at most this many pieces of the parameter and initial boxes (the "
                  "pieces whose tubes stop first are cut next, their halves run in parallel)")
      ->capture_default_str();
  app->add_option("--max-seconds", o->coverage.max_seconds,
                  "One tube: no more cuts after this many seconds per recording (the halves of the "
                  "last cuts still run)")
      ->capture_default_str();
  app->add_option("--horizon-pieces", o->coverage.horizon_pieces,
                  "Horizon mode: cut each restart's tube into at most this many pieces where it "
                  "stops short (1: one tube per restart)")
      ->capture_default_str();
  app->add_option("--restart-every", o->coverage.restart_every,
                  "Horizon mode: restart every this many seconds instead of every horizon (e.g. "
                  "the control period 0.016: overlapping tubes, each sample counted once per tube "
                  "that should reach it)")
      ->capture_default_str();
  app->add_option_function<std::string>(
         "--cut", [o](const std::string& v) { o->coverage.cut_by_share = v == "share"; },
         "How to cut a piece: along the parameter or initial-state component with the largest "
         "share of its width where its tube stopped, or the relatively widest (the paper's box "
         "released at rest in scenario (a), 32 pieces: 0.298 s against 0.224 s)")
      ->check(CLI::IsMember({"share", "widest"}))
      ->default_str("share");
  // The integrator's settings, with coverage's defaults (64 remainder steps, 64 input symbols).
  add_integrator_options(*app, o->coverage.integrator);
  app->add_option("--variation-interval", o->coverage.integrator.variation_interval,
                  "With --varying-model-error: bound the disturbance's variation over pieces of "
                  "at most this length (s), each with a symbol of its own (the bound grows with "
                  "the length squared; shorter pieces cost time)")
      ->capture_default_str();
  return {app, [o] { return run_coverage(*o); }};
}

}  // namespace vnmpc::cli
