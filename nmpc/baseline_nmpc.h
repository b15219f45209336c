#pragma once
// The classical (non-validated) NMPC on the point model: the same horizon, cost and limits as
// the validated controller, solved by NLopt (SLSQP on a penalised cost, forward-difference
// gradients, several starts). The baseline to compare against, and the validated controller's
// documented fallback when it finds no proof. Nothing it returns is proved.

#include <string>
#include <vector>

#include "nmpc/nmpc_problem.h"
#include "nmpc/point_prediction.h"

namespace vnmpc {

struct BaselineOptions {
  /// RK4 steps per control period in the prediction.
  int substeps = 2;
  /// Evaluations of the cost per start (each gradient costs horizon + 1 of them).
  int max_evaluations = 400;
  /// Weight of the squared state-limit violation added to the cost.
  double penalty = 1e6;
  /// The optimiser keeps this share of each state limit's half-width as a margin (a back-off:
  /// the validated controller proves tubes around its sequence, which are wider than a point).
  double limit_margin = 0.15;
  /// Starts besides the warm one: constant sequences at each input limit, and sequences that
  /// switch from one limit to the other after every `switch_stride` steps.
  int switch_stride = 1;
  /// The best this many starts (by their cost before optimisation) are optimised.
  int polished_starts = 3;
  std::string validate() const;
};

struct BaselineResult {
  std::vector<std::vector<double>> inputs;  ///< horizon x m
  PointPrediction prediction;
  int evaluations = 0;
  double seconds = 0.0;
};

class BaselineNmpc {
 public:
  /// Throws std::invalid_argument if problem.validate() or options.validate() is not empty.
  /// The point model is the midpoint of problem.params.
  BaselineNmpc(const NmpcProblem& problem, BaselineOptions options = {});

  /// The optimised sequence from the state y (a point); `warm` (may be empty) seeds one start.
  BaselineResult solve(const std::vector<double>& y,
                       const std::vector<std::vector<double>>& warm = {}) const;

  const PointCost& cost() const { return cost_; }
  const std::vector<double>& point_params() const { return p_; }

 private:
  NmpcProblem problem_;
  BaselineOptions options_;
  PointCost cost_;
  std::vector<double> p_;
};

/// The point cost terms of a problem (weights, reference midpoint, limits).
PointCost point_cost(const NmpcProblem& problem);

}  // namespace vnmpc
