#include "identify/integral_rows.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "identify/output_error.h"
#include "model/furuta_pendulum.h"

namespace vnmpc {

std::string IntegralRowOptions::validate() const {
  for (double w : windows)
    if (!(w > 0.0) || !std::isfinite(w)) return "integral windows: expected lengths > 0 (s)";
  if (!(stride > 0.0) || !std::isfinite(stride)) return "integral stride: expected > 0";
  if (!(margin >= 1.0) || !std::isfinite(margin)) return "integral margin: expected >= 1";
  if (!(allowance_margin >= 1.0) || !std::isfinite(allowance_margin))
    return "integral allowance margin: expected >= 1";
  for (double a : held_acceleration)
    if (!(a >= 0.0) || !std::isfinite(a))
      return "held-input acceleration: expected bounds >= 0 (rad/s^2; 0: automatic)";
  if (!(held_margin >= 1.0) || !std::isfinite(held_margin))
    return "held-input acceleration margin: expected >= 1";
  return {};
}

namespace {

// The recording's largest filtered |ddq| bound per joint, and the jerk bounds between samples
// (Bernstein's inequality: 2 pi cutoff times margin times that bound; see the header).
struct RecordingBounds {
  double a1 = 0.0, a2 = 0.0;  // max |ddq1|, |ddq2| at the samples
  double j1 = 0.0, j2 = 0.0;  // |dddq1|, |dddq2| between them
};

RecordingBounds recording_bounds(const DerivativeEstimate& est, double margin) {
  RecordingBounds b;
  for (std::size_t k = 0; k < est.t.size(); ++k) {
    b.a1 = std::max(b.a1, est.y1.ddq[k].mag());
    b.a2 = std::max(b.a2, est.y3.ddq[k].mag());
  }
  // Rounded up by a relative slack (these feed error terms, not coefficients).
  const double bernstein =
      2.0 * 3.141592653589794 * est.cutoff_hz * margin * (1.0 + 1e-12) * (1.0 + 1e-12);
  b.j1 = bernstein * b.a1;
  b.j2 = bernstein * b.a2;
  return b;
}

Interval plus_minus(double e) {
  const Interval x = Interval(e) * Interval(1.0 + 1e-9);  // e itself was rounded to nearest
  return Interval(-x.hi(), x.hi());
}

// The second difference of three readings at t0 < t1 < t2, as a rate (rad/s^2): a weighted mean
// of the acceleration over [t0, t2], so it bounds the held-input motion's acceleration from below.
Interval mean_acceleration(double t0, double t1, double t2, const Interval& r0, const Interval& r1,
                           const Interval& r2) {
  const Interval h0 = Interval(t1) - Interval(t0), h1 = Interval(t2) - Interval(t1);
  return ((r2 - r1) / h1 - (r1 - r0) / h0) / ((h0 + h1) * Interval(0.5));
}

// On a period of length h whose readings differ by `difference`, |dq| <= |difference| / h + A h / 2
// (the held-input motion, |ddq| <= A).
double chord_speed_bound(const Interval& difference, const Interval& h, double a) {
  return ((difference.mag() / Interval(h.lo())) + Interval(a) * Interval(h.hi()) * Interval(0.5))
      .hi();
}

// That bound once the readings are widened for the time stamps' uncertainty by the speed itself
// (the true angle difference within the readings' widened by 2 |dq| dt_err): d0 / (1 - 2 dt_err
// / h_min), or nothing where the time stamps are too uncertain for the periods.
std::optional<double> jittered_speed_bound(double d0, double dt_err, double h_min) {
  const Interval shrink = Interval(1.0) - Interval(2.0) * Interval(dt_err) / Interval(h_min);
  if (!(shrink.lo() > 0.0)) return std::nullopt;
  return (Interval(d0) / shrink).hi();
}

// The estimate's position of a series' first sample (the same samples, in order), or npos.
std::size_t aligned_start(const OeSeries& s, const DerivativeEstimate& est) {
  const std::size_t n = s.t.size();
  const auto first = std::lower_bound(est.t.begin(), est.t.end(), s.t.front());
  const auto k0 = static_cast<std::size_t>(first - est.t.begin());
  if (k0 + n <= est.t.size() && est.t[k0] == s.t.front() && est.t[k0 + n - 1] == s.t.back())
    return k0;
  return std::string::npos;
}

// Which windows' rows: those whose bounds stand (the filters'), those the input refuted (held), or
// both.
enum class RowKinds { kAll, kBand, kHeld };

// The rows; with `filtered_centres`, every angle is the filtered estimate's midpoint and every
// speed its bound's midpoint (thin: for the automatic allowance, whose centres then carry the
// filters' smoothing instead of the readings' quantisation noise).
int append_rows(const Recording& rec, const DerivativeEstimate& est,
                const IntegralRowOptions& options, IdmData& data,
                const IntegralAllowance& allowance, const IntegralAllowance& held_allowance,
                RowKinds kinds, bool filtered_centres, HeldRowsReport* held_report) {
  if (const std::string why = options.validate(); !why.empty())
    throw std::invalid_argument("IntegralRowOptions: " + why);
  if (options.windows.empty()) return 0;
  if ((!allowance.empty() && allowance.size() != options.windows.size()) ||
      (!held_allowance.empty() && held_allowance.size() != options.windows.size()))
    throw std::invalid_argument("expected an allowance per integral window");
  OeProblem problem = pendulum_oe_problem({&rec}, {&est}, {0.0, 0.0});
  if (filtered_centres) {
    for (OeSeries& s : problem.series) {
      const std::size_t k0 = aligned_start(s, est);
      if (k0 == std::string::npos) continue;
      for (std::size_t i = 0; i < s.t.size(); ++i) {
        const Interval q1(est.y1.q[k0 + i].mid()), q3(est.y3.q[k0 + i].mid());
        s.readings[i] = {q1, q3};
        s.states[i] = {q1, Interval(s.states[i][1].mid()), q3, Interval(s.states[i][3].mid())};
      }
    }
  }
  const bool voltage = rec.meta.actuator == ActuatorKind::kVoltage;
  if (data.param_names.empty()) data.param_names = pendulum_idm_data(false).param_names;
  const bool spring = has_arm_spring(data);
  const std::size_t n_params = data.param_names.size();
  // Jerks from the whole recording (Bernstein's inequality needs the global bound); speeds and
  // accelerations from the window's own samples (below).
  const RecordingBounds mb = recording_bounds(est, options.margin);
  const Interval zero(0.0), half(0.5);
  int added = 0;
  for (const OeSeries& s : problem.series) {
    const std::size_t n = s.t.size();
    if (n < 3) continue;
    // Per sample: functions of the pendulum angle on its reading, and the integrands that need
    // the filters' speeds.
    std::vector<Interval> sn(n), cs(n), sn2(n), g1(n), g2(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Interval q2 = s.readings[i][1];
      sn[i] = sin(q2);
      cs[i] = cos(q2);
      sn2[i] = sqr(sn[i]);
      const auto& x = s.states[i];
      const Interval sx = sin(x[2]);
      g1[i] = sx * cos(x[2]) * sqr(x[1]);
      g2[i] = sx * x[1] * x[3];
    }
    // |dq| and |ddq| at each sample: the filters' bounds (the estimate's samples, in order).
    std::vector<double> sp1(n), sp2(n), ac1(n, mb.a1), ac2(n, mb.a2);
    const std::size_t k0 = aligned_start(s, est);
    for (std::size_t i = 0; i < n; ++i) {
      sp1[i] = k0 == std::string::npos ? s.states[i][1].mag() : est.y1.dq[k0 + i].mag();
      sp2[i] = k0 == std::string::npos ? s.states[i][3].mag() : est.y3.dq[k0 + i].mag();
    }
    if (k0 != std::string::npos) {
      for (std::size_t i = 0; i < n; ++i) {
        ac1[i] = est.y1.ddq[k0 + i].mag();
        ac2[i] = est.y3.ddq[k0 + i].mag();
      }
    }
    // Windows holding a sample whose speed or acceleration bounds the input refutes
    // (InputCheck) are left out: their error terms and speed products rest on those bounds.
    std::vector<std::size_t> refuted_before(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i)
      refuted_before[i + 1] =
          refuted_before[i] +
          (k0 != std::string::npos && !est.input_check.acceleration_ok(k0 + i) ? 1 : 0);
    // The held-input motion's acceleration bounds (IntegralRowOptions::held_acceleration): given,
    // or the margin times the largest second difference the readings allow.
    std::array<double, 2> held_acc = options.held_acceleration;
    const bool any_refuted = refuted_before[n] > 0;
    if (options.held_rows && any_refuted) {
      for (std::size_t j = 0; j < 2; ++j) {
        if (held_acc[j] > 0.0) continue;
        double largest = 0.0;
        for (std::size_t i = 1; i + 1 < n; ++i)
          largest = std::max(largest,
                             mean_acceleration(s.t[i - 1], s.t[i], s.t[i + 1], s.readings[i - 1][j],
                                               s.readings[i][j], s.readings[i + 1][j])
                                 .mag());
        held_acc[j] = (Interval(largest) * Interval(options.held_margin)).hi();
      }
      if (held_report != nullptr)
        for (std::size_t j = 0; j < 2; ++j)
          held_report->acceleration[j] = std::max(held_report->acceleration[j], held_acc[j]);
    }
    const double dt_err = rec.meta.time_uncertainty;
    const double m_up = options.margin * (1.0 + 1e-12);
    // The arm's readings of the window at hand, for the spring's column (filled per window).
    std::vector<Interval> q1_window(spring ? n : 0);
    const double h_mean = (s.t.back() - s.t.front()) / static_cast<double>(n - 1);
    for (std::size_t w = 0; w < options.windows.size(); ++w) {
      const double length = options.windows[w];
      const std::size_t k =
          std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(0.5 * length / h_mean)));
      const std::size_t step = std::max<std::size_t>(
          1, static_cast<std::size_t>(std::llround(options.stride * 2.0 * k)));
      for (std::size_t a = 0; a + 2 * k < n; a += step) {
        const std::size_t m = a + k, b = a + 2 * k;
        const bool held = refuted_before[b + 1] != refuted_before[a];
        if (held ? !options.held_rows || kinds == RowKinds::kBand : kinds == RowKinds::kHeld)
          continue;
        const Interval t_l = Interval(s.t[m]) - Interval(s.t[a]);
        const Interval t_r = Interval(s.t[b]) - Interval(s.t[m]);
        const Interval inv_l = Interval(1.0) / t_l, inv_r = Interval(1.0) / t_r;
        auto period = [&](std::size_t i) { return Interval(s.t[i + 1]) - Interval(s.t[i]); };
        auto omega = [&](std::size_t i) { return i < m ? -inv_l : inv_r; };  // -K' on period i
        auto kernel = [&](std::size_t i) {
          return i <= m ? (Interval(s.t[i]) - Interval(s.t[a])) * inv_l
                        : (Interval(s.t[b]) - Interval(s.t[i])) * inv_r;
        };
        double sum_h3 = 0.0;
        for (std::size_t i = a; i < b; ++i) {
          const double h = period(i).hi();
          sum_h3 += h * h * h;
        }
        sum_h3 *= 1.0 + 1e-12;
        const double tau_min = std::min(t_l.lo(), t_r.lo());
        // Between the window's samples |dq| and |ddq| stay below the margin times their largest
        // bound at the samples (the filters' band assumption: a motion far below the sampling
        // rate does not peak between samples).
        double d1 = 0.0, d2 = 0.0, a1 = 0.0, a2 = 0.0;
        // On a held window, the readings widened for the time stamps' uncertainty by the held
        // speed bound (the series' widening took the filters' speeds, which the input refutes).
        std::array<double, 2> jitter{0.0, 0.0};
        if (!held) {
          for (std::size_t i = a; i <= b; ++i) {
            d1 = std::max(d1, sp1[i]);
            d2 = std::max(d2, sp2[i]);
            a1 = std::max(a1, ac1[i]);
            a2 = std::max(a2, ac2[i]);
          }
          d1 *= m_up, d2 *= m_up;
          a1 *= m_up, a2 *= m_up;
        } else {
          // The chords' speed bounds over the window's periods, from the readings as the series
          // has them, then with the readings widened by that speed times dt_err.
          std::array<double, 2> d{0.0, 0.0};
          double h_min = std::numeric_limits<double>::infinity();
          for (std::size_t i = a; i < b; ++i) {
            const Interval h = period(i);
            h_min = std::min(h_min, h.lo());
            for (std::size_t j = 0; j < 2; ++j)
              d[j] = std::max(
                  d[j], chord_speed_bound(s.readings[i + 1][j] - s.readings[i][j], h, held_acc[j]));
          }
          const std::optional<double> d1j = jittered_speed_bound(d[0], dt_err, h_min);
          const std::optional<double> d2j = jittered_speed_bound(d[1], dt_err, h_min);
          if (!d1j || !d2j) continue;  // time stamps too uncertain for the periods
          d = {*d1j, *d2j};
          for (std::size_t j = 0; j < 2; ++j) jitter[j] = (Interval(d[j]) * Interval(dt_err)).hi();
          d1 = d[0], d2 = d[1];
          a1 = held_acc[0] * (1.0 + 1e-12), a2 = held_acc[1] * (1.0 + 1e-12);
        }
        auto reading = [&](std::size_t i, std::size_t j) {
          return jitter[j] > 0.0 ? s.readings[i][j] + plus_minus(jitter[j]) : s.readings[i][j];
        };
        // |g'| and |g''| of the integrands that need speeds: g1 = s c dq1^2, g2 = s dq1 dq2
        // (|s|, |c| <= 1, |s c| <= 1/2; product rule, each factor's derivative bounded apart).
        const double g1p = d2 * d1 * d1 + d1 * a1;
        const double g1pp = 2.0 * d2 * d2 * d1 * d1 + 0.5 * a2 * d1 * d1 + 4.0 * d2 * d1 * a1 +
                            a1 * a1 + d1 * mb.j1;
        const double g2p = d2 * d2 * d1 + a1 * d2 + d1 * a2;
        const double g2pp = d2 * d2 * d2 * d1 + d2 * d2 * d1 + a2 * d1 +
                            2.0 * d2 * (a1 * d2 + d1 * a2) + mb.j1 * d2 + 2.0 * a1 * a2 +
                            d1 * mb.j2;
        // D2[x], each reading once.
        auto second_difference = [&](const Interval& xa, const Interval& xm, const Interval& xb) {
          return xb * inv_r - xm * (inv_r + inv_l) + xa * inv_l;
        };
        // F[x] = sum over periods of -K' h (x_i + x_i+1) / 2, gathered per sample; plus the
        // trapezoid's error h^3/12 max|x''| per period, times max|K'|.
        auto weighted_integral = [&](int joint, double accel) {
          Interval acc(0.0);
          for (std::size_t i = a; i <= b; ++i) {
            Interval w(0.0);
            if (i > a) w += omega(i - 1) * period(i - 1) * half;
            if (i < b) w += omega(i) * period(i) * half;
            acc += w * reading(i, static_cast<std::size_t>(joint));
          }
          return acc + plus_minus(sum_h3 / 12.0 * accel / tau_min);
        };
        // int K g by the trapezoid, plus h^3/12 max|(K g)''| <= h^3/12 (2 |g'| / tau + |g''|).
        auto kernel_integral = [&](const std::vector<Interval>& g, double gp, double gpp) {
          Interval acc(0.0);
          for (std::size_t i = a; i < b; ++i)
            acc += period(i) * half * (kernel(i) * g[i] + kernel(i + 1) * g[i + 1]);
          return acc + plus_minus(sum_h3 / 12.0 * (2.0 * gp / tau_min + gpp));
        };
        // S[f]: sum of -K' (f_i + f_i+1) / 2 (q1_i+1 - q1_i) over the periods, with each
        // reading of q1 split into its midpoint and its error e_i, the errors gathered per
        // sample (sum fb_i (e_i+1 - e_i) = sum e_i (fb_i-1 - fb_i)); plus the rule's error per
        // period, h^3 (|f''| |dq1| / 8 + |f'| |ddq1| / 12), times max|K'|.
        auto stieltjes = [&](const std::vector<Interval>& f, double fp, double fpp) {
          std::vector<Interval> fb(b - a);
          for (std::size_t i = a; i < b; ++i) fb[i - a] = omega(i) * (f[i] + f[i + 1]) * half;
          Interval acc(0.0);
          for (std::size_t i = a; i < b; ++i)
            acc += fb[i - a] * (Interval(reading(i + 1, 0).mid()) - Interval(reading(i, 0).mid()));
          for (std::size_t i = a; i <= b; ++i) {
            const Interval e = reading(i, 0) - Interval(reading(i, 0).mid());
            const Interval c = (i > a ? fb[i - 1 - a] : zero) - (i < b ? fb[i - a] : zero);
            acc += e * c;
          }
          return acc + plus_minus(sum_h3 * (fpp * d1 / 8.0 + fp * a1 / 12.0) / tau_min);
        };
        // int K over the window (exact for the tent: (tL + tR) / 2) and int K u for the held
        // inputs (K is linear on each period, the input constant).
        Interval k_int(0.0), input(0.0);
        for (std::size_t i = a; i < b; ++i) {
          const Interval ki = period(i) * half * (kernel(i) + kernel(i + 1));
          k_int += ki;
          input += ki * s.inputs[i][0];
        }
        const Interval f1 = weighted_integral(0, a1);  // int K dq1
        // The arm's torque integral: the held torque, or kt / Rm (int K V - km int K dq1).
        Interval torque = input;
        if (voltage) {
          const Interval kt(rec.meta.kt), km(rec.meta.km), rm(rec.meta.rm);
          torque = kt / rm * (input - km * f1);
        }
        IdmRow arm;
        arm.a.assign(n_params, zero);
        std::vector<Interval> sn2_held;
        if (held) {  // the pendulum's functions on the widened readings
          sn2_held = sn2;
          for (std::size_t i = a; i <= b; ++i) sn2_held[i] = sqr(sin(reading(i, 1)));
        }
        arm.a[0] = stieltjes(held ? sn2_held : sn2, d2, 2.0 * d2 * d2 + a2);  // mu1: S[s^2]
        arm.a[1] = second_difference(reading(a, 0), reading(m, 0), reading(b, 0));
        arm.a[2] =
            held ? second_difference(sin(reading(a, 1)), sin(reading(m, 1)), sin(reading(b, 1)))
                 : second_difference(sn[a], sn[m], sn[b]);  // mu3: D2[sin q2]
        arm.a[5] = f1;                                      // fv1
        if (spring) {                                       // ks: int K q1
          for (std::size_t i = a; i <= b; ++i) q1_window[i] = reading(i, 0);
          arm.a[FurutaPendulumSpringDynamics::kKs] = kernel_integral(q1_window, d1, a1);
        }
        arm.b = -torque;
        arm.equation = 0;
        IdmRow pend;
        pend.a.assign(n_params, zero);
        if (!held) {
          pend.a[0] = -kernel_integral(g1, g1p, g1pp);
          pend.a[2] = stieltjes(cs, d2, d2 * d2 + a2) + kernel_integral(g2, g2p, g2pp);
          pend.a[3] = second_difference(s.readings[a][1], s.readings[m][1], s.readings[b][1]);
          pend.a[4] = kernel_integral(sn, d2, d2 * d2 + a2);
        } else {
          // The speed products enclosed over each period instead of by the trapezoid (whose
          // error needs jerks): on period i, dq_j(t) lies in (q_j(t_i+1) - q_j(t_i)) / h +- A_j h/2
          // and q2(t) within A2 h^2 / 8 of the chord, so int_i K g lies in int_i K times the
          // hull of g over the period (K >= 0).
          // (On the centres of the automatic allowance, the chords themselves: the midpoint of
          // a product of wide intervals is biased, and the allowance would grow with A.)
          Interval c1(0.0), c2(0.0);
          for (std::size_t i = a; i < b; ++i) {
            const Interval h = period(i);
            const Interval ki = h * half * (kernel(i) + kernel(i + 1));
            auto speed = [&](std::size_t j) {
              const Interval chord = (reading(i + 1, j) - reading(i, j)) / h;
              return filtered_centres
                         ? chord
                         : chord +
                               plus_minus((Interval(held_acc[j]) * Interval(h.hi()) * half).hi());
            };
            const Interval q2 =
                filtered_centres
                    ? (reading(i, 1) + reading(i + 1, 1)) * half
                    : hull(reading(i, 1), reading(i + 1, 1)) +
                          plus_minus(
                              (Interval(held_acc[1]) * sqr(Interval(h.hi())) / Interval(8.0)).hi());
            const Interval v1 = speed(0), v2 = speed(1), sq = sin(q2);
            c1 += ki * (sin(Interval(2.0) * q2) * half * sqr(v1));
            c2 += ki * (sq * v1 * v2);
          }
          std::vector<Interval> sn_h(sn), cs_h(cs);
          for (std::size_t i = a; i <= b; ++i) {
            sn_h[i] = sin(reading(i, 1));
            cs_h[i] = cos(reading(i, 1));
          }
          pend.a[0] = -c1;
          pend.a[2] = stieltjes(cs_h, d2, d2 * d2 + a2) + c2;
          pend.a[3] = second_difference(reading(a, 1), reading(m, 1), reading(b, 1));
          pend.a[4] = kernel_integral(sn_h, d2, d2 * d2 + a2);
        }
        pend.a[6] = weighted_integral(1, a2);
        pend.b = zero;
        pend.equation = 1;
        if (held && held_report != nullptr) held_report->rows += 2;
        for (IdmRow* row : {&arm, &pend}) {
          const IntegralAllowance& eps =
              held && !held_allowance.empty() ? held_allowance : allowance;
          if (!eps.empty())
            row->b += plus_minus(eps[w][static_cast<std::size_t>(row->equation)]) * k_int;
          // Divided by int K: the disturbance torque's integral, |int K w| <= eps int K, becomes
          // the allowance eps of an IDM row.
          for (auto& x : row->a) x = x / k_int;
          row->b = row->b / k_int;
          for (const auto& x : row->a) row->a_center.push_back(Interval(x.mid()));
          row->b_center = Interval(row->b.mid());
          row->integrated = true;
          row->sample = static_cast<int>(m);  // in its run of samples; t names it
          row->source = s.source;
          row->t = s.t[m];
          data.rows.push_back(std::move(*row));
          ++added;
        }
      }
    }
  }
  return added;
}

}  // namespace

