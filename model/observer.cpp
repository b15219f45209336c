#include "model/observer.h"

#include "model/expression.h"

#include <Eigen/Dense>
#include <chrono>
#include <stdexcept>
#include <utility>

namespace vnmpc {

namespace {
std::vector<Interval> hull_of(const std::vector<Interval>& a, const std::vector<Interval>& b) {
  std::vector<Interval> out(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out[i] = hull(a[i], b[i]);
  return out;
}
}  // namespace

std::vector<std::pair<int, int>> measured_rates(const OdeModel& model,
                                                const std::vector<int>& measured) {
  std::vector<std::pair<int, int>> out;
  const ExprGraph& g = model.graph();
  for (int i : measured) {
    if (i < 0 || static_cast<std::size_t>(i) >= g.outputs().size()) continue;
    const int id = g.outputs()[static_cast<std::size_t>(i)];
    if (id < 0) continue;
    const ExprNode& node = g.nodes()[static_cast<std::size_t>(id)];
    if (node.op == ExprOp::kState && node.index != i) out.emplace_back(i, node.index);
  }
  return out;
}

bool bound_rates_by_differences(const OdeModel& model, const std::vector<Interval>& params,
                                const std::vector<std::pair<int, int>>& rates,
                                const std::vector<Interval>& before,
                                const std::vector<Interval>& input, double t0, double t1,
                                const Tube& tube, std::vector<Interval>& box) {
  if (rates.empty() || tube.steps.empty() || !(t1 > t0)) return true;
  // The tube must cover [t0, t1] step after step (it does when the prediction reached t1).
  if (tube.steps.front().t_lo != t0 || tube.steps.back().t_hi != t1) return true;
  for (std::size_t k = 1; k < tube.steps.size(); ++k)
    if (tube.steps[k].t_lo != tube.steps[k - 1].t_hi) return true;
  // An input that varies within the period (ValidatedIntegrator::advance's `variation`) still
  // lies in `input` at every time, and the tube's step boxes hold the trajectory it drives.
  const std::size_t n = box.size();
  std::vector<Interval> integral(n, Interval(0.0)), dy(n);
  const Interval from(t0);
  for (const TubeStep& step : tube.steps) {
    model.rhs(step.all.data(), input.data(), params.data(), dy.data());
    // int over the step of (s - t0) ds, outward.
    const Interval a = Interval(step.t_lo) - from, b = Interval(step.t_hi) - from;
    const Interval weight = (sqr(b) - sqr(a)) * Interval(0.5);
    for (const auto& [i, j] : rates)
      integral[static_cast<std::size_t>(j)] += dy[static_cast<std::size_t>(j)] * weight;
  }
  const Interval period = Interval(t1) - from;
  for (const auto& [i, j] : rates) {
    const auto si = static_cast<std::size_t>(i), sj = static_cast<std::size_t>(j);
    const Interval rate = (box[si] - before[si] + integral[sj]) / period;
    box[sj] = intersect(box[sj], rate);
    if (box[sj].is_empty()) return false;
  }
  return true;
}

std::string to_string(ObserverStatus status) {
  switch (status) {
    case ObserverStatus::kOk:
      return "ok";
    case ObserverStatus::kRefuted:
      return "refuted";
    case ObserverStatus::kIntegratorFailure:
      return "integrator-failure";
  }
  return "?";
}

GuaranteedObserver::GuaranteedObserver(const OdeModel& model, std::vector<Interval> params,
                                       std::vector<int> measured,
                                       ValidatedIntegratorOptions options)
    : model_(model),
      params_(std::move(params)),
      measured_(std::move(measured)),
      integrator_(model, integrator_options(options)) {
  if (static_cast<int>(params_.size()) != model.n_params())
    throw std::invalid_argument("expected " + std::to_string(model.n_params()) + " parameters");
  for (int j : measured_) {
    if (j < 0 || j >= model.n_states())
      throw std::invalid_argument("expected measured state indices in 0.." +
                                  std::to_string(model.n_states() - 1) + ", got " +
                                  std::to_string(j));
  }
  rates_ = measured_rates(model, measured_);
}

ObserverUpdate GuaranteedObserver::initialise(const std::vector<Interval>& prior,
                                              const std::vector<Interval>& readings) const {
  if (prior.size() != static_cast<std::size_t>(model_.n_states()) ||
      readings.size() != measured_.size())
    throw std::invalid_argument("expected a prior of every state and one reading per sensor");
  ObserverUpdate out;
  out.predicted = prior;
  out.box = prior;
  for (std::size_t j = 0; j < measured_.size(); ++j) {
    const Interval both = intersect(prior[measured_[j]], readings[j]);
    if (both.is_empty()) {
      out.status = ObserverStatus::kRefuted;
      out.box[measured_[j]] = readings[j];
    } else {
      out.box[measured_[j]] = both;
    }
  }
  return out;
}

bool correct_with_readings(SetState& st, const std::vector<int>& measured,
                           const std::vector<Interval>& readings) {
  std::vector<Interval>& box = st.box;
  const int n = static_cast<int>(st.center.size());
  const int s = static_cast<int>(st.symbols.size());
  // Variables: the s symbols, then the n remainder components; coefficient rows per state.
  std::vector<Interval> v(st.symbols);
  v.insert(v.end(), st.r.begin(), st.r.end());
  const int nv = s + n;
  auto coef = [&](int i, int c) {
    return c < s ? st.a[static_cast<std::size_t>(i) * s + c]
                 : st.b[static_cast<std::size_t>(i) * n + (c - s)];
  };
  std::vector<Interval> term(nv), prefix(nv + 1), suffix(nv + 1);
  for (int pass = 0; pass < 3; ++pass) {
    for (std::size_t j = 0; j < measured.size(); ++j) {
      const int i = measured[j];
      const Interval target = intersect(readings[j], box[i]);
      if (target.is_empty()) return false;
      for (int c = 0; c < nv; ++c) term[c] = Interval(coef(i, c)) * v[c];
      prefix[0] = Interval(st.center[i]);
      for (int c = 0; c < nv; ++c) prefix[c + 1] = prefix[c] + term[c];
      suffix[nv] = Interval(0.0);
      for (int c = nv - 1; c >= 0; --c) suffix[c] = suffix[c + 1] + term[c];
      if (intersect(prefix[nv], target).is_empty()) return false;
      for (int c = 0; c < nv; ++c) {
        const double a = coef(i, c);
        if (a == 0.0 || v[c].is_point()) continue;
        // a v_c = target - (everything else)
        const Interval rest = prefix[c] + suffix[c + 1];
        const Interval narrowed = intersect(v[c], (target - rest) / Interval(a));
        if (narrowed.is_empty()) return false;
        v[c] = narrowed;
      }
    }
  }
  // Each component on the contracted variables.
  for (int i = 0; i < n; ++i) {
    Interval y(st.center[i]);
    for (int c = 0; c < nv; ++c) y += Interval(coef(i, c)) * v[c];
    Interval both = intersect(box[i], y);
    if (both.is_empty()) return false;
    box[i] = both;
  }
  // And through the readings directly: for any lambda, the identity
  //   y_i = c_i + sum_j lambda_j (y_mj - c_mj) + sum_c (coef_ic - sum_j lambda_j coef_mj,c) v_c
  // holds, with y_mj in its reading. lambda is the least-squares fit of row i by the measured
  // rows (weighted by the variables' radii), so the last sum is what the readings cannot explain:
  // a speed correlated with an angle is bounded by that angle's reading.
  const int nm = static_cast<int>(measured.size());
  if (nm > 0) {
    Eigen::MatrixXd g(nv, nm);
    for (int c = 0; c < nv; ++c)
      for (int j = 0; j < nm; ++j) g(c, j) = coef(measured[j], c) * v[c].rad();
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr = g.colPivHouseholderQr();
    Eigen::VectorXd row(nv);
    for (int i = 0; i < n; ++i) {
      for (int c = 0; c < nv; ++c) row(c) = coef(i, c) * v[c].rad();
      const Eigen::VectorXd lambda = qr.solve(row);
      if (!lambda.allFinite()) continue;
      Interval y(st.center[i]);
      for (int j = 0; j < nm; ++j) {
        if (lambda(j) == 0.0) continue;
        const int mj = measured[j];
        y += Interval(lambda(j)) * (intersect(readings[j], box[mj]) - Interval(st.center[mj]));
      }
      for (int c = 0; c < nv; ++c) {
        Interval k(coef(i, c));
        for (int j = 0; j < nm; ++j) {
          if (lambda(j) != 0.0) k -= Interval(lambda(j)) * Interval(coef(measured[j], c));
        }
        y += k * v[c];
      }
      const Interval both = intersect(box[i], y);
      if (both.is_empty()) return false;
      box[i] = both;
    }
  }
  for (std::size_t j = 0; j < measured.size(); ++j) {
    const Interval both = intersect(box[measured[j]], readings[j]);
    if (both.is_empty()) return false;
    box[measured[j]] = both;
  }
  for (int c = 0; c < s; ++c) st.symbols[c] = v[c];
  for (int l = 0; l < n; ++l) st.r[l] = v[s + l];
  return true;
}

ObserverUpdate GuaranteedObserver::update(const std::vector<Interval>& box,
                                          const std::vector<Interval>& input, double t0, double t1,
                                          const std::vector<Interval>& readings,
                                          const std::vector<double>* variation) {
  const auto start = std::chrono::steady_clock::now();
  if (readings.size() != measured_.size())
    throw std::invalid_argument("expected one reading per sensor");
  ObserverUpdate out;
  // Two predictions when the last corrected set is the given box's at t0: from that set (its
  // correlations, and what the readings taught about the parameters, carry over) and afresh
  // from the box (its symbols new). A carried set can degrade while a fresh one stays narrow,
  // or the other way round (the closed loop of a 5 % box: y4 within +-288 rad/s carried, +-0.1
  // afresh). Each holds the true state, so their intersection does.
  struct Attempt {
    SetState st;
    Tube tube;
    bool ok = false;          // validated to t1
    bool consistent = false;  // and its correction by the readings is not empty
    std::vector<Interval> predicted;
  };
  auto attempt = [&](SetState from) {
    Attempt a;
    a.st = std::move(from);
    a.ok = integrator_.advance(a.st, params_, input, t1, &a.tube, nullptr, variation).ok();
    a.predicted = a.st.box;
    if (a.ok) a.consistent = correct_with_readings(a.st, measured_, readings);
    return a;
  };
  std::vector<Attempt> tries;
  const bool carry = have_state_ && state_.t == t0 && last_box_ == box;
  if (carry) tries.push_back(attempt(state_));
  if (!carry || afresh_) tries.push_back(attempt(integrator_.initial(box, params_, t0)));
  have_state_ = false;
  const Attempt* refuting = nullptr;
  std::vector<const Attempt*> good;
  for (const Attempt& a : tries) {
    if (a.ok && !a.consistent) refuting = &a;
    if (a.ok && a.consistent) good.push_back(&a);
  }
  auto refute = [&](const Attempt& a) {
    out.status = ObserverStatus::kRefuted;
    out.predicted = a.predicted;
    out.box = a.predicted;
    out.tube = a.tube;
    for (std::size_t j = 0; j < measured_.size(); ++j) out.box[measured_[j]] = readings[j];
  };
  if (refuting) {
    // A validated prediction that no reading agrees with: the model is refuted.
    refute(*refuting);
  } else if (good.empty()) {
    const Attempt& fresh = tries.back();
    if (max_pieces_ > 1 && split_update(box, input, t0, t1, readings, variation, out)) {
      // Split: out is the hull of the pieces (see split_update).
    } else {
      // Not at t1: the last validated set is at the time reached. The box is the readings and
      // that set, and is not proved.
      out.status = ObserverStatus::kIntegratorFailure;
      out.predicted = fresh.predicted;
      out.box = fresh.predicted;
      out.tube = fresh.tube;
      for (std::size_t j = 0; j < measured_.size(); ++j) out.box[measured_[j]] = readings[j];
    }
  } else {
    out.box = good[0]->st.box;
    out.predicted = good[0]->predicted;
    bool empty = false;
    for (std::size_t k = 1; k < good.size(); ++k) {
      for (std::size_t i = 0; i < out.box.size(); ++i) {
        out.box[i] = intersect(out.box[i], good[k]->st.box[i]);
        out.predicted[i] = intersect(out.predicted[i], good[k]->predicted[i]);
        empty |= out.box[i].is_empty();
      }
    }
    // And each speed from its angle's difference over the period, through every tube that
    // reached t1 (each holds the true trajectory).
    for (std::size_t k = 0; k < good.size() && !empty && rates_enabled_; ++k)
      empty = !bound_rates_by_differences(model_, params_, rates_, box, input, t0, t1,
                                          good[k]->tube, out.box);
    if (empty) {
      // Enclosures of the true state with nothing in common (the two predictions, or one and
      // the speeds' bound): refuted.
      refute(*good.back());
    } else {
      // Carry the set whose box is narrower, relative to the two (sum of width shares).
      const Attempt* keep = good[0];
      if (good.size() > 1) {
        double share[2] = {0.0, 0.0};
        for (std::size_t i = 0; i < out.box.size(); ++i) {
          const double w0 = good[0]->st.box[i].width(), w1 = good[1]->st.box[i].width();
          const double w = std::max(w0, w1);
          if (w > 0.0) share[0] += w0 / w, share[1] += w1 / w;
        }
        if (share[1] < share[0]) keep = good[1];
      }
      out.status = ObserverStatus::kOk;
      out.tube = keep->tube;
      state_ = keep->st;
      last_box_ = out.box;
      have_state_ = true;
    }
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

bool GuaranteedObserver::split_update(const std::vector<Interval>& box,
                                      const std::vector<Interval>& input, double t0, double t1,
                                      const std::vector<Interval>& readings,
                                      const std::vector<double>* variation, ObserverUpdate& out) {
  // Pieces of the box at t0, each bisected along its widest component while its prediction
  // fails, up to max_pieces_ in all. The true state lies in one piece, so it lies in the hull
  // of the pieces whose corrected sets are not empty.
  std::vector<std::vector<Interval>> todo{box};
  int pieces = 1;
  std::vector<Interval> hull_box, hull_predicted;
  Tube tube;
  while (!todo.empty()) {
    std::vector<Interval> piece = std::move(todo.back());
    todo.pop_back();
    SetState st = integrator_.initial(piece, params_, t0);
    Tube piece_tube;
    const ValidatedIntegratorSummary s =
        integrator_.advance(st, params_, input, t1, &piece_tube, nullptr, variation);
    if (!s.ok()) {
      if (pieces >= max_pieces_) return false;
      std::size_t w = 0;
      for (std::size_t i = 1; i < piece.size(); ++i)
        if (piece[i].width() > piece[w].width()) w = i;
      if (!(piece[w].width() > 0.0)) return false;
      auto [lo, hi] = piece[w].bisect();
      std::vector<Interval> other = piece;
      piece[w] = lo;
      other[w] = hi;
      todo.push_back(std::move(piece));
      todo.push_back(std::move(other));
      ++pieces;
      continue;
    }
    const std::vector<Interval> predicted = st.box;
    for (auto& step : piece_tube.steps) tube.steps.push_back(std::move(step));
    hull_predicted = hull_predicted.empty() ? predicted : hull_of(hull_predicted, predicted);
    if (!correct_with_readings(st, measured_, readings)) continue;  // this piece is refuted
    hull_box = hull_box.empty() ? st.box : hull_of(hull_box, st.box);
  }
  out.pieces = pieces;
  out.predicted = hull_predicted;
  out.tube = std::move(tube);
  if (hull_box.empty()) {
    out.status = ObserverStatus::kRefuted;
    out.box = hull_predicted;
    for (std::size_t j = 0; j < measured_.size(); ++j) out.box[measured_[j]] = readings[j];
  } else {
    out.status = ObserverStatus::kOk;
    out.box = hull_box;
  }
  return true;
}

ValidatedIntegratorOptions GuaranteedObserver::integrator_options(ValidatedIntegratorOptions o) {
  o.product_symbols = false;
  o.min_order = 0;
  return o;
}

}  // namespace vnmpc
