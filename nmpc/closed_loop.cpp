#include "nmpc/closed_loop.h"

#include "model/point_integrator.h"
#include "nmpc/point_prediction.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

namespace vnmpc {

Plant model_plant(const OdeModel& model, std::vector<double> params) {
  if (static_cast<int>(params.size()) != model.n_params())
    throw std::invalid_argument("expected " + std::to_string(model.n_params()) +
                                " plant parameters, got " + std::to_string(params.size()));
  Plant plant;
  plant.model = &model;
  plant.params = params;
  plant.dynamics = [&model, p = std::move(params)](const double* y, const double* u, double* dy) {
    model.rhs(y, u, p.data(), dy);
  };
  return plant;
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
  if (!(trust_width >= 0.0)) return "expected trust_width >= 0";
  if (!(recovery_band > 0.0)) return "expected recovery_band > 0";
  if (!(plant_tolerance > 0.0)) return "expected plant_tolerance > 0";
  if (!(check_slack >= 0.0)) return "expected check_slack >= 0";
  return {};
}

namespace {

bool inside(const std::vector<Interval>& box, const std::vector<double>& y, double slack = 0.0) {
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (!(box[i].lo() - slack <= y[i] && y[i] <= box[i].hi() + slack)) return false;
  }
  return true;
}

/// The plant over [t0, t1] under u: its states at `times` (inside [t0, t1], increasing) and at
/// t1, and for each the error allowance of the check.
struct PlantRun {
  std::vector<std::vector<double>> states;
  std::vector<double> slack;
};

PlantRun run_plant(const Plant& plant, ValidatedIntegrator* exact, std::vector<double>& y,
                   const std::vector<double>& u, double t0, double t1,
                   const std::vector<double>& times, double tol, double slack) {
  std::vector<double> obs{t0};
  for (double t : times) {
    if (t > obs.back() && t < t1) obs.push_back(t);
  }
  obs.push_back(t1);
  PlantRun out;
  if (exact) {
    // The validated integrator from the point state: each state is the midpoint of a thin
    // enclosure of the exact solution, within its half-width of it.
    std::vector<Interval> p, ui, y0;
    for (double v : plant.params) p.push_back(Interval(v));
    for (double v : u) ui.push_back(Interval(v));
    for (double v : y) y0.push_back(Interval(v));
    SetState st = exact->initial(y0, p, t0);
    for (std::size_t c = 1; c < obs.size(); ++c) {
      const ValidatedIntegratorSummary s = exact->advance(st, p, ui, obs[c]);
      std::vector<double> x;
      double half = 0.0;
      for (const auto& b : st.box) {
        x.push_back(b.mid());
        half = std::max(half, b.rad());
      }
      if (s.ok() && half < slack) {
        out.states.push_back(x);
        out.slack.push_back(2.0 * half + 1e-300);
        continue;
      }
      // Too wide to serve (it never is for the models here): dopri5 from here on.
      out.states.clear();
      out.slack.clear();
      exact = nullptr;
      break;
    }
    if (exact) {
      y = out.states.back();
      return out;
    }
  }
  PointIntegratorOptions o;
  o.abs_tol = o.rel_tol = tol;
  o.initial_step = 1e-5;  // max_steps 100,000 between check times: a period takes tens
  std::vector<std::vector<double>> states =
      integrate_point([&](const double* x, double* dx) { plant.dynamics(x, u.data(), dx); }, y, obs,
                      o, "the plant's simulation");
  states.erase(states.begin());  // t0
  out.states = std::move(states);
  out.slack.assign(out.states.size(), slack);
  return out;
}

/// A non-validated point estimate of the state for the baseline when the observer's box is too
/// wide to say where the plant is: the point model predicted over each period, then each
/// measured state set to its reading and the state that is its rate (found from the model's
/// graph: dy_j/dt = y_k) moved by the innovation over the period.
class PointEstimator {
 public:
  PointEstimator(const NmpcProblem& problem, const EncoderModel& enc, std::vector<double> x)
      : problem_(problem), enc_(enc), x_(std::move(x)), rate_(enc.measured.size(), -1) {
    const ExprGraph& g = problem.model->graph();
    for (std::size_t j = 0; j < enc.measured.size(); ++j) {
      const ExprNode& out = g.nodes()[g.outputs()[enc.measured[j]]];
      if (out.op == ExprOp::kState) rate_[j] = out.index;
    }
    for (const auto& p : problem.params) p_.push_back(p.mid());
    cost_ = point_cost(problem);
  }
  void update(const std::vector<double>& u, const std::vector<Interval>& readings) {
    const PointPrediction pr =
        predict_point(*problem_.model, x_, p_, {u}, problem_.period, 4, cost_);
    if (!pr.states.empty() && std::isfinite(pr.cost)) x_ = pr.states.back();
    for (std::size_t j = 0; j < enc_.measured.size(); ++j) {
      const int i = enc_.measured[j];
      const double e = readings[j].mid() - x_[i];
      x_[i] += e;
      if (rate_[j] >= 0) x_[rate_[j]] += e / problem_.period;
    }
  }
  const std::vector<double>& x() const { return x_; }

