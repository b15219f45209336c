#include "identify/sivia.h"

#include <tbb/parallel_for.h>

#include "identify/polytope_hull.h"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <mutex>
#include <stdexcept>

namespace vnmpc {

std::string to_string(SiviaStatus status) {
  switch (status) {
    case SiviaStatus::kComplete:
      return "complete";
    case SiviaStatus::kBoxLimit:
      return "box-limit";
    case SiviaStatus::kTimeLimit:
      return "time-limit";
    case SiviaStatus::kInconsistent:
      return "inconsistent";
  }
  return "?";
}

std::string SiviaOptions::validate() const {
  if (!(precision > 0.0 && precision < 1.0)) return "expected 0 < precision < 1";
  if (max_boxes < 1) return "expected max_boxes >= 1";
  if (!(max_seconds > 0.0)) return "expected max_seconds > 0";
  if (eps.size() != 2 || eps[0] < 0.0 || eps[1] < 0.0) return "expected two non-negative eps";
  return {};
}

IdmContractor::IdmContractor(const IdmData& data, std::vector<double> eps, int max_sweeps)
    : data_(data), eps_(std::move(eps)), max_sweeps_(max_sweeps) {}

void IdmContractor::contract(ParamBox& box) const {
  const std::size_t k = box.size();
  std::vector<Interval> term(k), prefix(k + 1), suffix(k + 1);
  for (int sweep = 0; sweep < max_sweeps_; ++sweep) {
    const ParamBox before = box;
    for (const IdmRow& row : data_.rows) {
      const double e = eps_[row.equation];
      const Interval target = Interval(-e, e) - row.b;
      for (std::size_t j = 0; j < k; ++j) term[j] = row.a[j] * box[j];
      prefix[0] = Interval(0.0);
      for (std::size_t j = 0; j < k; ++j) prefix[j + 1] = prefix[j] + term[j];
      suffix[k] = Interval(0.0);
      for (std::size_t j = k; j-- > 0;) suffix[j] = suffix[j + 1] + term[j];
      if (intersect(prefix[k], target).is_empty()) {
        box[0] = Interval::empty();
        return;
      }
      for (std::size_t j = 0; j < k; ++j) {
        if (row.a[j].contains_zero()) continue;
        const Interval proj = (target - (prefix[j] + suffix[j + 1])) / row.a[j];
        box[j] = intersect(box[j], proj);
        if (box[j].is_empty()) {
          box[0] = Interval::empty();
          return;
        }
        // Keep the sums consistent with the shrunk component.
        const Interval t = row.a[j] * box[j];
        if (t.width() < term[j].width()) {
          term[j] = t;
          for (std::size_t i = j; i < k; ++i) prefix[i + 1] = prefix[i] + term[i];
        }
      }
    }
    // Fix point: stop when no side shrank by more than 1 %.
    bool progress = false;
    for (std::size_t j = 0; j < k; ++j) {
      if (box[j].width() < 0.99 * before[j].width()) progress = true;
    }
    if (!progress) break;
  }
}

PreconditionedIdmContractor::PreconditionedIdmContractor(const IdmData& data,
                                                         const std::vector<double>& eps,
                                                         int iterations)
    : iterations_(iterations) {
  if (data.rows.empty()) return;
  k_ = data.rows.front().a.size();
  const std::size_t m = data.rows.size();
  Eigen::MatrixXd a(m, k_);
  for (std::size_t r = 0; r < m; ++r) {
    for (std::size_t j = 0; j < k_; ++j) a(r, j) = data.rows[r].a_center[j].mid();
  }
  // Column scaling keeps the normal equations well conditioned (parameters differ by 1e3).
  Eigen::VectorXd scale(k_);
  for (std::size_t j = 0; j < k_; ++j) scale(j) = std::max(a.col(j).norm(), 1e-300);
  const Eigen::MatrixXd as = a * scale.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd lambda = scale.cwiseInverse().asDiagonal() *
                                 (as.transpose() * as).ldlt().solve(as.transpose());  // k x m
  c_.assign(k_ * k_, Interval(0.0));
  d_.assign(k_, Interval(0.0));
  for (std::size_t r = 0; r < m; ++r) {
    const IdmRow& row = data.rows[r];
    const double e = eps[row.equation];
    const Interval target = Interval(-e, e) - row.b;
    for (std::size_t j = 0; j < k_; ++j) {
      const double l = lambda(j, r);
      if (l == 0.0) continue;
      d_[j] += target * l;
      for (std::size_t i = 0; i < k_; ++i) c_[j * k_ + i] += row.a[i] * l;
    }
  }
}

void PreconditionedIdmContractor::contract(ParamBox& box) const {
  if (k_ == 0) return;
  for (int it = 0; it < iterations_; ++it) {
    bool changed = false;
    for (std::size_t j = 0; j < k_; ++j) {
      const Interval& cjj = c_[j * k_ + j];
      if (cjj.contains_zero()) continue;
      Interval rest(0.0);
      for (std::size_t i = 0; i < k_; ++i) {
        if (i != j) rest += c_[j * k_ + i] * box[i];
      }
      const Interval proj = intersect(box[j], (d_[j] - rest) / cjj);
      if (proj.is_empty()) {
        box[0] = Interval::empty();
        return;
      }
      if (proj.width() < 0.999 * box[j].width()) changed = true;
      box[j] = proj;
    }
    if (!changed) break;
  }
}

ParamBox Paving::hull() const {
  ParamBox h;
  for (const auto* list : {&inside, &boundary}) {
    for (const auto& b : *list) {
      if (h.empty()) {
        h = b;
      } else {
        for (std::size_t j = 0; j < h.size(); ++j) h[j] = vnmpc::hull(h[j], b[j]);
      }
    }
  }
  return h;
}

namespace {

bool is_empty_box(const ParamBox& b) {
  return std::any_of(b.begin(), b.end(), [](const Interval& x) { return x.is_empty(); });
}

// Every p of the box consistent with the centre of every measurement box.
bool inside_test(const IdmData& data, const ParamBox& box, const std::vector<double>& eps) {
  for (const IdmRow& row : data.rows) {
    Interval s = row.b_center;
    for (std::size_t j = 0; j < box.size(); ++j) s += row.a_center[j] * box[j];
    const double e = eps[row.equation];
    if (!s.subset(Interval(-e, e))) return false;
  }
  return true;
}

}  // namespace

Paving sivia(const IdmData& data, const ParamBox& prior, const SiviaOptions& options,
             SiviaSummary& summary, const std::function<void(int)>& progress) {
  if (const std::string why = options.validate(); !why.empty())
    throw std::invalid_argument("SiviaOptions: " + why);
  const auto start = std::chrono::steady_clock::now();
  summary = {};
  Paving paving;
  const IdmContractor contractor(data, options.eps);
  const PreconditionedIdmContractor combined(data, options.eps);
  const PolytopeHull polytope(data, options.eps);
  std::vector<double> scale;
  for (const auto& x : prior) scale.push_back(std::max(x.width(), 1e-300));
  // Each box travels with its parent's optimal LP bases (warm starts).
  struct Pending {
    ParamBox box;
    PolytopeHull::Bases bases;
  };
  std::vector<Pending> frontier{{prior, {}}};
  std::mutex mutex;
  while (!frontier.empty()) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (summary.boxes_processed >= options.max_boxes || elapsed > options.max_seconds) {
      summary.status = summary.boxes_processed >= options.max_boxes ? SiviaStatus::kBoxLimit
                                                                    : SiviaStatus::kTimeLimit;
      // Unprocessed boxes stay in the answer as boundary: the enclosure remains sound.
      for (auto& b : frontier) paving.boundary.push_back(std::move(b.box));
      summary.boundary = static_cast<int>(paving.boundary.size());
      break;
    }
    std::vector<Pending> next;
    bool out_of_time = false;
    tbb::parallel_for(std::size_t{0}, frontier.size(), [&](std::size_t i) {
      ParamBox box = frontier[i].box;
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >
          options.max_seconds) {
        // Left unprocessed: kept as boundary, so the enclosure stays sound.
        std::lock_guard<std::mutex> lock(mutex);
        out_of_time = true;
        paving.boundary.push_back(std::move(box));
        return;
      }
      bool exact_hull = false;
      PolytopeHull::Bases bases;
      if (options.polytope_hull) {
        PolytopeHullStats stats;
        box = polytope.hull(box, &stats, &frontier[i].bases, &bases);
        exact_hull = stats.exact;
        std::lock_guard<std::mutex> lock(mutex);
        summary.lp_solved += stats.lp_solved;
        summary.lp_pivots += stats.iterations;
        summary.lp_pivot_limit += stats.iteration_limit;
      }
      // After an exact polytope hull the row contractors cannot shrink the box: its bounds are
      // attained by consistent points.
      if (!exact_hull && !is_empty_box(box)) {
        combined.contract(box);
        if (!is_empty_box(box)) contractor.contract(box);
      }
      std::vector<Pending> children;
      int kind = 0;  // 0 outside, 1 inside, 2 boundary, 3 bisected
      if (is_empty_box(box)) {
        kind = 0;
      } else if (inside_test(data, box, options.eps)) {
        kind = 1;
      } else {
        std::size_t widest = 0;
        double rel = -1.0;
        for (std::size_t j = 0; j < box.size(); ++j) {
          const double r = box[j].width() / scale[j];
          if (r > rel) {
            rel = r;
            widest = j;
          }
        }
        if (rel <= options.precision) {
          kind = 2;
        } else {
          kind = 3;
          const auto [l, r] = box[widest].bisect();
          children.push_back({box, bases});
          children.back().box[widest] = l;
          children.push_back({box, std::move(bases)});
          children.back().box[widest] = r;
        }
      }
      std::lock_guard<std::mutex> lock(mutex);
      ++summary.boxes_processed;
      if (kind == 0) ++summary.outside;
      if (kind == 1) paving.inside.push_back(std::move(box));
      if (kind == 2) paving.boundary.push_back(std::move(box));
      for (auto& c : children) next.push_back(std::move(c));
    });
    frontier = std::move(next);
    if (progress) progress(summary.boxes_processed);
    if (out_of_time) {
      summary.status = SiviaStatus::kTimeLimit;
      for (auto& b : frontier) paving.boundary.push_back(std::move(b.box));
      break;
    }
  }
  summary.inside = static_cast<int>(paving.inside.size());
  summary.boundary = static_cast<int>(paving.boundary.size());
  if (summary.inside + summary.boundary == 0) {
    summary.status = SiviaStatus::kInconsistent;
    summary.message = "no parameter in the prior box is consistent with these data and bounds";
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return paving;
}

std::vector<std::pair<double, const IdmRow*>> most_violated(const IdmData& data,
                                                            const std::vector<double>& p,
                                                            const std::vector<double>& eps,
                                                            std::size_t count) {
  std::vector<std::pair<double, const IdmRow*>> out;
  for (const IdmRow& row : data.rows) {
    Interval s = row.b;
    for (std::size_t j = 0; j < p.size(); ++j) s += row.a[j] * Interval(p[j]);
    const double e = eps[row.equation];
    const double distance = std::max(0.0, std::max(s.lo() - e, -e - s.hi()));
    out.emplace_back(distance, &row);
  }
  std::partial_sort(out.begin(), out.begin() + std::min(count, out.size()), out.end(),
                    [](const auto& x, const auto& y) { return x.first > y.first; });
  out.resize(std::min(count, out.size()));
  return out;
}

}  // namespace vnmpc
