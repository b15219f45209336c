#include "identify/polytope_hull.h"

#include <tbb/parallel_for.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace vnmpc {

namespace {

constexpr double kFeasibilityTol = 1e-11;  // scaled rows have unit normals, s in [0, 1]^k
constexpr double kPivotTol = 1e-9;

// The rows linearised on one box, in the scaled variables s = (p - lo) / width in [0, 1]^k;
// every inequality g.s <= h has |g| = 1. Inequality 2r is the upper side of IDM row r,
// 2r + 1 the lower side; rows whose coefficients vanish on the box are left out (dropping an
// inequality only loosens the bound).
struct Linearized {
  std::size_t k = 0;
  std::vector<double> g;      // count x k, row-major: the normals, for the basis matrices
  std::vector<double> gt;     // k x count: component j of every normal, contiguous
  std::vector<double> h;      // count
  std::vector<double> norm;   // the factor each inequality was divided by
  std::vector<int> source;    // 2 * row + side
  std::vector<int> index_of;  // 2 * rows: the inequality of each source, or -1 if left out
  std::size_t count() const { return h.size(); }
};

Linearized linearize(const IdmData& data, const std::vector<double>& eps, const ParamBox& box,
                     const std::vector<double>& mid, const std::vector<double>& radius) {
  Linearized lin;
  const std::size_t k = box.size();
  lin.k = k;
  // |p_j| <= alpha_j p_j + beta_j on the box (exact when the component keeps one sign).
  std::vector<double> alpha(k), beta(k), lo(k), width(k);
  for (std::size_t j = 0; j < k; ++j) {
    const double l = box[j].lo(), u = box[j].hi();
    lo[j] = l;
    width[j] = u - l;
    if (l >= 0.0) {
      alpha[j] = 1.0, beta[j] = 0.0;
    } else if (u <= 0.0) {
      alpha[j] = -1.0, beta[j] = 0.0;
    } else {
      alpha[j] = (u + l) / (u - l), beta[j] = -2.0 * u * l / (u - l);
    }
  }
  lin.g.reserve(2 * data.rows.size() * k);
  lin.index_of.assign(2 * data.rows.size(), -1);
  std::vector<double> up(k), down(k);
  for (std::size_t r = 0; r < data.rows.size(); ++r) {
    const IdmRow& row = data.rows[r];
    const double e = eps[row.equation];
    // upper:  sum (c - rad alpha) p <= e - lo(b) + sum rad beta
    // lower: -sum (c + rad alpha) p <= e + hi(b) + sum rad beta
    double h_up = e - row.b.lo(), h_down = e + row.b.hi();
    for (std::size_t j = 0; j < k; ++j) {
      const double c = mid[r * k + j], rad = radius[r * k + j];
      up[j] = c - rad * alpha[j];
      down[j] = -(c + rad * alpha[j]);
      h_up += rad * beta[j];
      h_down += rad * beta[j];
    }
    for (int side = 0; side < 2; ++side) {
      const std::vector<double>& coef = side == 0 ? up : down;
      double h = side == 0 ? h_up : h_down;
      double n2 = 0.0;
      for (std::size_t j = 0; j < k; ++j) {
        h -= coef[j] * lo[j];
        n2 += (coef[j] * width[j]) * (coef[j] * width[j]);
      }
      const double n = std::sqrt(n2);
      if (!(n > 1e-300) || !std::isfinite(h)) continue;
      for (std::size_t j = 0; j < k; ++j) lin.g.push_back(coef[j] * width[j] / n);
      lin.h.push_back(h / n);
      lin.norm.push_back(n);
      lin.index_of[2 * r + static_cast<std::size_t>(side)] = static_cast<int>(lin.source.size());
      lin.source.push_back(static_cast<int>(2 * r) + side);
    }
  }
  const std::size_t m = lin.count();
  lin.gt.resize(k * m);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < k; ++j) lin.gt[j * m + i] = lin.g[i * k + j];
  }
  return lin;
}

enum class LpStatus { kOptimal, kInfeasible, kPivotLimit };

struct LpOutcome {
  LpStatus status = LpStatus::kPivotLimit;
  std::vector<int> basis;  // k constraint indices: < count rows, then s_j <= 1, then -s_j <= 0
  std::vector<double> y;   // dual multipliers of the basis (>= 0), or the dual ray
  Eigen::VectorXd s;       // the last vertex
  int pivots = 0;
};

