#include "model/refined_hull.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>

namespace vnmpc {

namespace {

// One uncertain scalar of a problem: an initial state, a parameter, or one segment's input.
struct Dim {
  enum Kind { kState, kParam, kInput } kind;
  int index;
  int segment;
};

Interval& component(BenchmarkProblem& p, const Dim& d) {
  if (d.kind == Dim::kState) return p.y0[d.index];
  if (d.kind == Dim::kParam) return p.params[d.index];
  return p.inputs[d.segment][d.index];
}

// Below this ratio of the largest second difference to the largest first difference, the state
// counts as nearly linear in every dimension and the curvature rule gives way to the movement.
constexpr double kNearlyLinear = 1e-3;

// States at each objective (the report times, then t_end).
using Samples = std::vector<std::vector<double>>;

struct Piece {
  BenchmarkProblem problem;
  BenchmarkRun run;
  // Point simulations at the centres of the two halves along each dimension (lazily).
  std::vector<std::pair<Samples, Samples>> halves;
};

class Refiner {
 public:
  Refiner(const BenchmarkProblem& root, ValidatedIntegrator& integrator,
          const RefineOptions& options)
      : root_(root), integrator_(integrator), options_(options), n_(root.y0.size()) {
    for (int i = 0; i < static_cast<int>(root.y0.size()); ++i)
      if (!root.y0[i].is_point()) dims_.push_back({Dim::kState, i, 0});
    for (int i = 0; i < static_cast<int>(root.params.size()); ++i)
      if (!root.params[i].is_point()) dims_.push_back({Dim::kParam, i, 0});
    for (int j = 0; j < static_cast<int>(root.inputs.size()); ++j) {
      for (int l = 0; l < static_cast<int>(root.inputs[j].size()); ++l)
        if (!root.inputs[j][l].is_point()) dims_.push_back({Dim::kInput, l, j});
    }
    for (double t : root.report_times)
      if (t <= root.t_end) times_.push_back(t);
    times_.push_back(root.t_end);
    sampled_.assign(times_.size(), std::vector<Interval>(n_, Interval::empty()));
  }

  RefinedRun run();

 private:
  Samples simulate(const BenchmarkProblem& at, const Dim* dim, double value,
                   const std::vector<double>& times = {});
  void sample_vertices();
  void add_sample(const Samples& s);
  void evaluate(Piece& piece);
  void ensure_halves(Piece& piece);
  void split(std::size_t which, std::size_t dim);
  // The box of `piece` at objective o (nullptr if the piece did not reach it).
  const std::vector<Interval>* box_at(const Piece& piece, std::size_t o) const;
  double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

