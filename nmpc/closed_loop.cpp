#include "nmpc/closed_loop.h"

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <stdexcept>

namespace vnmpc {

PlantDynamics model_plant(const OdeModel& model, std::vector<double> params) {
  if (static_cast<int>(params.size()) != model.n_params())
    throw std::invalid_argument("expected " + std::to_string(model.n_params()) +
                                " plant parameters, got " + std::to_string(params.size()));
  return [&model, p = std::move(params)](const double* y, const double* u, double* dy) {
    model.rhs(y, u, p.data(), dy);
  };
}

std::vector<double> EncoderModel::read(const std::vector<double>& y) const {
  std::vector<double> out;
  for (std::size_t j = 0; j < measured.size(); ++j)
    out.push_back(std::floor(y[measured[j]] / step[j]) * step[j]);
  return out;
}

std::vector<Interval> EncoderModel::intervals(const std::vector<double>& readings) const {
  std::vector<Interval> out;
  for (std::size_t j = 0; j < measured.size(); ++j) {
    // One ulp-level margin on each side covers the rounding of floor(y / step) * step.
    const Interval r(readings[j]);
    const Interval s(step[j]);
    const Interval margin = Interval(-1e-15, 1e-15) * (Interval(std::fabs(readings[j])) + s);
    out.push_back(floor_known ? hull(r, r + s) + margin : hull(r - s, r + s) + margin);
  }
  return out;
}

std::string ClosedLoopOptions::validate(int n) const {
  if (!(t_end > 0.0) || !std::isfinite(t_end)) return "expected t_end > 0 s";
  if (static_cast<int>(y0_box.size()) != n || static_cast<int>(y0.size()) != n)
    return "expected an initial box and state of " + std::to_string(n) + " components";
  for (int i = 0; i < n; ++i) {
    if (!y0_box[i].contains(y0[i]))
      return "expected the plant's initial state inside the initial box (component " +
             std::to_string(i + 1) + ")";
  }
  if (encoders.measured.size() != encoders.step.size() || encoders.measured.empty())
    return "expected one count size per measured state";
  for (std::size_t j = 0; j < encoders.measured.size(); ++j) {
    if (encoders.measured[j] < 0 || encoders.measured[j] >= n)
      return "expected measured state indices in 0.." + std::to_string(n - 1);
    if (!(encoders.step[j] > 0.0)) return "expected encoder counts of positive size";
  }
  if (checks_per_period < 0) return "expected checks_per_period >= 0";
  if (!(plant_tolerance > 0.0)) return "expected plant_tolerance > 0";
  return {};
}

namespace {

bool inside(const std::vector<Interval>& box, const std::vector<double>& y) {
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (!box[i].contains(y[i])) return false;
  }
  return true;
}

/// The plant over [t0, t1] under u: its states at `times` (inside [t0, t1], increasing) and at t1.
std::vector<std::vector<double>> run_plant(const PlantDynamics& plant, std::vector<double>& y,
                                           const std::vector<double>& u, double t0, double t1,
                                           const std::vector<double>& times, double tol) {
  namespace odeint = boost::numeric::odeint;
  using State = std::vector<double>;
  auto rhs = [&](const State& x, State& dx, double) {
    dx.resize(x.size());
    plant(x.data(), u.data(), dx.data());
  };
  std::vector<double> obs{t0};
  for (double t : times) {
    if (t > obs.back() && t < t1) obs.push_back(t);
  }
  obs.push_back(t1);
  auto stepper = odeint::make_dense_output(tol, tol, odeint::runge_kutta_dopri5<State>());
  std::vector<State> states;
  odeint::integrate_times(stepper, rhs, y, obs.begin(), obs.end(), 1e-5,
                          [&](const State& x, double) { states.push_back(x); });
  y = states.back();
  states.erase(states.begin());  // t0
  return states;
}

}  // namespace

