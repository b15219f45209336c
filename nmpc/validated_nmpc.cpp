#include "nmpc/validated_nmpc.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>

#include "model/graph_model.h"

namespace vnmpc {

namespace {
/// Each option's names, in the order the error message lists them: to_string and parse_* read
/// the same table.
template <class E>
using Names = std::pair<const char*, E>;
constexpr Names<AppliedInput> kAppliedNames[] = {{"lower", AppliedInput::kLowerBound},
                                                 {"midpoint", AppliedInput::kMidpoint},
                                                 {"upper", AppliedInput::kUpperBound}};
constexpr Names<BranchOrder> kBranchOrderNames[] = {{"stage-cost", BranchOrder::kStageCost},
                                                    {"lookahead", BranchOrder::kLookahead}};
constexpr Names<Guide> kGuideNames[] = {
    {"none", Guide::kNone}, {"previous", Guide::kPreviousSequence}, {"baseline", Guide::kBaseline}};
constexpr Names<Fallback> kFallbackNames[] = {{"baseline", Fallback::kBaseline},
                                              {"tail", Fallback::kProvedTail}};
constexpr Names<RefineStart> kRefineStartNames[] = {{"algorithm1", RefineStart::kAlgorithm1},
                                                    {"full-range", RefineStart::kFullRange}};
constexpr Names<NmpcStatus> kStatusNames[] = {{"proved", NmpcStatus::kProved},
                                              {"no-proof", NmpcStatus::kNoProof},
                                              {"budget", NmpcStatus::kBudget}};

template <class E, std::size_t N>
std::string name_of(const Names<E> (&names)[N], E v) {
  for (const auto& [n, e] : names) {
    if (e == v) return n;
  }
  return "?";
}
template <class E, std::size_t N>
E parse_named(const std::string& name, const Names<E> (&names)[N], const char* what) {
  std::string list;
  for (const auto& [n, v] : names) {
    if (name == n) return v;
    list += list.empty() ? n : std::string(", ") + n;
  }
  throw std::invalid_argument(std::string("expected ") + what + " in {" + list + "}, got '" + name +
                              "'");
}
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

std::string to_string(AppliedInput v) { return name_of(kAppliedNames, v); }
AppliedInput parse_applied_input(const std::string& name) {
  return parse_named(name, kAppliedNames, "an applied input");
}
std::string to_string(BranchOrder v) { return name_of(kBranchOrderNames, v); }
BranchOrder parse_branch_order(const std::string& name) {
  return parse_named(name, kBranchOrderNames, "a branch order");
}
std::string to_string(Guide v) { return name_of(kGuideNames, v); }
Guide parse_guide(const std::string& name) { return parse_named(name, kGuideNames, "a guide"); }
std::string to_string(Fallback v) { return name_of(kFallbackNames, v); }
Fallback parse_fallback(const std::string& name) {
  return parse_named(name, kFallbackNames, "a fallback");
}
std::string to_string(RefineStart v) { return name_of(kRefineStartNames, v); }
RefineStart parse_refine_start(const std::string& name) {
  return parse_named(name, kRefineStartNames, "a refine start");
}
std::string to_string(NmpcStatus v) { return name_of(kStatusNames, v); }

ValidatedIntegratorOptions NmpcOptions::default_integrator() {
  ValidatedIntegratorOptions o;
  o.min_step = 1e-6;
  return o;
}

std::string NmpcOptions::validate() const {
  if (!(sensitivity_epsilon >= 0.0)) return "expected sensitivity_epsilon >= 0";
  if (!(guide_width >= 0.0)) return "expected guide_width >= 0";
  if (max_simulations < 1) return "expected max_simulations >= 1";
  if (!(time_budget >= 0.0)) return "expected time_budget >= 0 s";
  if (threads < 1 || threads > 2) return "expected threads in 1..2, got " + std::to_string(threads);
  if (auto why = integrator.validate(); !why.empty()) return "integrator: " + why;
  if (auto why = baseline.validate(); !why.empty()) return "baseline: " + why;
  return {};
}

std::string NmpcStepSummary::brief_report() const {
  std::ostringstream out;
  out << to_string(status) << ": u =";
  for (double u : applied) out << ' ' << u;
  if (proved)
    out << " in [" << inputs[0][0].lo() << ", " << inputs[0][0].hi() << "], J <= " << cost.hi();
  out << "; " << simulations << " simulations, " << backtracks << " backtracks, "
      << seconds.total * 1e3 << " ms";
  if (!message.empty()) out << "; " << message;
  return out.str();
}

namespace {

using Sequence = std::vector<std::vector<Interval>>;

struct StageResult {
  SetState end;
  Tube tube;
  Interval cost = Interval::empty();
  bool ok = false;
  bool in_reference = false;
  double key = 0.0;
};

struct Worker {
  std::unique_ptr<ValidatedIntegrator> integrator;
  std::unique_ptr<GraphModel> sensitivity_model;
  std::unique_ptr<ValidatedIntegrator> sensitivity;
};

bool wider_than(const std::vector<Interval>& u, double tol) {
  for (const auto& x : u) {
    if (x.width() > tol) return true;
  }
  return false;
}

/// Bisects the widest component.
std::pair<std::vector<Interval>, std::vector<Interval>> bisect_input(
    const std::vector<Interval>& u) {
  std::size_t j = 0;
  for (std::size_t l = 1; l < u.size(); ++l) {
    if (u[l].width() > u[j].width()) j = l;
  }
  auto [a, b] = u[j].bisect();
  std::vector<Interval> left = u, right = u;
  left[j] = a;
  right[j] = b;
  return {left, right};
}

/// The wall time of the last two pieces of work of one kind.
struct Recent {
  double last = 0.0, before = 0.0;
  void add(double s) { before = std::exchange(last, s); }
  double predict() const { return std::max(last, before); }
};

}  // namespace

struct ValidatedNmpc::Impl {
  const NmpcProblem& problem;
  const NmpcOptions& options;
  std::vector<Worker> workers;
  BaselineNmpc baseline;
  PointCost point;
  std::vector<double> p_mid;
  Sequence previous;  // the last sequence (proved, or the fallback's widened), for the guide
  /// The last proof, for the tail fallback: its sequence and tube from its step's time t, and
  /// the index of the interval due at the next step. It is dropped as soon as a step sends an
  /// input outside it (or comes at another time), so that every input sent since lies in it.
  struct Proof {
    Sequence seq;
    Tube tube;
    double t = 0.0;
    int next = 1;
  };
  std::optional<Proof> proof;
  Recent single, pair;  // one simulation, a bisection's two: the time budget's predictions
  tbb::task_arena arena;

