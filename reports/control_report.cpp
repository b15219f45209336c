#include "reports/control_report.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "reports/plot.h"
#include "reports/tables.h"

namespace vnmpc::reports {

namespace {
std::string lo(const Interval& x) { return format_bound(x.lo(), false); }
std::string hi(const Interval& x) { return format_bound(x.hi(), true); }
}  // namespace

std::string closed_loop_csv(const ControlRecord& r) {
  const OdeModel& m = *r.model;
  std::ostringstream out;
  out << 't';
  for (const auto& s : m.states()) out << ',' << s.name;
  for (const auto& u : m.inputs()) out << ',' << u.name;
  out << ",proved";
  for (const auto& s : m.states()) out << ',' << s.name << "_lo," << s.name << "_hi";
  out << ",status,observer,nmpc_ms,observer_ms,simulations,covered,covered_until\n";
  for (const auto& s : r.result->steps) {
    out << fmt(s.t, 17);
    for (double v : s.y) out << ',' << fmt(v, 17);
    for (double u : s.applied) out << ',' << fmt(u, 17);
    out << ',' << (s.proved ? 1 : 0);
    for (const auto& b : s.box) out << ',' << lo(b) << ',' << hi(b);
    out << ',' << to_string(s.status) << ',' << to_string(s.observer) << ','
        << fmt(s.nmpc_seconds * 1e3, 4) << ',' << fmt(s.observer_seconds * 1e3, 4) << ','
        << s.simulations << ',' << (s.covered ? 1 : 0) << ',' << fmt(s.covered_until, 17) << '\n';
  }
  return out.str();
}

std::string inputs_csv(const ControlRecord& r) {
  std::ostringstream out;
  out << "step,t,k";
  for (const auto& u : r.model->inputs()) out << ',' << u.name << "_lo," << u.name << "_hi";
  out << '\n';
  int step = 0;
  for (const auto& s : r.result->steps) {
    for (std::size_t k = 0; k < s.inputs.size(); ++k) {
      out << step << ',' << fmt(s.t, 17) << ',' << k + 1;
      for (const auto& u : s.inputs[k]) out << ',' << lo(u) << ',' << hi(u);
      out << '\n';
    }
    ++step;
  }
  return out.str();
}

std::string tubes_csv(const ControlRecord& r) {
  std::ostringstream out;
  out << "step,t_lo,t_hi";
  for (const auto& s : r.model->states()) out << ',' << s.name << "_lo," << s.name << "_hi";
  out << '\n';
  int step = 0;
  for (const auto& s : r.result->steps) {
    for (const auto& ts : s.predicted.steps) {
      out << step << ',' << fmt(ts.t_lo, 17) << ',' << fmt(ts.t_hi, 17);
      for (const auto& b : ts.all) out << ',' << lo(b) << ',' << hi(b);
      out << '\n';
    }
    ++step;
  }
  return out.str();
}

nlohmann::json control_summary_json(const ControlRecord& r) {
  const ClosedLoopSummary& s = r.result->summary;
  nlohmann::json j;
  j["reached_reference_at"] = s.reached_reference_at >= 0 ? nlohmann::json(s.reached_reference_at)
                                                          : nlohmann::json(nullptr);
  j["constraints_held"] = s.constraints_held;
  j["steps"] = s.steps;
  j["proved_steps"] = s.proved_steps;
  j["fallback_steps"] = s.fallback_steps;
  j["tail_steps"] = s.tail_steps;
  j["uncovered_steps"] = s.uncovered_steps;
  j["refuted_steps"] = s.refuted_steps;
  j["model_refuted"] = s.model_refuted;
  std::vector<double> nmpc, obs;
  for (const auto& st : r.result->steps) {
    nmpc.push_back(st.nmpc_seconds);
    obs.push_back(st.observer_seconds);
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const std::size_t h = v.size() / 2;
    return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
  };
  j["step_seconds"] = {{"median", s.median_step_seconds},
                       {"max", s.max_step_seconds},
                       {"nmpc_median", median(nmpc)},
                       {"observer_median", median(obs)},
                       {"periods_overrun", s.periods_overrun}};
  j["period"] = r.problem->period;
  j["horizon"] = r.problem->horizon;
  nlohmann::json limits = nlohmann::json::array();
  for (const Interval& u : r.problem->input_limits) limits.push_back({u.lo(), u.hi()});
  j["input_limits"] = limits;
  j["tolerance"] = r.problem->tolerance;
  j["guarantee_checks"] = {{"checks", s.checks},
                           {"prediction_escapes", s.prediction_escapes},
                           {"plan_escapes", s.plan_escapes},
                           {"box_escapes", s.box_escapes}};
  nlohmann::json plant;
  for (std::size_t i = 0; i < r.plant_params.size(); ++i)
    plant[r.model->params()[i].name] = r.plant_params[i];
  j["plant_parameters"] = plant;
  return j;
}

std::vector<std::pair<std::string, std::vector<unsigned char>>> control_figures(
    const ControlRecord& r, const std::string& prefix, const std::string& caption) {
  const auto& steps = r.result->steps;
  const NmpcProblem& pr = *r.problem;
  const Color blue{31, 119, 180}, black{0, 0, 0}, green{44, 160, 44}, red{214, 39, 40};
  std::vector<std::pair<std::string, std::vector<unsigned char>>> out;
  auto state_figure = [&](int i, const std::string& title, const std::string& label, bool band) {
    Figure f;
    f.title = (caption.empty() ? "" : caption + ": ") + title;
    f.x_label = "t (s)";
    f.y_label = label;
    Boxes tubes{"tube for the applied input", {}, blue, true};
    Series truth{"true " + r.model->states()[i].name, {}, {}, black, 2};
    double lo_v = INFINITY, hi_v = -INFINITY;
    for (const auto& s : steps) {
      for (const auto& ts : s.predicted.steps) {
        if (!ts.all[i].is_bounded()) continue;
        tubes.boxes.push_back({ts.t_lo, ts.t_hi, ts.all[i].lo(), ts.all[i].hi()});
      }
      truth.x.push_back(s.t);
      truth.y.push_back(s.y[i]);
      lo_v = std::min(lo_v, s.y[i]);
      hi_v = std::max(hi_v, s.y[i]);
    }
    if (band) {
      const double t0 = steps.empty() ? 0.0 : steps.front().t;
      const double t1 = steps.empty() ? 1.0 : steps.back().t + pr.period;
      f.bands.push_back({"reference band",
                         {t0, t1},
                         {pr.reference[i].lo(), pr.reference[i].lo()},
                         {pr.reference[i].hi(), pr.reference[i].hi()},
                         green});
      lo_v = std::min(lo_v, pr.reference[i].lo());
      hi_v = std::max(hi_v, pr.reference[i].hi());
    }
    // The range of the true trajectory (and band) with a margin: a tube that blew up does not
    // flatten the plot.
    const double pad = 0.15 * std::max(hi_v - lo_v, 1e-3);
    f.y_min = lo_v - pad;
    f.y_max = hi_v + pad;
    f.boxes.push_back(tubes);
    f.series.push_back(truth);
    return f;
  };
  out.emplace_back(
      prefix + "control_angle.png",
      render_png(state_figure(2, "pendulum angle tubes (Fig. 4a/5a)", "y3 (rad)", true)));
  out.emplace_back(
      prefix + "control_speed.png",
      render_png(state_figure(3, "pendulum speed tubes (Fig. 4b/5b)", "y4 (rad/s)", false)));
  Figure f;
  f.title = (caption.empty() ? "" : caption + ": ") +
            "proved input intervals [u1] and applied input (Fig. 4c/5c)";
  f.x_label = "t (s)";
  f.y_label = r.model->inputs()[0].name + " (" + r.model->inputs()[0].unit + ")";
  Boxes proved{"proved [u1]", {}, blue, true};
  Series applied{"applied", {}, {}, black, 2};
  Boxes marks{"applied without proof", {}, red, true};
  Boxes tails{"a proof's tail (covered)", {}, Color{230, 140, 0}, true};
  // Unproved steps as short marks, a fortieth of the input's range tall.
  const double mark = 0.0125 * pr.input_limits[0].width();
  for (const auto& s : steps) {
    if (!s.inputs.empty())
      proved.boxes.push_back({s.t, s.t + pr.period, s.inputs[0][0].lo(), s.inputs[0][0].hi()});
    applied.x.push_back(s.t);
    applied.y.push_back(s.applied[0]);
    applied.x.push_back(s.t + pr.period);
    applied.y.push_back(s.applied[0]);
    if (!s.proved)
      (s.covered ? tails : marks)
          .boxes.push_back({s.t + 0.2 * pr.period, s.t + 0.8 * pr.period, s.applied[0] - mark,
                            s.applied[0] + mark});
  }
  f.bands.push_back(
      {"input limits",
       {steps.empty() ? 0.0 : steps.front().t, steps.empty() ? 1.0 : steps.back().t + pr.period},
       {pr.input_limits[0].lo(), pr.input_limits[0].lo()},
       {pr.input_limits[0].hi(), pr.input_limits[0].hi()},
       Color{235, 235, 235}});
  f.boxes.push_back(proved);
  if (!marks.boxes.empty()) f.boxes.push_back(marks);
  if (!tails.boxes.empty()) f.boxes.push_back(tails);
  f.series.push_back(applied);
  out.emplace_back(prefix + "control_input.png", render_png(f));
  return out;
}

}  // namespace vnmpc::reports
