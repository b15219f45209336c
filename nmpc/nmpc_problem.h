#pragma once
// The validated NMPC problem (paper §3.2, SPEC §6), in the acados spirit: dimensions and model,
// cost, state and input constraints, reference set, horizon and period. Immutable once built;
// validate() says what is wrong. Nothing here names a particular model: the pendulum's limits
// live with the pendulum (model/furuta_pendulum.h).

#include <string>
#include <vector>

#include "model/interval.h"
#include "model/ode_model.h"

namespace vnmpc {

struct NmpcProblem {
  /// The model (not owned; must outlive every solver built on the problem).
  const OdeModel* model = nullptr;
  /// The parameter box the controller must be safe for (k components; a point is a point model).
  std::vector<Interval> params;
  /// State constraints X (n components, state units): every plant consistent with the model must
  /// stay inside for every t of the horizon.
  std::vector<Interval> state_limits;
  /// Input constraints U (m components, input units): the admissible inputs.
  std::vector<Interval> input_limits;
  /// Reference set y_r (n components): the cost measures ([y] - y_r); a point for a component
  /// means a set-point, an interval a target band (paper: y3 in [pi - 0.1, pi + 0.1]).
  std::vector<Interval> reference;
  /// Diagonal of Q (n, >= 0) and of R (m, >= 0) in the cost of paper eq. (14).
  std::vector<double> state_weights;
  std::vector<double> input_weights;
  /// Terminal weight P_f (n x n, row-major, symmetric positive semi-definite; empty: none): the
  /// cost gains (y(t + Np Tc) - y_r)^T P_f (y(t + Np Tc) - y_r), evaluated on the horizon's end
  /// box. lqr_terminal_weights() gives the cost-to-go of the linearised problem.
  std::vector<double> terminal_weights;
  /// Np: control steps in the horizon.
  int horizon = 10;
  /// Tc: the control period (s); the input is constant on each period.
  double period = 0.016;
  /// Input intervals are bisected while wider than this (input units; the paper's tol).
  double tolerance = 0.25;

  int n_states() const { return model ? model->n_states() : 0; }
  int n_inputs() const { return model ? model->n_inputs() : 0; }
  /// Empty if usable, else what is wrong ("expected X, got Y").
  std::string validate() const;
};

/// A problem with the paper's scalar settings (Np = 10, Tc = 16 ms, tol = 0.25, Q = 1000 I,
/// R = I) for `model`, with the given parameter box, limits and reference.
/// The infinite-horizon cost-to-go of the problem linearised at the reference's midpoint with
/// input `u_eq` (m; the equilibrium input, usually 0), discretised with the period (zero-order
/// hold): the solution P of the discrete algebraic Riccati equation with Q and R = diag of the
/// weights, times Tc (the stage cost's scale). Throws std::invalid_argument when the linearised
/// system is not stabilisable (the iteration does not converge).
std::vector<double> lqr_terminal_weights(const NmpcProblem& problem,
                                         const std::vector<double>& u_eq);

NmpcProblem make_nmpc_problem(const OdeModel& model, std::vector<Interval> params,
                              std::vector<Interval> state_limits,
                              std::vector<Interval> input_limits, std::vector<Interval> reference);

}  // namespace vnmpc
