#include "filters/derivative_pipeline.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numbers>
#include <stdexcept>

#include "filters/remez.h"

namespace vnmpc {

std::string DerivativePipelineOptions::validate() const {
  if (butter_order < 1 || butter_order > 20) return "expected a Butterworth order in 1..20";
  if (numtaps != 0 && (numtaps < 5 || numtaps % 2 == 0 || numtaps > 999))
    return "expected an odd number of differentiator taps in 5..999 (or 0: auto)";
  if (cutoff_hz < 0 || pass_hz < 0 || stop_hz < 0 || window_s < 0)
    return "expected non-negative frequencies";
  if (rel_q < 0 || rel_dq < 0 || rel_ddq < 0 || abs_q < 0 || abs_dq < 0 || abs_ddq < 0) {
    return "expected non-negative allowances";
  }
  if (!(interval_tolerance > 0)) return "expected interval_tolerance > 0";
  return {};
}

std::vector<double> apply_fir_zero_phase(const std::vector<double>& h,
                                         const std::vector<double>& x) {
  const int n = static_cast<int>(x.size());
  const int taps = static_cast<int>(h.size());
  const int half = (taps - 1) / 2;
  std::vector<double> y(x.size(), 0.0);
  for (int i = half; i + half < n; ++i) {
    double acc = 0.0;
    for (int k = 0; k < taps; ++k) acc += h[k] * x[i + half - k];
    y[i] = acc;
  }
  return y;
}

namespace {

std::vector<double> convolve(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> c(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < b.size(); ++j) c[i + j] += a[i] * b[j];
  }
  return c;
}

double l1(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += std::fabs(x);
  return s * (1.0 + 1e-9);
}

// Local maximum of |v| over +-w samples (v restricted to [lo, hi)), by a monotone deque: O(n).
std::vector<double> local_max(const std::vector<double>& v, int lo, int hi, int w) {
  std::vector<double> out(v.size(), 0.0);
  std::deque<int> window;  // indices with decreasing |v|
  int next = lo;           // next index to enter the window
  for (int i = lo; i < hi; ++i) {
    while (next < hi && next <= i + w) {
      while (!window.empty() && std::fabs(v[window.back()]) <= std::fabs(v[next]))
        window.pop_back();
      window.push_back(next++);
    }
    while (window.front() < i - w) window.pop_front();
    out[i] = std::fabs(v[window.front()]);
  }
  return out;
}

}  // namespace

int differentiator_taps(const DerivativePipelineOptions& o, double fs, double pass, double stop) {
  if (o.numtaps > 0) return o.numtaps;
  const long n = std::lround(6.0 * fs / (stop - pass));
  return static_cast<int>(std::clamp(n | 1L, 31L, 301L));
}