 private:
  const NmpcProblem& problem_;
  const EncoderModel& enc_;
  std::vector<double> x_;
  std::vector<int> rate_;
  std::vector<double> p_;
  PointCost cost_;
};

}  // namespace

GuaranteeCheck check_guarantees(const std::vector<ClosedLoopStep>& steps, double slack) {
  GuaranteeCheck g;
  for (const auto& rec : steps) {
    if (!rec.box_proved) continue;
    ++g.checks;
    if (!inside(rec.box, rec.y, rec.y_slack)) ++g.box_escapes;
    for (std::size_t c = 0; c < rec.samples.size(); ++c) {
      const auto& [t, y] = rec.samples[c];
      const double e = c < rec.sample_slack.size() ? rec.sample_slack[c] : slack;
      if (rec.prediction_ok) {
        ++g.checks;
        const std::vector<Interval> at = rec.predicted.at(t);
        if (at.empty() || !inside(at, y, e)) ++g.prediction_escapes;
      }
      // (The plan ends at t + Tc in its own arithmetic, which may fall an ulp before the
      // period's end time.)
      if (rec.covered && !rec.planned.steps.empty() && t <= rec.planned.steps.back().t_hi) {
        ++g.checks;
        const std::vector<Interval> at = rec.planned.at(t);
        if (at.empty() || !inside(at, y, e)) ++g.plan_escapes;
      }
    }
  }
  return g;
}

