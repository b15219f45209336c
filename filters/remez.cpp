#include "filters/remez.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace vnmpc {

namespace {

constexpr double kPi = std::numbers::pi;

struct Spec {
  int numtaps = 0;
  bool antisymmetric = false;
  bool odd = false;
  int r = 0;                  // basis size (degree of P + 1)
  std::vector<double> edges;  // normalised, pairs
  std::vector<double> desired, weight;
  RemezType type = RemezType::kBandpass;
};

// A(f) = Q(f) P(cos 2 pi f).
double q_factor(const Spec& s, double f) {
  if (!s.antisymmetric) return s.odd ? 1.0 : std::cos(kPi * f);
  return s.odd ? std::sin(2 * kPi * f) : std::sin(kPi * f);
}

double desired_at(const Spec& s, int band, double f) {
  return s.type == RemezType::kDifferentiator ? s.desired[band] * f : s.desired[band];
}

double weight_at(const Spec& s, int band, double f) {
  if (s.type == RemezType::kDifferentiator && std::fabs(s.desired[band]) >= 1e-4)
    return s.weight[band] / f;
  return s.weight[band];
}

Spec make_spec(int numtaps, const std::vector<double>& bands, const std::vector<double>& desired,
               const std::vector<double>& weight, RemezType type, double fs) {
  if (numtaps < 3 || numtaps > 1000) {
    throw std::invalid_argument("expected 3..1000 taps, got " + std::to_string(numtaps));
  }
  if (!(fs > 0.0)) throw std::invalid_argument("expected fs > 0");
  if (bands.size() < 2 || bands.size() % 2 != 0)
    throw std::invalid_argument("expected band edges in pairs");
  const std::size_t nb = bands.size() / 2;
  if (desired.size() != nb) throw std::invalid_argument("expected one desired value per band");
  if (!weight.empty() && weight.size() != nb)
    throw std::invalid_argument("expected one weight per band");
  Spec s;
  s.numtaps = numtaps;
  s.type = type;
  s.antisymmetric = type == RemezType::kDifferentiator;
  s.odd = numtaps % 2 == 1;
  s.r = s.antisymmetric ? (s.odd ? (numtaps - 1) / 2 : numtaps / 2)
                        : (s.odd ? (numtaps + 1) / 2 : numtaps / 2);
  for (std::size_t i = 0; i < bands.size(); ++i) {
    const double e = bands[i] / fs;
    if (e < 0.0 || e > 0.5 || (i > 0 && e < s.edges.back())) {
      throw std::invalid_argument("expected increasing band edges in [0, fs/2]");
    }
    s.edges.push_back(e);
  }
  s.desired = desired;
  s.weight = weight.empty() ? std::vector<double>(nb, 1.0) : weight;
  for (double w : s.weight) {
    if (!(w > 0.0)) throw std::invalid_argument("expected positive weights");
  }
  return s;
}

struct Grid {
  std::vector<double> f, d, w;  // frequency, desired/Q, weight*Q
  std::vector<int> band;
};

Grid make_grid(const Spec& s, int density) {
  Grid g;
  const double delf = 0.5 / (density * s.r);
  const int nb = static_cast<int>(s.edges.size() / 2);
  for (int b = 0; b < nb; ++b) {
    double lo = s.edges[2 * b], hi = s.edges[2 * b + 1];
    // Drop the points where Q vanishes (f = 0 for antisymmetric, f = 1/2 for odd antisymmetric
    // and even symmetric filters).
    if (s.antisymmetric && lo < delf) lo = delf;
    if (((s.antisymmetric && s.odd) || (!s.antisymmetric && !s.odd)) && hi > 0.5 - delf)
      hi = 0.5 - delf;
    if (hi < lo) continue;
    const int count = std::max(1, static_cast<int>(std::ceil((hi - lo) / delf)));
    for (int i = 0; i <= count; ++i) {
      const double f = i == count ? hi : lo + i * (hi - lo) / count;
      const double q = q_factor(s, f);
      g.f.push_back(f);
      g.d.push_back(desired_at(s, b, f) / q);
      g.w.push_back(weight_at(s, b, f) * q);
      g.band.push_back(b);
    }
  }
  return g;
}

// The barycentric weights 1 / prod_{i != k} (x_k - x_i), up to a common factor (which cancels in
// every use). The products of a few hundred factors overflow or underflow a double, so they are
// formed as logarithms and scaled by the largest before exponentiation.
std::vector<double> barycentric_weights(const std::vector<double>& x) {
  const std::size_t n = x.size();
  std::vector<double> logs(n), sign(n, 1.0);
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < n; ++k) {
    double l = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (i == k) continue;
      const double d = x[k] - x[i];
      l -= std::log(std::fabs(d));
      if (d < 0) sign[k] = -sign[k];
    }
    logs[k] = l;
    top = std::max(top, l);
  }
  std::vector<double> w(n);
  for (std::size_t k = 0; k < n; ++k) w[k] = sign[k] * std::exp(logs[k] - top);
  return w;
}

