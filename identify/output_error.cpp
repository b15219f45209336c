#include "identify/output_error.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <stdexcept>

#include "identify/internal/oe_rows.h"
#include "identify/polytope_hull.h"
#include "model/furuta_pendulum.h"

namespace vnmpc {

std::string to_string(OeStatus status) {
  switch (status) {
    case OeStatus::kConverged:
      return "converged";
    case OeStatus::kPassLimit:
      return "pass-limit";
    case OeStatus::kTimeLimit:
      return "time-limit";
    case OeStatus::kInconsistent:
      return "inconsistent";
    case OeStatus::kNoWindow:
      return "no-window";
  }
  return "?";
}

ValidatedIntegratorOptions OutputErrorOptions::default_integrator() {
  ValidatedIntegratorOptions o;
  o.min_step = 1e-7;
  // Steps end at every sample (the input is held per sample period), where order 6 suffices:
  // the 1 kHz identification recording's output error 2x faster, every bound within 5e-10 of
  // its width (docs/simulation.md, item 6).
  o.min_order = 6;
  // Model errors that vary within a period (OeSeries::variation) are bounded per 2 ms piece.
  o.variation_interval = 0.002;
  return o;
}

std::string OutputErrorOptions::validate() const {
  if (windows.empty()) return "expected at least one window length";
  for (double w : windows) {
    if (!(w > 0.0)) return "expected window lengths > 0 s";
  }
  if (max_passes < 1) return "expected max_passes >= 1";
  if (!(max_seconds > 0.0)) return "expected max_seconds > 0";
  if (!(min_shrink >= 0.0 && min_shrink < 1.0)) return "expected min_shrink in [0, 1)";
  if (max_windows < 0) return "expected max_windows >= 0";
  if (max_boxes < 1) return "expected max_boxes >= 1";
  if (auto why = integrator.validate(); !why.empty()) return "integrator: " + why;
  return {};
}

const FurutaPendulumDisturbed& disturbed_pendulum() {
  static const FurutaPendulumDisturbed model;
  return model;
}

OeProblem pendulum_oe_problem(const std::vector<const Recording*>& recordings,
                              const std::vector<const DerivativeEstimate*>& estimates,
                              const std::vector<double>& model_error, bool varying,
                              bool arm_spring) {
  if (recordings.size() != estimates.size())
    throw std::invalid_argument("expected one estimate per recording");
  if (model_error.size() != 2 || !(model_error[0] >= 0.0) || !(model_error[1] >= 0.0))
    throw std::invalid_argument("expected two model-error allowances >= 0 (N*m)");
  OeProblem p;
  static const FurutaPendulumSpringDisturbed spring_disturbed;
  p.model = arm_spring ? static_cast<const OdeModel*>(&spring_disturbed) : &disturbed_pendulum();
  p.measured = {0, 2};
  const bool voltage =
      !recordings.empty() && recordings[0]->meta.actuator == ActuatorKind::kVoltage;
  for (const Recording* r : recordings) {
    if ((r->meta.actuator == ActuatorKind::kVoltage) != voltage)
      throw std::invalid_argument(r->source + ": expected every recording with the same actuator");
    if (voltage && (r->meta.kt != recordings[0]->meta.kt || r->meta.km != recordings[0]->meta.km ||
                    r->meta.rm != recordings[0]->meta.rm))
      throw std::invalid_argument(r->source +
                                  ": expected the same motor constants in every recording");
  }
  if (voltage) {
    const RecordingMeta& m = recordings[0]->meta;
    if (!(m.kt > 0.0) || !(m.rm > 0.0)) throw std::invalid_argument("expected kt > 0 and rm > 0");
    p.owned = furuta_pendulum_voltage_model(m.kt, m.km, m.rm, arm_spring, true);
    p.model = p.owned.get();
  }
  for (std::size_t r = 0; r < recordings.size(); ++r) {
    const Recording& rec = *recordings[r];
    const DerivativeEstimate& est = *estimates[r];
    const double e1 = rec.meta.angle_error_y1(), e3 = rec.meta.angle_error_y3();
    const double o1 = rec.meta.angle_offset_y1(), o3 = rec.meta.angle_offset_y3();
    const double dt_err = rec.meta.time_uncertainty;
    const Interval w2 = Interval(-model_error[1], model_error[1]);
    const Interval w1 = Interval(-model_error[0], model_error[0]);
    // With `varying`, the model-error torques vary in time as they please within their bounds.
    const double vary1 = voltage ? (Interval(2.0) * Interval(model_error[0]) *
                                    Interval(rec.meta.rm) / Interval(rec.meta.kt))
                                       .hi()
                                 : (Interval(2.0) * Interval(model_error[0])).hi();
    const std::vector<double> variation = {vary1, (Interval(2.0) * Interval(model_error[1])).hi()};
    OeSeries s;
    auto flush = [&] {
      if (s.t.size() >= 2) p.series.push_back(std::move(s));
      s = OeSeries{};
    };
    for (std::size_t k = 0; k < est.t.size(); ++k) {
      if (k > 0 && est.index[k] != est.index[k - 1] + 1) flush();
      const int i = est.index[k];
      if (s.t.empty()) {
        s.source = rec.source;
        if (varying && (variation[0] > 0.0 || variation[1] > 0.0)) s.variation = variation;
      }
      // A reading taken at t + e (|e| <= dt_err) is recorded at t: widen by |dq| dt_err.
      const Interval r1 = Interval(rec.y1[i] + o1) + Interval(-e1, e1) +
                          Interval(-1.0, 1.0) * Interval(est.y1.dq[k].mag() * dt_err);
      const Interval r3 = Interval(rec.y3[i] + o3) + Interval(-e3, e3) +
                          Interval(-1.0, 1.0) * Interval(est.y3.dq[k].mag() * dt_err);
      s.t.push_back(rec.t[i]);
      s.readings.push_back({r1, r3});
      const Interval u = Interval(rec.input[i]) +
                         Interval(-rec.meta.input_uncertainty, rec.meta.input_uncertainty);
      if (voltage) {
        // The arm's model error as a voltage: w1 Rm / kt (rounded outward).
        const Interval wv = w1 * Interval(rec.meta.rm) / Interval(rec.meta.kt);
        s.inputs.push_back({u + wv, w2});
      } else {
        s.inputs.push_back({actuator_torque(rec.meta, u, est.y1.dq[k]) + w1, w2});
      }
      Interval q1 = intersect(est.y1.q[k], r1), q3 = intersect(est.y3.q[k], r3);
      if (q1.is_empty()) q1 = r1;
      if (q3.is_empty()) q3 = r3;
      s.states.push_back({q1, est.y1.dq[k], q3, est.y3.dq[k]});
      if (!est.input_check.at_dq.empty())
        s.startable.push_back(est.input_check.speed_ok(k) ? 1 : 0);
    }
    flush();
  }
  return p;
}

OeProblem pendulum_oe_problem_from_start(const std::vector<const Recording*>& recordings,
                                         const std::vector<Interval>& y0,
                                         const std::vector<double>& model_error, bool varying,
                                         bool arm_spring) {
  if (y0.size() != 4) throw std::invalid_argument("expected an initial box of 4 components");
  // Build it through the filtered-problem builder's conventions, on a pseudo estimate that
  // holds every sample: the states only matter at the start, where y0 is used.
  std::vector<DerivativeEstimate> est(recordings.size());
  std::vector<const DerivativeEstimate*> ep;
  for (std::size_t r = 0; r < recordings.size(); ++r) {
    const Recording& rec = *recordings[r];
    DerivativeEstimate& e = est[r];
    for (std::size_t i = 0; i < rec.t.size(); ++i) {
      e.t.push_back(rec.t[i]);
      e.index.push_back(static_cast<int>(i));
      e.y1.q.push_back(y0[0]);
      // (Speeds within the pendulum's limits widen the readings for time-stamp jitter.)
      e.y1.dq.push_back(i == 0 ? y0[1] : Interval(-52.4, 52.4));
      e.y3.q.push_back(y0[2]);
      e.y3.dq.push_back(i == 0 ? y0[3] : Interval(-100.0, 100.0));
    }
    ep.push_back(&e);
  }
  OeProblem p = pendulum_oe_problem(recordings, ep, model_error, varying, arm_spring);
  for (OeSeries& s : p.series) {
    s.states.resize(1);  // only the start is meaningful
    s.states[0][1] = y0[1];
    s.states[0][3] = y0[3];
  }
  return p;
}

namespace internal {

std::vector<OeWindow> make_windows(const OeProblem& problem, double seconds) {
  std::vector<OeWindow> out;
  for (std::size_t s = 0; s < problem.series.size(); ++s) {
    const OeSeries& series = problem.series[s];
    const auto& t = series.t;
    std::size_t first = 0;
    while (first + 1 < t.size()) {
      if (!series.can_start(first)) {  // the next sample whose state box may start a tube
        ++first;
        continue;
      }
      std::size_t last = first + 1;
      while (last + 1 < t.size() && t[last + 1] - t[first] <= seconds + 1e-12) ++last;
      out.push_back({static_cast<int>(s), static_cast<int>(first), static_cast<int>(last)});
      first = last;
    }
  }
  return out;
}

OeWindowRows window_rows(const OeProblem& problem, const OeWindow& w,
                         const std::vector<Interval>& params, ValidatedIntegrator& integrator,
                         bool keep_remainder) {
  const OeSeries& s = problem.series[static_cast<std::size_t>(w.series)];
  const OdeModel& model = *problem.model;
  const int n = model.n_states();
  const int np = model.n_params();
  OeWindowRows out;
  SetState st = integrator.initial(s.states[static_cast<std::size_t>(w.first)], params,
                                   s.t[static_cast<std::size_t>(w.first)], true);
  // The initial-state symbols, in state order: the columns of H, and their deviation boxes.
  std::vector<int> state_col(static_cast<std::size_t>(n), -1);
  std::vector<Interval> y0_dev;
  for (std::size_t c = 0; c < st.symbols.size(); ++c) {
    if (st.symbol_param[c] == SetState::kInitialSymbol) {
      state_col[static_cast<std::size_t>(st.symbol_state[c])] = static_cast<int>(y0_dev.size());
      y0_dev.push_back(st.symbols[c]);
    }
  }
  const int k = static_cast<int>(y0_dev.size());
  std::vector<double> p_hat;
  for (const auto& x : params) p_hat.push_back(x.mid());
  // Raw rows: G (np), H (k), R (interval) per measured component and sample.
  std::vector<std::vector<double>> g, h;
  std::vector<Interval> rhs;
  std::vector<double> times;
  for (int i = w.first + 1; i <= w.last; ++i) {
    const ValidatedIntegratorSummary sum = integrator.advance(
        st, params, s.inputs[static_cast<std::size_t>(i - 1)], s.t[static_cast<std::size_t>(i)],
        nullptr, nullptr, s.variation_or_null());
    if (!sum.ok()) {
      out.completed = false;
      break;
    }
    const int sc = static_cast<int>(st.symbols.size());
    for (std::size_t j = 0; j < problem.measured.size(); ++j) {
      const int mj = problem.measured[j];
      std::vector<double> gr(static_cast<std::size_t>(np), 0.0),
          hr(static_cast<std::size_t>(k), 0.0);
      Interval e(0.0);
      for (int c = 0; c < sc; ++c) {
        const double a = st.a[static_cast<std::size_t>(mj) * sc + c];
        const int code = st.symbol_param[static_cast<std::size_t>(c)];
        if (code >= 0) {
          gr[static_cast<std::size_t>(code)] += a;
        } else if (code == SetState::kInitialSymbol) {
          hr[static_cast<std::size_t>(state_col[static_cast<std::size_t>(st.symbol_state[c])])] +=
              a;
        } else if (keep_remainder) {
          e += Interval(a) * st.symbols[static_cast<std::size_t>(c)];
        }
      }
      if (keep_remainder) {
        for (int l = 0; l < n; ++l)
          e += Interval(st.b[static_cast<std::size_t>(mj * n + l)]) *
               st.r[static_cast<std::size_t>(l)];
      }
      // reading in c + G dp + H dy0 + e  =>  G dp + H dy0 in reading - c - e
      rhs.push_back(s.readings[static_cast<std::size_t>(i)][j] -
                    Interval(st.center[static_cast<std::size_t>(mj)]) - e);
      g.push_back(std::move(gr));
      h.push_back(std::move(hr));
      times.push_back(s.t[static_cast<std::size_t>(i)]);
    }
  }
  const int m = static_cast<int>(rhs.size());
  if (m <= k) return out;
  // lambda_i = e_i - H_i (H^T H)^-1 H^T: combinations free of the initial state.
  Eigen::MatrixXd hm(m, std::max(k, 1));
  hm.setZero();
  for (int i = 0; i < m; ++i)
    for (int c = 0; c < k; ++c)
      hm(i, c) = h[static_cast<std::size_t>(i)][static_cast<std::size_t>(c)];
  Eigen::MatrixXd proj = Eigen::MatrixXd::Zero(m, std::max(k, 1));  // H (H^T H)^-1
  if (k > 0) {
    const Eigen::MatrixXd hth = hm.transpose() * hm;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(hth);
    proj = ldlt.solve(hm.transpose()).transpose();
    if (!proj.allFinite()) return out;
  }
  std::vector<Interval> a(static_cast<std::size_t>(np)), hres(static_cast<std::size_t>(k));
  for (int i = 0; i < m; ++i) {
    std::fill(a.begin(), a.end(), Interval(0.0));
    std::fill(hres.begin(), hres.end(), Interval(0.0));
    Interval r(0.0);
    for (int q = 0; q < m; ++q) {
      double lam = q == i ? 1.0 : 0.0;
      if (k > 0) lam -= proj.row(i).dot(hm.row(q));
      if (lam == 0.0) continue;
      const Interval l(lam);
      for (int j = 0; j < np; ++j) {
        const double gq = g[static_cast<std::size_t>(q)][static_cast<std::size_t>(j)];
        if (gq != 0.0) a[static_cast<std::size_t>(j)] += l * Interval(gq);
      }
      for (int c = 0; c < k; ++c) {
        const double hq = h[static_cast<std::size_t>(q)][static_cast<std::size_t>(c)];
        if (hq != 0.0) hres[static_cast<std::size_t>(c)] += l * Interval(hq);
      }
      r += l * rhs[static_cast<std::size_t>(q)];
    }
    // lambda^T H is 0 up to rounding: what is left times the initial-state box stays an
    // interval.
    for (int c = 0; c < k; ++c)
      r -= hres[static_cast<std::size_t>(c)] * y0_dev[static_cast<std::size_t>(c)];
    // a (p - p_hat) in r  =>  a p + b in {0} with b = -(r + a p_hat).
    Interval shift(0.0);
    for (int j = 0; j < np; ++j)
      shift += a[static_cast<std::size_t>(j)] * Interval(p_hat[static_cast<std::size_t>(j)]);
    IdmRow row;
    row.a = a;
    row.b = -(r + shift);
    row.a_center = a;
    row.b_center = row.b;
    row.equation = 2;
    row.sample = i;
    row.source = s.source;
    row.t = times[static_cast<std::size_t>(i)];
    out.rows.push_back(std::move(row));
  }
  return out;
}

}  // namespace internal

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

ParamBox intersect_box(const ParamBox& a, const ParamBox& b) {
  ParamBox out(a.size());
  for (std::size_t j = 0; j < a.size(); ++j) out[j] = intersect(a[j], b[j]);
  return out;
}

bool is_empty(const ParamBox& b) {
  return std::any_of(b.begin(), b.end(), [](const Interval& x) { return x.is_empty(); });
}

}  // namespace