ClosedLoopResult run_closed_loop(ValidatedNmpc& controller, GuaranteedObserver& observer,
                                 const Plant& plant, const ClosedLoopOptions& options,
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
  double y_slack = 0.0;  // the error allowance of the plant's state y
  std::vector<double> readings = options.encoders.read(y);
  ObserverUpdate obs = observer.initialise(options.y0_box, options.encoders.intervals(readings));
  // Once a box is not proved (refuted, or a prediction that could not be validated), no later
  // box is: each is predicted from the one before.
  bool lost = obs.status != ObserverStatus::kOk;
  if (lost) {
    sum.model_refuted = true;
    ++sum.refuted_steps;
  }
  std::vector<double> step_seconds;
  controller.reset();
  std::vector<double> x0;
  for (const auto& b : obs.box) x0.push_back(b.mid());
  PointEstimator estimator(problem, options.encoders, x0);
  std::unique_ptr<ValidatedIntegrator> exact;
  if (plant.model) {
    if (plant.model->n_states() != n ||
        static_cast<int>(plant.params.size()) != plant.model->n_params())
      throw std::invalid_argument("expected a plant model of the controller's dimensions");
    exact = std::make_unique<ValidatedIntegrator>(*plant.model);
  } else if (!plant.dynamics) {
    throw std::invalid_argument("expected plant dynamics or a plant model");
  }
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
    rec.y_slack = y_slack;
    rec.readings = readings;
    rec.box = obs.box;
    rec.observer = obs.status;
    // A period's work: the observer's update that gave this box, then the NMPC step.
    rec.observer_seconds = obs.seconds;
    // Reference band and limits at the step's start.
    bool in_band = true;
    for (int i = 0; i < n; ++i) {
      if (banded[i] && !problem.reference[i].contains(y[i])) in_band = false;
    }
    if (in_band && in_band_since < 0.0) in_band_since = t0;
    if (!in_band) in_band_since = -1.0;
    if (!inside(problem.state_limits, y)) sum.constraints_held = false;
    const bool box_proved = !lost;
    rec.box_proved = box_proved;

    bool narrow = box_proved;
    for (int i = 0; i < n && narrow; ++i)
      narrow = obs.box[i].width() <= options.trust_width * problem.state_limits[i].width();
    std::vector<double> estimate;
    for (int i = 0; i < n; ++i) {
      const Interval& b = obs.box[i];
      estimate.push_back(narrow       ? b.mid()
                         : box_proved ? std::clamp(estimator.x()[i], b.lo(), b.hi())
                                      : estimator.x()[i]);
    }
    rec.used_point_estimate = !narrow;
    // The observer's update that gave this box used part of the period already.
    NmpcStepSummary s = controller.step(obs.box, t0, &estimate, obs.seconds);
    rec.status = s.status;
    rec.proved = s.proved && box_proved;
    rec.covered = s.covered && box_proved;
    rec.covered_until = rec.covered ? s.covered_until : t0;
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
    const PlantRun pr = run_plant(plant, exact.get(), y, rec.applied, t0, t1, times,
                                  options.plant_tolerance, options.check_slack);
    const std::vector<std::vector<double>>& traj = pr.states;
    std::vector<double> traj_t(times.begin(), times.end());
    traj_t.resize(traj.size() - 1);
    traj_t.push_back(t1);
    y_slack = pr.slack.back();
    readings = options.encoders.read(y);
    std::vector<Interval> u_box;
    for (double u : rec.applied) u_box.push_back(Interval(u));
    const std::vector<Interval> reading_box = options.encoders.intervals(readings);
    obs = observer.update(rec.box, u_box, t0, t1, reading_box);
    estimator.update(rec.applied, reading_box);
    rec.predicted = obs.tube;
    if (obs.status == ObserverStatus::kRefuted) {
      sum.model_refuted = true;
      ++sum.refuted_steps;
    }
    if (obs.status != ObserverStatus::kOk) lost = true;
    if (lost) {
      // An assumed box, not a proved one: the readings, and the point estimate within a band of
      // recovery_band of each limit's width for the other states.
      for (int i = 0; i < n; ++i) {
        const double band = 0.5 * options.recovery_band * problem.state_limits[i].width();
        obs.box[i] = Interval(estimator.x()[i] - band, estimator.x()[i] + band);
      }
      for (std::size_t j = 0; j < options.encoders.measured.size(); ++j)
        obs.box[options.encoders.measured[j]] = reading_box[j];
    }
    rec.prediction_ok = obs.status == ObserverStatus::kOk;
    for (std::size_t c = 0; c < traj.size(); ++c) {
      if (!inside(problem.state_limits, traj[c])) sum.constraints_held = false;
      rec.samples.emplace_back(traj_t[c], traj[c]);
      rec.sample_slack.push_back(pr.slack[c]);
    }
    ++sum.steps;
    if (rec.proved)
      ++sum.proved_steps;
    else
      ++sum.fallback_steps;
    if (!rec.covered)
      ++sum.uncovered_steps;
    else if (!rec.proved)
      ++sum.tail_steps;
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
  const GuaranteeCheck g = check_guarantees(result.steps, options.check_slack);
  sum.checks = g.checks;
  sum.prediction_escapes = g.prediction_escapes;
  sum.plan_escapes = g.plan_escapes;
  sum.box_escapes = g.box_escapes;
  if (!step_seconds.empty()) {
    std::vector<double> sorted = step_seconds;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t h = sorted.size() / 2;
    sum.median_step_seconds = sorted.size() % 2 ? sorted[h] : 0.5 * (sorted[h - 1] + sorted[h]);
    sum.max_step_seconds = sorted.back();
    sum.periods_overrun = static_cast<int>(
        std::count_if(sorted.begin(), sorted.end(), [&](double x) { return x > tc; }));
  }
  return result;
}

}  // namespace vnmpc
