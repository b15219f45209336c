#pragma once
// A fast non-validated point integrator (Boost.Odeint, Dormand-Prince 5(4) with dense output) for
// data generation and reference trajectories. No guarantee: its error is controlled to the
// tolerances, not bounded.

#include <functional>
#include <vector>

#include "model/ode_model.h"

namespace vnmpc {

struct PointIntegratorOptions {
  double abs_tol = 1e-12;
  double rel_tol = 1e-12;
  double initial_step = 1e-4;
};

/// Piecewise-constant input: value[j] holds on [j*dt, (j+1)*dt); the last value holds after.
struct PiecewiseConstantInput {
  double dt = 0.0;
  std::vector<std::vector<double>> values;
  const std::vector<double>& at(double t) const;
};

/// States at each of `times` (increasing, >= 0), starting from y0 at t = 0. Integration restarts
/// at every input switch so the discontinuities are not stepped over.
std::vector<std::vector<double>> simulate_point(const OdeModel& model, std::vector<double> y0,
                                                const std::vector<double>& params,
                                                const PiecewiseConstantInput& input,
                                                const std::vector<double>& times,
                                                const PointIntegratorOptions& options = {});

}  // namespace vnmpc
