#include "identify/coverage.h"

#include "model/expression.h"
#include "model/observer.h"
#include "model/storage_function.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <utility>

namespace vnmpc {

ValidatedIntegratorOptions CoverageOptions::default_integrator() {
  ValidatedIntegratorOptions o = OutputErrorOptions::default_integrator();
  o.remainder_symbol_steps = 64;
  o.max_input_symbols = 64;
  return o;
}

std::string CoverageOptions::validate() const {
  if (!(horizon >= 0.0)) return "expected a horizon >= 0 s";
  if (counted < 0) return "expected a counted component >= 0";
  if (max_pieces < 1) return "expected max_pieces >= 1";
  if (horizon_pieces < 1) return "expected horizon_pieces >= 1";
  if (!(restart_every >= 0.0)) return "expected restart_every >= 0 s";
  if (restart_every > 0.0 && horizon <= 0.0) return "restart_every needs a horizon > 0 s";
  if (!(max_seconds > 0.0)) return "expected max_seconds > 0";
  if (horizon > 0.0 && (checkpoint || resume != nullptr))
    return "checkpoint and resume are for paper mode (no horizon)";
  if (auto why = integrator.validate(); !why.empty()) return "integrator: " + why;
  return {};
}

namespace {

/// A piece of a paving (identify/coverage.h, PavingPiece): a box of the parameters and the
/// initial state, its tube of the counted component over a window of samples (index 0 = the
/// window's first sample; `reached` is an absolute index), and each component's share of the
/// set's width where the tube stopped.
using Piece = PavingPiece;

/// Runs a piece's tube from sample `first` to `last`. A half of a cut piece keeps its parent's tube
/// up to where the parent stopped (sound: the half's solutions are among the parent's), so a piece
/// never reaches less than its parent; its own boxes, tighter, replace the parent's where it
/// gets.
void run_piece(ValidatedIntegrator& integ, const OeSeries& s, std::size_t np, int state, int first,
               int last, Piece& piece) {
  const std::vector<Interval> params(piece.box.begin(), piece.box.begin() + static_cast<long>(np));
  const std::vector<Interval> y0(piece.box.begin() + static_cast<long>(np), piece.box.end());
  SetState st = integ.initial(y0, params, s.t[static_cast<std::size_t>(first)], true);
  int reached = first;
  for (int i = first + 1; i <= last; ++i) {
    if (!integ
             .advance(st, params, s.inputs[static_cast<std::size_t>(i - 1)],
                      s.t[static_cast<std::size_t>(i)], nullptr, nullptr, s.variation_or_null())
             .ok())
      break;
    piece.tube[static_cast<std::size_t>(i - first)] = st.box[static_cast<std::size_t>(state)];
    reached = i;
  }
  piece.reached = std::max(piece.reached, reached);
  // Each component's share of the width of the set where the tube stopped: sum over states of
  // |sensitivity| x radius / the state's radius, over the component's symbol and half of each
  // product symbol it is a factor of.
  piece.share.assign(piece.box.size(), 0.0);
  const std::size_t S = st.symbols.size(), nx = st.box.size();
  auto component = [&](std::size_t c) -> long {
    const int code = st.symbol_param[c];
    if (code >= 0) return code;
    if (code == SetState::kInitialSymbol && st.symbol_state[c] >= 0)
      return static_cast<long>(np) + st.symbol_state[c];
    return -1;
  };
  auto by_id = [&](int id) -> long {
    const auto it = std::lower_bound(st.symbol_id.begin(), st.symbol_id.end(), id);
    return it != st.symbol_id.end() && *it == id ? it - st.symbol_id.begin() : -1;
  };
  for (std::size_t c = 0; c < S; ++c) {
    double w = 0.0;
    for (std::size_t i = 0; i < nx; ++i) {
      const double rad = st.box[i].rad();
      if (rad > 0.0 && std::isfinite(rad))
        w += std::fabs(st.a[i * S + c]) * st.symbols[c].mag() / rad;
    }
    if (!std::isfinite(w)) continue;
    if (const long k = component(c); k >= 0) {
      piece.share[static_cast<std::size_t>(k)] += w;
    } else if (st.symbol_param[c] == SetState::kProductSymbol) {
      for (const int id : st.symbol_factors[c]) {
        const long d = by_id(id);
        const long k = d >= 0 ? component(static_cast<std::size_t>(d)) : -1;
        if (k >= 0) piece.share[static_cast<std::size_t>(k)] += 0.5 * w;
      }
    }
  }
}

/// The component to cut: the largest share of the width where the tube stopped (by_share), or
/// the parameter of largest relative width / initial-state component of largest width relative
/// to the whole state box's; whole.size() if the piece is a point.
std::size_t cut_component(const Piece& piece, const std::vector<Interval>& whole, std::size_t np,
                          bool by_share) {
  std::size_t j = whole.size();
  double best = 0.0;
  if (by_share) {
    for (std::size_t k = 0; k < piece.box.size(); ++k)
      if (piece.share[k] > best && piece.box[k].width() > 0.0) best = piece.share[k], j = k;
    if (j < whole.size()) return j;
  }
  for (std::size_t k = 0; k < piece.box.size(); ++k) {
    const double scale = k < np ? piece.box[k].mag() : std::max(1e-3, whole[k].width() * 8.0);
    const double rel = piece.box[k].width() / std::max(1e-300, scale);
    if (rel > best) best = rel, j = k;
  }
  return best > 1e-9 ? j : whole.size();
}

/// The component to cut for a piece whose tube did not get past its first sample, so that no
/// share says where its width is. A tube cannot start where the model's right-hand side is
/// unbounded over the piece: a division whose denominator holds 0 (a mass matrix that may be
/// singular). So the cut is the one whose halves leave the fewest such divisions, and then the
/// least of them on the far side of 0 (sum over the halves of min(-lo, hi) / width of each
/// denominator holding 0: how far a half is from excluding it), then the narrowest derivatives
/// (widths relative to the whole piece's); the model's graph evaluated in interval arithmetic
/// at the window's first input. whole.size() if the piece is a point.
std::size_t cut_where_tube_cannot_start(const OdeModel& model, const Piece& piece, std::size_t np,
                                        const std::vector<Interval>& input) {
  const ExprGraph& g = model.graph();
  const std::size_t nx = piece.box.size() - np;
  std::vector<Interval> values;
  struct Key {
    int straddling = 0;
    double beyond = 0.0;
    double widths = 0.0;
    bool operator<(const Key& o) const {
      if (straddling != o.straddling) return straddling < o.straddling;
      if (beyond != o.beyond) return beyond < o.beyond;
      return widths < o.widths;
    }
  };
  std::vector<double> ref(nx, 0.0);
  auto evaluate = [&](const std::vector<Interval>& box) {
    g.evaluate(box.data() + np, input.data(), box.data(), values);
    Key key;
    for (const ExprNode& node : g.nodes()) {
      if (node.op != ExprOp::kDiv) continue;
      const Interval& d = values[static_cast<std::size_t>(node.b)];
      if (d.is_empty() || !d.contains(0.0)) continue;
      ++key.straddling;
      const double w = d.width();
      if (std::isfinite(w) && w > 0.0)
        key.beyond += std::min(-d.lo(), d.hi()) / w;
      else
        key.beyond += 0.5;
    }
    for (std::size_t i = 0; i < nx && i < g.outputs().size(); ++i) {
      const double w = values[static_cast<std::size_t>(g.outputs()[i])].width();
      if (std::isfinite(w) && ref[i] > 0.0 && std::isfinite(ref[i])) key.widths += w / ref[i];
    }
    return key;
  };
  evaluate(piece.box);
  for (std::size_t i = 0; i < nx && i < g.outputs().size(); ++i)
    ref[i] = values[static_cast<std::size_t>(g.outputs()[i])].width();
  std::size_t best = piece.box.size();
  Key best_key;
  std::vector<Interval> half(piece.box);
  for (std::size_t k = 0; k < piece.box.size(); ++k) {
    if (!(piece.box[k].width() > 0.0)) continue;
    const auto [lo, hi] = piece.box[k].bisect();
    half[k] = lo;
    const Key a = evaluate(half);
    half[k] = hi;
    const Key b = evaluate(half);
    half[k] = piece.box[k];
    const Key key{a.straddling + b.straddling, a.beyond + b.beyond, a.widths + b.widths};
    if (best == piece.box.size() || key < best_key) best = k, best_key = key;
  }
  return best;
}

/// Contracts a piece's parameters to the certified hull of their part of the identified set (no
/// set: unchanged). False when the set's rows prove the piece holds none of its parameters.
/// With `warm`, the programs start from the bases the piece's parent ended with, and the piece
/// keeps its own for its halves (a few pivots instead of a cold start).
bool contract(const PolytopeHull* set, std::size_t np, Piece& piece, bool warm) {
  if (set == nullptr) return true;
  const ParamBox p(piece.box.begin(), piece.box.begin() + static_cast<long>(np));
  auto bases = warm ? std::make_shared<PolytopeHull::Bases>() : nullptr;
  const ParamBox c = set->hull(p, nullptr, warm ? piece.bases.get() : nullptr, bases.get());
  if (c.size() != np || c[0].is_empty()) return false;
  for (std::size_t j = 0; j < np; ++j) {
    piece.box[j] = intersect(piece.box[j], c[j]);
    if (piece.box[j].is_empty()) return false;
  }
  piece.bases = std::move(bases);
  return true;
}

/// The pieces of one tube from sample `first` to `last`: the box `whole` (parameters, then the
/// initial state) is cut into pieces (they cover it, or with `set` its part of the set) until
/// every piece reaches `last`, there are `max_pieces`, or `max_seconds` have passed since
/// `start`. Each round cuts the pieces that stopped first (as many as there are workers for
/// their halves) and runs the halves in parallel. `round` (may be empty) gets the pieces and the
/// sample the shortest has reached after each round. `warm_lp` (may be null): the bases of the
/// whole box's contraction; each half's contraction then starts from its parent's programs'
/// bases (horizon mode; paper mode's checkpoints do not keep them, and a resumed paving must cut
/// as one run would).
/// `resume` (may be null): start from these pieces, already run (checked by the caller);
/// `checkpoint` (may be empty) gets the pieces after each round and when the paving ends.
template <class Integrators>
std::vector<Piece> pave(
    Integrators& integrators, const OeSeries& s, std::size_t np, int state, int first, int last,
    const std::vector<Interval>& whole, int max_pieces, bool cut_by_share, const PolytopeHull* set,
    std::chrono::steady_clock::time_point start, double max_seconds,
    const std::shared_ptr<const PolytopeHull::Bases>& warm_lp,
    const std::function<void(int, int)>& round = {}, const std::vector<Piece>* resume = nullptr,
    const std::function<void(const std::vector<Piece>&, bool)>& checkpoint = {}) {
  std::vector<Piece> pieces(1);
  pieces[0].box = whole;
  pieces[0].reached = first;
  pieces[0].bases = warm_lp;
  pieces[0].tube.assign(static_cast<std::size_t>(last - first + 1), Interval::empty());
  std::vector<std::size_t> pending{0};
  if (resume != nullptr) {
    pieces = *resume;
    pending.clear();
  }
  const int workers = std::max(1, tbb::this_task_arena::max_concurrency());
  while (true) {
    tbb::parallel_for(std::size_t{0}, pending.size(), [&](std::size_t k) {
      run_piece(*integrators.local(), s, np, state, first, last, pieces[pending[k]]);
    });
    pending.clear();
    std::vector<std::size_t> stopped;
    int shortest = last;
    for (std::size_t k = 0; k < pieces.size(); ++k) {
      if (pieces[k].reached < last) stopped.push_back(k);
      shortest = std::min(shortest, pieces[k].reached);
    }
    if (round) round(static_cast<int>(pieces.size()), shortest);
    if (checkpoint) checkpoint(pieces, false);
    std::stable_sort(stopped.begin(), stopped.end(), [&](std::size_t a, std::size_t b) {
      return pieces[a].reached < pieces[b].reached;
    });
    const int room = max_pieces - static_cast<int>(pieces.size());
    const int cuts = std::min({static_cast<int>(stopped.size()), room, std::max(1, workers / 2)});
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed >= max_seconds || cuts <= 0) break;
    for (int c = 0; c < cuts; ++c) {
      const std::size_t k = stopped[static_cast<std::size_t>(c)];
      // A piece whose tube never left the first sample has no shares to follow.
      const std::size_t j =
          cut_by_share && pieces[k].reached == first
              ? cut_where_tube_cannot_start(integrators.local()->model(), pieces[k], np,
                                            s.inputs[static_cast<std::size_t>(first)])
              : cut_component(pieces[k], whole, np, cut_by_share);
      if (j == whole.size()) continue;  // a point: nothing to cut
      auto [lo, hi] = pieces[k].box[j].bisect();
      Piece a = pieces[k];  // both halves start from the parent's tube (see run_piece)
      Piece b = pieces[k];
      a.box[j] = lo;
      b.box[j] = hi;
      // A cut of a parameter: each half keeps only its part of the identified set. A half the
      // set's rows disprove holds no parameter of it and is dropped. (The pieces are hulls of
      // parts of a convex set, so both halves of a cut meet it and this does not happen with
      // exact bounds; not both, which would prove the parent empty: keep the parent then.)
      const bool keep_a = j >= np || contract(set, np, a, warm_lp != nullptr);
      const bool keep_b = j >= np || contract(set, np, b, warm_lp != nullptr);
      if (!keep_a && !keep_b) continue;
      pieces[k] = std::move(keep_a ? a : b);
      pending.push_back(k);
      if (keep_a && keep_b) {
        pieces.push_back(std::move(b));
        pending.push_back(pieces.size() - 1);
      }
    }
    if (pending.empty()) break;
  }
  if (checkpoint) checkpoint(pieces, true);
  return pieces;
}

/// Checks a checkpoint's paving against this run's box and window.
void check_resumed(const PavingState& state, const std::vector<Interval>& whole, int first,
                   int last) {
  if (state.whole != whole)  // (Interval's ==: the same bounds, or both empty)
    throw std::invalid_argument(
        "the paving to resume was made for another box (parameters, constraints or initial "
        "state differ): its pieces do not cover this one");
  if (state.first != first || state.last != last)
    throw std::invalid_argument("the paving to resume was made for samples " +
                                std::to_string(state.first) + " to " + std::to_string(state.last) +
                                " of its recording, this one runs " + std::to_string(first) +
                                " to " + std::to_string(last));
  if (state.pieces.empty()) throw std::invalid_argument("the paving to resume has no pieces");
  for (std::size_t k = 0; k < state.pieces.size(); ++k) {
    const Piece& q = state.pieces[k];
    bool inside = q.box.size() == whole.size() && q.share.size() == whole.size();
    for (std::size_t j = 0; inside && j < whole.size(); ++j)
      inside = !q.box[j].is_empty() && q.box[j].subset(whole[j]);
    if (!inside || q.reached < first || q.reached > last ||
        q.tube.size() != static_cast<std::size_t>(last - first + 1))
      throw std::invalid_argument("the paving to resume: piece " + std::to_string(k + 1) +
                                  " does not fit its box and window");
  }
}

}  // namespace

