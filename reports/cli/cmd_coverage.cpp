// vnmpc coverage: Table 2 rows (SPEC §5), coverage of recordings by the validated tubes of an
// identified model.

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string_view>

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
  std::string checkpoint;
  std::string resume;
  CoverageOptions coverage;
};

// --- Paving checkpoints (--checkpoint, --resume) -------------------------------------------
// JSON: {"format": "vnmpc-paving", "version": 1, "fingerprint": F, "whole": [[lo, hi], ...],
// "first": i, "last": j, "pieces": [{"box": [[lo, hi], ...], "reached": k, "share": [...],
// "tube": [[lo, hi], ...]}], "checksum": C}, the tube from sample `first` to `reached` (empty
// after it). Doubles are written so that they read back to the same bits. F hashes the inputs
// the box comes from, C the pieces as written.

constexpr const char* kPavingFormat = "vnmpc-paving";

// FNV-1a, 64 bits: what the pieces must be a paving of (the inputs that set the box and the
// model), so that a checkpoint is not resumed for another recording or parameter set.
std::uint64_t fnv1a(std::string_view data, std::uint64_t h = 1469598103934665603ull) {
  for (const unsigned char c : data) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string hex(std::uint64_t h) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

std::string paving_fingerprint(const CoverageCliOptions& o, const std::string& recording) {
  std::uint64_t h = fnv1a(o.params == "paper" ? std::string("paper") : file_bytes(o.params));
  h = fnv1a(file_bytes(recording), h);
  std::ostringstream settings;
  settings << o.format << '|' << o.encoder_cpr << '|' << o.model_error << '|' << o.y0 << '|'
           << o.constraints << '|' << o.varying_model_error << '|' << o.coverage.counted;
  h = fnv1a(settings.str(), h);
  return hex(h);
}

nlohmann::json interval_json(const Interval& x) { return nlohmann::json::array({x.lo(), x.hi()}); }

std::string paving_json(const PavingState& st, const std::string& fingerprint) {
  nlohmann::json j = {{"format", kPavingFormat},
                      {"version", 1},
                      {"fingerprint", fingerprint},
                      {"first", st.first},
                      {"last", st.last},
                      {"whole", nlohmann::json::array()},
                      {"pieces", nlohmann::json::array()}};
  for (const Interval& x : st.whole) j["whole"].push_back(interval_json(x));
  for (const PavingPiece& q : st.pieces) {
    nlohmann::json piece = {{"box", nlohmann::json::array()},
                            {"reached", q.reached},
                            {"share", q.share},
                            {"tube", nlohmann::json::array()}};
    for (const Interval& x : q.box) piece["box"].push_back(interval_json(x));
    for (int i = st.first; i <= q.reached; ++i) {
      const Interval& x = q.tube[static_cast<std::size_t>(i - st.first)];
      piece["tube"].push_back(x.is_empty() ? nlohmann::json(nullptr) : interval_json(x));
    }
    j["pieces"].push_back(std::move(piece));
  }
  // A paving with a piece missing would not cover the box: the pieces' checksum catches a file
  // changed after it was written.
  j["checksum"] = hex(fnv1a(j["pieces"].dump()));
  return j.dump() + "\n";
}

PavingState read_paving(const std::string& path, const std::string& fingerprint) {
  const std::string text = file_bytes(path);
  if (text.empty() && !std::ifstream(path)) throw UsageError(path + ": cannot read the paving");
  auto where = [&](std::size_t offset) {
    const auto [line, column] = line_column(text, offset);
    return path + ":" + std::to_string(line) + ":" + std::to_string(column) + ": ";
  };
  auto at_key = [&](const std::string& key) {
    const std::size_t k = text.find("\"" + key + "\"");
    return where(k == std::string::npos ? 0 : k);
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw UsageError(where(e.byte == 0 ? 0 : e.byte - 1) + "not valid JSON");
  } catch (const nlohmann::json::out_of_range& e) {  // a number outside double's range
    throw UsageError(where(json_overflow_offset(text, e.what())) +
                     "expected a number within double's range");
  }
  auto text_at = [&](const char* key) {
    return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
  };
  if (!j.is_object() || text_at("format") != kPavingFormat)
    throw UsageError(where(0) + "not a paving checkpoint (expected \"format\": \"" + kPavingFormat +
                     "\", as --checkpoint writes)");
  if (!j.contains("version") || j["version"] != 1)
    throw UsageError(at_key("version") + "expected version 1 of the paving format");
  if (text_at("fingerprint") != fingerprint)
    throw UsageError(at_key("fingerprint") +
                     "this paving was made for another recording, parameter file or setting "
                     "(--params, --y0, --model-error, --constraints, --format, --encoder-cpr): "
                     "resume it with the same ones");
  if (!j.contains("pieces") || text_at("checksum") != hex(fnv1a(j["pieces"].dump())))
    throw UsageError(
        at_key("checksum") +
        "the pieces do not match their checksum: the file was changed after "
        "--checkpoint wrote it (a paving with a piece missing would not cover the box)");
  auto interval = [&](const nlohmann::json& x, const std::string& key) {
    if (!x.is_array() || x.size() != 2 || !x[0].is_number() || !x[1].is_number() ||
        !(x[0].get<double>() <= x[1].get<double>()))
      throw UsageError(at_key(key) + "expected intervals [lo, hi] with lo <= hi");
    return Interval(x[0].get<double>(), x[1].get<double>());
  };
  PavingState st;
  if (!j.contains("first") || !j["first"].is_number_integer() || !j.contains("last") ||
      !j["last"].is_number_integer())
    throw UsageError(where(0) + "expected the sample window \"first\" and \"last\"");
  auto index = [&](const nlohmann::json& x, const std::string& key) {
    const long long v = x.get<long long>();
    if (v < 0 || v > 1000000000)
      throw UsageError(at_key(key) + "expected a sample index from 0 to 1e9");
    return static_cast<int>(v);
  };
  st.first = index(j["first"], "first");
  st.last = index(j["last"], "last");
  if (!j.contains("whole") || !j["whole"].is_array())
    throw UsageError(where(0) + "expected the box that was cut, \"whole\"");
  for (const auto& x : j["whole"]) st.whole.push_back(interval(x, "whole"));
  if (!j.contains("pieces") || !j["pieces"].is_array() || j["pieces"].empty())
    throw UsageError(at_key("pieces") + "expected a non-empty array of pieces");
  const std::size_t window =
      st.last >= st.first ? static_cast<std::size_t>(st.last - st.first + 1) : 0;
  for (const auto& q : j["pieces"]) {
    if (!q.is_object() || !q.contains("box") || !q["box"].is_array() || !q.contains("reached") ||
        !q["reached"].is_number_integer() || !q.contains("share") || !q["share"].is_array() ||
        !q.contains("tube") || !q["tube"].is_array())
      throw UsageError(at_key("pieces") +
                       "expected pieces with \"box\", \"reached\", \"share\" and \"tube\"");
    PavingPiece piece;
    for (const auto& x : q["box"]) piece.box.push_back(interval(x, "box"));
    piece.reached = index(q["reached"], "reached");
    for (const auto& v : q["share"]) {
      if (!v.is_number()) throw UsageError(at_key("share") + "expected numbers");
      piece.share.push_back(v.get<double>());
    }
    if (q["tube"].size() > window)
      throw UsageError(at_key("tube") + "a piece's tube is longer than the sample window");
    for (const auto& x : q["tube"])
      piece.tube.push_back(x.is_null() ? Interval::empty() : interval(x, "tube"));
    piece.tube.resize(window, Interval::empty());
    st.pieces.push_back(std::move(piece));
  }
  return st;
}

int run_coverage(const CoverageCliOptions& o) {
  // The parameter file's model: the pendulum's (SPEC §2) or with the arm's spring.
  const ParameterSet params = load_pendulum_parameter_set(o.params);
  const bool spring = params.model == FurutaPendulumSpringDynamics::kName;
  const std::vector<double> error = model_error_of(o.params, o.model_error);
  const std::vector<double> error_held = model_error_of(o.params, o.model_error, true);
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
  // Checkpoints: one recording, one tube; never over a file the user gave.
  PavingState resumed;
  std::string fingerprint;
  if (!o.checkpoint.empty() || !o.resume.empty()) {
    if (o.horizon > 0.0)
      throw UsageError("--checkpoint and --resume are for the one tube (no --horizon)");
    if (o.recordings.size() != 1)
      throw UsageError("--checkpoint and --resume take one recording at a time");
    fingerprint = paving_fingerprint(o, o.recordings.front());
    std::vector<std::filesystem::path> given(o.recordings.begin(), o.recordings.end());
    given.push_back(o.params);
    if (!o.resume.empty()) given.push_back(o.resume);
    for (const auto& g : given) {
      std::error_code ec;
      if (!o.checkpoint.empty() && std::filesystem::exists(o.checkpoint) &&
          std::filesystem::equivalent(o.checkpoint, g, ec))
        throw UsageError("--checkpoint " + o.checkpoint +
                         ": that is a file given to this run; write the paving elsewhere");
    }
    if (!o.resume.empty()) {
      resumed = read_paving(o.resume, fingerprint);
      copt.resume = &resumed;
    }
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
    // A recording whose filtered bounds the input refutes takes the torques identify found for
    // such recordings (the held-input rows'); if its filters cannot run, the larger ones.
    bool held = false;
    if (error_held != error) {
      try {
        held = (y0.empty() ? ests[r] : estimate_derivatives(recs[r])).input_check.unheld() > 0;
      } catch (const std::exception&) {
        held = true;
      }
      if (held)
        status("coverage: " + recs[r].source +
               ": its input refutes the filters' bounds, so the tubes take the parameter file's "
               "held-input disturbance torques, " +
               reports::fmt(error_held[0], 3) + ", " + reports::fmt(error_held[1], 3) + " N*m");
    }
    const std::vector<double>& e = held ? error_held : error;
    const OeProblem problem = y0.empty()
                                  ? pendulum_oe_problem({&recs[r]}, {&ests[r]}, e, vary, spring)
                                  : pendulum_oe_problem_from_start({&recs[r]}, y0, e, vary, spring);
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
    // The checkpoint: at the end, and after a round at most once a minute (a long paving's
    // file holds every piece's tube).
    // (The first round writes at once, so that a path it cannot write fails within seconds.)
    auto last_write = std::chrono::steady_clock::now() - std::chrono::hours(1);
    if (!o.checkpoint.empty()) {
      copt.checkpoint = [&](const PavingState& st, bool done) {
        const auto now = std::chrono::steady_clock::now();
        if (!done && now - last_write < std::chrono::seconds(60)) return;
        last_write = now;
        reports::write_file_atomically(o.checkpoint, paving_json(st, fingerprint));
      };
    }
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
                                 {"seconds", row.seconds},
                                 {"disturbance_torque", {e[0], e[1]}}});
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

std::vector<double> model_error_of(const std::string& params_spec, const std::string& given,
                                   bool held_input) {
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
  if (held_input && j.contains("disturbance_torque_held_input")) {
    auto v = pair_of(j["disturbance_torque_held_input"]);
    if (!v.empty()) return v;
  }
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
  app->add_option("--encoder-cpr", o->encoder_cpr, "Encoder counts per revolution")
      ->check(encoder_counts());
  app->add_option("--horizon", o->horizon,
                  "Restart a tube of this length (s) from the measured state every H seconds "
                  "(0: one tube over the recording)")
      ->capture_default_str()
      ->check(non_negative_value());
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
      ->capture_default_str()
      ->check(at_least(1));
  app->add_option("--max-seconds", o->coverage.max_seconds,
                  "One tube: no more cuts after this many seconds per recording (the halves of the "
                  "last cuts still run)")
      ->capture_default_str()
      ->check(positive_value());
  app->add_option("--checkpoint", o->checkpoint,
                  "One tube, one recording: write the paving to this file (JSON) when it ends and "
                  "at most once a minute as it goes, for --resume")
      ->check(CLI::NonexistentPath | CLI::ExistingFile);
  app->add_option("--resume", o->resume,
                  "One tube, one recording: go on with the paving in this file (from "
                  "--checkpoint, made with the same recording, parameters and --y0) under this "
                  "run's --max-pieces and --max-seconds")
      ->check(CLI::ExistingFile);
  app->add_option("--horizon-pieces", o->coverage.horizon_pieces,
                  "Horizon mode: cut each restart's tube into at most this many pieces where it "
                  "stops short (1: one tube per restart)")
      ->capture_default_str()
      ->check(at_least(1));
  app->add_option("--restart-every", o->coverage.restart_every,
                  "Horizon mode: restart every this many seconds instead of every horizon (e.g. "
                  "the control period 0.016: overlapping tubes, each sample counted once per tube "
                  "that should reach it)")
      ->capture_default_str()
      ->check(non_negative_value());
  app->add_option_function<std::string>(
         "--cut", [o](const std::string& v) { o->coverage.cut_by_share = v == "share"; },
         "How to cut a piece: along the parameter or initial-state component with the largest "
         "share of its width where its tube stopped (a tube that cannot take its first step: "
         "where the model's divisions stop holding 0), or the relatively widest (the paper's box "
         "released at rest in scenario (a), 32 pieces: 0.298 s against 0.224 s)")
      ->check(CLI::IsMember({"share", "widest"}))
      ->default_str("share");
  // The integrator's settings, with coverage's defaults (64 remainder steps, 64 input symbols).
  add_integrator_options(*app, o->coverage.integrator);
  app->add_option("--variation-interval", o->coverage.integrator.variation_interval,
                  "With --varying-model-error: bound the disturbance's variation over pieces of "
                  "at most this length (s), each with a symbol of its own (the bound grows with "
                  "the length squared; shorter pieces cost time)")
      ->capture_default_str()
      ->check(non_negative_value());
  return {app, [o] { return run_coverage(*o); }};
}

}  // namespace vnmpc::cli
