#include "model/point_integrator.h"

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace vnmpc {

const std::vector<double>& PiecewiseConstantInput::at(double t) const {
  if (values.empty()) throw std::invalid_argument("expected at least one input value");
  if (dt <= 0.0) return values.front();
  const auto j = static_cast<std::size_t>(std::max(0.0, std::floor(t / dt)));
  return values[std::min(j, values.size() - 1)];
}

std::vector<std::vector<double>> integrate_point(
    const std::function<void(const double* y, double* dy)>& rhs, std::vector<double>& y,
    const std::vector<double>& times, const PointIntegratorOptions& options,
    const std::string& subject) {
  namespace odeint = boost::numeric::odeint;
  using State = std::vector<double>;
  auto system = [&](const State& x, State& dx, double) {
    dx.resize(x.size());
    rhs(x.data(), dx.data());
  };
  auto stepper = odeint::make_dense_output(options.abs_tol, options.rel_tol,
                                           odeint::runge_kutta_dopri5<State>());
  std::vector<State> states;
  try {
    odeint::integrate_times(
        stepper, system, y, times.begin(), times.end(), options.initial_step,
        [&](const State& x, double) { states.push_back(x); },
        odeint::max_step_checker(options.max_steps));
  } catch (const odeint::odeint_error&) {
    throw std::runtime_error(
        subject + " took more than " + std::to_string(options.max_steps) + " steps between t = " +
        std::to_string(times.front()) + " s and t = " + std::to_string(times.back()) +
        " s: the model's dynamics at these parameters are far faster than the time grid, or "
        "grow without bound");
  }
  if (states.size() != times.size())
    throw std::runtime_error(subject + ": the integrator skipped an observation time");
  for (const State& x : states) {
    for (double v : x) {
      if (!std::isfinite(v))
        throw std::runtime_error(subject + ": the state is no longer finite by t = " +
                                 std::to_string(times.back()) + " s");
    }
  }
  y = states.back();
  return states;
}

std::vector<std::vector<double>> simulate_point(const OdeModel& model, std::vector<double> y,
                                                const std::vector<double>& params,
                                                const PiecewiseConstantInput& input,
                                                const std::vector<double>& times,
                                                const PointIntegratorOptions& options) {
  if (static_cast<int>(y.size()) != model.n_states() ||
      static_cast<int>(params.size()) != model.n_params()) {
    throw std::invalid_argument("simulate_point: expected " + std::to_string(model.n_states()) +
                                " states and " + std::to_string(model.n_params()) + " parameters");
  }
  std::vector<std::vector<double>> out;
  out.reserve(times.size());
  double t = 0.0;
  std::size_t next = 0;
  while (next < times.size()) {
    // A time within a few ulps of where the integration stands (0, or a time one rounding past
    // an input switch) is that state: odeint takes no step over so short an interval and calls
    // no observer for it.
    const double tiny = 64.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t));
    if (times[next] <= t + tiny) {
      out.push_back(y);
      ++next;
      continue;
    }
    const double segment_end =
        input.dt > 0.0 ? (std::floor(t / input.dt + 0.5) + 1.0) * input.dt : times.back();
    const std::vector<double> u = input.at(t + 0.5 * (input.dt > 0 ? input.dt : 1.0) * 1e-9);
    std::vector<double> obs_times{t};
    std::size_t last = next;
    while (last < times.size() && times[last] <= segment_end) obs_times.push_back(times[last++]);
    const double stop = std::min(segment_end, times.back());
    if (obs_times.back() + tiny < stop) obs_times.push_back(stop);
    const auto states = integrate_point(
        [&](const double* x, double* dx) { model.rhs(x, u.data(), params.data(), dx); }, y,
        obs_times, options, "the point simulation");
    for (std::size_t i = next; i < last; ++i) out.push_back(states[1 + (i - next)]);
    t = stop;
    next = last;
  }
  return out;
}

}  // namespace vnmpc
