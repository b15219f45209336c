#pragma once
// The exact hull of the IDM feasible set by linear programming, with rigorous dual certificates.
//
// On a box P whose components each keep one sign, the set of p consistent with an
// interval-linear row  [a].p + [b] in [-eps, eps]  is exactly (Oettli-Prager)
//     min_{a in [a]} a.p + lo[b] <= eps   and   max_{a in [a]} a.p + hi[b] >= -eps,
// two linear inequalities in p. All rows together are a polytope, and the hull of its part in
// P is one linear program per bound. A component that straddles zero is relaxed by the chord of
// |p_j| (an outer approximation), so the answer is then an enclosure, not the exact hull.
//
// The linear programs run in floating point (a dual simplex on the inequality form: every
// iterate is dual feasible), and only their multipliers are used: for any y+, y- >= 0,
//     c.p <= sum (y+ + y-) eps - sum lambda [b] + (c - sum lambda [a]).P,  lambda = y+ - y-,
// holds for every consistent p in P whatever the true a and b are; its right-hand side is
// evaluated in interval arithmetic. The bound is therefore sound however inaccurate the
// multipliers are (an early stop only loosens it), and a dual ray proves a box empty the same way.

#include <vector>

#include "identify/idm_data.h"
#include "identify/sivia.h"
#include "model/interval.h"
#include "model/parameter_set.h"

namespace vnmpc {

struct PolytopeHullStats {
  int lp_solved = 0;        ///< linear programs run
  int iterations = 0;       ///< dual simplex pivots, all programs
  int iteration_limit = 0;  ///< programs stopped at the pivot limit (bound still certified)
  /// Largest gap between a certified bound and the floating-point optimum's primal value,
  /// relative to the box side: how far from exact the certified hull can be.
  double max_relative_gap = 0.0;
  /// True when every component of the box kept one sign (the hull is then exact up to the gap).
  bool exact = true;
};

class PolytopeHull {
 public:
  PolytopeHull(const IdmData& data, std::vector<double> eps, int max_pivots = 2000);

  /// The optimal bases of the 2k programs (max p_0, min p_0, max p_1, ...), in box-independent
  /// constraint ids; an optimal basis stays dual feasible in any sub-box, so a child box starts
  /// its programs from its parent's bases (a few pivots instead of a cold start).
  using Bases = std::vector<std::vector<int>>;

  /// The certified hull of the consistent parameters in `box`: every consistent p of `box` lies
  /// in the result. An empty first component means the box was proved to hold none.
  /// `warm` (may be null) seeds the programs; `bases` (may be null) receives their optimal bases.
  /// Thread-safe; the 2k programs run in parallel (TBB).
  /// `bounded` (k flags, may be empty: all): only these components are bounded; the others
  /// are returned as given (they still take part as variables).
  ParamBox hull(const ParamBox& box, PolytopeHullStats* stats = nullptr,
                const Bases* warm = nullptr, Bases* bases = nullptr,
                const std::vector<bool>& bounded = {}) const;

 private:
  struct Program;
  const IdmData& data_;
  std::vector<double> eps_;
  int max_pivots_;
  std::vector<double> mid_, rad_;  // rows x k: centre and radius of each coefficient
};

/// PolytopeHull as a contractor (one pass: the hull is already a fix point).
class PolytopeContractor final : public Contractor {
 public:
  PolytopeContractor(const IdmData& data, std::vector<double> eps) : hull_(data, std::move(eps)) {}
  void contract(ParamBox& box) const override { box = hull_.hull(box); }

 private:
  PolytopeHull hull_;
};

/// The rows of `data` that can cut `box`, as constraints of a parameter set (the row's eps folded
/// into b): a row dropped here holds at every p of the box (bounded with outward rounding), so
/// within the box, and within any part of it, the kept rows describe the same set as all of them.
std::vector<LinearConstraint> cutting_constraints(const IdmData& data,
                                                  const std::vector<double>& eps,
                                                  const ParamBox& box);

/// The constraints of a parameter set as rows for PolytopeHull (one equation, eps 0).
IdmData constraint_data(const std::vector<LinearConstraint>& constraints,
                        const std::vector<std::string>& names);

}  // namespace vnmpc
