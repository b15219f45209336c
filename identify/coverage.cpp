#include "identify/coverage.h"

#include <algorithm>
#include <chrono>
#include <deque>
#include <stdexcept>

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
  if (!(max_seconds > 0.0)) return "expected max_seconds > 0";
  if (auto why = integrator.validate(); !why.empty()) return "integrator: " + why;
  return {};
}

namespace {

/// One tube from sample `first` to `last` (or where it stops): the enclosure of component
/// `state` at each sample after `first`; returns the last sample reached.
int run_tube(ValidatedIntegrator& integ, const OeSeries& s, const std::vector<Interval>& params,
             int first, int last, int state, std::vector<Interval>& out,
             const std::vector<Interval>* y0 = nullptr) {
  SetState st = integ.initial(y0 ? *y0 : s.states[static_cast<std::size_t>(first)], params,
                              s.t[static_cast<std::size_t>(first)], true);
  int reached = first;
  for (int i = first + 1; i <= last; ++i) {
    if (!integ
             .advance(st, params, s.inputs[static_cast<std::size_t>(i - 1)],
                      s.t[static_cast<std::size_t>(i)])
             .ok())
      break;
    out[static_cast<std::size_t>(i)] = st.box[static_cast<std::size_t>(state)];
    reached = i;
  }
  return reached;
}

}  // namespace

std::vector<CoverageResult> coverage(const OeProblem& problem, const std::vector<Interval>& params,
                                     const CoverageOptions& o) {
  if (const std::string why = o.validate(); !why.empty())
    throw std::invalid_argument("CoverageOptions: " + why);
  if (problem.model == nullptr || static_cast<int>(params.size()) != problem.model->n_params())
    throw std::invalid_argument("expected a model and a box of its parameters");
  if (o.counted >= static_cast<int>(problem.measured.size()))
    throw std::invalid_argument("expected the counted component among the measured ones");
  const int state = problem.measured[static_cast<std::size_t>(o.counted)];
  ValidatedIntegrator integ(*problem.model, o.integrator);
  std::vector<CoverageResult> results;
  for (const OeSeries& s : problem.series) {
    const auto start = std::chrono::steady_clock::now();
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
    std::vector<bool> counted(static_cast<std::size_t>(n), false);
    if (o.horizon > 0.0 && s.states.size() != s.t.size())
      throw std::invalid_argument("horizon mode needs a state box at every sample (filtered data)");
    if (o.horizon > 0.0) {
      int first = 0;
      while (first + 1 < n) {
        int last = first + 1;
        while (last + 1 < n &&
               s.t[static_cast<std::size_t>(last + 1)] - s.t[static_cast<std::size_t>(first)] <=
                   o.horizon + 1e-12)
          ++last;
        std::vector<Interval> piece(static_cast<std::size_t>(n), Interval::empty());
        const int reached = run_tube(integ, s, params, first, last, state, piece);
        ++r.restarts;
        if (reached < last) ++r.failed_restarts;
        for (int i = first + 1; i <= reached; ++i) {
          r.tube[static_cast<std::size_t>(i)] = piece[static_cast<std::size_t>(i)];
          counted[static_cast<std::size_t>(i)] = true;
        }
        first = last;
      }
      r.t_reached = r.t_end;
    } else {
      // Pieces of the parameter box; a failing piece is bisected along its relatively widest
      // parameter until every piece reaches the end or the budget is spent.
      // A piece is a parameter box and an initial-state box: the pieces cover both.
      struct Piece {
        std::vector<Interval> p;  // parameters, then the initial state
        int reached = 0;
        std::vector<Interval> tube;
      };
      const std::size_t np = params.size();
      std::vector<Interval> whole = params;
      whole.insert(whole.end(), s.states.front().begin(), s.states.front().end());
      std::deque<std::vector<Interval>> todo{whole};
      std::vector<Piece> done;
      int reached_all = n - 1;
      while (!todo.empty()) {
        Piece piece{todo.front(), 0,
                    std::vector<Interval>(static_cast<std::size_t>(n), Interval::empty())};
        todo.pop_front();
        const std::vector<Interval> pp(piece.p.begin(), piece.p.begin() + static_cast<long>(np));
        const std::vector<Interval> y0(piece.p.begin() + static_cast<long>(np), piece.p.end());
        piece.reached = run_tube(integ, s, pp, 0, n - 1, state, piece.tube, &y0);
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const bool can_split = static_cast<int>(done.size() + todo.size()) + 2 <= o.max_pieces &&
                               elapsed < o.max_seconds;
        // Cut the parameter of largest relative width, or the initial-state component of
        // largest width relative to the whole state box's (speeds and angles alike).
        std::size_t j = 0;
        double widest = 0.0;
        for (std::size_t k = 0; k < piece.p.size(); ++k) {
          const double scale = k < np ? piece.p[k].mag() : std::max(1e-3, whole[k].width() * 8.0);
          const double rel = piece.p[k].width() / std::max(1e-300, scale);
          if (rel > widest) widest = rel, j = k;
        }
        if (piece.reached < n - 1 && can_split && widest > 1e-9) {
          auto [lo, hi] = piece.p[j].bisect();
          std::vector<Interval> a = piece.p, b = piece.p;
          a[j] = lo;
          b[j] = hi;
          todo.push_back(a);
          todo.push_back(b);
          continue;
        }
        done.push_back(std::move(piece));
      }
      for (const auto& piece : done) reached_all = std::min(reached_all, piece.reached);
      r.pieces = static_cast<int>(done.size());
      for (int i = 1; i <= reached_all; ++i) {
        Interval u = Interval::empty();
        for (const auto& piece : done) {
          const Interval& b = piece.tube[static_cast<std::size_t>(i)];
          u = u.is_empty() ? b : hull(u, b);
        }
        r.tube[static_cast<std::size_t>(i)] = u;
        counted[static_cast<std::size_t>(i)] = true;
        // Covered when some piece's box meets the reading.
        bool met = false;
        for (const auto& piece : done)
          met |= !intersect(piece.tube[static_cast<std::size_t>(i)],
                            r.reading[static_cast<std::size_t>(i)])
                      .is_empty();
        r.n_q += met ? 1 : 0;
      }
      r.n_t = reached_all;
      r.t_reached = s.t[static_cast<std::size_t>(reached_all)];
    }
    if (o.horizon > 0.0) {
      for (int i = 1; i < n; ++i) {
        if (!counted[static_cast<std::size_t>(i)]) continue;
        ++r.n_t;
        if (!intersect(r.tube[static_cast<std::size_t>(i)], r.reading[static_cast<std::size_t>(i)])
                 .is_empty())
          ++r.n_q;
      }
    }
    r.samples = n - 1;
    r.coverage_percent =
        r.n_t > 0 ? 100.0 * static_cast<double>(r.n_q) / static_cast<double>(r.n_t) : 0.0;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace vnmpc