namespace {

DerivativeEstimate estimate_once(const Recording& rec, const DerivativePipelineOptions& o) {
  DerivativeEstimate out;
  const auto segments =
      uniform_segments(rec.t, o.interval_tolerance, 2.0 * rec.meta.time_uncertainty);
  for (const auto& [begin, end] : segments) {
    const int n = end - begin;
    if (n < 2) {
      out.dropped += n;
      continue;
    }
    const double fs = (n - 1) / (rec.t[end - 1] - rec.t[begin]);
    const double cutoff = o.cutoff_hz > 0 ? o.cutoff_hz : std::min(fs / 5.0, 15.0);
    const double pass = o.pass_hz > 0 ? o.pass_hz : cutoff;
    const double stop = o.stop_hz > 0 ? o.stop_hz : std::min(2.5 * cutoff, 0.45 * fs);
    if (!(cutoff < fs / 2) || !(pass < stop) || !(stop <= fs / 2)) {
      throw std::invalid_argument("filter design does not fit fs = " + std::to_string(fs) + " Hz");
    }
    const Sos sos = butterworth_lowpass(o.butter_order, cutoff, fs);
    // The design; with the automatic length, the nearest length whose exchange converges.
    int numtaps = differentiator_taps(o, fs, pass, stop);
    auto design = [&](int taps) {
      return remez(taps, {0.0, pass, stop, fs / 2}, {2 * std::numbers::pi * fs, 0.0}, {},
                   RemezType::kDifferentiator, fs);
    };
    RemezResult rz = design(numtaps);
    for (int step = 2; o.numtaps == 0 && !rz.converged && step <= 40; step += 2) {
      for (int taps : {numtaps - step, numtaps + step}) {
        if (taps < 31 || taps > 301) continue;
        RemezResult other = design(taps);
        if (other.converged) {
          rz = std::move(other);
          numtaps = taps;
          break;
        }
      }
    }
    const std::vector<double> d = rz.taps;
    // Impulse responses of the chain: q = G x, dq = D G x, ddq = D D G x.
    const int probe = 4001;
    std::vector<double> impulse(probe, 0.0);
    impulse[probe / 2] = 1.0;
    std::vector<double> g = sosfiltfilt(sos, impulse);
    // Support of g: beyond `tail` samples from the centre, |g| carries < kTail of the mass (the
    // truncated part enters the bound as kTail * ||g||_1 * max|x| * 2 below).
    constexpr double kTail = 1e-4;
    const double mass = l1(g);
    int tail = probe / 2;
    double outside = 0.0;
    while (tail > 0) {
      const double add = std::fabs(g[probe / 2 - tail]) + std::fabs(g[probe / 2 + tail]);
      if (outside + add > kTail * mass) break;
      outside += add;
      --tail;
    }
    const std::vector<double> g1 = convolve(d, g), g2 = convolve(d, g1);
    const double half = (numtaps - 1) / 2.0;
    const int margin = tail + 2 * static_cast<int>(half) + 1;
    if (out.segments == 0) {
      out.fs = fs;
      out.cutoff_hz = cutoff;
      out.gain_q = mass;
      out.gain_dq = l1(g1);
      out.gain_ddq = l1(g2);
      out.butterworth = sos;
      out.differentiator = d;
    }
    if (n <= 2 * margin || n <= sosfiltfilt_padlen(sos)) {
      out.dropped += n;
      continue;
    }
    ++out.segments;
    const double sig = cutoff / 2.0;
    const int w =
        std::max(1, static_cast<int>(std::lround((o.window_s > 0 ? o.window_s : 1.0 / sig) * fs)));
    const double tail_rel = 2 * kTail;  // truncated tails, relative to ||g||_1 times the data scale
    const double time_err = rec.meta.time_uncertainty;
    const double gain_q = mass, gain_dq = l1(g1), gain_ddq = l1(g2);
    auto joint = [&](const std::vector<double>& raw, double delta, double offset,
                     JointEstimate& je) {
      std::vector<double> x(raw.begin() + begin, raw.begin() + end);
      for (double& v : x) v += offset;  // centre the reading error (floor convention)
      double scale = 0.0;
      for (double v : x) scale = std::max(scale, std::fabs(v));
      const std::vector<double> q = sosfiltfilt(sos, x);
      const std::vector<double> dq = apply_fir_zero_phase(d, q);
      const std::vector<double> ddq = apply_fir_zero_phase(d, dq);
      const int lo = margin, hi = n - margin;
      for (auto* v : {&je.q, &je.dq, &je.ddq})
        v->reserve(v->size() + static_cast<std::size_t>(hi - lo));
      const auto mq = local_max(q, lo, hi, w), mdq = local_max(dq, lo, hi, w),
                 mddq = local_max(ddq, lo, hi, w);
      for (int i = lo; i < hi; ++i) {
        // Time-stamp error: a sample taken at t + e shifts q by dq e, dq by ddq e.
        const double rq = delta * gain_q + tail_rel * gain_q * scale + o.rel_q * mq[i] + o.abs_q +
                          mdq[i] * time_err;
        const double rdq = delta * gain_dq + tail_rel * gain_dq * scale + o.rel_dq * mdq[i] +
                           o.abs_dq + mddq[i] * time_err;
        const double rddq =
            delta * gain_ddq + tail_rel * gain_ddq * scale + o.rel_ddq * mddq[i] + o.abs_ddq;
        je.q.push_back(Interval(q[i]) + Interval(-rq, rq));
        // The reading's own interval (the true angle lies within delta of the centred reading;
        // a time-stamp error moves it by at most |dq| time_err, bounded as in rq).
        const double reach = delta + (mdq[i] + rdq) * time_err;
        const double miss = std::fabs(q[i] - x[static_cast<std::size_t>(i)]) - rq - reach;
        if (miss > 1e-12 * (1.0 + scale)) {
          ++je.check.refuted;
          if (miss > je.check.worst_miss) {
            je.check.worst_miss = miss;
            je.check.worst = static_cast<int>(je.q.size()) - 1;
          }
        }
        je.dq.push_back(Interval(dq[i]) + Interval(-rdq, rdq));
        je.ddq.push_back(Interval(ddq[i]) + Interval(-rddq, rddq));
      }
    };
    joint(rec.y1, rec.meta.angle_error_y1(), rec.meta.angle_offset_y1(), out.y1);
    joint(rec.y3, rec.meta.angle_error_y3(), rec.meta.angle_offset_y3(), out.y3);
    {
      // The input as an acceleration (InputCheck): its integrals, exact for values held on
      // [t_i, t_i+1), through the dq and ddq chains, against the speed at t_i and the hull of the
      // accelerations either side of t_i.
      const double h = 1.0 / fs;
      std::vector<double> x(static_cast<std::size_t>(n), 0.0), speed(x);
      for (std::size_t i = 0; i + 1 < x.size(); ++i) {
        const double u = rec.input[begin + static_cast<int>(i)];
        x[i + 1] = x[i] + speed[i] * h + 0.5 * u * h * h;
        speed[i + 1] = speed[i] + u * h;
      }
      const std::vector<double> b = apply_fir_zero_phase(d, sosfiltfilt(sos, x));
      const std::vector<double> c = apply_fir_zero_phase(d, b);
      const auto mb = local_max(b, margin, n - margin, w), mc = local_max(c, margin, n - margin, w);
      InputCheck& ic = out.input_check;
      for (int i = margin; i < n - margin; ++i) {
        const auto k = static_cast<std::size_t>(i);
        const double miss_dq = std::fabs(b[k] - speed[k]) - (o.rel_dq * mb[k] + o.abs_dq);
        const bool refuted_dq = miss_dq > 1e-12 * (1.0 + mb[k]);
        ic.at_dq.push_back(refuted_dq ? 1 : 0);
        if (refuted_dq) {
          ++ic.refuted_dq;
          ic.worst_miss_dq = std::max(ic.worst_miss_dq, miss_dq);
        }
        const double now = rec.input[begin + i], before = rec.input[begin + i - 1];
        ic.scale = std::max(ic.scale, std::fabs(now));
        const double allow = o.rel_ddq * mc[k] + o.abs_ddq + rec.meta.input_uncertainty;
        const double miss =
            std::max(std::min(now, before) - c[k], c[k] - std::max(now, before)) - allow;
        const bool refuted = miss > 1e-12 * (1.0 + ic.scale);
        ic.at.push_back(refuted ? 1 : 0);
        if (refuted) {
          ++ic.refuted;
          ic.worst_miss = std::max(ic.worst_miss, miss);
        }
      }
      // A miss at one sample means out-of-band content around it: the samples within the
      // allowance's window (+-w) are refuted too (on a white-noise input, single samples where
      // the chain's error happens to cross zero pass the test; 64 of 1533 truly violated
      // samples did at 500 Hz).
      for (auto* flags : {&ic.at, &ic.at_dq}) {
        const std::size_t m = static_cast<std::size_t>(n - 2 * margin);
        std::vector<unsigned char>& f = *flags;
        const std::size_t off = f.size() - m;  // this segment's samples
        std::vector<unsigned char> dilated(m, 0);
        for (std::size_t i = 0; i < m; ++i) {
          if (f[off + i] == 0) continue;
          const std::size_t lo =
              i >= static_cast<std::size_t>(w) ? i - static_cast<std::size_t>(w) : 0;
          const std::size_t hi = std::min(m, i + static_cast<std::size_t>(w) + 1);
          std::fill(dilated.begin() + static_cast<long>(lo),
                    dilated.begin() + static_cast<long>(hi), 1);
        }
        std::copy(dilated.begin(), dilated.end(), f.begin() + static_cast<long>(off));
      }
    }
    for (int i = margin; i < n - margin; ++i) {
      out.t.push_back(rec.t[begin + i]);
      out.index.push_back(begin + i);
      const double u = rec.input[begin + i], du = rec.meta.input_uncertainty;
      out.input.push_back(Interval(u - du, u + du));
    }
    out.dropped += 2 * margin;
  }
  if (out.t.empty()) {
    throw std::invalid_argument(rec.source + ": no segment is long enough to filter (" +
                                std::to_string(rec.t.size()) + " samples in " +
                                std::to_string(segments.size()) + " uniform segment(s))");
  }
  return out;
}

}  // namespace

