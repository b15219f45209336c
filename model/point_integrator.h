#pragma once
// A fast non-validated point integrator (Boost.Odeint, Dormand-Prince 5(4) with dense output) for
// data generation and reference trajectories. No guarantee: its error is controlled to the
// tolerances, not bounded.

#include <functional>
#include <string>
#include <vector>

#include "model/ode_model.h"

namespace vnmpc {

struct PointIntegratorOptions {
  double abs_tol = 1e-12;
  double rel_tol = 1e-12;
  double initial_step = 1e-4;
  /// At most this many steps between two consecutive output times (or input switches): a
  /// solution that needs more (dynamics far faster than the time grid, or growing without bound)
  /// ends the simulation with an error instead of running for hours.
  int max_steps = 100000;
};

/// Piecewise-constant input: value[j] holds on [j*dt, (j+1)*dt); the last value holds after.
struct PiecewiseConstantInput {
  double dt = 0.0;
  std::vector<std::vector<double>> values;
  const std::vector<double>& at(double t) const;
};

/// dy/dt = rhs(y, dy) (no time dependence) from `y` at times[0]: the states at every one of
/// `times` (increasing, at least two; the first is `y` itself) by Dormand-Prince with dense
/// output at options' tolerances and first step; `y` becomes the state at times.back(). Throws
/// std::runtime_error, beginning with `subject` ("the plant's simulation"), when a stretch
/// between two times takes more than options.max_steps steps or the state stops being finite.
std::vector<std::vector<double>> integrate_point(
    const std::function<void(const double* y, double* dy)>& rhs, std::vector<double>& y,
    const std::vector<double>& times, const PointIntegratorOptions& options,
    const std::string& subject);

/// States at each of `times` (increasing, >= 0), starting from y0 at t = 0. Integration restarts
/// at every input switch so the discontinuities are not stepped over. Throws std::runtime_error
/// (naming the time) when a stretch takes more than options.max_steps steps or the state stops
/// being finite.
std::vector<std::vector<double>> simulate_point(const OdeModel& model, std::vector<double> y0,
                                                const std::vector<double>& params,
                                                const PiecewiseConstantInput& input,
                                                const std::vector<double>& times,
                                                const PointIntegratorOptions& options = {});

}  // namespace vnmpc