  Impl(const NmpcProblem& pr, const NmpcOptions& op)
      : problem(pr),
        options(op),
        baseline(pr, op.baseline),
        point(point_cost(pr)),
        arena(op.threads) {
    for (const auto& p : pr.params) p_mid.push_back(p.mid());
    workers.resize(static_cast<std::size_t>(op.threads));
    for (auto& w : workers) {
      w.integrator = std::make_unique<ValidatedIntegrator>(*pr.model, op.integrator);
      if (op.sensitivity_test) {
        w.sensitivity_model = sensitivity_model(*pr.model);
        w.sensitivity = std::make_unique<ValidatedIntegrator>(*w.sensitivity_model, op.integrator);
      }
    }
  }

  /// Interval cost of one period's tube steps (eq. (15)-(16), summed per integrator step: the
  /// same integral, bounded on finer boxes).
  Interval stage_cost(const Tube& tube, const std::vector<Interval>& u) const {
    Interval input_term(0.0);
    for (std::size_t l = 0; l < u.size(); ++l)
      input_term += Interval(problem.input_weights[l]) * sqr(u[l]);
    Interval total(0.0);
    for (const auto& s : tube.steps) {
      Interval f = input_term;
      for (std::size_t i = 0; i < s.all.size(); ++i) {
        if (problem.state_weights[i] == 0.0) continue;
        f += Interval(problem.state_weights[i]) * sqr(s.all[i] - problem.reference[i]);
      }
      total += (Interval(s.t_hi) - Interval(s.t_lo)) * f;
    }
    return total;
  }