ClosedLoopResult run_closed_loop(ValidatedNmpc& controller, GuaranteedObserver& observer,
                                 const PlantDynamics& plant, const ClosedLoopOptions& options,
                                 const std::function<void(const ClosedLoopStep&)>& progress) {
  const NmpcProblem& problem = controller.problem();
  const int n = problem.n_states();
  if (const std::string why = options.validate(n); !why.empty())
    throw std::invalid_argument("ClosedLoopOptions: " + why);
  if (observer.measured() != options.encoders.measured)
    throw std::invalid_argument("expected the observer to read the encoders' states");
  const double tc = problem.period;
  ClosedLoopResult result;
  ClosedLoopSummary& sum = result.summary;
  std::vector<double> y = options.y0;
  std::vector<double> readings = options.encoders.read(y);
  ObserverUpdate obs = observer.initialise(options.y0_box, options.encoders.intervals(readings));
  bool refuted = obs.status != ObserverStatus::kOk;
  if (refuted) {
    sum.model_refuted = true;
    ++sum.refuted_steps;
  }
  std::vector<double> step_seconds;
  controller.reset();
  const int steps = static_cast<int>(std::ceil(options.t_end / tc - 1e-9));
  std::vector<bool> banded(n, false);
  for (int i = 0; i < n; ++i) banded[i] = problem.reference[i].width() > 0.0;
  double in_band_since = -1.0;
  for (int k = 0; k < steps; ++k) {
    const double t0 = static_cast<double>(k) * tc;
    const double t1 = static_cast<double>(k + 1) * tc;
    ClosedLoopStep rec;
    rec.t = t0;
    rec.y = y;
    rec.readings = readings;
    rec.box = obs.box;
    rec.observer = obs.status;
    // Reference band and limits at the step's start.
    bool in_band = true;
    for (int i = 0; i < n; ++i) {
      if (banded[i] && !problem.reference[i].contains(y[i])) in_band = false;
    }
    if (in_band && in_band_since < 0.0) in_band_since = t0;
    if (!in_band) in_band_since = -1.0;
    if (!inside(problem.state_limits, y)) sum.constraints_held = false;
    const bool box_proved = !refuted && obs.status == ObserverStatus::kOk;
    if (box_proved) {
      ++sum.checks;
      if (!inside(obs.box, y)) ++sum.box_escapes;
    }

    NmpcStepSummary s = controller.step(obs.box, t0);
    rec.status = s.status;
    rec.proved = s.proved && box_proved;
    rec.applied = s.applied;
    rec.inputs = s.inputs;
    rec.cost = s.cost;
    rec.simulations = s.simulations;
    rec.backtracks = s.backtracks;
    rec.nmpc_seconds = s.seconds.total;
    for (auto& st : s.tube.steps) {
      if (!options.keep_horizon_tubes && st.t_lo >= t0 + tc) break;
      rec.planned.steps.push_back(std::move(st));
    }
    for (std::size_t l = 0; l < rec.applied.size(); ++l) {
      if (!problem.input_limits[l].contains(rec.applied[l])) sum.constraints_held = false;
    }

    // The plant runs one period; the guarantees are checked on its trajectory.
    std::vector<double> times;
    for (int c = 1; c <= options.checks_per_period; ++c)
      times.push_back(t0 + tc * c / (options.checks_per_period + 1.0));
    const std::vector<std::vector<double>> traj =
        run_plant(plant, y, rec.applied, t0, t1, times, options.plant_tolerance);
    std::vector<double> traj_t(times.begin(), times.end());
    traj_t.resize(traj.size() - 1);
    traj_t.push_back(t1);
    readings = options.encoders.read(y);
    std::vector<Interval> u_box;
    for (double u : rec.applied) u_box.push_back(Interval(u));
    obs = observer.update(rec.box, u_box, t0, t1, options.encoders.intervals(readings));
    rec.observer_seconds = obs.seconds;
    rec.predicted = obs.tube;
    if (obs.status == ObserverStatus::kRefuted) {
      refuted = true;
      sum.model_refuted = true;
      ++sum.refuted_steps;
    }
    for (std::size_t c = 0; c < traj.size(); ++c) {
      if (!inside(problem.state_limits, traj[c])) sum.constraints_held = false;
      if (!box_proved) continue;
      if (obs.status != ObserverStatus::kIntegratorFailure) {
        ++sum.checks;
        const std::vector<Interval> at = obs.tube.at(traj_t[c]);
        if (at.empty() || !inside(at, traj[c])) ++sum.prediction_escapes;
      }
      if (rec.proved) {
        ++sum.checks;
        const std::vector<Interval> at = rec.planned.at(traj_t[c]);
        if (at.empty() || !inside(at, traj[c])) ++sum.plan_escapes;
      }
    }
    ++sum.steps;
    if (rec.proved) ++sum.proved_steps;
    else ++sum.fallback_steps;
    step_seconds.push_back(rec.nmpc_seconds + rec.observer_seconds);
    if (progress) progress(rec);
    result.steps.push_back(std::move(rec));
  }
  // The final state (after the last period) decides whether the band was kept to the end.
  bool in_band = true;
  for (int i = 0; i < n; ++i) {
    if (banded[i] && !problem.reference[i].contains(y[i])) in_band = false;
  }
  if (!in_band) in_band_since = -1.0;
  sum.reached_reference_at = in_band_since;
  if (!step_seconds.empty()) {
    std::vector<double> sorted = step_seconds;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t h = sorted.size() / 2;
    sum.median_step_seconds =
        sorted.size() % 2 ? sorted[h] : 0.5 * (sorted[h - 1] + sorted[h]);
    sum.max_step_seconds = sorted.back();
  }
  return result;
}

}  // namespace vnmpc
