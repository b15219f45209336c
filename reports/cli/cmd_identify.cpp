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
#include "reports/output_files.h"
#include "reports/plot.h"
#include "reports/tables.h"

namespace vnmpc::cli {

namespace {

struct IdentifyOptions {
  std::vector<std::string> recordings;
  std::string out;
  std::string format = "spec";
  double encoder_cpr = 0.0;
  std::string method = "both";
  std::string model_error_text = "auto";
  double model_error_margin = 1.5;
  std::vector<double> model_error{0.002, 0.0005};
  OutputErrorOptions oe;
  std::string prior;
  std::string contractor = "lp";
  SiviaOptions sivia;
  DerivativePipelineOptions pipeline;
};

std::string point_json(double v) { return reports::fmt(v, 17); }

int run_identify(IdentifyOptions o) {
  FurutaPendulum model;
  const auto t_start = std::chrono::steady_clock::now();
  if (o.method != "oe" && o.method != "idm" && o.method != "both")
    throw UsageError("--method: expected oe, idm or both, got '" + o.method + "'");
  const bool auto_error = o.model_error_text == "auto";
  if (!auto_error) {
    o.model_error.clear();
    std::stringstream ss(o.model_error_text);
    std::string part;
    while (std::getline(ss, part, ',')) {
      try {
        std::size_t used = 0;
        o.model_error.push_back(std::stod(part, &used));
        if (used != part.size()) throw std::invalid_argument(part);
      } catch (const std::exception&) {
        throw UsageError("--model-error: expected auto or one or two numbers (N*m), got '" +
                         o.model_error_text + "'");
      }
    }
    if (o.model_error.size() == 1) o.model_error.push_back(o.model_error[0]);
  }
  if (!auto_error &&
      (o.model_error.size() != 2 || !(o.model_error[0] >= 0) || !(o.model_error[1] >= 0) ||
       !std::isfinite(o.model_error[0]) || !std::isfinite(o.model_error[1]))) {
    throw UsageError(
        "--model-error: expected auto or one or two non-negative values (N*m), arm and pendulum "
        "equations");
  }
  if (!(o.model_error_margin >= 1.0)) throw UsageError("--model-error-margin: expected >= 1");
  if (const std::string why = o.oe.validate(); !why.empty()) throw UsageError(why);
  if (o.contractor != "lp" && o.contractor != "rows") {
    throw UsageError("--contractor: expected lp or rows, got '" + o.contractor + "'");
  }
  o.sivia.polytope_hull = o.contractor == "lp";
  if (const std::string why = o.sivia.validate(); !why.empty()) throw UsageError(why);
  IdmData data;
  std::vector<Recording> recs;
  std::vector<DerivativeEstimate> ests;
  for (const auto& path : o.recordings) {
    Recording rec = load_recording(path, o.format);
    if (o.encoder_cpr > 0.0) rec.meta.encoder_cpr_y1 = rec.meta.encoder_cpr_y3 = o.encoder_cpr;
    DerivativeEstimate est = estimate_derivatives(rec, o.pipeline);
    append_pendulum_idm(rec, est, data);
    status("identify: " + path + ": " + std::to_string(est.t.size()) + " samples (" +
           reports::fmt(est.fs, 4) + " Hz, " + std::to_string(est.differentiator.size()) +
           "-tap differentiator)");
    recs.push_back(std::move(rec));
    ests.push_back(std::move(est));
  }
  // Prior: all parameters are physically non-negative; default [0, 10 x the paper's upper bounds].
  ParamBox prior;
  if (o.prior.empty()) {
    for (const auto& b : paper_parameters().values) prior.push_back(Interval(0.0, 10.0 * b.hi()));
  } else {
    prior = load_parameter_set(o.prior, model).values;
  }
  const LsmiResult lsmi = lsmi_pendulum(data);
  status("identify: LSMI " + lsmi.report);
  // The model-error allowance: the smallest that makes the IDM rows consistent, per equation
  // (each with the other generous), times the margin.
  std::vector<double> needed{0.0, 0.0};
  if (auto_error) {
    const double generous = 1.0;
    needed[0] = minimal_model_error(data, prior, 0, {generous, generous});
    needed[1] = minimal_model_error(data, prior, 1, {needed[0] * o.model_error_margin, generous});
    needed[0] = minimal_model_error(data, prior, 0, {generous, needed[1] * o.model_error_margin});
    o.model_error = {needed[0] * o.model_error_margin, needed[1] * o.model_error_margin};
    status("identify: model error (auto): smallest consistent allowance " +
           reports::fmt(needed[0], 3) + ", " + reports::fmt(needed[1], 3) + " N*m, times " +
           reports::fmt(o.model_error_margin, 3) + " -> " + reports::fmt(o.model_error[0], 3) +
           ", " + reports::fmt(o.model_error[1], 3) + " N*m");
  }
  o.sivia.eps = o.model_error;
  SiviaSummary summary;
  const Paving paving = sivia(data, prior, o.sivia, summary, [](int boxes) {
    if (boxes % 4096 == 0) status("identify: SIVIA " + std::to_string(boxes) + " boxes ...");
  });
  const ParameterSet paper = paper_parameters();
  const ParamBox idm_hull = paving.hull();
  // Output error on the angles, from the IDM hull, with the IDM rows in every program.
  const bool want_oe = o.method != "idm";
  std::string oe_note;
  OutputErrorSummary oe_summary;
  ParamBox oe_box;
  bool oe_ran = false;
  std::vector<double> oe_error{0.0, 0.0};
  if (want_oe && !idm_hull.empty()) {
    std::vector<const Recording*> rp;
    std::vector<const DerivativeEstimate*> ep;
    for (std::size_t r = 0; r < recs.size(); ++r) {
      rp.push_back(&recs[r]);
      ep.push_back(&ests[r]);
    }
    {
      const ParamBox start = o.method == "oe" ? prior : idm_hull;
      // The disturbance torques of output error: with --model-error auto, the smallest of
      // 0, 1, 2, 4, ... mN*m on the arm (an eighth of it on the pendulum) for which a short
      // output-error run does not prove the data inconsistent, times the margin; never below
      // the IDM's allowance.
      if (auto_error) {
        OutputErrorOptions quick = o.oe;
        quick.max_passes = 3;
        quick.max_boxes = 1;
        quick.windows = {quick.windows.front()};
        double a = 0.0;
        for (; a <= 0.512; a = a == 0.0 ? 0.001 : 2.0 * a) {
          const OeProblem trial = pendulum_oe_problem(rp, ep, {a, a / 8.0});
          OutputErrorSummary qs;
          const ParamBox b = output_error_hull(trial, start, o.method == "both" ? &data : nullptr,
                                               o.model_error, quick, qs);
          const bool empty = b.empty() || b[0].is_empty();
          status("identify: output-error model error " + reports::fmt(a, 3) + ", " +
                 reports::fmt(a / 8.0, 3) + " N*m: " + (empty ? "inconsistent" : "consistent"));
          if (!empty) break;
        }
        oe_error = {std::max(o.model_error[0], a * o.model_error_margin),
                    std::max(o.model_error[1], a / 8.0 * o.model_error_margin)};
      } else {
        oe_error = o.model_error;
      }
      const OeProblem problem = pendulum_oe_problem(rp, ep, oe_error);
      oe_box = output_error_hull(
          problem, start, o.method == "both" ? &data : nullptr, o.model_error, o.oe, oe_summary,
          [&](const OePass& pass) {
            std::ostringstream line;
            line << "identify: output error, " << pass.windows << " windows of "
                 << reports::fmt(pass.window * 1e3, 3) << " ms (" << pass.failed << " cut short), "
                 << pass.rows << " rows, " << reports::fmt(pass.seconds, 3)
                 << " s; widths / paper:";
            for (std::size_t j = 0; j < pass.box.size(); ++j)
              line << ' '
                   << (pass.box[j].is_empty()
                           ? std::string("empty")
                           : reports::fmt(pass.box[j].width() / paper.values[j].width(), 3));
            status(line.str());
          });
      oe_ran = true;
    }
  }
  ParamBox hull = idm_hull;
  if (oe_ran) {
    if (oe_box.empty() || oe_box[0].is_empty()) {
      hull.clear();
    } else {
      for (std::size_t j = 0; j < hull.size(); ++j) hull[j] = intersect(hull[j], oe_box[j]);
    }
  }

  const auto& names = data.param_names;
  // The exact hull of the feasible polytope in the prior (certified LP bounds), for the
  // tightness ratio of the SIVIA hull.
  const auto lp_start = std::chrono::steady_clock::now();
  PolytopeHullStats lp_stats;
  const ParamBox exact = PolytopeHull(data, o.model_error).hull(prior, &lp_stats);
  const double lp_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - lp_start).count();
  const bool have_exact = !exact.empty() && !exact[0].is_empty();
  auto ratio = [](const ParamBox& num, const ParamBox& den, std::size_t j) {
    if (num.empty() || num[0].is_empty() || den.empty() || den[0].is_empty())
      return std::string("-");
    const double w = den[j].width();
    return w > 0.0 ? reports::fmt(num[j].width() / w, 4) : std::string("-");
  };
  status("identify: exact polytope hull (" + std::to_string(lp_stats.lp_solved) +
         " linear programs, " + reports::fmt(lp_seconds, 3) + " s)" +
         (have_exact ? "" : ": proved empty"));

