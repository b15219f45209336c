#pragma once
// Taylor coefficients of ODE solutions in affine arithmetic: every coefficient is an affine form
//     x = c + sum_s l_s e_s + [-r, r],   e_s in [-1, 1] shared by all quantities,
// over the symbols e (the integrator's parameter, input and remainder deviations, normalised).
// The linear part keeps how each coefficient depends on each symbol, so the dependency that
// makes interval Jacobians over a box wide (the same variable entering a recurrence many times)
// does not arise for it; only the nonlinear remainder (products of deviations, the curvature of
// sin/cos/reciprocal) and rounding go into r.
//
// Guarantee: for every point e of [-1, 1]^N, the exact Taylor coefficient of the solution from
// the point state, parameters and input that e designates lies in c + l.e + [-r, r]. Rounding
// is bounded a posteriori (round-to-nearest sums with gamma_n factors, as in the interval
// evaluator); no rounding-mode switches.

#include <cstdint>
#include <vector>

#include "model/expression.h"
#include "model/interval.h"

namespace vnmpc::internal {

/// A symbol that stands for the product of two others: e_at = e_s e_t (s != t). Products of
/// forms put the bilinear part x_s y_t + x_t y_s of such pairs on e_at instead of into r, so a
/// quadratic dependence (an uncertain parameter times an uncertain input, two parameters) is
/// carried, as in a second-order Taylor model, rather than bounded afresh at every operation.
/// Sound whatever the caller does with e_at later: e_s e_t lies in [-1, 1]. sin, cos and the
/// reciprocal of a form take their second-order expansion when that is tighter, with the
/// quadratic part on the same symbols. Each unordered pair may be named once.
struct SymbolPair {
  int s;
  int t;
  int at;
};

/// One affine form over `n` symbols, as a view into the evaluator's storage.
struct AffineView {
  const double* c;  ///< centre
  const double* l;  ///< n linear coefficients
  const double* r;  ///< error radius (>= 0), an upper bound
  int n;
  /// An interval enclosing the form's range.
  Interval range() const;
};

class AffineTaylorEvaluator {
 public:
  AffineTaylorEvaluator(const ExprGraph& graph, int max_order, int max_symbols);

  /// An affine input: centre, coefficients (symbols() of them), error radius.
  struct Input {
    double c = 0.0;
    std::vector<double> l;
    double r = 0.0;
  };

  /// Coefficients y^[0..order] for states, inputs and parameters given as affine forms over
  /// `symbols` symbols (each of y0/u/p has graph.states()/inputs()/params() entries).
  /// `pairs` (may be empty) names the product symbols (each index < symbols, s != t, each
  /// unordered pair once).
  /// Returns false if a reciprocal's range contains zero (no enclosure).
  bool run(const std::vector<Input>& y0, const std::vector<Input>& u, const std::vector<Input>& p,
           int symbols, int order, const std::vector<SymbolPair>& pairs = {});

  AffineView coef(int state, int k) const { return view(state_node_[state], k); }

  /// sum_{k=0}^{order} h^k y_state^[k] for the h of the interval `h` (Horner), into `out`.
  void polynomial(int state, int order, const Interval& h, Input& out) const;
  int symbols() const { return n_; }
  int max_symbols() const { return max_symbols_; }

 private:
  AffineView view(int node, int k) const {
    const std::size_t at = slot(node, k);
    return {&c_[at], &l_[at * stride_], &r_[at], n_};
  }
  std::size_t slot(int node, int k) const {
    return static_cast<std::size_t>(node) * (max_order_ + 1) + static_cast<std::size_t>(k);
  }
  void set_input(int node, const Input& in);
  void node_order(int i, int k);

  const ExprGraph& graph_;
  int max_order_;
  int max_symbols_;
  std::size_t stride_ = 1;  // linear coefficients per form in this run (symbols, at least 1)
  int n_ = 0;
  const SymbolPair* pairs_ = nullptr;
  int n_pairs_ = 0;
  std::vector<int> state_node_;
  std::vector<double> c_, l_, r_;
  std::vector<double> rad_;  // per slot: sum |l| + r, rounded up (the form's radius)
  std::vector<double> recip_c_, recip_l_, recip_r_;  // per division node: 1 / b_0 as a form
  std::vector<double> scratch_;                      // two forms (no allocation after the first)
  std::vector<std::uint64_t> pair_keys_;             // run()'s check that no pair repeats
  mutable std::vector<double> poly_scratch_;         // one form, for polynomial()
  bool ok_ = true;
};

}  // namespace vnmpc::internal
