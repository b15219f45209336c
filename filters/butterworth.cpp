#include "filters/butterworth.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <string>

namespace vnmpc {

Sos butterworth_lowpass(int order, double cutoff_hz, double fs_hz) {
  if (order < 1 || order > 64) {
    throw std::invalid_argument("expected a Butterworth order in 1..64, got " +
                                std::to_string(order));
  }
  if (!(fs_hz > 0.0) || !(cutoff_hz > 0.0) || !(cutoff_hz < fs_hz / 2.0)) {
    throw std::invalid_argument("expected 0 < cutoff < fs/2, got cutoff " +
                                std::to_string(cutoff_hz) + " Hz at fs " + std::to_string(fs_hz) +
                                " Hz");
  }
  using C = std::complex<double>;
  const double pi = std::numbers::pi;
  // scipy: Wn = 2 fc / fs; prewarp with fs = 2: warped = 4 tan(pi Wn / 2); bilinear with fs2 = 4.
  const double wn = 2.0 * cutoff_hz / fs_hz;
  const double warped = 4.0 * std::tan(pi * wn / 2.0);
  const double fs2 = 4.0;
  // Analog prototype poles -exp(i pi m / (2N)), m = -N+1, -N+3, ..., N-1, scaled by warped.
  std::vector<C> poles;
  for (int m = -order + 1; m < order; m += 2) {
    poles.push_back(-std::exp(C(0.0, pi * m / (2.0 * order))) * warped);
  }
  // Bilinear: z = (fs2 + p) / (fs2 - p); zeros all at -1; gain k = warped^N / prod(fs2 - p).
  C gain_c = 1.0;
  std::vector<C> zpoles;
  for (const C& p : poles) {
    zpoles.push_back((fs2 + p) / (fs2 - p));
    gain_c *= warped / (fs2 - p);
  }
  const double gain = gain_c.real();
  // Pair conjugates (imag > 0 with its conjugate); a real pole (odd order) forms a first-order
  // section.
  Sos sos;
  for (const C& p : zpoles) {
    if (p.imag() > 1e-14 * std::abs(p)) {
      sos.push_back({1.0, 2.0, 1.0, 1.0, -2.0 * p.real(), std::norm(p)});
    }
  }
  for (const C& p : zpoles) {
    if (std::fabs(p.imag()) <= 1e-14 * std::abs(p))
      sos.push_back({1.0, 1.0, 0.0, 1.0, -p.real(), 0.0});
  }
  for (int i = 0; i < 3; ++i) sos.front()[i] *= gain;
  return sos;
}

std::vector<std::array<double, 2>> sos_initial_conditions(const Sos& sos) {
  std::vector<std::array<double, 2>> zi(sos.size());
  double scale = 1.0;
  for (std::size_t s = 0; s < sos.size(); ++s) {
    const auto& q = sos[s];
    const double b0 = q[0], b1 = q[1], b2 = q[2], a1 = q[4] / q[3], a2 = q[5] / q[3];
    // (I - companion(a)^T) zi = b[1:] - a[1:] b0, i.e. [[1 + a1, -1], [a2, 1]] zi = B.
    const double r0 = b1 - a1 * b0, r1 = b2 - a2 * b0;
    const double det = (1.0 + a1) * 1.0 + a2;  // det [[1+a1, -1], [a2, 1]]
    const double z0 = (r0 * 1.0 + r1) / det;
    const double z1 = ((1.0 + a1) * r1 - a2 * r0) / det;
    zi[s] = {scale * z0, scale * z1};
    scale *= (b0 + b1 + b2) / (q[3] + q[4] + q[5]);
  }
  return zi;
}

void sos_filter(const Sos& sos, std::vector<double>& x, std::vector<std::array<double, 2>>& state) {
  const std::size_t ns = sos.size();
  for (double& sample : x) {
    double cur = sample;
    for (std::size_t s = 0; s < ns; ++s) {
      const auto& q = sos[s];
      auto& z = state[s];
      const double next = q[0] * cur + z[0];
      z[0] = q[1] * cur - q[4] * next + z[1];
      z[1] = q[2] * cur - q[5] * next;
      cur = next;
    }
    sample = cur;
  }
}

int sosfiltfilt_padlen(const Sos& sos) {
  int zb = 0, za = 0;
  for (const auto& q : sos) {
    zb += q[2] == 0.0;
    za += q[5] == 0.0;
  }
  return 3 * (2 * static_cast<int>(sos.size()) + 1 - std::min(zb, za));
}

std::vector<double> sosfiltfilt(const Sos& sos, const std::vector<double>& x, int padlen) {
  if (padlen < 0) padlen = sosfiltfilt_padlen(sos);
  const int n = static_cast<int>(x.size());
  if (n <= padlen) {
    throw std::invalid_argument("expected more than " + std::to_string(padlen) +
                                " samples for zero-phase filtering, got " + std::to_string(n));
  }
  // Odd extension: 2 x[0] - x[padlen..1], x, 2 x[n-1] - x[n-2..n-1-padlen].
  std::vector<double> ext;
  ext.reserve(static_cast<std::size_t>(n + 2 * padlen));
  for (int i = padlen; i >= 1; --i) ext.push_back(2.0 * x[0] - x[i]);
  ext.insert(ext.end(), x.begin(), x.end());
  for (int i = n - 2; i >= n - 1 - padlen; --i) ext.push_back(2.0 * x[n - 1] - x[i]);
  const auto zi = sos_initial_conditions(sos);
  auto state = zi;
  for (std::size_t s = 0; s < zi.size(); ++s)
    state[s] = {zi[s][0] * ext.front(), zi[s][1] * ext.front()};
  sos_filter(sos, ext, state);
  std::vector<double> rev(ext.rbegin(), ext.rend());
  for (std::size_t s = 0; s < zi.size(); ++s)
    state[s] = {zi[s][0] * rev.front(), zi[s][1] * rev.front()};
  sos_filter(sos, rev, state);
  std::vector<double> y(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) y[i] = rev[static_cast<std::size_t>(n + 2 * padlen - 1 - padlen - i)];
  return y;
}

}  // namespace vnmpc