// Dual simplex on  max c.s  s.t.  G s <= h,  0 <= s <= 1.  Starts from `start` when it is a
// dual feasible basis, else from the box corner that maximises c (dual feasible for any c), and
// keeps y >= 0 throughout; enters the most violated inequality, leaves by the ratio test. No
// violated inequality: optimal. No admissible leaving index: the primal is infeasible and
// (y, entering) is a dual ray.
LpOutcome dual_simplex(const Linearized& lin, const Eigen::VectorXd& c, int max_pivots,
                       const std::vector<int>* start) {
  const std::size_t k = lin.k;
  const std::size_t m = lin.count();
  LpOutcome out;
  out.basis.resize(k);
  out.y.resize(k);
  auto corner = [&] {
    for (std::size_t j = 0; j < k; ++j) {
      out.basis[j] = static_cast<int>(c[j] >= 0.0 ? m + j : m + k + j);
      out.y[j] = std::fabs(c[j]);
    }
  };
  auto normal_into = [&](int i, double* row, double& rhs) {
    const std::size_t idx = static_cast<std::size_t>(i);
    if (idx < m) {
      std::copy_n(&lin.g[idx * k], k, row);
      rhs = lin.h[idx];
    } else {
      std::fill_n(row, k, 0.0);
      const bool upper = idx < m + k;
      row[upper ? idx - m : idx - m - k] = upper ? 1.0 : -1.0;
      rhs = upper ? 1.0 : 0.0;
    }
  };
  Eigen::MatrixXd rows(k, k);  // the basis normals, one per row
  Eigen::VectorXd hb(k), gr(k), normal(k);
  std::vector<double> violation(m);
  bool warm = start != nullptr && start->size() == k;
  if (warm) {
    // c = rows^T y with y >= 0 (up to rounding), else a cold start.
    for (std::size_t j = 0; j < k; ++j) {
      out.basis[j] = (*start)[j];
      normal_into(out.basis[j], normal.data(), hb[j]);
      rows.row(static_cast<Eigen::Index>(j)) = normal.transpose();
    }
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(rows.transpose());
    if (lu.isInvertible()) {
      const Eigen::VectorXd y = lu.solve(c);
      const double ymax = y.cwiseAbs().maxCoeff();
      for (std::size_t j = 0; j < k && warm; ++j) {
        if (!(y[j] >= -1e-9 * std::max(1.0, ymax))) warm = false;
        out.y[j] = std::max(y[j], 0.0);
      }
    } else {
      warm = false;
    }
  }
  if (!warm) corner();
  for (int pivot = 0;; ++pivot) {
    for (std::size_t j = 0; j < k; ++j) {
      normal_into(out.basis[j], normal.data(), hb[j]);
      rows.row(static_cast<Eigen::Index>(j)) = normal.transpose();
    }
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(rows);
    out.s = lu.solve(hb);
    // Most violated inequality (component by component: the loops vectorise).
    for (std::size_t i = 0; i < m; ++i) violation[i] = -lin.h[i];
    for (std::size_t j = 0; j < k; ++j) {
      const double sj = out.s[j];
      const double* gj = lin.gt.data() + j * m;  // no rows (m = 0): gt is empty
      for (std::size_t i = 0; i < m; ++i) violation[i] += gj[i] * sj;
    }
    double worst = kFeasibilityTol;
    int enter = -1;
    for (std::size_t i = 0; i < m; ++i) {
      if (violation[i] > worst) worst = violation[i], enter = static_cast<int>(i);
    }
    for (std::size_t j = 0; j < k; ++j) {
      if (out.s[j] - 1.0 > worst) worst = out.s[j] - 1.0, enter = static_cast<int>(m + j);
      if (-out.s[j] > worst) worst = -out.s[j], enter = static_cast<int>(m + k + j);
    }
    out.pivots = pivot;
    if (enter < 0) {
      out.status = LpStatus::kOptimal;
      return out;
    }
    if (pivot >= max_pivots) {
      out.status = LpStatus::kPivotLimit;
      return out;
    }
    double rhs = 0.0;
    normal_into(enter, gr.data(), rhs);
    // g_enter = rows^T w.
    const Eigen::VectorXd w = rows.transpose().partialPivLu().solve(gr);
    const double wmax = w.cwiseAbs().maxCoeff();
    int leave = -1;
    double ratio = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < k; ++j) {
      if (w[j] > kPivotTol * std::max(1.0, wmax)) {
        const double t = std::max(out.y[j], 0.0) / w[j];
        if (t < ratio) ratio = t, leave = static_cast<int>(j);
      }
    }
    if (leave < 0) {
      // Dual ray: (-w on the basis, 1 on the entering inequality), all >= 0 up to rounding.
      for (std::size_t j = 0; j < k; ++j) out.y[j] = std::max(-w[j], 0.0);
      out.basis.push_back(enter);
      out.y.push_back(1.0);
      out.status = LpStatus::kInfeasible;
      return out;
    }
    for (std::size_t j = 0; j < k; ++j) out.y[j] = std::max(out.y[j] - ratio * w[j], 0.0);
    out.y[static_cast<std::size_t>(leave)] = ratio;
    out.basis[static_cast<std::size_t>(leave)] = enter;
  }
}

