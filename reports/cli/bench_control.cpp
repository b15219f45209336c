#include "reports/cli/bench_control.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "filters/derivative_pipeline.h"
#include "filters/recording.h"
#include "identify/idm_data.h"
#include "identify/lsmi.h"
#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "model/point_integrator.h"
#include "nmpc/closed_loop.h"
#include "reports/cli/cli_common.h"
#include "reports/tables.h"

namespace vnmpc::cli {

std::vector<std::string> controller_bench_names() {
  return {"C/point/1", "C/point/2", "C/paper/1", "C/paper/2", "C/baseline"};
}

namespace {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

NmpcProblem pendulum_problem(const OdeModel& model, const std::vector<Interval>& params) {
  NmpcProblem p = make_nmpc_problem(model, params, FurutaPendulumDynamics::state_limits(),
                                    FurutaPendulumDynamics::input_limits(),
                                    FurutaPendulumDynamics::upright_reference());
  p.state_weights = FurutaPendulumDynamics::swing_up_state_weights();
  p.terminal_weights = lqr_terminal_weights(p, {0.0});
  return p;
}

std::vector<std::vector<Interval>> starts() {
  const Interval deg = pi() / Interval(180.0);
  return {{Interval(0.0), Interval(0.0), Interval(0.0), Interval(0.0)},
          {Interval(0.0), Interval(0.0), hull(Interval(149.0) * deg, Interval(150.0) * deg),
           Interval(0.0)}};
}

}  // namespace

void run_controller_bench(const std::vector<std::string>& names, const ControllerBenchOptions& o,
                          std::vector<std::vector<std::string>>& rows,
                          std::vector<nlohmann::json>& json) {
  FurutaPendulum model;
  // The LSMI point model of the bundled identification recording.
  std::vector<Interval> lsmi_point;
  auto point_model = [&] {
    if (!lsmi_point.empty()) return;
    const Recording rec = read_recording(o.data_dir + "/identification.csv");
    const DerivativeEstimate est = estimate_derivatives(rec);
    IdmData data;
    append_pendulum_idm(rec, est, data, true);  // least squares: every sample
    const LsmiResult r = lsmi_pendulum(data);
    for (double v : r.p) lsmi_point.push_back(Interval(v));
  };
  const ParameterSet paper = paper_parameters();
  for (const std::string& name : names) {
    status("bench: " + name + " (closed loop from 0 and from [149, 150] deg, " +
           reports::fmt(o.t_end, 3) + " s each) ...");
    const bool baseline_only = name == "C/baseline";
    const bool paper_box = name.rfind("C/paper", 0) == 0;
    const int threads = name.back() == '2' ? 2 : 1;
    std::vector<Interval> params;
    if (paper_box) {
      params = paper.values;
    } else {
      point_model();
      params = lsmi_point;
    }
    std::vector<double> plant;
    for (const auto& x : params) plant.push_back(x.mid());
    std::vector<double> step_seconds;
    double period = 0.0;
    int steps = 0, proved = 0;
    std::vector<std::string> reach;
    bool held = true;
    for (const auto& y0_box : starts()) {
      std::vector<double> y0;
      for (const auto& x : y0_box) y0.push_back(x.mid());
      const NmpcProblem problem = pendulum_problem(model, params);
      period = problem.period;
      if (baseline_only) {
        // The point-model NMPC on the true state (no observer): its solve time per step.
        BaselineNmpc b(problem);
        std::vector<double> y = y0, p = plant;
        std::vector<std::vector<double>> warm;
        double in_since = -1.0;
        const int n_steps = static_cast<int>(std::ceil(o.t_end / problem.period - 1e-9));
        for (int k = 0; k < n_steps; ++k) {
          const BaselineResult r = b.solve(y, warm);
          step_seconds.push_back(r.seconds);
          warm.assign(r.inputs.begin() + 1, r.inputs.end());
          warm.push_back(warm.back());
          y = simulate_point(model, y, p, PiecewiseConstantInput{problem.period, {r.inputs[0]}},
                             {problem.period})
                  .back();
          const bool in = problem.reference[2].contains(y[2]);
          if (in && in_since < 0) in_since = (k + 1) * problem.period;
          if (!in) in_since = -1.0;
          for (int i = 0; i < 4; ++i) held &= problem.state_limits[i].contains(y[i]);
          ++steps;
        }
        reach.push_back(in_since >= 0 ? reports::fmt(in_since, 3) : "-");
        continue;
      }
      NmpcOptions nopt;
      nopt.threads = threads;
      nopt.max_simulations = o.max_simulations;
      nopt.time_budget = NmpcOptions::real_time_budget(problem.period);
      ValidatedNmpc controller(problem, nopt);
      GuaranteedObserver observer(model, params, {0, 2}, nopt.integrator);
      ClosedLoopOptions c;
      c.t_end = o.t_end;
      c.y0_box = y0_box;
      c.y0 = y0;
      const double st = 2 * M_PI / 8192;
      c.encoders.measured = {0, 2};
      c.encoders.step = {st, st};
      const ClosedLoopResult r =
          run_closed_loop(controller, observer, model_plant(model, plant), c);
      for (const auto& s : r.steps) step_seconds.push_back(s.nmpc_seconds + s.observer_seconds);
      steps += r.summary.steps;
      proved += r.summary.proved_steps;
      held &= r.summary.constraints_held;
      reach.push_back(r.summary.reached_reference_at >= 0
                          ? reports::fmt(r.summary.reached_reference_at, 3)
                          : "-");
    }
    const double med = median_of(step_seconds);
    const double mx =
        step_seconds.empty() ? 0.0 : *std::max_element(step_seconds.begin(), step_seconds.end());
    const long overran = std::count_if(step_seconds.begin(), step_seconds.end(),
                                       [&](double s) { return s > period; });
    const std::string model_name = paper_box ? "paper box" : "LSMI point";
    const std::string what = baseline_only ? "baseline NMPC (NLopt, point model, true state)"
                                           : "validated NMPC, " + model_name + ", " +
                                                 std::to_string(threads) + " thread(s)";
    const std::string share = baseline_only
                                  ? "- (not validated)"
                                  : reports::fmt(100.0 * proved / std::max(1, steps), 3) + " %";
    rows.push_back({name, what, reports::fmt(med * 1e3, 3), reports::fmt(mx * 1e3, 3), share,
                    reach[0] + " / " + reach[1], held ? "yes" : "no",
                    std::to_string(overran) + " of " + std::to_string(step_seconds.size())});
    nlohmann::json j;
    j["problem"] = name;
    j["median_step_seconds"] = med;
    j["max_step_seconds"] = mx;
    j["periods_overrun"] = overran;
    j["steps"] = steps;
    j["proved_steps"] = baseline_only ? nlohmann::json(nullptr) : nlohmann::json(proved);
    j["reached_reference_at"] = reach;
    j["constraints_held"] = held;
    json.push_back(j);
  }
}

}  // namespace vnmpc::cli
