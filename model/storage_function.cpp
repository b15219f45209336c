#include "model/storage_function.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "model/furuta_pendulum.h"

namespace vnmpc {
namespace {

using P = FurutaPendulumDynamics::Param;
using S = FurutaPendulumDynamics::State;

/// A lower bound of the smallest eigenvalue of the mass matrix over the box and every y3, or <= 0
/// when it is not proved positive definite: Delta = (mu2 mu4 - mu3^2) + (mu1 mu4 + mu3^2) sin^2
/// is linear in sin^2, so its least value is at sin^2 = 0 or 1; lambda_min >= Delta / trace.
double least_eigenvalue(const Interval* p) {
  const Interval d0 = p[P::kMu2] * p[P::kMu4] - sqr(p[P::kMu3]);
  const Interval d1 = d0 + p[P::kMu1] * p[P::kMu4] + sqr(p[P::kMu3]);
  const double det = std::min(d0.lo(), d1.lo());
  const Interval trace = p[P::kMu2] + p[P::kMu4] + p[P::kMu1] * Interval(0.0, 1.0);
  if (!(det > 0.0) || !(p[P::kMu4].lo() > 0.0) || !(trace.hi() < internal::kInf)) return 0.0;
  return (Interval(det) / Interval(trace.hi())).lo();
}

/// The largest speed of either joint where T <= mug_hi s: |dq|^2 <= 2 T / lambda_min.
double speed_bound(double s, const Interval* p, double lambda) {
  return sqrt(Interval(2.0) * Interval(p[P::kMug].hi()) * Interval(std::max(s, 0.0)) /
              Interval(lambda))
      .hi();
}

/// An upper bound of c |v| - f v^2 over |v| <= v_max (f >= 0): c v_max, and c^2 / (4 f) for f > 0.
double power_bound(double c, double f, double v_max) {
  double bound = (Interval(c) * Interval(v_max)).hi();
  if (f > 0.0) bound = std::min(bound, (sqr(Interval(c)) / (Interval(4.0) * Interval(f))).hi());
  return bound;
}

}  // namespace

bool FurutaEnergy::applies(const Interval* p) const {
  for (int j = 0; j < 7; ++j)
    if (p[j].is_empty() || !p[j].is_bounded()) return false;
  return p[P::kMug].lo() > 0.0 && p[P::kFv1].lo() >= 0.0 && p[P::kFv2].lo() >= 0.0 &&
         least_eigenvalue(p) > 0.0;
}

std::vector<std::unique_ptr<StorageFunction>> StorageFunction::variants(
    const Interval* /*p*/, const std::vector<std::vector<Interval>>& /*inputs*/) const {
  return {};
}

Interval FurutaEnergy::value(const Interval* y, const Interval* p) const {
  const Interval c = cos(y[S::kPendulumAngle]);
  const Interval s = sin(y[S::kPendulumAngle]);
  const Interval y2 = y[S::kArmSpeed] - Interval(v_);
  const Interval& y4 = y[S::kPendulumSpeed];
  const Interval twice_t = (p[P::kMu2] + p[P::kMu1] * sqr(s)) * sqr(y2) +
                           Interval(2.0) * p[P::kMu3] * c * y2 * y4 + p[P::kMu4] * sqr(y4);
  // T >= 0 for a positive definite mass matrix, which the enclosure may not see.
  const Interval kinetic =
      intersect(twice_t / (Interval(2.0) * p[P::kMug]), Interval(0.0, internal::kInf));
  return kinetic + (Interval(1.0) - c);
}

double FurutaEnergy::rate_bound(double s, const Interval* p, const Interval* u) const {
  const double speed = speed_bound(s, p, least_eigenvalue(p));
  // The arm: (y2 - v)(u - fv1 y2) = -fv1 z^2 + (u - fv1 v) z with z = y2 - v, |z| <= speed.
  const Interval excess = u[0] - p[P::kFv1] * Interval(v_);
  double power = power_bound(excess.mag(), p[P::kFv1].lo(), speed);
  if (v_ != 0.0 && p[P::kFv1].lo() > 0.0)  // the largest (u - fv1 v)^2 / (4 fv1) over the box
    power = std::min(power, (sqr(excess) / (Interval(4.0) * p[P::kFv1])).hi());
  // The pendulum: (w2 + v^2 mu1 sin(2 y3) / 2) y4 - fv2 y4^2, |sin(2 y3)| <= 1.
  const Interval w2 = pendulum_input_ >= 0 ? u[pendulum_input_] : Interval(0.0);
  const double pull =
      (Interval(w2.mag()) + sqr(Interval(v_)) * Interval(p[P::kMu1].mag()) / Interval(2.0)).hi();
  if (pull > 0.0)
    power = (Interval(power) + Interval(power_bound(pull, p[P::kFv2].lo(), speed))).hi();
  return (Interval(power) / Interval(p[P::kMug].lo())).hi();
}

std::vector<Interval> FurutaEnergy::level_box(double s, const Interval* p,
                                              const Interval* start) const {
  std::vector<Interval> box(4, Interval::entire());
  const double v = speed_bound(s, p, least_eigenvalue(p));
  if (std::isfinite(v)) {
    box[S::kArmSpeed] = Interval(v_) + Interval(-v, v);
    box[S::kPendulumSpeed] = Interval(-v, v);
  }
  // 1 - cos y3 <= s < 2 keeps y3 off every odd multiple of pi, so it stays in the branch
  // 2 pi k + (-pi, pi) it started in, within acos(1 - s) = 2 atan(sqrt(s / (2 - s))) of 2 pi k.
  const Interval& y3 = start[S::kPendulumAngle];
  if (y3.is_empty() || !y3.is_bounded()) return box;
  const double k = std::round(y3.mid() / (2.0 * std::numbers::pi));
  const Interval centre = Interval(2.0 * k) * pi();
  const Interval shifted = y3 - centre;
  const Interval level(std::max(s, 0.0));
  const Interval room = Interval(2.0) - level;
  if (!(shifted.lo() > -pi().lo()) || !(shifted.hi() < pi().lo()) || !(room.lo() > 0.0)) return box;
  const double a = (Interval(2.0) * atan(sqrt(level / room))).hi();
  box[S::kPendulumAngle] = centre + Interval(-a, a);
  return box;
}

std::vector<std::unique_ptr<StorageFunction>> FurutaEnergy::variants(
    const Interval* p, const std::vector<std::vector<Interval>>& inputs) const {
  std::vector<std::unique_ptr<StorageFunction>> out;
  if (inputs.empty() || !(p[P::kFv1].lo() > 0.0)) return out;
  double sum = 0.0;
  for (const auto& u : inputs) sum += u[0].mid();
  const double mean = sum / static_cast<double>(inputs.size());
  if (mean == 0.0 || !std::isfinite(mean)) return out;
  for (int k = 0; k < 5; ++k) {
    const double fv1 = p[P::kFv1].lo() + 0.25 * k * (p[P::kFv1].hi() - p[P::kFv1].lo());
    out.push_back(std::make_unique<FurutaEnergy>(pendulum_input_, mean / fv1));
  }
  return out;
}

std::vector<double> storage_bounds(const StorageFunction& f, const Interval* p, double s0,
                                   const std::vector<double>& t,
                                   const std::vector<std::vector<Interval>>& inputs) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> out(t.size(), kInf);
  if (t.empty() || !(s0 < kInf)) return out;
  out[0] = s0;
  double current = s0;
  for (std::size_t i = 0; i + 1 < t.size(); ++i) {
    const std::vector<Interval>& u = inputs[i];
    const Interval h = Interval(t[i + 1]) - Interval(t[i]);
    const auto step = [&](double level) {
      return (Interval(current) + h * Interval(f.rate_bound(level, p, u.data()))).hi();
    };
    // A level C with current + h rate(C) < C bounds S over the whole period (were S to reach C
    // first at some time in it, it would be below current + h rate(C) there), and S at its end
    // by current + h rate(C).
    double guess = step(current);
    bool proved = false;
    for (int iteration = 0; iteration < 30 && std::isfinite(guess); ++iteration) {
      const double level = guess + std::fabs(guess) * 1e-6 + 1e-300;
      const double end = step(level);
      if (end < level) {
        current = end;
        proved = true;
        break;
      }
      guess = end;
    }
    if (!proved) return out;
    out[i + 1] = current;
  }
  return out;
}

const StorageFunction& FurutaPendulumDynamics::storage() {
  static const FurutaEnergy energy(-1);
  return energy;
}

const StorageFunction& FurutaPendulumDisturbedDynamics::storage() {
  static const FurutaEnergy energy(1);
  return energy;
}

}  // namespace vnmpc