  const BenchmarkProblem& root_;
  ValidatedIntegrator& integrator_;
  const RefineOptions& options_;
  std::size_t n_;
  std::vector<Dim> dims_;
  std::vector<double> times_;
  std::vector<std::vector<Interval>> sampled_;  // objectives x n
  std::vector<Piece> pieces_;
  int integrations_ = 0;
  int point_simulations_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

Samples Refiner::simulate(const BenchmarkProblem& at, const Dim* dim, double value,
                          const std::vector<double>& times) {
  std::vector<double> y0(at.y0.size()), p(at.params.size());
  for (std::size_t i = 0; i < y0.size(); ++i) y0[i] = at.y0[i].mid();
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = at.params[i].mid();
  PiecewiseConstantInput input;
  input.dt = at.dt;
  for (const auto& seg : at.inputs) {
    std::vector<double> u(seg.size());
    for (std::size_t l = 0; l < u.size(); ++l) u[l] = seg[l].mid();
    input.values.push_back(std::move(u));
  }
  if (dim) {
    if (dim->kind == Dim::kState) y0[dim->index] = value;
    if (dim->kind == Dim::kParam) p[dim->index] = value;
    if (dim->kind == Dim::kInput) input.values[dim->segment][dim->index] = value;
  }
  ++point_simulations_;
  if (!times.empty())
    return simulate_point(integrator_.model(), y0, p, input, times, options_.point);
  Samples s = simulate_point(integrator_.model(), y0, p, input, times_, options_.point);
  add_sample(s);
  return s;
}

void Refiner::sample_vertices() {
  std::mt19937_64 rng(options_.seed);
  std::bernoulli_distribution coin;
  for (int k = 0; k < options_.vertex_samples && !dims_.empty(); ++k) {
    BenchmarkProblem vertex = root_;
    for (const Dim& d : dims_) {
      Interval& x = component(vertex, d);
      x = Interval(coin(rng) ? x.hi() : x.lo());
    }
    simulate(vertex, nullptr, 0.0);
  }
}

void Refiner::add_sample(const Samples& s) {
  for (std::size_t o = 0; o < s.size() && o < sampled_.size(); ++o) {
    for (std::size_t i = 0; i < n_; ++i) {
      if (!std::isfinite(s[o][i])) continue;
      sampled_[o][i] = hull(sampled_[o][i], Interval(s[o][i]));
    }
  }
}

void Refiner::evaluate(Piece& piece) {
  piece.run = run_benchmark(piece.problem, integrator_);
  ++integrations_;
}

void Refiner::ensure_halves(Piece& piece) {
  if (!piece.halves.empty()) return;
  piece.halves.resize(dims_.size());
  for (std::size_t d = 0; d < dims_.size(); ++d) {
    const Interval x = component(piece.problem, dims_[d]);
    const auto [left, right] = x.bisect();
    piece.halves[d].first = simulate(piece.problem, &dims_[d], left.mid());
    piece.halves[d].second = simulate(piece.problem, &dims_[d], right.mid());
  }
}

void Refiner::split(std::size_t which, std::size_t d) {
  Piece& parent = pieces_[which];
  const auto [left, right] = component(parent.problem, dims_[d]).bisect();
  Piece a{parent.problem, {}, {}}, b{parent.problem, {}, {}};
  component(a.problem, dims_[d]) = left;
  component(b.problem, dims_[d]) = right;
  evaluate(a);
  evaluate(b);
  pieces_[which] = std::move(a);
  pieces_.push_back(std::move(b));
}

const std::vector<Interval>* Refiner::box_at(const Piece& piece, std::size_t o) const {
  if (o + 1 == times_.size()) return piece.run.summary.ok() ? &piece.run.end : nullptr;
  return o < piece.run.at_report.size() ? &piece.run.at_report[o] : nullptr;
}

RefinedRun Refiner::run() {
  RefinedRun out;
  pieces_.push_back({root_, {}, {}});
  evaluate(pieces_.front());
  simulate(root_, nullptr, 0.0);
  sample_vertices();
  ensure_halves(pieces_.front());
  const std::size_t objectives = times_.size();
  // The scale of a component at an objective: its sampled width, floored so that a component the
  // uncertainty does not move is not chased for its rounding.
  auto scale = [&](std::size_t o, std::size_t i) {
    const Interval& s = sampled_[o][i];
    return std::max(s.width(), 1e-6 * std::max(1.0, s.mag()));
  };
  bool budget_left = true;
  while (true) {
    budget_left =
        integrations_ + 2 <= options_.max_integrations && elapsed() < options_.max_seconds;
    // 1. A failed piece: bisect the earliest-failing one.
    std::size_t failed = pieces_.size();
    for (std::size_t k = 0; k < pieces_.size(); ++k) {
      if (pieces_[k].run.summary.ok()) continue;
      if (failed == pieces_.size() ||
          pieces_[k].run.summary.t_reached < pieces_[failed].run.summary.t_reached) {
        failed = k;
      }
    }
    if (failed < pieces_.size()) {
      if (!budget_left || dims_.empty()) break;
      // The dimension along which the state at the time the piece failed (later inputs cannot
      // matter there) is most curved, relative to each component's sampled width at t_end: the
      // second difference of the children's centres about the piece's centre. A failure comes
      // from the nonlinear error, which bisecting a dimension cuts by the square of its share.
      Piece& piece = pieces_[failed];
      const double t_fail = piece.run.summary.t_reached;
      const Samples mid = simulate(piece.problem, nullptr, 0.0, {t_fail});
      std::size_t best_bend = 0, best_move = 0;
      double bend_score = -1.0, move_score = -1.0;
      for (std::size_t d = 0; d < dims_.size(); ++d) {
        if (dims_[d].kind == Dim::kInput && dims_[d].segment * root_.dt >= t_fail) continue;
        const auto [left, right] = component(piece.problem, dims_[d]).bisect();
        const Samples lo = simulate(piece.problem, &dims_[d], left.mid(), {t_fail});
        const Samples hi = simulate(piece.problem, &dims_[d], right.mid(), {t_fail});
        double bend = 0.0, move = 0.0;
        for (std::size_t i = 0; i < n_; ++i) {
          const double w = scale(times_.size() - 1, i);
          const double b = std::fabs(hi[0][i] + lo[0][i] - 2.0 * mid[0][i]) / w;
          const double m = std::fabs(hi[0][i] - lo[0][i]) / w;
          if (std::isfinite(b)) bend = std::max(bend, b);
          if (std::isfinite(m)) move = std::max(move, m);
        }
        if (bend > bend_score) {
          bend_score = bend;
          best_bend = d;
        }
        if (move > move_score) {
          move_score = move;
          best_move = d;
        }
      }
      // Where the state is nearly linear in every dimension (B2 over its 16 ms: the largest
      // second difference below a thousandth of the largest first difference), the curvature
      // says nothing: cut where the state moves most.
      const std::size_t best = bend_score >= kNearlyLinear * move_score ? best_bend : best_move;
      split(failed, best);
      continue;
    }
    // 2. Every piece completed: find the hull bound furthest beyond the sampled one.
    if (out.completed_seconds < 0.0) {
      out.completed_seconds = elapsed();
      out.completed_integrations = integrations_;
    }
    double worst = 0.0;
    std::size_t worst_piece = 0, worst_o = 0, worst_i = 0;
    for (std::size_t o = 0; o < objectives; ++o) {
      for (std::size_t i = 0; i < n_; ++i) {
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        std::size_t lo_piece = 0, hi_piece = 0;
        for (std::size_t k = 0; k < pieces_.size(); ++k) {
          const auto* box = box_at(pieces_[k], o);
          if (!box) continue;
          if ((*box)[i].lo() < lo) {
            lo = (*box)[i].lo();
            lo_piece = k;
          }
          if ((*box)[i].hi() > hi) {
            hi = (*box)[i].hi();
            hi_piece = k;
          }
        }
        const Interval& s = sampled_[o][i];
        if (s.is_empty()) continue;
        const double below = (s.lo() - lo) / scale(o, i);
        const double above = (hi - s.hi()) / scale(o, i);
        if (below > worst) {
          worst = below;
          worst_piece = lo_piece;
          worst_o = o;
          worst_i = i;
        }
        if (above > worst) {
          worst = above;
          worst_piece = hi_piece;
          worst_o = o;
          worst_i = i;
        }
      }
    }
    out.worst_excess = worst;
    if (worst <= options_.tolerance) {
      out.converged = true;
      break;
    }
    if (!budget_left || dims_.empty()) break;
    Piece& piece = pieces_[worst_piece];
    ensure_halves(piece);
    // As for a failed piece: the dimension in which that bound's component is most curved (its
    // excess over the sampled hull is the nonlinear error), or where it moves most if it is
    // nearly linear in every dimension. B4/r after 60 s: w(y2) = 32.0 this way, 67.0 cutting
    // where it moves most; B2/r converges either way (93 integrations against 43).
    const Samples mid = simulate(piece.problem, nullptr, 0.0, {times_[worst_o]});
    std::size_t best_bend = 0, best_move = 0;
    double bend_score = -1.0, move_score = -1.0;
    for (std::size_t d = 0; d < dims_.size(); ++d) {
      const auto& [lo, hi] = piece.halves[d];
      const double move = std::fabs(hi[worst_o][worst_i] - lo[worst_o][worst_i]);
      const double bend =
          std::fabs(hi[worst_o][worst_i] + lo[worst_o][worst_i] - 2.0 * mid[0][worst_i]);
      if (std::isfinite(move) && move > move_score) {
        move_score = move;
        best_move = d;
      }
      if (std::isfinite(bend) && bend > bend_score) {
        bend_score = bend;
        best_bend = d;
      }
    }
    split(worst_piece, bend_score >= kNearlyLinear * move_score ? best_bend : best_move);
  }

  // The hull of the pieces.
  auto& h = out.hull;
  h.summary.status = IntegrationStatus::kCompleted;
  h.summary.t_reached = root_.t_end;
  std::size_t reports = root_.report_times.size();
  for (const auto& piece : pieces_) {
    const auto& s = piece.run.summary;
    h.summary.steps += s.steps;
    h.summary.rejected_steps += s.rejected_steps;
    h.summary.mean_value_steps += s.mean_value_steps;
    if (!s.ok() && (h.summary.ok() || s.t_reached < h.summary.t_reached)) {
      h.summary.status = s.status;
      h.summary.message = s.message;
      h.summary.t_reached = s.t_reached;
    }
    reports = std::min(reports, piece.run.at_report.size());
    hull_into(h.end, piece.run.end);
  }
  if (!h.summary.ok()) {
    h.summary.message = std::to_string(pieces_.size()) + " pieces after " +
                        std::to_string(integrations_) + " integrations, some not completed (" +
                        h.summary.message + ")";
  }
  h.at_report.assign(reports, {});
  for (const auto& piece : pieces_) {
    for (std::size_t j = 0; j < reports; ++j) hull_into(h.at_report[j], piece.run.at_report[j]);
  }
  out.sampled_end = sampled_.back();
  out.sampled_at_report.assign(sampled_.begin(), sampled_.end() - 1);
  out.pieces = static_cast<int>(pieces_.size());
  out.integrations = integrations_;
  out.point_simulations = point_simulations_;
  h.summary.seconds = elapsed();
  return out;
}

}  // namespace

RefinedRun refine_hull(const BenchmarkProblem& problem, ValidatedIntegrator& integrator,
                       const RefineOptions& options) {
  return Refiner(problem, integrator, options).run();
}

}  // namespace vnmpc
