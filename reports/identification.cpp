#include "reports/identification.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "reports/plot.h"
#include "reports/tables.h"

namespace vnmpc::reports {

namespace {
std::string point_json(double v) { return fmt(v, 17); }

// "0.2, 0.3, ..." (s) and "0.2 s 0.0139, 0.000439; ..." (N*m, arm and pendulum per length).
std::string windows_text(const std::vector<double>& windows) {
  std::string w;
  for (double x : windows) w += (w.empty() ? "" : ", ") + fmt(x, 3);
  return w;
}
std::string allowance_text(const IntegralAllowance& allowance, const std::vector<double>& windows) {
  std::string a;
  for (std::size_t w = 0; w < allowance.size(); ++w)
    a += (w > 0 ? "; " : "") + fmt(windows[w], 3) + " s " + fmt(allowance[w][0], 3) + ", " +
         fmt(allowance[w][1], 3);
  return a;
}
std::string lsmi_rank_note(const LsmiResult& lsmi) {
  return "LSMI is rank deficient: its Jacobian has rank " + std::to_string(lsmi.rank) + " of " +
         std::to_string(lsmi.parameters) + " over " + std::to_string(lsmi.residuals) +
         " rows, so the data do not determine the point (along what they do not see it stays "
         "where the fit began) and its standard deviations are undefined.";
}
}  // namespace

IdentificationResult identify_pendulum(const std::vector<Recording>& recs,
                                       const std::vector<DerivativeEstimate>& ests,
                                       const ParamBox& prior, IdentificationSettings s,
                                       const std::function<void(const std::string&)>& report) {
  const auto t_start = std::chrono::steady_clock::now();
  auto progress = [&](const std::string& line) {
    if (report) report(line);
  };
  // The prior's parameters say which model: the pendulum's (SPEC §2) or with the arm's spring.
  const bool spring = prior.size() == FurutaPendulumSpringDynamics::params().size();
  static const FurutaPendulum plain_model;
  static const FurutaPendulumSpring spring_model;
  const OdeModel& model = spring ? static_cast<const OdeModel&>(spring_model) : plain_model;
  if (prior.size() != static_cast<std::size_t>(model.n_params()))
    throw std::invalid_argument("expected a prior of 7 or 8 parameters");
  const bool auto_error = s.auto_error;
  s.sivia.polytope_hull = s.contractor == "lp";
  IdentificationResult r;
  IdmData& data = r.data;
  data = pendulum_idm_data(spring);
  // least squares: the centres of every sample (InputCheck concerns the bounds)
  IdmData every = pendulum_idm_data(spring);
  for (std::size_t i = 0; i < recs.size(); ++i) {
    append_pendulum_idm(recs[i], ests[i], data);
    append_pendulum_idm(recs[i], ests[i], every, true);
  }
  r.lsmi = lsmi_pendulum(every);
  const LsmiResult& lsmi = r.lsmi;
  progress("identify: LSMI " + lsmi.report);
  if (lsmi.rank < lsmi.parameters) progress("identify: " + lsmi_rank_note(lsmi));
  // The integrated equations of motion: rows from the angles themselves (after least squares,
  // which fits the IDM rows' centres only).
  // Their allowance: automatic (the centres' smallest one times a margin, on top of the IDM's
  // automatic one), or none beyond a given --model-error (which every row then carries).
  if (auto_error && !s.integral.windows.empty()) {
    std::vector<const Recording*> rp;
    std::vector<const DerivativeEstimate*> ep;
    for (std::size_t i = 0; i < recs.size(); ++i) {
      rp.push_back(&recs[i]);
      ep.push_back(&ests[i]);
    }
    r.integral_allowance = integral_rows_allowance(rp, ep, s.integral, prior, &r.integral_centres);
    bool any_held = false;
    for (const DerivativeEstimate& e : ests) any_held = any_held || e.input_check.unheld() > 0;
    if (s.integral.held_rows && any_held)
      r.held_allowance =
          integral_rows_allowance(rp, ep, s.integral, prior, &r.held_centres, /*held=*/true);
  }
  for (std::size_t i = 0; i < recs.size(); ++i)
    r.integral_rows += append_pendulum_integral_rows(
        recs[i], ests[i], s.integral, data, r.integral_allowance, r.held_allowance, &r.held);
  if (r.integral_rows > 0)
    progress("identify: " + std::to_string(r.integral_rows) + " integrated rows (tent kernels of " +
             windows_text(s.integral.windows) + " s)" +
             (r.integral_allowance.empty()
                  ? std::string()
                  : "; their allowance (auto, the centres' smallest times " +
                        fmt(s.integral.allowance_margin, 3) + "), arm, pendulum: " +
                        allowance_text(r.integral_allowance, s.integral.windows) + " N*m"));
  if (r.held.rows > 0)
    progress("identify: " + std::to_string(r.held.rows) +
             " of them on windows whose filtered bounds the input refutes (held-input rows, sound "
             "if between samples |ddq1| <= " +
             fmt(r.held.acceleration[0], 3) + ", |ddq2| <= " + fmt(r.held.acceleration[1], 3) +
             " rad/s^2" +
             (r.held_allowance.empty()
                  ? std::string()
                  : "; their own allowance (auto), arm, pendulum: " +
                        allowance_text(r.held_allowance, s.integral.windows) + " N*m") +
             ")");
  // The model-error allowance: the smallest that makes the IDM rows consistent, per equation
  // (each with the other generous), times the margin.
  std::vector<double> needed{0.0, 0.0};
  if (auto_error) {
    const double generous = 1.0;
    needed[0] = minimal_model_error(data, prior, 0, {generous, generous});
    needed[1] = minimal_model_error(data, prior, 1, {needed[0] * s.margin, generous});
    needed[0] = minimal_model_error(data, prior, 0, {generous, needed[1] * s.margin});
    s.model_error = {needed[0] * s.margin, needed[1] * s.margin};
    progress("identify: model error (auto): smallest consistent allowance " + fmt(needed[0], 3) +
             ", " + fmt(needed[1], 3) + " N*m, times " + fmt(s.margin, 3) + " -> " +
             fmt(s.model_error[0], 3) + ", " + fmt(s.model_error[1], 3) + " N*m");
  }
  s.sivia.eps = s.model_error;
  SiviaSummary summary;
  const Paving paving = sivia(data, prior, s.sivia, summary, [&](int boxes) {
    if (boxes % 4096 == 0) progress("identify: SIVIA " + std::to_string(boxes) + " boxes ...");
  });
  // The paper's Table 1; its model has no spring (ks = 0).
  ParameterSet paper = paper_parameters();
  if (spring) paper.values.push_back(Interval(0.0));
  const ParamBox idm_hull = paving.hull();
  // Output error on the angles, from the IDM hull, with the IDM rows in every program.
  const bool want_oe = s.method != "idm";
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
      const ParamBox start = s.method == "oe" ? prior : idm_hull;
      // The disturbance torques of output error: with --model-error auto, the smallest of
      // 0, 1, 2, 4, ... mN*m on the arm (an eighth of it on the pendulum) for which a short
      // output-error run does not prove the data inconsistent, times the margin; never below
      // the IDM's allowance.
      if (auto_error) {
        OutputErrorOptions quick = s.oe;
        quick.max_passes = 3;
        quick.max_boxes = 1;
        quick.windows = {quick.windows.front()};
        double a = 0.0;
        for (; a <= 0.512; a = a == 0.0 ? 0.001 : 2.0 * a) {
          const OeProblem trial =
              pendulum_oe_problem(rp, ep, {a, a / 8.0}, s.varying_model_error, spring);
          OutputErrorSummary qs;
          const ParamBox b = output_error_hull(trial, start, s.method == "both" ? &data : nullptr,
                                               s.model_error, quick, qs);
          const bool empty = b.empty() || b[0].is_empty();
          progress("identify: output-error model error " + fmt(a, 3) + ", " + fmt(a / 8.0, 3) +
                   " N*m: " + (empty ? "inconsistent" : "consistent"));
          if (!empty) break;
        }
        oe_error = {std::max(s.model_error[0], a * s.margin),
                    std::max(s.model_error[1], a / 8.0 * s.margin)};
      } else {
        oe_error = s.model_error;
      }
      const OeProblem problem =
          pendulum_oe_problem(rp, ep, oe_error, s.varying_model_error, spring);
      oe_box = output_error_hull(
          problem, start, s.method == "both" ? &data : nullptr, s.model_error, s.oe, oe_summary,
          [&](const OePass& pass) {
            std::ostringstream line;
            line << "identify: output error, " << pass.windows << " windows of "
                 << fmt(pass.window * 1e3, 3) << " ms (" << pass.failed << " cut short), "
                 << pass.rows << " rows, " << fmt(pass.seconds, 3) << " s; widths / paper:";
            for (std::size_t j = 0; j < pass.box.size(); ++j)
              line << ' '
                   << (pass.box[j].is_empty() ? std::string("empty")
                       : paper.values[j].width() > 0.0
                           ? fmt(pass.box[j].width() / paper.values[j].width(), 3)
                           : std::string("-"));  // ks: the paper has no spring
            progress(line.str());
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
  const ParamBox exact = PolytopeHull(data, s.model_error).hull(prior, &lp_stats);
  const double lp_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - lp_start).count();
  const bool have_exact = !exact.empty() && !exact[0].is_empty();
  auto ratio = [](const ParamBox& num, const ParamBox& den, std::size_t j) {
    if (num.empty() || num[0].is_empty() || den.empty() || den[0].is_empty())
      return std::string("-");
    const double w = den[j].width();
    return w > 0.0 ? fmt(num[j].width() / w, 4) : std::string("-");
  };
  progress("identify: exact polytope hull (" + std::to_string(lp_stats.lp_solved) +
           " linear programs, " + fmt(lp_seconds, 3) + " s)" +
           (have_exact ? "" : ": proved empty"));

  nlohmann::json sj;
  sj["model"] = model.name();
  sj["status"] = to_string(summary.status);
  sj["eps"] = s.model_error;
  sj["eps_note"] =
      "model-error allowance per IDM equation (N*m); measurement errors enter as interval "
      "regressors";
  sj["precision"] = s.sivia.precision;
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
  sj["contractor"] = s.contractor;
  sj["method"] = s.method;
  sj["model_error"] = {{"arm", s.model_error[0]},
                       {"pendulum", s.model_error[1]},
                       {"mode", auto_error ? "auto" : "given"},
                       {"smallest_consistent", needed},
                       {"margin", auto_error ? s.margin : 1.0}};
  if (r.integral_rows > 0) {
    nlohmann::json ij;
    ij["rows"] = r.integral_rows;
    ij["windows"] = s.integral.windows;
    ij["mode"] = r.integral_allowance.empty() ? "given" : "auto";
    if (!r.integral_allowance.empty()) {
      ij["allowance"] = nlohmann::json::array();
      ij["centres_smallest"] = nlohmann::json::array();
      for (std::size_t w = 0; w < r.integral_allowance.size(); ++w) {
        ij["allowance"].push_back({r.integral_allowance[w][0], r.integral_allowance[w][1]});
        ij["centres_smallest"].push_back({r.integral_centres[w][0], r.integral_centres[w][1]});
      }
      ij["margin"] = s.integral.allowance_margin;
    }
    if (r.held.rows > 0) {
      nlohmann::json hj;
      hj["rows"] = r.held.rows;
      hj["acceleration"] = {r.held.acceleration[0], r.held.acceleration[1]};
      hj["acceleration_mode"] =
          s.integral.held_acceleration[0] > 0.0 && s.integral.held_acceleration[1] > 0.0 ? "given"
                                                                                         : "auto";
      if (!r.held_allowance.empty()) {
        hj["allowance"] = nlohmann::json::array();
        for (const auto& a : r.held_allowance) hj["allowance"].push_back({a[0], a[1]});
      }
      hj["note"] =
          "integrated rows on windows whose filtered bounds the recorded input refutes, sound "
          "under |ddq_j| <= acceleration[j] (rad/s^2) between samples; allowance: per kernel "
          "length, arm and pendulum (N*m)";
      ij["held_input"] = hj;
    }
    ij["note"] =
        "equations of motion integrated against tent kernels of these lengths (s); allowance: "
        "per kernel length, arm and pendulum (N*m), on top of eps";
    sj["integral_rows"] = ij;
  }
  // The disturbance torques under which the box was identified, for the tubes that use it
  // (coverage): the largest of the IDM's, output error's and the integrated rows' allowances.
  std::vector<double> tube_error = oe_ran ? oe_error : s.model_error;
  for (const auto& a : r.integral_allowance)
    for (std::size_t e = 0; e < 2; ++e) tube_error[e] = std::max(tube_error[e], a[e]);
  sj["disturbance_torque"] = {
      {"arm", tube_error[0]},
      {"pendulum", tube_error[1]},
      {"note",
       "N*m per joint: the largest allowance the box was identified under (IDM, output error, "
       "integrated rows), for validated tubes of this box on recordings whose filtered bounds "
       "stand"}};
  // Recordings whose filtered bounds the input refutes were identified under the held-input
  // rows' own allowance: tubes on such recordings take it.
  std::vector<double> held_error = tube_error;
  for (const auto& a : r.held_allowance)
    for (std::size_t e = 0; e < 2; ++e) held_error[e] = std::max(held_error[e], a[e]);
  if (!r.held_allowance.empty())
    sj["disturbance_torque_held_input"] = {
        {"arm", held_error[0]},
        {"pendulum", held_error[1]},
        {"note",
         "N*m per joint: the same for recordings whose filtered bounds the recorded input "
         "refutes (a voltage held above the filters' band), with the held-input rows' allowance"}};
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
  if (!hull.empty() && !hull[0].is_empty()) {
    r.constraints = cutting_constraints(data, s.model_error, hull);
    sj["constraints"] = {
        {"note",
         "the identified set is the parameters of the box that satisfy every row: a.p + b = 0 "
         "for some a, b in the row's intervals (a1_lo, a1_hi, ..., b_lo, b_hi; parameters in "
         "the model's order; the model-error allowances folded into b). Only the rows of the "
         "IDM and integrated equations that can cut the box are kept; output error's narrowing "
         "is in the box"},
        {"count", r.constraints.size()}};  // the rows: sivia_text()
  }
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
  lj["rank"] = lsmi.rank;
  lj["residuals"] = lsmi.residuals;
  // Table 1 layout.
  std::vector<std::vector<std::string>> rows;
  std::ostringstream csv;
  csv << "symbol,unit,sivia_lo,sivia_hi,lsmi,lsmi_std,paper_lo,paper_hi,exact_lo,exact_hi,"
         "sivia_over_exact,sivia_over_paper\n";
  for (std::size_t j = 0; j < names.size(); ++j) {
    const std::string box = hull.empty() ? "empty" : to_string(hull[j], 6);
    rows.push_back({names[j], model.params()[j].unit, box,
                    fmt(lsmi.p[j], 6) + " ± " + fmt(lsmi.std[j], 2), to_string(paper.values[j], 6),
                    ratio(hull, exact, j), ratio(hull, paper.values, j)});
    csv << names[j] << ',' << model.params()[j].unit << ','
        << (hull.empty() ? "nan" : format_bound(hull[j].lo(), false)) << ','
        << (hull.empty() ? "nan" : format_bound(hull[j].hi(), true)) << ',' << point_json(lsmi.p[j])
        << ',' << fmt(lsmi.std[j], 6) << ',' << format_bound(paper.values[j].lo(), false) << ','
        << format_bound(paper.values[j].hi(), true) << ','
        << (have_exact ? format_bound(exact[j].lo(), false) : "nan") << ','
        << (have_exact ? format_bound(exact[j].hi(), true) : "nan") << ',' << ratio(hull, exact, j)
        << ',' << ratio(hull, paper.values, j) << '\n';
  }
  std::ostringstream md;
  md << "# Table 1: identified parameters (ours beside the paper's)\n\n"
     << markdown_table({"symbol", "unit",
                        "enclosure (" + s.method + "; guaranteed under the model error below)",
                        "LSMI (± 1 std)", "paper (Table 1)", "width / exact hull", "width / paper"},
                       rows)
     << "\nMethod: " << s.method
     << (oe_ran
             ? " (output error on the angles, " + std::to_string(oe_summary.passes.size()) +
                   " passes, windows up to " +
                   fmt((oe_summary.passes.empty() ? 0.0 : oe_summary.passes.back().window) * 1e3,
                       3) +
                   " ms, " + to_string(oe_summary.status) + ", disturbance torques " +
                   fmt(oe_error[0], 3) + ", " + fmt(oe_error[1], 3) +
                   " N*m; the enclosure is its box intersected with the IDM's)"
             : std::string(s.method == "idm" ? " (inverse dynamics only)" : " (" + oe_note + ")"))
     << ". Model error: " << fmt(s.model_error[0], 3) << " N*m (arm), " << fmt(s.model_error[1], 3)
     << " N*m (pendulum)"
     << (auto_error ? ", automatic: the smallest consistent allowance (" + fmt(needed[0], 3) +
                          ", " + fmt(needed[1], 3) + " N*m) times " + fmt(s.margin, 3)
                    : std::string(", given"))
     << "."
     << (r.integral_rows > 0
             ? " Integrated equations of motion: " + std::to_string(r.integral_rows) +
                   " rows, tent kernels of " + windows_text(s.integral.windows) + " s" +
                   (r.integral_allowance.empty()
                        ? std::string(", the given model error")
                        : ", automatic allowance (the centres' smallest times " +
                              fmt(s.integral.allowance_margin, 3) + ", arm, pendulum) " +
                              allowance_text(r.integral_allowance, s.integral.windows) + " N*m") +
                   "."
             : std::string())
     << (r.held.rows > 0
             ? " Of them " + std::to_string(r.held.rows) +
                   " are held-input rows (on windows whose filtered bounds the input refutes), "
                   "sound if between samples |ddq1| <= " +
                   fmt(r.held.acceleration[0], 3) +
                   " and |ddq2| <= " + fmt(r.held.acceleration[1], 3) + " rad/s^2" +
                   (r.held_allowance.empty()
                        ? std::string()
                        : ", with an allowance of their own, arm, pendulum: " +
                              allowance_text(r.held_allowance, s.integral.windows) + " N*m") +
                   "."
             : std::string())
     << (lsmi.rank < lsmi.parameters ? "\n" + lsmi_rank_note(lsmi) : std::string())
     << "\nSIVIA status: " << to_string(summary.status) << ", " << summary.boxes_processed
     << " boxes (" << summary.inside << " inside, " << summary.boundary << " boundary, "
     << summary.outside << " outside); " << data.rows.size() << " IDM rows; contractor "
     << s.contractor << ".\n"
     << "Exact hull of the feasible polytope in the prior: " << lp_stats.lp_solved
     << " linear programs with certified dual bounds (largest primal-dual gap "
     << fmt(lp_stats.max_relative_gap, 2) << " of the prior side"
     << (lp_stats.exact ? "" : "; prior straddles zero: a relaxation") << ").\n";
  const std::pair<int, int> pairs[] = {{3, 4}, {5, 6}, {1, 5}};
  for (const auto& [a, b] : pairs) {
    Figure fig;
    fig.title =
        "SIVIA paving: " + names[a] + " x " + names[b] + " (" + to_string(summary.status) + ")";
    fig.x_label = names[a] + " (" + model.params()[a].unit + ")";
    fig.y_label = names[b] + " (" + model.params()[b].unit + ")";
    Boxes inside{"inside", {}, {44, 160, 44}, true};
    Boxes boundary{"boundary", {}, {255, 187, 120}, true};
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
    const auto png = render_png(fig);
    r.figures.emplace_back("paving_" + names[a] + "_" + names[b] + ".png", png);
  }
  r.paving = paving;
  r.summary = summary;
  r.idm_hull = idm_hull;
  r.exact = exact;
  r.oe_box = oe_box;
  r.hull = hull;
  r.oe_summary = oe_summary;
  r.oe_ran = oe_ran;
  r.oe_note = oe_note;
  r.model_error = s.model_error;
  r.needed = needed;
  r.oe_error = oe_error;
  r.tube_error = tube_error;
  r.tube_error_held = held_error;
  r.sivia_json = sj;
  r.lsmi_json = lj;
  r.table1_md = md.str();
  r.table1_csv = csv.str();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return r;
}

std::string sivia_text(const IdentificationResult& r, const nlohmann::json& sj) {
  if (!sj.contains("constraints")) return sj.dump(2) + "\n";
  // The constraints last (they run to thousands of lines), their rows one per line.
  nlohmann::json head = sj;
  head.erase("constraints");
  std::string text = head.dump(2);
  text.resize(text.size() - 2);  // the document's closing "\n}"
  text += ",\n  \"constraints\": {";
  for (const auto& [key, value] : sj["constraints"].items())
    text += "\n    \"" + key + "\": " + value.dump() + ",";
  return text + "\n    \"rows\": " + constraint_rows_json(r.constraints, 4) + "\n  }\n}\n";
}

std::string inconsistency(const IdentificationResult& r) {
  std::ostringstream why;
  if (r.oe_ran && r.hull.empty() && !r.idm_hull.empty()) {
    why << "inconsistent: output error proved that no parameter of the IDM hull lets the model "
           "pass through the measured angles (disturbance torques "
        << fmt(r.oe_error[0], 3) << ", " << fmt(r.oe_error[1], 3)
        << " N*m); try a larger --model-error";
    return why.str();
  }
  if (r.summary.status == SiviaStatus::kInconsistent) {
    why << "inconsistent: " << r.summary.message << "; most violated at the LSMI estimate:";
    for (const auto& [distance, row] : most_violated(r.data, r.lsmi.p, r.model_error, 3)) {
      why << ' ' << row->source << " t=" << fmt(row->t, 6) << " eq" << row->equation + 1 << " by "
          << fmt(distance, 3) << " N*m;";
    }
    return why.str();
  }
  return {};
}

}  // namespace vnmpc::reports