// sup over the consistent p of `box` of c.p, from multipliers mu >= 0 on IDM sides (p units):
//     sum mu eps - sum lambda [b] + (c - sum lambda [a]).box,   lambda = +mu (upper), -mu (lower).
double certified_bound(const IdmData& data, const std::vector<double>& eps, const ParamBox& box,
                       const std::vector<double>& c,
                       const std::vector<std::pair<int, double>>& mu) {
  const std::size_t k = box.size();
  std::vector<Interval> gcoef(k);
  for (std::size_t j = 0; j < k; ++j) gcoef[j] = Interval(c[j]);
  Interval total(0.0);
  for (const auto& [source, m] : mu) {
    if (!(m > 0.0) || !std::isfinite(m)) continue;
    const IdmRow& row = data.rows[static_cast<std::size_t>(source / 2)];
    const Interval lambda(source % 2 == 0 ? m : -m);
    total += Interval(m) * Interval(eps[row.equation]) - lambda * row.b;
    for (std::size_t j = 0; j < k; ++j) gcoef[j] -= lambda * row.a[j];
  }
  for (std::size_t j = 0; j < k; ++j) total += gcoef[j] * box[j];
  return total.hi();
}

}  // namespace

PolytopeHull::PolytopeHull(const IdmData& data, std::vector<double> eps, int max_pivots)
    : data_(data), eps_(std::move(eps)), max_pivots_(max_pivots) {
  for (const IdmRow& row : data.rows) {
    for (const Interval& a : row.a) {
      mid_.push_back(a.mid());
      rad_.push_back(a.rad());
    }
  }
}

