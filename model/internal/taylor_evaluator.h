#pragma once
// Taylor coefficients of ODE solutions by automatic differentiation on an expression graph.
//
// For y' = f(y, u, p) with y(0) in a box, u and p constant boxes, run() encloses the
// normalised Taylor coefficients y^[k] = y^(k)(0) / k! for k = 0..order, for every point of the
// boxes. With gradients, it also encloses dy^[k]/dz for the seeded variables z (initial states,
// parameters, inputs): the Taylor coefficients of the variational equation.
//
// Memory is allocated once, in the constructor; run() does not allocate.

#include <cstdint>
#include <vector>

#include "model/expression.h"
#include "model/interval.h"

namespace vnmpc::internal {

class TaylorEvaluator {
 public:
  /// `max_order` bounds the order of run(); `max_grad` the number of gradient directions.
  TaylorEvaluator(const ExprGraph& graph, int max_order, int max_grad);

  /// Which gradient direction each variable seeds (-1: not differentiated).
  struct Seeds {
    std::vector<int> state, input, param;
  };

  /// Computes y^[0..order] and, if grad_dims > 0, the gradients along `seeds` of
  /// y^[0..grad_order] (grad_order < 0: up to `order`).
  void run(const Interval* y0, const Interval* u, const Interval* p, int order, int grad_dims = 0,
           const Seeds* seeds = nullptr, int grad_order = -1);

  /// y_i^[k] from the last run.
  const Interval& coef(int state, int k) const { return val_[at(state_node_[state], k)]; }
  /// d y_i^[k] / d z_d for d < grad_dims, from the last run.
  const Interval* grad(int state, int k) const {
    return &grad_[static_cast<std::size_t>(at(state_node_[state], k)) * max_grad_];
  }

  int max_order() const { return max_order_; }

  /// Gradient sizes up to this use the fast accumulated sums; larger ones are exact term by term.
  static constexpr int kMaxGradAccumulators = 32;
  /// Gradient sizes up to this skip the directions a node cannot depend on (bit masks).
  static constexpr int kMaxMaskedGrad = 64;

 private:
  int at(int node, int k) const { return node * (max_order_ + 1) + k; }
  void node_order(int i, int k);
  void node_grad(int i, int k);
  void compute_masks(const Seeds& seeds);

  const ExprGraph& graph_;
  int max_order_;
  int max_grad_;
  int grad_dims_ = 0;
  std::vector<int> state_node_;
  std::vector<Interval> val_;   // node x order
  std::vector<Interval> grad_;  // node x order x max_grad
  // Per node, the gradient directions it may depend on at some order (bit d: direction d);
  // the other directions' gradients are exactly zero, so their product terms are skipped.
  std::vector<std::uint64_t> mask_;
};

}  // namespace vnmpc::internal