// Barycentric interpolation through (x[k], c[k]).
struct Interpolant {
  std::vector<double> x, c, beta;
  void build(const std::vector<double>& xs, const std::vector<double>& cs) {
    x = xs;
    c = cs;
    beta = barycentric_weights(x);
  }
  double operator()(double xv) const {
    double num = 0.0, den = 0.0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      const double dx = xv - x[k];
      if (dx == 0.0) return c[k];
      const double t = beta[k] / dx;
      num += t * c[k];
      den += t;
    }
    return num / den;
  }
};

}  // namespace

RemezResult remez(int numtaps, const std::vector<double>& bands, const std::vector<double>& desired,
                  const std::vector<double>& weight, RemezType type, double fs,
                  const RemezOptions& options) {
  const Spec s = make_spec(numtaps, bands, desired, weight, type, fs);
  const Grid g = make_grid(s, options.grid_density);
  const int r = s.r;
  const int ng = static_cast<int>(g.f.size());
  if (ng < r + 1) throw std::invalid_argument("the bands are too narrow for this many taps");
  std::vector<int> ext(r + 1);
  for (int k = 0; k <= r; ++k)
    ext[k] = static_cast<int>(std::lround(static_cast<double>(k) * (ng - 1) / r));
  RemezResult result;
  Interpolant p;
  std::vector<double> err(ng);
  double delta = 0.0;
  for (int it = 0; it < options.max_iterations; ++it) {
    result.iterations = it + 1;
    // Equiripple level delta and the interpolant through r of the r+1 extremal points.
    std::vector<double> x(r + 1);
    for (int k = 0; k <= r; ++k) x[k] = std::cos(2 * kPi * g.f[ext[k]]);
    const std::vector<double> a = barycentric_weights(x);
    double num = 0.0, den = 0.0;
    for (int k = 0; k <= r; ++k) {
      num += a[k] * g.d[ext[k]];
      den += (k % 2 == 0 ? 1.0 : -1.0) * a[k] / g.w[ext[k]];
    }
    delta = num / den;
    std::vector<double> xs(r), cs(r);
    for (int k = 0; k < r; ++k) {
      xs[k] = x[k];
      cs[k] = g.d[ext[k]] - (k % 2 == 0 ? 1.0 : -1.0) * delta / g.w[ext[k]];
    }
    p.build(xs, cs);
    double emax = 0.0;
    for (int j = 0; j < ng; ++j) {
      err[j] = g.w[j] * (g.d[j] - p(std::cos(2 * kPi * g.f[j])));
      emax = std::max(emax, std::fabs(err[j]));
    }
    result.max_weighted_error = emax;
    // Candidate extrema: local extrema of err (band edges included) at least |delta|.
    std::vector<int> cand;
    for (int j = 0; j < ng; ++j) {
      const bool edge_left = j == 0 || g.band[j - 1] != g.band[j];
      const bool edge_right = j == ng - 1 || g.band[j + 1] != g.band[j];
      const double e = err[j];
      bool extremum;
      if (edge_left && edge_right) {
        extremum = true;
      } else if (edge_left) {
        extremum = (e > 0 && e >= err[j + 1]) || (e < 0 && e <= err[j + 1]);
      } else if (edge_right) {
        extremum = (e > 0 && e >= err[j - 1]) || (e < 0 && e <= err[j - 1]);
      } else {
        extremum = (e > 0 && e >= err[j - 1] && e >= err[j + 1]) ||
                   (e < 0 && e <= err[j - 1] && e <= err[j + 1]);
      }
      // |E| >= |delta| up to the rounding noise of evaluating E (relative to |D|, not |delta|).
      // The last extremal set is kept too: E is +-delta there by construction, and only the
      // rounding of an ill-conditioned interpolation (a few hundred nodes) can put it below.
      if ((extremum && std::fabs(e) >= std::fabs(delta) * (1 - 1e-6)) ||
          std::binary_search(ext.begin(), ext.end(), j))
        cand.push_back(j);
    }
    // Alternation: of consecutive same-sign candidates keep the largest.
    std::vector<int> alt;
    for (int j : cand) {
      if (!alt.empty() && (err[alt.back()] > 0) == (err[j] > 0)) {
        if (std::fabs(err[j]) > std::fabs(err[alt.back()])) alt.back() = j;
      } else {
        alt.push_back(j);
      }
    }
    // Too many: drop the smaller end (keeps alternation) until r+1 remain.
    while (static_cast<int>(alt.size()) > r + 1) {
      if (std::fabs(err[alt.front()]) < std::fabs(err[alt.back()])) {
        alt.erase(alt.begin());
      } else {
        alt.pop_back();
      }
    }
    const bool converged = (emax - std::fabs(delta)) <= 1e-10 * std::fabs(delta);
    if (static_cast<int>(alt.size()) < r + 1 || converged || alt == ext) {
      result.converged = converged || alt == ext;
      break;
    }
    ext = alt;
  }
  // Taps from the amplitude A(f) = Q(f) P(cos 2 pi f) at r nodes, in the filter's basis.
  Eigen::MatrixXd basis(r, r);
  Eigen::VectorXd amp(r);
  for (int l = 0; l < r; ++l) {
    const double f = (l + 0.5) * 0.5 / r;
    amp(l) = q_factor(s, f) * p(std::cos(2 * kPi * f));
    for (int m = 0; m < r; ++m) {
      double arg;
      if (s.odd) {
        arg = 2 * kPi * f * (s.antisymmetric ? m + 1 : m);
      } else {
        arg = 2 * kPi * f * (m + 0.5);
      }
      basis(l, m) = s.antisymmetric ? std::sin(arg) : std::cos(arg);
    }
  }
  const Eigen::VectorXd b = basis.partialPivLu().solve(amp);
  std::vector<double> h(numtaps, 0.0);
  if (s.odd) {
    const int mid = (numtaps - 1) / 2;
    if (s.antisymmetric) {
      for (int m = 1; m <= r; ++m) {
        h[mid - m] = b(m - 1) / 2;
        h[mid + m] = -b(m - 1) / 2;
      }
    } else {
      h[mid] = b(0);
      for (int m = 1; m < r; ++m) h[mid - m] = h[mid + m] = b(m) / 2;
    }
  } else {
    const int half = numtaps / 2;
    for (int m = 1; m <= r; ++m) {
      h[half - m] = b(m - 1) / 2;
      h[half - 1 + m] = s.antisymmetric ? -b(m - 1) / 2 : b(m - 1) / 2;
    }
  }
  result.taps = h;
  return result;
}

double weighted_error(const std::vector<double>& taps, const std::vector<double>& bands,
                      const std::vector<double>& desired, const std::vector<double>& weight,
                      RemezType type, double fs, int points_per_band) {
  const Spec s = make_spec(static_cast<int>(taps.size()), bands, desired, weight, type, fs);
  const double center = (static_cast<double>(taps.size()) - 1.0) / 2.0;
  double worst = 0.0;
  for (std::size_t b = 0; b < s.edges.size() / 2; ++b) {
    for (int i = 0; i <= points_per_band; ++i) {
      const double f = s.edges[2 * b] + (s.edges[2 * b + 1] - s.edges[2 * b]) * i / points_per_band;
      if (s.antisymmetric && f == 0.0) continue;
      double a = 0.0;
      for (std::size_t k = 0; k < taps.size(); ++k) {
        const double arg = 2 * kPi * f * (center - static_cast<double>(k));
        a += taps[k] * (s.antisymmetric ? std::sin(arg) : std::cos(arg));
      }
      const int band = static_cast<int>(b);
      worst = std::max(worst, weight_at(s, band, f) * std::fabs(desired_at(s, band, f) - a));
    }
  }
  return worst;
}

}  // namespace vnmpc