DerivativeEstimate estimate_derivatives(const Recording& rec, const DerivativePipelineOptions& o) {
  if (const std::string why = o.validate(); !why.empty()) throw std::invalid_argument(why);
  if (o.cutoff_hz > 0) return estimate_once(rec, o);
  const auto misses = [](const DerivativeEstimate& e) {
    return e.y1.check.refuted + e.y3.check.refuted;
  };
  constexpr double kStep = 1.25, kHighest = 0.4;  // step, and the highest cut-off / fs
  DerivativePipelineOptions at = o;
  DerivativeEstimate est = estimate_once(rec, o);
  std::vector<double> refuted;
  while (misses(est) > 0 && est.cutoff_hz * kStep <= kHighest * est.fs) {
    refuted.push_back(est.cutoff_hz);
    at.cutoff_hz = est.cutoff_hz * kStep;
    est = estimate_once(rec, at);
  }
  if (misses(est) > 0) {
    refuted.push_back(est.cutoff_hz);
  } else if (!refuted.empty() && est.cutoff_hz * kStep <= kHighest * est.fs) {
    at.cutoff_hz = est.cutoff_hz * kStep;  // the margin step
    DerivativeEstimate wider = estimate_once(rec, at);
    if (misses(wider) == 0) est = std::move(wider);
  }
  est.refuted_cutoffs = std::move(refuted);
  return est;
}

}  // namespace vnmpc