std::vector<CoverageResult> coverage(const OeProblem& problem, const std::vector<Interval>& box,
                                     const CoverageOptions& o) {
  if (const std::string why = o.validate(); !why.empty())
    throw std::invalid_argument("CoverageOptions: " + why);
  if (problem.model == nullptr || static_cast<int>(box.size()) != problem.model->n_params())
    throw std::invalid_argument("expected a model and a box of its parameters");
  std::vector<Interval> params = box;
  std::shared_ptr<const PolytopeHull::Bases> root_bases;  // the whole box's contraction's
  if (o.parameter_set != nullptr) {
    Piece whole;
    whole.box = box;
    if (!contract(o.parameter_set, box.size(), whole, true))
      throw std::invalid_argument(
          "the parameter box holds none of its identified set (the set's rows refute every "
          "parameter of it)");
    params = whole.box;
    root_bases = whole.bases;
  }
  if (o.counted >= static_cast<int>(problem.measured.size()))
    throw std::invalid_argument("expected the counted component among the measured ones");
  const int state = problem.measured[static_cast<std::size_t>(o.counted)];
  tbb::enumerable_thread_specific<std::unique_ptr<ValidatedIntegrator>> integrators(
      [&] { return std::make_unique<ValidatedIntegrator>(*problem.model, o.integrator); });
  const std::size_t np = params.size();
  std::vector<CoverageResult> results;
  std::mutex progress_lock;
  for (const OeSeries& s : problem.series) {
    const auto start = std::chrono::steady_clock::now();
    CoverageProgress at;
    at.series = results.size();
    at.t_end = s.t.back();
    auto report = [&] {  // under progress_lock where workers call it
      at.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      o.progress(at);
    };
    CoverageResult r;
    r.source = s.source;
    r.horizon = o.horizon;
    const int n = static_cast<int>(s.t.size());
    r.t = s.t;
    r.t_start = s.t.front();
    r.t_end = s.t.back();
    r.tube.assign(static_cast<std::size_t>(n), Interval::empty());
    for (const auto& reading : s.readings)
      r.reading.push_back(reading[static_cast<std::size_t>(o.counted)]);
    if (o.horizon > 0.0 && !o.observer && s.states.size() != s.t.size())
      throw std::invalid_argument(
          "horizon mode needs a state box at every sample (filtered data) or the observer");
    // The joint tube of a paving over samples first..last: the hull of the pieces' boxes at each
    // sample up to where the shortest piece got; a sample is covered when some piece's box meets
    // its reading. Returns the last sample reached.
    auto join = [&](const std::vector<Piece>& pieces, int first, int last) {
      int reached = last;
      for (const auto& piece : pieces) reached = std::min(reached, piece.reached);
      for (int i = first + 1; i <= reached; ++i) {
        Interval u = Interval::empty();
        bool met = false;
        for (const auto& piece : pieces) {
          const Interval& b = piece.tube[static_cast<std::size_t>(i - first)];
          u = u.is_empty() ? b : hull(u, b);
          met |= !intersect(b, r.reading[static_cast<std::size_t>(i)]).is_empty();
        }
        Interval& joint = r.tube[static_cast<std::size_t>(i)];  // overlapping restarts: the hull
        joint = joint.is_empty() ? u : hull(joint, u);
        ++r.n_t;
        r.n_q += met ? 1 : 0;
      }
      return reached;
    };
    if (o.horizon > 0.0) {
      // A tube of length H from the measured state box every H seconds (or every restart_every
      // seconds, from the first sample at or after each restart time), each cut into at most
      // horizon_pieces pieces where it stops short. The restarts are independent: they run in
      // parallel, and are joined in order.
      std::vector<std::pair<int, int>> windows;
      auto last_of = [&](int first) {
        int last = first + 1;
        while (last + 1 < n &&
               s.t[static_cast<std::size_t>(last + 1)] - s.t[static_cast<std::size_t>(first)] <=
                   o.horizon + 1e-12)
          ++last;
        return last;
      };
      // The restarts' state boxes: each sample's own, or the observer's (Options::observer).
      std::vector<std::vector<Interval>> observed;
      if (o.observer) {
        GuaranteedObserver obs(*problem.model, params, problem.measured, o.integrator);
        ObserverUpdate u = obs.initialise(s.states.front(), s.readings.front());
        r.observed_to = s.t.front();
        for (int i = 0; u.status == ObserverStatus::kOk; ++i) {
          observed.push_back(u.box);
          r.observed_to = s.t[static_cast<std::size_t>(i)];
          if (i + 1 >= n) break;
          const auto k = static_cast<std::size_t>(i);
          u = obs.update(u.box, s.inputs[k], s.t[k], s.t[k + 1], s.readings[k + 1],
                         s.variation_or_null());
        }
        if (u.status != ObserverStatus::kOk)
          r.observer_stop = to_string(u.status) + " after t = " + std::to_string(r.observed_to);
      }
      const auto state_box = [&](int i) -> const std::vector<Interval>& {
        return o.observer ? observed[static_cast<std::size_t>(i)]
                          : s.states[static_cast<std::size_t>(i)];
      };
      // A restart needs a state box that holds: the observer's, as far as it got, or one the
      // filters' speed bounds hold (OeSeries::startable). It starts at the first such sample at
      // or after its time.
      auto startable_from = [&](int first) {
        if (o.observer) return first < static_cast<int>(observed.size()) ? first : n;
        while (first < n && !s.can_start(static_cast<std::size_t>(first))) ++first;
        return first;
      };
      // The samples the restarts should reach (N_t's denominator), whether or not a restart
      // could start: every sample after the first, or with restart_every every (restart, sample)
      // pair of the nominal restart times t0 + k restart_every.
      long expected = n - 1;
      if (o.restart_every > 0.0) {
        expected = 0;
        for (double k = 0.0;; k += 1.0) {
          const double t_k = s.t.front() + k * o.restart_every;
          const int nominal =
              static_cast<int>(std::lower_bound(s.t.begin(), s.t.end(), t_k - 1e-12) - s.t.begin());
          if (nominal + 1 >= n) break;
          expected += last_of(nominal) - nominal;
        }
      }
      if (o.restart_every > 0.0) {
        const double t0 = s.t.front();
        for (double t_k = t0;;) {
          const int first = startable_from(static_cast<int>(
              std::lower_bound(s.t.begin(), s.t.end(), t_k - 1e-12) - s.t.begin()));
          if (first + 1 >= n) break;
          windows.emplace_back(first, last_of(first));
          // The next restart time after this sample's (restart times t0 + k * restart_every).
          const double t_first = s.t[static_cast<std::size_t>(first)];
          double k = std::floor((t_first - t0) / o.restart_every) + 1.0;
          while (t0 + k * o.restart_every <= t_first + 1e-12) k += 1.0;
          t_k = t0 + k * o.restart_every;
        }
      } else {
        for (int first = startable_from(0); first + 1 < n;
             first = startable_from(windows.back().second))
          windows.emplace_back(first, last_of(first));
      }
      std::vector<std::vector<Piece>> pavings(windows.size());
      at.restarts = static_cast<int>(windows.size());
      tbb::parallel_for(std::size_t{0}, windows.size(), [&](std::size_t w) {
        const auto [first, last] = windows[w];
        std::vector<Interval> box(params);
        const std::vector<Interval>& y0 = state_box(first);
        box.insert(box.end(), y0.begin(), y0.end());
        pavings[w] =
            pave(integrators, s, np, state, first, last, box, o.horizon_pieces, o.cut_by_share,
                 o.parameter_set, start, std::numeric_limits<double>::infinity(), root_bases);
        if (o.progress) {
          const std::lock_guard<std::mutex> hold(progress_lock);
          ++at.restarts_done;
          report();
        }
      });
      r.samples = expected;
      for (std::size_t w = 0; w < windows.size(); ++w) {
        const int reached = join(pavings[w], windows[w].first, windows[w].second);
        ++r.restarts;
        r.pieces = std::max(r.pieces, static_cast<int>(pavings[w].size()));
        if (reached < windows[w].second) ++r.failed_restarts;
      }
      r.t_reached = r.t_end;
    } else {
      // From the first sample whose state box the filters' speed bounds hold (the earlier ones
      // are not counted).
      int first = 0;
      while (first + 1 < n && !s.can_start(static_cast<std::size_t>(first))) ++first;
      std::vector<Interval> whole(params);
      const auto& y0 = s.states[static_cast<std::size_t>(first)];
      whole.insert(whole.end(), y0.begin(), y0.end());
      r.t_start = s.t[static_cast<std::size_t>(first)];
      std::function<void(int, int)> round;
      if (o.progress) {
        round = [&](int count, int shortest) {
          at.pieces = count;
          at.t_reached = s.t[static_cast<std::size_t>(shortest)];
          report();
        };
      }
      if (o.resume != nullptr) {
        if (problem.series.size() != 1)
          throw std::invalid_argument("a paving can be resumed for one recording at a time");
        check_resumed(*o.resume, whole, first, n - 1);
      }
      std::function<void(const std::vector<Piece>&, bool)> keep;
      if (o.checkpoint) {
        keep = [&](const std::vector<Piece>& pieces, bool done) {
          o.checkpoint(PavingState{whole, first, n - 1, pieces}, done);
        };
      }
      const std::vector<Piece> pieces =
          pave(integrators, s, np, state, first, n - 1, whole, o.max_pieces, o.cut_by_share,
               o.parameter_set, start, o.max_seconds, nullptr, round,
               o.resume != nullptr ? &o.resume->pieces : nullptr, keep);
      r.pieces = static_cast<int>(pieces.size());
      for (const Piece& piece : pieces)
        r.piece_params.emplace_back(piece.box.begin(), piece.box.begin() + static_cast<long>(np));
      const int reached = join(pieces, first, n - 1);
      r.t_reached = r.bounded_to = s.t[static_cast<std::size_t>(reached)];
      r.samples = n - 1;
      // Past the joint tube, the storage function's level set (Options::storage_bound), from
      // the largest value it takes on the whole box at the start; with its variants for these
      // inputs (each valid alone), the intersection of their boxes.
      const StorageFunction* f = problem.model->storage();
      if (o.storage_bound && reached + 1 < n && f != nullptr && f->applies(params.data())) {
        const auto from = static_cast<std::ptrdiff_t>(first);
        const std::vector<double> t(s.t.begin() + from, s.t.end());
        const std::vector<std::vector<Interval>> u(s.inputs.begin() + from,
                                                   s.inputs.begin() + static_cast<long>(n));
        std::vector<std::unique_ptr<StorageFunction>> variants = f->variants(params.data(), u);
        std::vector<const StorageFunction*> functions{f};
        for (const auto& v : variants) functions.push_back(v.get());
        std::vector<std::vector<double>> levels;
        for (const StorageFunction* g : functions)
          levels.push_back(
              storage_bounds(*g, params.data(), g->value(y0.data(), params.data()).hi(), t, u));
        for (int i = reached + 1; i < n; ++i) {
          Interval b = Interval::entire();
          for (std::size_t g = 0; g < functions.size(); ++g) {
            const double l = levels[g][static_cast<std::size_t>(i - first)];
            if (std::isfinite(l))
              b = intersect(b, functions[g]->level_box(l, params.data(),
                                                       y0.data())[static_cast<std::size_t>(state)]);
          }
          if (b.is_empty() || !b.is_bounded()) break;
          r.tube[static_cast<std::size_t>(i)] = b;
          const bool met = !intersect(b, r.reading[static_cast<std::size_t>(i)]).is_empty();
          ++r.bounded_t;
          r.bounded_q += met ? 1 : 0;
          r.bounded_to = s.t[static_cast<std::size_t>(i)];
          r.bounded_width = std::max(r.bounded_width, b.width());
        }
      }
    }
    r.coverage_percent =
        r.n_t > 0 ? 100.0 * static_cast<double>(r.n_q) / static_cast<double>(r.n_t) : 0.0;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace vnmpc