int append_pendulum_integral_rows(const Recording& rec, const DerivativeEstimate& est,
                                  const IntegralRowOptions& options, IdmData& data,
                                  const IntegralAllowance& allowance,
                                  const IntegralAllowance& held_allowance, HeldRowsReport* held) {
  return append_rows(rec, est, options, data, allowance, held_allowance, RowKinds::kAll, false,
                     held);
}

std::optional<HeldAccelerationMiss> refute_held_acceleration(const Recording& rec,
                                                             const DerivativeEstimate& est,
                                                             const std::array<double, 2>& bound) {
  const std::size_t n = est.t.size();
  const double dt_err = rec.meta.time_uncertainty;
  for (int j = 0; j < 2; ++j) {
    const std::vector<double>& y = j == 0 ? rec.y1 : rec.y3;
    const double e = j == 0 ? rec.meta.angle_error_y1() : rec.meta.angle_error_y3();
    const double o = j == 0 ? rec.meta.angle_offset_y1() : rec.meta.angle_offset_y3();
    auto consecutive = [&](std::size_t k) { return est.index[k] + 1 == est.index[k + 1]; };
    auto reading = [&](std::size_t k, double widen) {
      return Interval(y[static_cast<std::size_t>(est.index[k])] + o) + Interval(-e, e) +
             plus_minus(widen);
    };
    // A speed bound for the time stamps' widening, as the rows take it.
    double d0 = 0.0, h_min = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k + 1 < n; ++k) {
      if (!consecutive(k)) continue;
      const Interval h = Interval(est.t[k + 1]) - Interval(est.t[k]);
      h_min = std::min(h_min, h.lo());
      d0 = std::max(d0, chord_speed_bound(reading(k + 1, 0.0) - reading(k, 0.0), h,
                                          bound[static_cast<std::size_t>(j)]));
    }
    const std::optional<double> d = jittered_speed_bound(d0, dt_err, h_min);
    if (!d) continue;  // time stamps too uncertain to refute anything
    const double widen = (Interval(*d) * Interval(dt_err)).hi();
    for (std::size_t k = 1; k + 1 < n; ++k) {
      if (!consecutive(k - 1) || !consecutive(k)) continue;
      const Interval d2 =
          mean_acceleration(est.t[k - 1], est.t[k], est.t[k + 1], reading(k - 1, widen),
                            reading(k, widen), reading(k + 1, widen));
      const double least = d2.contains(0.0) ? 0.0 : std::min(std::abs(d2.lo()), std::abs(d2.hi()));
      if (least > bound[static_cast<std::size_t>(j)])
        return HeldAccelerationMiss{static_cast<std::size_t>(est.index[k]), j,
                                    std::nextafter(least, 0.0)};
    }
  }
  return std::nullopt;
}

