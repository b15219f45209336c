#include "model/observer.h"

#include <Eigen/Dense>
#include <chrono>
#include <stdexcept>

namespace vnmpc {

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
  // Continue from the last corrected set when it is the given box at t0 (its correlations, and
  // what the readings taught about the parameters, carry over); otherwise start from the box.
  bool carry = have_state_ && state_.t == t0 && state_.box == box;
  SetState st = carry ? state_ : integrator_.initial(box, params_, t0);
  const ValidatedIntegratorSummary s =
      integrator_.advance(st, params_, input, t1, &out.tube, nullptr, variation);
  out.predicted = st.box;
  out.box = st.box;
  have_state_ = false;
  if (!s.ok()) {
    // Not at t1: the last validated set is at s.t_reached. The box is the readings and that set,
    // and is not proved.
    out.status = ObserverStatus::kIntegratorFailure;
    for (std::size_t j = 0; j < measured_.size(); ++j) out.box[measured_[j]] = readings[j];
  } else if (!correct_with_readings(st, measured_, readings)) {
    out.status = ObserverStatus::kRefuted;
    for (std::size_t j = 0; j < measured_.size(); ++j) out.box[measured_[j]] = readings[j];
  } else {
    out.box = st.box;
    state_ = std::move(st);
    have_state_ = true;
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

ValidatedIntegratorOptions GuaranteedObserver::integrator_options(ValidatedIntegratorOptions o) {
  o.product_symbols = false;
  o.min_order = 0;
  return o;
}

}  // namespace vnmpc
