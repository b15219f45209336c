#pragma once
// Bounded-error set inversion (SIVIA, paper appendix A.2) of the IDM constraints.
//
// Result: a paving of the prior box into inside boxes (every parameter vector of the box is
// consistent with every sample, for the centre of each sample's measurement box), boundary boxes
// (undetermined at the precision) and, implicitly, outside parts (proved inconsistent: removed by
// the contractor or rejected). The union of inside and boundary boxes encloses every parameter
// vector consistent with the data and the error bounds.

#include <functional>
#include <string>
#include <vector>

#include "identify/idm_data.h"
#include "model/interval.h"

namespace vnmpc {

using ParamBox = std::vector<Interval>;

/// One interface for contractors (IBEX style): shrink the box in place, never losing a
/// consistent point; an empty component means the whole box is inconsistent.
class Contractor {
 public:
  virtual ~Contractor() = default;
  virtual void contract(ParamBox& box) const = 0;
};

/// Forward-backward projection of every IDM row  sum_j A_j p_j + B in [-eps, eps]  onto each
/// parameter (exact for one interval-linear constraint), swept over all rows to a fix point.
class IdmContractor final : public Contractor {
 public:
  IdmContractor(const IdmData& data, std::vector<double> eps, int max_sweeps = 8);
  void contract(ParamBox& box) const override;

 private:
  const IdmData& data_;
  std::vector<double> eps_;  // per equation
  int max_sweeps_;
};

/// All rows combined: any real combination sum_r lambda_r (A_r p + B_r) lies in
/// sum_r lambda_r [-eps, eps], so with Lambda = (A^T A)^-1 A^T (least-squares pseudo-inverse of
/// the centre coefficients) the rows become a 7x7 interval system C p in D, C = Lambda [A] ~ I,
/// contracted by interval Gauss-Seidel. Much stronger than row-by-row projection when the rows
/// are many and individually weak.
class PreconditionedIdmContractor final : public Contractor {
 public:
  PreconditionedIdmContractor(const IdmData& data, const std::vector<double>& eps,
                              int iterations = 4);
  void contract(ParamBox& box) const override;

 private:
  std::vector<Interval> c_;  // k x k
  std::vector<Interval> d_;  // k
  std::size_t k_ = 0;
  int iterations_;
};

enum class SiviaStatus { kComplete, kBoxLimit, kTimeLimit, kInconsistent };
std::string to_string(SiviaStatus status);

struct SiviaOptions {
  /// A box whose every side is below precision * (prior side) is not bisected further.
  double precision = 0.05;
  int max_boxes = 200000;
  double max_seconds = 60.0;
  /// Model-error allowance per equation (N·m), added to the interval regressors.
  std::vector<double> eps{0.0, 0.0};
  /// Contract every box to the certified hull of its polytope (identify/polytope_hull.h) before
  /// the row contractors: the exact hull in one pass, 2k linear programs per box.
  bool polytope_hull = true;
  std::string validate() const;
};

struct SiviaSummary {
  SiviaStatus status = SiviaStatus::kComplete;
  int boxes_processed = 0;
  int inside = 0, boundary = 0, outside = 0;
  int lp_solved = 0, lp_pivots = 0, lp_pivot_limit = 0;
  double seconds = 0.0;
  std::string message;
};

struct Paving {
  std::vector<ParamBox> inside;
  std::vector<ParamBox> boundary;
  /// Hull of inside and boundary boxes (empty vector if none).
  ParamBox hull() const;
};

/// Runs SIVIA from `prior` on the rows of `data` (parallel over boxes with TBB).
/// `progress` (may be empty) is called now and then with the number of boxes processed.
Paving sivia(const IdmData& data, const ParamBox& prior, const SiviaOptions& options,
             SiviaSummary& summary, const std::function<void(int)>& progress = {});

/// The rows most violated at `p` (distance of the interval residual from [-eps, eps]), worst
/// first: for the "inconsistent" answer.
std::vector<std::pair<double, const IdmRow*>> most_violated(const IdmData& data,
                                                            const std::vector<double>& p,
                                                            const std::vector<double>& eps,
                                                            std::size_t count);

}  // namespace vnmpc