  /// The terminal cost on the horizon's end box: sum P_ii e_i^2 + 2 sum_{i<j} P_ij e_i e_j with
  /// e = box - y_r.
  Interval terminal_cost(const std::vector<Interval>& box) const {
    const auto& pf = problem.terminal_weights;
    if (pf.empty()) return Interval(0.0);
    const std::size_t n = box.size();
    std::vector<Interval> e(n);
    for (std::size_t i = 0; i < n; ++i) e[i] = box[i] - problem.reference[i];
    Interval total(0.0);
    for (std::size_t i = 0; i < n; ++i) {
      total += Interval(pf[i * n + i]) * sqr(e[i]);
      for (std::size_t j = i + 1; j < n; ++j)
        if (pf[i * n + j] != 0.0) total += Interval(2.0) * Interval(pf[i * n + j]) * (e[i] * e[j]);
    }
    return total;
  }

  StageResult simulate(Worker& w, const SetState& from, const std::vector<Interval>& u,
                       double t_end, bool last) const {
    StageResult r;
    r.end = from;
    const ValidatedIntegratorSummary s =
        w.integrator->advance(r.end, problem.params, u, t_end, &r.tube, &problem.state_limits);
    r.ok = s.ok();
    if (!r.ok) return r;
    r.cost = stage_cost(r.tube, u);
    if (last) r.cost += terminal_cost(r.end.box);
    r.in_reference = true;
    for (std::size_t i = 0; i < r.end.box.size(); ++i)
      r.in_reference &= r.end.box[i].subset(problem.reference[i]);
    return r;
  }

  /// Eq. (10): true when the input sensitivity of some state contains 0 and is not within
  /// +-epsilon at the end of the period (the input moves that state both ways), or cannot be
  /// enclosed.
  bool sensitive(Worker& w, const SetState& from, const std::vector<Interval>& u,
                 double t_end) const {
    const int n = problem.n_states();
    const int m = problem.n_inputs();
    std::vector<Interval> y0 = from.box;
    y0.resize(static_cast<std::size_t>(n * (1 + m)), Interval(0.0));
    SetState st = w.sensitivity->initial(y0, problem.params, from.t);
    const ValidatedIntegratorSummary s = w.sensitivity->advance(st, problem.params, u, t_end);
    if (!s.ok()) return true;
    const double eps = options.sensitivity_epsilon;
    for (int i = n; i < n * (1 + m); ++i) {
      const Interval& x = st.box[i];
      if (x.contains_zero() && !x.subset(Interval(-eps, eps))) return true;
    }
    return false;
  }

  /// Point cost of the remaining stages after stage k from the end box's midpoint, with the
  /// guide's point inputs (the search order only).
  double lookahead(const SetState& end, int k, const Sequence& guide) const {
    const int np = problem.horizon;
    if (k + 1 >= np) return 0.0;
    std::vector<std::vector<double>> u;
    for (int j = k + 1; j < np; ++j) {
      const bool guided = j < static_cast<int>(guide.size()) && !guide[j].empty();
      std::vector<double> v;
      for (const auto& x : guided ? guide[j] : problem.input_limits) v.push_back(x.mid());
      u.push_back(v);
    }
    std::vector<double> y;
    for (const auto& x : end.box) y.push_back(x.mid());
    const PointPrediction pr = predict_point(*problem.model, y, p_mid, u, problem.period, 2, point);
    const double v = pr.cost + options.baseline.penalty * pr.violation;
    return std::isfinite(v) ? v : 1e300;
  }