ParamBox output_error_hull(const OeProblem& problem, const ParamBox& prior, const IdmData* idm,
                           const std::vector<double>& idm_eps, const OutputErrorOptions& options,
                           OutputErrorSummary& summary,
                           const std::function<void(const OePass&)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  if (const std::string why = options.validate(); !why.empty())
    throw std::invalid_argument("OutputErrorOptions: " + why);
  if (problem.model == nullptr || static_cast<int>(prior.size()) != problem.model->n_params())
    throw std::invalid_argument("expected a model and a prior of its parameters");
  for (const auto& x : prior) {
    if (x.is_empty() || !x.is_bounded()) throw std::invalid_argument("expected a bounded prior");
  }
  summary = {};
  const std::vector<double> eps{idm_eps.size() > 0 ? idm_eps[0] : 0.0,
                                idm_eps.size() > 1 ? idm_eps[1] : 0.0, 0.0};
  tbb::enumerable_thread_specific<std::unique_ptr<ValidatedIntegrator>> integrators(
      [&] { return std::make_unique<ValidatedIntegrator>(*problem.model, options.integrator); });
  IdmData names;
  for (const auto& v : problem.model->params()) names.param_names.push_back(v.name);

  // One pass on one box: the rows of the windows, then the certified hull with the IDM rows.
  auto pass_on = [&](const ParamBox& box, double window, OePass& pass) {
    std::vector<internal::OeWindow> windows = internal::make_windows(problem, window);
    if (options.max_windows > 0 && static_cast<int>(windows.size()) > options.max_windows) {
      std::vector<internal::OeWindow> picked;
      for (int i = 0; i < options.max_windows; ++i)
        picked.push_back(windows[static_cast<std::size_t>(
            static_cast<double>(i) * static_cast<double>(windows.size()) / options.max_windows)]);
      windows = std::move(picked);
    }
    std::vector<internal::OeWindowRows> parts(windows.size());
    tbb::parallel_for(std::size_t{0}, windows.size(), [&](std::size_t i) {
      parts[i] = internal::window_rows(problem, windows[i], box, *integrators.local());
    });
    IdmData data = names;
    if (idm != nullptr) data.rows = idm->rows;
    pass.window = window;
    pass.windows = static_cast<int>(windows.size());
    for (auto& part : parts) {
      pass.failed += part.completed ? 0 : 1;
      pass.rows += static_cast<int>(part.rows.size());
      for (auto& r : part.rows) data.rows.push_back(std::move(r));
    }
    const PolytopeHull hull(data, eps);
    return intersect_box(hull.hull(box), box);
  };

  // SIVIA over the prior: a box whose tubes mostly fail is bisected; each box is re-linearised
  // until it stops shrinking; a box proved empty is dropped; the answer is the hull of the rest.
  struct Work {
    ParamBox box;
    std::size_t window = 0;
  };
  std::deque<Work> work{{prior, 0}};
  std::vector<ParamBox> kept;
  int passes = 0, boxes = 0;
  bool timed_out = false;
  while (!work.empty()) {
    Work w = std::move(work.front());
    work.pop_front();
    ++boxes;
    bool dropped = false, split = false;
    while (true) {
      if (seconds_since(start) > options.max_seconds || passes >= options.max_passes) {
        timed_out = true;
        break;
      }
      OePass pass;
      const auto t0 = std::chrono::steady_clock::now();
      const ParamBox next = pass_on(w.box, options.windows[w.window], pass);
      ++passes;
      pass.seconds = seconds_since(t0);
      pass.box = next;
      summary.passes.push_back(pass);
      if (progress) progress(pass);
      if (is_empty(next)) {
        dropped = true;
        break;
      }
      double shrink = 0.0;
      for (std::size_t j = 0; j < next.size(); ++j) {
        if (w.box[j].width() > 0.0)
          shrink = std::max(shrink, 1.0 - next[j].width() / w.box[j].width());
      }
      w.box = next;
      const bool mostly_failed = pass.windows == 0 || 2 * pass.failed > pass.windows;
      if (shrink >= options.min_shrink) continue;
      if (mostly_failed) {
        split = static_cast<int>(kept.size() + work.size()) + 2 <= options.max_boxes;
        break;
      }
      if (w.window + 1 < options.windows.size()) {
        ++w.window;
        continue;
      }
      break;
    }
    if (dropped) continue;
    if (split) {
      // Bisect the relatively widest parameter.
      std::size_t j = 0;
      double best = -1.0;
      for (std::size_t i = 0; i < w.box.size(); ++i) {
        const double rel = w.box[i].width() / std::max(1e-300, w.box[i].mag());
        if (rel > best) best = rel, j = i;
      }
      auto [lo, hi] = w.box[j].bisect();
      Work a = w, b = w;
      a.box[j] = lo;
      b.box[j] = hi;
      work.push_back(std::move(a));
      work.push_back(std::move(b));
      continue;
    }
    kept.push_back(std::move(w.box));
    if (timed_out) {
      for (auto& rest : work) kept.push_back(std::move(rest.box));
      work.clear();
    }
  }
  summary.seconds = seconds_since(start);
  summary.boxes = boxes;
  if (kept.empty()) {
    summary.status = OeStatus::kInconsistent;
    summary.message = "no parameter of the prior is consistent with the angles";
    ParamBox empty(prior.size(), Interval::empty());
    return empty;
  }
  ParamBox out = kept.front();
  for (const auto& b : kept)
    for (std::size_t j = 0; j < out.size(); ++j) out[j] = hull(out[j], b[j]);
  summary.kept = static_cast<int>(kept.size());
  summary.status =
      timed_out ? (passes >= options.max_passes ? OeStatus::kPassLimit : OeStatus::kTimeLimit)
                : OeStatus::kConverged;
  return out;
}

double minimal_model_error(const IdmData& data, const ParamBox& prior, int equation,
                           const std::vector<double>& others) {
  auto consistent = [&](double e) {
    std::vector<double> eps = others;
    eps.resize(std::max<std::size_t>(eps.size(), 2), 0.0);
    eps[static_cast<std::size_t>(equation)] = e;
    const PolytopeHull hull(data, eps);
    const ParamBox h = hull.hull(prior);
    return !std::any_of(h.begin(), h.end(), [](const Interval& x) { return x.is_empty(); });
  };
  if (consistent(0.0)) return 0.0;
  double lo = 0.0, hi = 1e-3;
  while (!consistent(hi)) {
    lo = hi;
    hi *= 2.0;
    if (hi > 1e3) return hi;  // nothing reasonable makes them consistent
  }
  while (hi - lo > std::max(1e-6, 0.01 * hi)) {
    const double mid = 0.5 * (lo + hi);
    (consistent(mid) ? hi : lo) = mid;
  }
  return hi;
}

}  // namespace vnmpc
