#pragma once
// LSMI: the classical least-squares fit of the same inverse dynamic model (Ceres), at the centres
// of the measurement boxes. A point estimate with standard deviations, no guarantee.

#include <string>
#include <vector>

#include "identify/idm_data.h"

namespace vnmpc {

struct LsmiOptions {
  /// Parameter scales (the unknowns are p / scale); empty: the paper's box midpoints.
  std::vector<double> scale;
  int max_iterations = 50;
};

struct LsmiResult {
  std::vector<double> p;
  std::vector<double> std;  ///< standard deviations (sigma^2 (J^T J)^-1, sigma^2 = RSS / (N - k))
  double rms_residual = 0.0;
  int residuals = 0;  ///< the IDM rows fitted (the integrated rows are not)
  /// The numerical rank of the residuals' Jacobian at p, of `parameters` (column-pivoted QR of the
  /// scaled unknowns, pivots below 1e-10 of the largest dropped). Below that the data do not
  /// determine p: it stays where the fit began along what they do not see, and std is NaN.
  int rank = 0;
  int parameters = 7;  ///< the unknowns fitted: 7, or 8 with the arm's spring
  bool converged = false;
  std::string report;  ///< Ceres' brief report
};

/// Fits the Furuta pendulum's IDM (FurutaPendulumDynamics::inverse_dynamics on ceres::Jet; with
/// the arm's spring if `data` is for that model, has_arm_spring).
LsmiResult lsmi_pendulum(const IdmData& data, const LsmiOptions& options = {});

}  // namespace vnmpc