  void run_pair(const std::function<void(Worker&)>& a, const std::function<void(Worker&)>& b) {
    if (workers.size() < 2) {
      a(workers[0]);
      b(workers[0]);
      return;
    }
    arena.execute([&] { tbb::parallel_invoke([&] { a(workers[0]); }, [&] { b(workers[1]); }); });
  }

  /// The whole sequence from `start`; stops at the first stage that is not proved.
  struct SequenceResult {
    bool ok = false;
    Interval cost{0.0};
    Tube tube;
    int simulations = 0;
  };
  SequenceResult evaluate_sequence(Worker& w, const SetState& start, const Sequence& seq,
                                   double t0) const {
    SequenceResult out;
    SetState st = start;
    for (std::size_t k = 0; k < seq.size(); ++k) {
      const double t_end = t0 + static_cast<double>(k + 1) * problem.period;
      StageResult r = simulate(w, st, seq[k], t_end, k + 1 == seq.size());
      ++out.simulations;
      if (!r.ok) return out;
      out.cost += r.cost;
      for (auto& s : r.tube.steps) out.tube.steps.push_back(std::move(s));
      st = std::move(r.end);
    }
    out.ok = true;
    return out;
  }
};

ValidatedNmpc::ValidatedNmpc(NmpcProblem problem, NmpcOptions options)
    : problem_(std::move(problem)), options_(std::move(options)) {
  if (const std::string why = problem_.validate(); !why.empty())
    throw std::invalid_argument("NmpcProblem: " + why);
  if (const std::string why = options_.validate(); !why.empty())
    throw std::invalid_argument("NmpcOptions: " + why);
  impl_ = std::make_unique<Impl>(problem_, options_);
}

ValidatedNmpc::~ValidatedNmpc() = default;

void ValidatedNmpc::reset() {
  impl_->previous.clear();
  impl_->proof.reset();
  impl_->single = {};
  impl_->pair = {};
}

NmpcStepSummary ValidatedNmpc::step(const std::vector<Interval>& state_box, double t,
                                    const std::vector<double>* estimate, double spent) {
  const auto t_start = Clock::now();
  Impl& im = *impl_;
  const int n = problem_.n_states();
  const int m = problem_.n_inputs();
  const int np = problem_.horizon;
  const double tc = problem_.period;
  const double tol = problem_.tolerance;
  if (static_cast<int>(state_box.size()) != n)
    throw std::invalid_argument("expected a state box of " + std::to_string(n) +
                                " components, got " + std::to_string(state_box.size()));
  for (const auto& x : state_box) {
    if (x.is_empty() || !x.is_bounded())
      throw std::invalid_argument("expected a bounded, non-empty state box");
  }
  NmpcStepSummary out;
  out.covered_until = t;
  Worker& w0 = im.workers[0];
  const SetState start = w0.integrator->initial(state_box, problem_.params, t);

  // The guide: the first candidate of each stage.
  Sequence guide;
  double baseline_seconds = 0.0;
  // The baseline's plan from this state, kept for the fallback: the same solve would give it.
  std::optional<BaselineResult> baseline_plan;
  std::vector<double> centre;
  if (estimate) {
    if (static_cast<int>(estimate->size()) != n)
      throw std::invalid_argument("expected an estimate of " + std::to_string(n) + " components");
    centre = *estimate;
  } else {
    for (const auto& x : state_box) centre.push_back(x.mid());
  }
  auto widen = [&](const std::vector<double>& u) {
    std::vector<Interval> v;
    const double half = std::min(options_.guide_width, tol) / 2;
    for (int l = 0; l < m; ++l) {
      const Interval& lim = problem_.input_limits[l];
      const double lo = std::clamp(u[l] - half, lim.lo(), lim.hi());
      const double hi = std::clamp(u[l] + half, lim.lo(), lim.hi());
      v.push_back(Interval(std::min(lo, hi), std::max(lo, hi)));
    }
    return v;
  };
  if (options_.guide == Guide::kPreviousSequence && !im.previous.empty()) {
    guide.assign(im.previous.begin() + 1, im.previous.end());
  } else if (options_.guide == Guide::kBaseline) {
    std::vector<std::vector<double>> warm;
    for (std::size_t k = 1; k < im.previous.size(); ++k) {
      std::vector<double> v;
      for (const auto& x : im.previous[k]) v.push_back(x.mid());
      warm.push_back(v);
    }
    if (!warm.empty()) warm.push_back(warm.back());
    baseline_plan = im.baseline.solve(centre, warm);
    baseline_seconds = baseline_plan->seconds;
    for (const auto& u : baseline_plan->inputs) guide.push_back(widen(u));
  }

  // Algorithm 1: depth-first over the stages, bisect-check within each. A start box outside
  // the limits cannot be proved safe: no search then.
  const auto t_alg1 = Clock::now();
  bool start_inside = true;
  for (int i = 0; i < n; ++i) start_inside &= state_box[i].subset(problem_.state_limits[i]);
  struct Node {
    std::vector<Interval> u;
    bool evaluated = false;
    StageResult r;
  };
  std::vector<std::vector<Node>> stack(np);
  std::vector<StageResult> accepted(np);
  Sequence seq(np);
  auto from = [&](int k) -> const SetState& { return k == 0 ? start : accepted[k - 1].end; };
  auto t_end = [&](int k) { return t + static_cast<double>(k + 1) * tc; };
  auto evaluate = [&](Worker& w, Node& node, int k) {
    node.r = im.simulate(w, from(k), node.u, t_end(k), k + 1 == np);
    node.evaluated = true;
    if (node.r.ok) {
      node.r.key = options_.branch_order == BranchOrder::kStageCost
                       ? node.r.cost.hi()
                       : node.r.cost.mid() + im.lookahead(node.r.end, k, guide);
    }
  };
  auto init_stage = [&](int k) {
    stack[k].clear();
    stack[k].push_back(Node{problem_.input_limits, false, {}});
    if (k < static_cast<int>(guide.size()) && !guide[k].empty())
      stack[k].push_back(Node{guide[k], false, {}});
  };
  bool found = false, budget = false;
  int k = 0;
  init_stage(0);
  if (!start_inside) stack[0].clear();
  // The time budget is a deadline for the whole control period (`spent` of it gone before this
  // call): a simulation that would end past it is not started. Its cost is predicted from the
  // same kind of work just before (the longer of the last two, carried over from the previous
  // step), so that the search rarely starts what the deadline then stops.
  Recent& single = im.single;
  Recent& pair = im.pair;
  const double deadline = options_.time_budget - std::max(spent, 0.0);
  // A simulation still running near the end of the period (at 0.95 of it, or at the deadline
  // when the budget is longer) stops there: it is not safe, and the search then ends.
  std::optional<Clock::time_point> stop;
  if (options_.time_budget > 0.0) {
    const double hard = std::max(deadline, 0.95 * tc - std::max(spent, 0.0));
    stop = t_start + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(std::max(hard, 0.0)));
  }
  for (Worker& w : im.workers) {
    w.integrator->set_deadline(stop);
    if (w.sensitivity) w.sensitivity->set_deadline(stop);
  }
  // `needed` simulations more, predicted to take `predicted` seconds.
  auto over_budget = [&](int needed, double predicted) {
    return out.simulations + needed > options_.max_simulations ||
           (options_.time_budget > 0.0 && since(t_start) + predicted > deadline);
  };
  auto timed = [](Recent& r, auto&& work) {
    const auto t0 = Clock::now();
    work();
    r.add(since(t0));
  };
  const double pair_factor = im.workers.size() < 2 ? 2.0 : 1.0;
  while (true) {
    if (over_budget(0, 0.0)) {
      budget = true;
      break;
    }
    if (stack[k].empty()) {
      if (k == 0) break;
      --k;
      ++out.backtracks;
      continue;
    }
    Node node = std::move(stack[k].back());
    stack[k].pop_back();
    if (!node.evaluated) {
      // A step's first simulation starts whenever time is left (the hard stop bounds it), so
      // that the prediction is measured again: one slow period (the machine busy) would
      // otherwise leave it too high for any later step to start one, and no step would search.
      if (over_budget(1, out.simulations == 0 ? 0.0 : single.predict())) {
        budget = true;
        break;
      }
      timed(single, [&] { evaluate(w0, node, k); });
      ++out.simulations;
    }
    const bool wide = wider_than(node.u, tol);
    if (node.r.ok) {
      bool accept = !wide || node.r.in_reference;
      if (!accept && options_.sensitivity_test) {
        if (over_budget(1, single.predict())) {
          budget = true;
          break;
        }
        accept = !im.sensitive(w0, from(k), node.u, t_end(k));
        ++out.simulations;
      }
      if (accept) {
        accepted[k] = std::move(node.r);
        seq[k] = node.u;
        if (++k == np) {
          found = true;
          break;
        }
        init_stage(k);
        continue;
      }
    } else if (!wide) {
      continue;  // dead end
    }
    // A pair costs about pair_factor simulations; its own last two, measured in an earlier
    // step, are capped by twice that, so that a slow pair long ago does not stop every
    // bisection after it.
    const double pair_predicted =
        pair.last > 0.0 ? std::min(pair.predict(), 2.0 * pair_factor * single.predict())
                        : pair_factor * single.predict();
    if (over_budget(2, pair_predicted)) {
      budget = true;
      break;
    }
    auto [lu, ru] = bisect_input(node.u);
    Node left{lu, false, {}}, right{ru, false, {}};
    timed(pair, [&] {
      im.run_pair([&](Worker& w) { evaluate(w, left, k); },
                  [&](Worker& w) { evaluate(w, right, k); });
    });
    out.simulations += 2;
    auto rank = [](const Node& x) {
      return std::make_pair(x.r.ok ? 0 : 1, x.r.ok ? x.r.key : 0.0);
    };
    Node* better = &left;
    Node* worse = &right;
    if (rank(right) < rank(left)) std::swap(better, worse);
    for (Node* c : {worse, better}) {
      if (c->r.ok || wider_than(c->u, tol)) stack[k].push_back(std::move(*c));
    }
  }
  out.seconds.algorithm1 = since(t_alg1);

