#pragma once
// A tight enclosure of the reachable set of a wide uncertain problem by branch and bound over its
// uncertainty box (the initial state, the parameters, each control segment's input).
//
// One validated integration of the whole box overestimates it by the affine forms' nonlinear
// errors, which grow with the square of the box; a box wide enough can fail outright. Here the
// box is cut into pieces, each integrated on its own; the hull of the pieces' enclosures is the
// enclosure (every solution comes from some piece). Pieces are cut where it pays:
//   1. a piece that fails is bisected until its halves complete, along the dimension in which
//      the state is most curved where it failed (the second difference of point simulations at
//      the children's centres about the piece's centre: the nonlinear error that made it fail
//      falls with the square of the cut dimension's share; B4/r in 40 s reaches 0.139 s this
//      way against 0.102 s cutting where the state moves most), or where the state moves most
//      when it is nearly linear in every dimension there;
//   2. then the piece that sets the worst bound of the hull (the one furthest beyond the sampled
//      hull, see below) is bisected, until every bound is within `tolerance` or a budget is spent,
//      by the same rule applied to that bound's component (the point simulations at the halves'
//      centres are cached per piece). All point simulations are samples of the
// reachable set, so their hull is an inner estimate: the true hull lies between the two.
//
// Guarantee: if summary.ok(), every solution of the problem is in `hull.end` at t_end and in
// hull.at_report[j] at report time j. The sampled hull is not guaranteed (it is what the
// enclosure is measured against).

#include <vector>

#include "model/benchmark_problems.h"
#include "model/point_integrator.h"

namespace vnmpc {

struct RefineOptions {
  /// Stop when every bound of the hull (each component, each side, at t_end and the report
  /// times) is within this share of the sampled width of the sampled hull's bound.
  double tolerance = 0.05;
  /// At most this many validated integrations in all (failed ones included).
  int max_integrations = 2000;
  /// Give up (with the hull so far, if every piece completed) after this many seconds.
  double max_seconds = 30.0;
  /// Point simulations at random vertices of the box (bang-bang inputs, extreme parameters) to
  /// start the sampled hull; seeded, so a run is repeatable.
  int vertex_samples = 64;
  unsigned seed = 1;
  /// The point simulations (their error is controlled, not bounded: they only steer the cuts
  /// and make the inner estimate).
  PointIntegratorOptions point{1e-10, 1e-10, 1e-5};
};

struct RefinedRun {
  /// The hull of the pieces. summary.ok() iff every piece completed; otherwise t_reached is the
  /// earliest time a piece reached and `end` is not an enclosure.
  BenchmarkRun hull;
  /// Hull of the point simulations at t_end and at each report time (an inner estimate).
  std::vector<Interval> sampled_end;
  std::vector<std::vector<Interval>> sampled_at_report;
  int pieces = 0;             ///< pieces in the final partition
  int integrations = 0;       ///< validated integrations in all
  int point_simulations = 0;  ///< point simulations in all
  /// max over the hull's bounds of (hull bound - sampled bound) / sampled width (0 is tight).
  double worst_excess = 0.0;
  /// Every bound within the tolerance.
  bool converged = false;
  /// When every piece had first completed (seconds since the start, integrations so far), the
  /// rest of the budget going to tightening; -1 if that never happened.
  double completed_seconds = -1.0;
  int completed_integrations = -1;
};

/// Refines `problem` with `integrator` (built once; its workspace serves every piece).
RefinedRun refine_hull(const BenchmarkProblem& problem, ValidatedIntegrator& integrator,
                       const RefineOptions& options = {});

}  // namespace vnmpc
