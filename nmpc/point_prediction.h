#pragma once
// Point predictions of a model under a piecewise-constant input (fixed-step RK4, double): what
// the baseline NMPC optimises and what orders the validated search's branches. Non-validated:
// nothing proved rests on them.

#include <vector>

#include "model/ode_model.h"

namespace vnmpc {

struct PointPrediction {
  /// The state at the end of each control step (steps x n).
  std::vector<std::vector<double>> states;
  /// The point version of the cost of paper eq. (14): Tc sum_k (y_k - r)^T Q (y_k - r) +
  /// u_k^T R u_k, with y_k the state at the end of step k and r the reference's midpoint, plus
  /// the terminal cost (y_N - r)^T P_f (y_N - r) when P_f is given.
  double cost = 0.0;
  /// Squared violation of the state limits at the step ends (0 if every step end is inside).
  double violation = 0.0;
};

struct PointCost {
  std::vector<double> state_weights, input_weights;
  std::vector<double> reference;           ///< n
  std::vector<double> state_lo, state_hi;  ///< n: the limits
  std::vector<double> terminal;            ///< n x n, or empty
};

/// Predicts `inputs` (steps x m) from y0 with parameters p over steps of `period` seconds, each
/// integrated with `substeps` RK4 steps.
PointPrediction predict_point(const OdeModel& model, const std::vector<double>& y0,
                              const std::vector<double>& p,
                              const std::vector<std::vector<double>>& inputs, double period,
                              int substeps, const PointCost& cost);

}  // namespace vnmpc