  if (found) {
    // Algorithm 2: bisect [u_1] on the upper bound of the interval cost of the whole sequence.
    const auto t_alg2 = Clock::now();
    Impl::SequenceResult best;
    best.ok = true;
    for (int j = 0; j < np; ++j) {
      best.cost += accepted[j].cost;
      for (auto& s : accepted[j].tube.steps) best.tube.steps.push_back(std::move(s));
    }
    std::vector<Interval> u1 =
        options_.refine_start == RefineStart::kFullRange ? problem_.input_limits : seq[0];
    bool u1_proved = options_.refine_start == RefineStart::kAlgorithm1;
    // A refinement evaluates two whole sequences; the first is predicted from Algorithm 1's
    // mean cost per simulation.
    Recent refinement;
    const double per_simulation =
        out.simulations > 0 ? out.seconds.algorithm1 / out.simulations : 0.0;
    auto predicted_refinement = [&] {
      return refinement.last > 0.0 ? refinement.predict() : pair_factor * np * per_simulation;
    };
    while (wider_than(u1, tol) && !over_budget(2 * np, predicted_refinement())) {
      auto [lu, ru] = bisect_input(u1);
      Sequence sl = seq, sr = seq;
      sl[0] = lu;
      sr[0] = ru;
      Impl::SequenceResult rl, rr;
      timed(refinement, [&] {
        im.run_pair([&](Worker& w) { rl = im.evaluate_sequence(w, start, sl, t); },
                    [&](Worker& w) { rr = im.evaluate_sequence(w, start, sr, t); });
      });
      out.simulations += rl.simulations + rr.simulations;
      if (!rl.ok && !rr.ok) break;
      const bool take_left =
          rl.ok && (!rr.ok || rl.cost.hi() < rr.cost.hi() ||
                    (rl.cost.hi() == rr.cost.hi() && rl.cost.mid() <= rr.cost.mid()));
      u1 = take_left ? lu : ru;
      best = std::move(take_left ? rl : rr);
      u1_proved = true;
      ++out.refinements;
    }
    if (u1_proved) seq[0] = u1;
    out.seconds.algorithm2 = since(t_alg2);
    out.status = NmpcStatus::kProved;
    out.proved = true;
    out.inputs = seq;
    out.cost = best.cost;
    out.tube = std::move(best.tube);
    for (int l = 0; l < m; ++l) {
      const Interval& x = seq[0][l];
      double v = x.mid();
      if (options_.applied_input == AppliedInput::kLowerBound) v = x.lo();
      if (options_.applied_input == AppliedInput::kUpperBound) v = x.hi();
      out.applied.push_back(v);
    }
    im.previous = seq;
    out.covered = true;
    out.covered_until = t + static_cast<double>(np) * tc;
    im.proof = Impl::Proof{seq, out.tube, t, 1};
  } else {
    out.status = budget ? NmpcStatus::kBudget : NmpcStatus::kNoProof;
    out.message = budget          ? "budget spent before a proof"
                  : !start_inside ? "the state box is not inside the state limits"
                                  : "no input sequence could be proved safe";
    const auto t_fb = Clock::now();
    bool done = false;
    if (options_.fallback == Fallback::kProvedTail && im.proof) {
      // The last proof covers this period if its horizon lasts and this is the step it expects.
      Impl::Proof& pf = *im.proof;
      const double due = pf.t + static_cast<double>(pf.next) * tc;
      if (pf.next < np && std::fabs(t - due) <= 1e-9 * tc) {
        const std::vector<Interval>& iv = pf.seq[static_cast<std::size_t>(pf.next)];
        for (int l = 0; l < m; ++l) {
          const double v = baseline_plan ? baseline_plan->inputs[0][l] : iv[l].mid();
          out.applied.push_back(std::clamp(v, iv[l].lo(), iv[l].hi()));
        }
        out.covered = true;
        out.covered_until = pf.t + static_cast<double>(np) * tc;
        for (const auto& st : pf.tube.steps) {
          if (st.t_hi > t) out.tube.steps.push_back(st);
        }
        std::ostringstream why;
        why << "; sent the interval of the proof of t = " << pf.t << " s, which covers to "
            << out.covered_until << " s";
        out.message += why.str();
        im.previous.assign(pf.seq.begin() + pf.next, pf.seq.end());
        ++pf.next;
        done = true;
      }
    }
    if (!out.covered) im.proof.reset();
    if (!done && baseline_plan) {
      // The guide's solve, from the same state and warm start: solving again gives the same plan.
      out.applied = baseline_plan->inputs[0];
      im.previous.clear();
      for (const auto& u : baseline_plan->inputs) im.previous.push_back(widen(u));
      done = true;
    }
    if (!done) {
      std::vector<std::vector<double>> warm;
      for (std::size_t j = 1; j < im.previous.size(); ++j) {
        std::vector<double> v;
        for (const auto& x : im.previous[j]) v.push_back(x.mid());
        warm.push_back(v);
      }
      if (!warm.empty()) warm.push_back(warm.back());
      const BaselineResult b = im.baseline.solve(centre, warm);
      out.applied = b.inputs[0];
      im.previous.clear();
      for (const auto& u : b.inputs) im.previous.push_back(widen(u));
    }
    out.seconds.fallback = since(t_fb);
  }
  out.seconds.fallback += baseline_seconds;
  out.seconds.total = since(t_start);
  return out;
}

}  // namespace vnmpc