  nlohmann::json sj;
  sj["model"] = model.name();
  sj["status"] = to_string(summary.status);
  sj["eps"] = o.model_error;
  sj["eps_note"] =
      "model-error allowance per IDM equation (N*m); measurement errors enter as interval "
      "regressors";
  sj["precision"] = o.sivia.precision;
  sj["boxes"] = {{"processed", summary.boxes_processed},
                 {"inside", summary.inside},
                 {"boundary", summary.boundary},
                 {"outside", summary.outside}};
  sj["rows"] = data.rows.size();
  sj["linear_programs"] = {{"solved", summary.lp_solved},
                           {"pivots", summary.lp_pivots},
                           {"at_pivot_limit", summary.lp_pivot_limit}};
  sj["seconds"] = summary.seconds;
  nlohmann::json sp = nlohmann::json::object();
  for (std::size_t j = 0; j < hull.size(); ++j) {
    sp[names[j]] = {hull[j].lo(), hull[j].hi()};  // the doubles themselves: no rounding
  }
  sj["parameters"] = sp;
  sj["contractor"] = o.contractor;
  sj["method"] = o.method;
  sj["model_error"] = {{"arm", o.model_error[0]},
                       {"pendulum", o.model_error[1]},
                       {"mode", auto_error ? "auto" : "given"},
                       {"smallest_consistent", needed},
                       {"margin", auto_error ? o.model_error_margin : 1.0}};
  if (oe_ran) {
    nlohmann::json oj;
    oj["status"] = to_string(oe_summary.status);
    oj["disturbance_torque"] = {{"arm", oe_error[0]}, {"pendulum", oe_error[1]}};
    oj["passes"] = oe_summary.passes.size();
    oj["boxes"] = oe_summary.boxes;
    oj["seconds"] = oe_summary.seconds;
    nlohmann::json pj = nlohmann::json::array();
    for (const auto& pass : oe_summary.passes)
      pj.push_back({{"window", pass.window},
                    {"windows", pass.windows},
                    {"cut_short", pass.failed},
                    {"rows", pass.rows},
                    {"seconds", pass.seconds}});
    oj["pass_log"] = pj;
    nlohmann::json ob = nlohmann::json::object();
    if (!oe_box.empty() && !oe_box[0].is_empty())
      for (std::size_t j = 0; j < names.size(); ++j)
        ob[names[j]] = {oe_box[j].lo(), oe_box[j].hi()};
    oj["parameters"] = ob;
    sj["output_error"] = oj;
  } else if (!oe_note.empty()) {
    sj["output_error"] = {{"note", oe_note}};
  }
  nlohmann::json ij = nlohmann::json::object();
  if (!idm_hull.empty())
    for (std::size_t j = 0; j < names.size(); ++j)
      ij[names[j]] = {idm_hull[j].lo(), idm_hull[j].hi()};
  sj["idm_parameters"] = ij;
  sj["seconds_total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  nlohmann::json ej;
  ej["note"] = lp_stats.exact
                   ? "exact hull of the feasible polytope in the prior (Oettli-Prager), bounds "
                     "certified by LP dual multipliers"
                   : "the prior straddles zero: an outer linear relaxation, not the exact hull";
  ej["exact"] = lp_stats.exact;
  ej["max_relative_gap"] = lp_stats.max_relative_gap;
  ej["linear_programs"] = lp_stats.lp_solved;
  ej["pivots"] = lp_stats.iterations;
  ej["seconds"] = lp_seconds;
  nlohmann::json ep = nlohmann::json::object(), er = nlohmann::json::object();
  for (std::size_t j = 0; j < names.size() && have_exact; ++j) {
    ep[names[j]] = {exact[j].lo(), exact[j].hi()};
    if (!hull.empty()) er[names[j]] = hull[j].width() / exact[j].width();
  }
  ej["parameters"] = ep;
  ej["sivia_width_ratio"] = er;
  sj["polytope_hull"] = ej;
  nlohmann::json lj;
  lj["model"] = model.name();
  nlohmann::json lp = nlohmann::json::object(), ls = nlohmann::json::object();
  for (std::size_t j = 0; j < lsmi.p.size(); ++j) {
    lp[names[j]] = {lsmi.p[j], lsmi.p[j]};
    ls[names[j]] = lsmi.std[j];
  }
  lj["parameters"] = lp;
  lj["std"] = ls;
  lj["rms_residual"] = lsmi.rms_residual;
  // Table 1 layout.
  std::vector<std::vector<std::string>> rows;
  std::ostringstream csv;
  csv << "symbol,unit,sivia_lo,sivia_hi,lsmi,lsmi_std,paper_lo,paper_hi,exact_lo,exact_hi,"
         "sivia_over_exact,sivia_over_paper\n";
  for (std::size_t j = 0; j < names.size(); ++j) {
    const std::string box = hull.empty() ? "empty" : to_string(hull[j], 6);
    rows.push_back({names[j], model.params()[j].unit, box,
                    reports::fmt(lsmi.p[j], 6) + " ± " + reports::fmt(lsmi.std[j], 2),
                    to_string(paper.values[j], 6), ratio(hull, exact, j),
                    ratio(hull, paper.values, j)});
    csv << names[j] << ',' << model.params()[j].unit << ','
        << (hull.empty() ? "nan" : format_bound(hull[j].lo(), false)) << ','
        << (hull.empty() ? "nan" : format_bound(hull[j].hi(), true)) << ',' << point_json(lsmi.p[j])
        << ',' << reports::fmt(lsmi.std[j], 6) << ',' << format_bound(paper.values[j].lo(), false)
        << ',' << format_bound(paper.values[j].hi(), true) << ','
        << (have_exact ? format_bound(exact[j].lo(), false) : "nan") << ','
        << (have_exact ? format_bound(exact[j].hi(), true) : "nan") << ',' << ratio(hull, exact, j)
        << ',' << ratio(hull, paper.values, j) << '\n';
  }
  std::ostringstream md;
  md << "# Table 1: identified parameters (ours beside the paper's)\n\n"
     << reports::markdown_table(
            {"symbol", "unit", "guaranteed enclosure (" + o.method + ")", "LSMI (± 1 std)",
             "paper (Table 1)", "width / exact hull", "width / paper"},
            rows)
     << "\nMethod: " << o.method
     << (oe_ran
             ? " (output error on the angles, " + std::to_string(oe_summary.passes.size()) +
                   " passes, windows up to " +
                   reports::fmt(
                       (oe_summary.passes.empty() ? 0.0 : oe_summary.passes.back().window) * 1e3,
                       3) +
                   " ms, " + to_string(oe_summary.status) + ", disturbance torques " +
                   reports::fmt(oe_error[0], 3) + ", " + reports::fmt(oe_error[1], 3) +
                   " N*m; the enclosure is its box intersected with the IDM's)"
             : std::string(o.method == "idm" ? " (inverse dynamics only)" : " (" + oe_note + ")"))
     << ". Model error: " << reports::fmt(o.model_error[0], 3) << " N*m (arm), "
     << reports::fmt(o.model_error[1], 3) << " N*m (pendulum)"
     << (auto_error ? ", automatic: the smallest consistent allowance (" +
                          reports::fmt(needed[0], 3) + ", " + reports::fmt(needed[1], 3) +
                          " N*m) times " + reports::fmt(o.model_error_margin, 3)
                    : std::string(", given"))
     << ".\nSIVIA status: " << to_string(summary.status) << ", " << summary.boxes_processed
     << " boxes (" << summary.inside << " inside, " << summary.boundary << " boundary, "
     << summary.outside << " outside) in " << reports::fmt(summary.seconds, 3) << " s; "
     << data.rows.size() << " IDM rows; contractor " << o.contractor << ".\n"
     << "Exact hull of the feasible polytope in the prior: " << lp_stats.lp_solved
     << " linear programs with certified dual bounds in " << reports::fmt(lp_seconds, 3)
     << " s (largest primal-dual gap " << reports::fmt(lp_stats.max_relative_gap, 2)
     << " of the prior side" << (lp_stats.exact ? "" : "; prior straddles zero: a relaxation")
     << ").\n";
  std::vector<std::filesystem::path> inputs(o.recordings.begin(), o.recordings.end());
  reports::OutputSet out(inputs);
  const std::filesystem::path dir(o.out);
  // Projections of the paving on parameter pairs, with the LSMI estimate.
  const std::pair<int, int> pairs[] = {{3, 4}, {5, 6}, {1, 5}};
  for (const auto& [a, b] : pairs) {
    reports::Figure fig;
    fig.title =
        "SIVIA paving: " + names[a] + " x " + names[b] + " (" + to_string(summary.status) + ")";
    fig.x_label = names[a] + " (" + model.params()[a].unit + ")";
    fig.y_label = names[b] + " (" + model.params()[b].unit + ")";
    reports::Boxes inside{"inside", {}, {44, 160, 44}, true};
    reports::Boxes boundary{"boundary", {}, {255, 187, 120}, true};
    for (const auto& box : paving.inside)
      inside.boxes.push_back({box[a].lo(), box[a].hi(), box[b].lo(), box[b].hi()});
    for (const auto& box : paving.boundary) {
      boundary.boxes.push_back({box[a].lo(), box[a].hi(), box[b].lo(), box[b].hi()});
    }
    fig.boxes = {boundary, inside};
    const double dx = 0.02 * (hull.empty() ? std::fabs(lsmi.p[a]) : hull[a].width());
    const double dy = 0.02 * (hull.empty() ? std::fabs(lsmi.p[b]) : hull[b].width());
    fig.series.push_back({"LSMI",
                          {lsmi.p[a] - dx, lsmi.p[a] + dx, lsmi.p[a], lsmi.p[a], lsmi.p[a]},
                          {lsmi.p[b], lsmi.p[b], lsmi.p[b], lsmi.p[b] - dy, lsmi.p[b] + dy},
                          {31, 119, 180},
                          2});
    const auto png = reports::render_png(fig);
    out.add(dir / ("paving_" + names[a] + "_" + names[b] + ".png"),
            std::string(png.begin(), png.end()));
  }
  out.add(dir / "sivia.json", sj.dump(2) + "\n");
  out.add(dir / "lsmi.json", lj.dump(2) + "\n");
  out.add(dir / "table1.md", md.str());
  out.add(dir / "table1.csv", csv.str());
  out.commit();
  status("identify: SIVIA " + to_string(summary.status) + " -> " + (dir / "sivia.json").string());
  if (oe_ran && hull.empty()) {
    throw CannotDo(
        "inconsistent: output error proved that no parameter of the IDM hull lets the "
        "model pass through the measured angles (model error " +
        reports::fmt(o.model_error[0], 3) + ", " + reports::fmt(o.model_error[1], 3) +
        " N*m); try a larger --model-error");
  }
  if (summary.status == SiviaStatus::kInconsistent) {
    std::ostringstream why;
    why << "inconsistent: " << summary.message << "; most violated at the LSMI estimate:";
    for (const auto& [distance, row] : most_violated(data, lsmi.p, o.model_error, 3)) {
      why << ' ' << row->source << " t=" << reports::fmt(row->t, 6) << " eq" << row->equation + 1
          << " by " << reports::fmt(distance, 3) << " N*m;";
    }
    throw CannotDo(why.str());
  }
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
                  "Encoder counts per revolution (overrides the sidecar)");
  app->add_option("--model-error", o->model_error_text,
                  "Model-error allowance (N*m): auto (the smallest consistent one times "
                  "--model-error-margin), one value, or arm,pendulum")
      ->capture_default_str();
  app->add_option("--model-error-margin", o->model_error_margin,
                  "Margin on the automatic model error")
      ->capture_default_str();
  app->add_option("--method", o->method,
                  "oe (output error on the angles), idm (inverse dynamics) or both (intersection)")
      ->capture_default_str();
  app->add_option("--oe-seconds", o->oe.max_seconds, "Output-error time limit (s)")
      ->capture_default_str();
  app->add_option("--oe-windows", o->oe.windows, "Output-error window lengths (s), in order")
      ->delimiter(',');
  app->add_option("--prior", o->prior,
                  "Prior parameter box (JSON or 'paper'); default [0, 10 x paper upper bounds]");
  app->add_option("--contractor", o->contractor,
                  "lp: every box contracted to its exact polytope hull; rows: row projections "
                  "and the preconditioned system only")
      ->capture_default_str();
  app->add_option("--cutoff", o->pipeline.cutoff_hz,
                  "Butterworth cut-off of the filters (Hz); default min(fs/10, 15)");
  app->add_option("--precision", o->sivia.precision,
                  "Relative box size below which SIVIA stops bisecting")
      ->capture_default_str();
  app->add_option("--max-boxes", o->sivia.max_boxes, "SIVIA box limit")->capture_default_str();
  app->add_option("--max-seconds", o->sivia.max_seconds, "SIVIA time limit (s)")
      ->capture_default_str();
  return {app, [o] { return run_identify(*o); }};
}

}  // namespace vnmpc::cli