ParamBox PolytopeHull::hull(const ParamBox& box, PolytopeHullStats* stats, const Bases* warm,
                            Bases* bases, const std::vector<bool>& bounded) const {
  const std::size_t k = box.size();
  ParamBox out = box;
  if (k == 0 || data_.rows.empty()) return out;
  for (const auto& x : box) {
    if (x.is_empty()) return out;
    if (!x.is_bounded()) return out;  // no scaling for an unbounded side: left to other contractors
  }
  const Linearized lin = linearize(data_, eps_, box, mid_, rad_);
  struct One {
    double bound = std::numeric_limits<double>::infinity();
    double primal = -std::numeric_limits<double>::infinity();
    bool empty = false;
    LpStatus status = LpStatus::kPivotLimit;
    int pivots = 0;
    std::vector<int> basis;  // box-independent ids, if optimal
  };
  std::vector<One> results(2 * k);
  tbb::parallel_for(std::size_t{0}, 2 * k, [&](std::size_t task) {
    const std::size_t j = task / 2;
    const double sign = task % 2 == 0 ? 1.0 : -1.0;  // maximise p_j, then -p_j
    One& r = results[task];
    const double width = box[j].hi() - box[j].lo();
    if (!(width > 0.0)) return;  // a point stays a point
    if (!bounded.empty() && !bounded[j]) return;
    Eigen::VectorXd c = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(k));
    c[static_cast<Eigen::Index>(j)] = sign;
    // The warm basis in this box's inequality indices (a left-out row: cold start).
    std::vector<int> start;
    if (warm != nullptr && task < warm->size() && (*warm)[task].size() == k) {
      for (int id : (*warm)[task]) {
        if (id >= 0) {
          const int i = static_cast<std::size_t>(id) < lin.index_of.size()
                            ? lin.index_of[static_cast<std::size_t>(id)]
                            : -1;
          if (i < 0) break;
          start.push_back(i);
        } else {
          start.push_back(static_cast<int>(lin.count()) - 1 - id);  // -1-j: s_j <= 1, ...
        }
      }
    }
    const LpOutcome lp = dual_simplex(lin, c, max_pivots_, start.size() == k ? &start : nullptr);
    if (lp.status == LpStatus::kOptimal) {
      for (int i : lp.basis) {
        r.basis.push_back(static_cast<std::size_t>(i) < lin.count()
                              ? lin.source[static_cast<std::size_t>(i)]
                              : static_cast<int>(lin.count()) - 1 - i);
      }
    }
    r.status = lp.status;
    r.pivots = lp.pivots;
    std::vector<std::pair<int, double>> mu;
    const bool ray = lp.status == LpStatus::kInfeasible;
    for (std::size_t b = 0; b < lp.basis.size(); ++b) {
      const auto i = static_cast<std::size_t>(lp.basis[b]);
      if (i >= lin.count()) continue;  // box sides: covered by the sum over the box
      const double scale = ray ? 1.0 : width;
      mu.emplace_back(lin.source[i], lp.y[b] * scale / lin.norm[i]);
    }
    std::vector<double> cp(k, 0.0);
    if (!ray) cp[j] = sign;
    const double bound = certified_bound(data_, eps_, box, cp, mu);
    if (ray) {
      r.empty = bound < 0.0;  // 0 <= bound for every consistent p: none exists
      return;
    }
    r.bound = bound;
    if (lp.status == LpStatus::kOptimal) r.primal = sign * (box[j].lo() + width * lp.s[j]);
  });
  double gap = 0.0;
  int pivots = 0, limited = 0, solved = 0;
  for (std::size_t task = 0; task < 2 * k; ++task) {
    const One& r = results[task];
    const std::size_t j = task / 2;
    pivots += r.pivots;
    ++solved;
    if (r.status == LpStatus::kPivotLimit) ++limited;
    if (r.empty) {
      out[0] = Interval::empty();
      break;
    }
    if (!std::isfinite(r.bound)) continue;
    const double lo = out[j].lo(), hi = out[j].hi();
    if (task % 2 == 0) {
      if (r.bound < lo) {
        out[0] = Interval::empty();
        break;
      }
      if (r.bound < hi) out[j] = Interval(lo, r.bound);
    } else {
      if (-r.bound > hi) {
        out[0] = Interval::empty();
        break;
      }
      if (-r.bound > lo) out[j] = Interval(-r.bound, hi);
    }
    if (std::isfinite(r.primal)) {
      gap = std::max(gap, (r.bound - r.primal) / (box[j].hi() - box[j].lo()));
    }
  }
  if (bases != nullptr) {
    bases->resize(2 * k);
    for (std::size_t task = 0; task < 2 * k; ++task) (*bases)[task] = results[task].basis;
  }
  if (stats != nullptr) {
    stats->lp_solved += solved;
    stats->iterations += pivots;
    stats->iteration_limit += limited;
    stats->max_relative_gap = std::max(stats->max_relative_gap, gap);
    for (const auto& x : box) {
      if (x.lo() < 0.0 && x.hi() > 0.0) stats->exact = false;
    }
  }
  return out;
}

std::vector<LinearConstraint> cutting_constraints(const IdmData& data,
                                                  const std::vector<double>& eps,
                                                  const ParamBox& box) {
  std::vector<LinearConstraint> out;
  for (const IdmRow& row : data.rows) {
    const Interval e(-eps[static_cast<std::size_t>(row.equation)],
                     eps[static_cast<std::size_t>(row.equation)]);
    const Interval b = row.b + e;
    // The row holds at p when inf([a].p + b) <= 0 <= sup([a].p + b). Over the box, the largest
    // inf is at most b_lo + sum_j min(max a_lo p_j, max a_hi p_j), the smallest sup at least
    // b_hi + sum_j max(min a_lo p_j, min a_hi p_j) (both rounded outward).
    Interval largest_inf(b.lo()), smallest_sup(b.hi());
    for (std::size_t j = 0; j < box.size(); ++j) {
      const Interval lo = Interval(row.a[j].lo()) * box[j];
      const Interval hi = Interval(row.a[j].hi()) * box[j];
      largest_inf = largest_inf + Interval(std::min(lo.hi(), hi.hi()));
      smallest_sup = smallest_sup + Interval(std::max(lo.lo(), hi.lo()));
    }
    if (largest_inf.hi() <= 0.0 && smallest_sup.lo() >= 0.0) continue;  // holds on the whole box
    out.push_back({row.a, b});
  }
  return out;
}

IdmData constraint_data(const std::vector<LinearConstraint>& constraints,
                        const std::vector<std::string>& names) {
  IdmData data;
  data.param_names = names;
  for (const LinearConstraint& c : constraints) {
    IdmRow row;
    row.a = c.a;
    row.b = c.b;
    row.integrated = true;  // no measurement-box centre
    data.rows.push_back(std::move(row));
  }
  return data;
}

}  // namespace vnmpc