IntegralAllowance integral_rows_allowance(const std::vector<const Recording*>& recordings,
                                          const std::vector<const DerivativeEstimate*>& ests,
                                          const IntegralRowOptions& options, const ParamBox& prior,
                                          IntegralAllowance* centres, bool held) {
  if (recordings.size() != ests.size())
    throw std::invalid_argument("expected one estimate per recording");
  IntegralAllowance out, found;
  const double margin = options.allowance_margin;
  for (double length : options.windows) {
    IntegralRowOptions one = options;
    one.windows = {length};
    // The prior's parameters say which model: the pendulum's, or with the arm's spring.
    IdmData thin = pendulum_idm_data(prior.size() == FurutaPendulumSpringDynamics::params().size());
    for (std::size_t r = 0; r < recordings.size(); ++r)
      append_rows(*recordings[r], *ests[r], one, thin, {}, {},
                  held ? RowKinds::kHeld : RowKinds::kBand, true, nullptr);
    std::array<double, 2> e{0.0, 0.0};
    if (!thin.rows.empty()) {
      for (auto& row : thin.rows) {
        row.a = row.a_center;
        row.b = row.b_center;
      }
      // The pendulum's rows are homogeneous in p (no input), so their centres alone are met by
      // p = 0 whatever the data: the pendulum's allowance is taken with the arm's rows (which
      // fix the scale through mu3) held near their own smallest allowance (5 % above it, the
      // bisection's tolerance being 1 %); with the arm's margin on, p near 0 can meet both.
      e[0] = minimal_model_error(thin, prior, 0, {1.0, 1.0});
      e[1] = minimal_model_error(thin, prior, 1, {e[0] * 1.05, 1.0});
    }
    found.push_back(e);
    out.push_back({e[0] * margin, e[1] * margin});
  }
  if (centres != nullptr) *centres = found;
  return out;
}

}  // namespace vnmpc
