// Inputs that vary within a step (ValidatedIntegrator::advance's `variation`): a disturbance
// torque is not held per sample period, and a tube computed for held inputs need not contain
// what a varying one does. Checked against exact and fine-step solutions under sampled
// piecewise-constant inputs that switch inside the periods.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "model/validated_integrator.h"

namespace vnmpc {
namespace {

/// x' = w y, y' = -w x + u: one turn per input period T = 2 pi / w, so a held input returns the
/// state to where it was, and an input that changes sign half-way does not.
struct OscillatorDynamics {
  static constexpr const char* kName = "oscillator";
  static std::vector<Variable> states() { return {{"x", "1"}, {"y", "1"}}; }
  static std::vector<Variable> inputs() { return {{"u", "1"}}; }
  static std::vector<Variable> params() { return {{"w", "1/s"}}; }
  template <class T>
  static void rhs(const T* y, const T* u, const T* p, T* dy) {
    dy[0] = p[0] * y[1];
    dy[1] = u[0] - p[0] * y[0];
  }
};

constexpr double kOmega = 62.5;  // exactly representable
const double kPeriod = 2.0 * M_PI / kOmega;

/// The oscillator's exact solution over duration d under the constant input u.
void rotate(double& x, double& y, double u, double d) {
  const double xe = u / kOmega, c = std::cos(kOmega * d), s = std::sin(kOmega * d);
  const double dx = x - xe;
  x = xe + dx * c + y * s;
  y = -dx * s + y * c;
}

bool contains(const std::vector<Interval>& box, const std::vector<double>& v, double slack) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!(v[i] >= box[i].lo() - slack && v[i] <= box[i].hi() + slack)) return false;
  }
  return true;
}

TEST(VaryingInput, HeldTubesMissAnInputThatSwitchesInsideThePeriodAndVaryingOnesHoldIt) {
  ModelOf<OscillatorDynamics> model;
  ValidatedIntegrator integ(model);
  const std::vector<Interval> p = {Interval(kOmega)};
  const std::vector<Interval> u = {Interval(-1.0, 1.0)};
  const std::vector<double> variation = {2.0};
  const int periods = 3;

  // Held: every input gives back the start (0, 0) after a period; +1 then -1 ends at (-4/w, 0).
  SetState held = integ.initial({Interval(0.0), Interval(0.0)}, p);
  ASSERT_TRUE(integ.advance(held, p, u, kPeriod).ok());
  double x = 0.0, y = 0.0;
  rotate(x, y, 1.0, kPeriod / 2);
  rotate(x, y, -1.0, kPeriod / 2);
  EXPECT_NEAR(x, -4.0 / kOmega, 1e-12);
  EXPECT_FALSE(contains(held.box, {x, y}, 0.0))
      << "held tube x " << held.box[0] << " should miss the switched input's " << x;

  // Varying: random inputs in [-1, 1] switching at random times hold at every period's end and
  // in every step's box at the switch times.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  SetState st = integ.initial({Interval(0.0), Interval(0.0)}, p);
  Tube tube;
  std::vector<std::vector<Interval>> ends;
  for (int k = 1; k <= periods; ++k) {
    ASSERT_TRUE(integ.advance(st, p, u, k * kPeriod, &tube, nullptr, &variation).ok());
    ends.push_back(st.box);
  }
  int checked = 0;
  for (int sample = 0; sample < 2000; ++sample) {
    double sx = 0.0, sy = 0.0, t = 0.0;
    for (int k = 0; k < periods; ++k) {
      // Bang-bang around a random switch, or random levels at random times.
      std::vector<double> cuts = {k * kPeriod};
      const int pieces = sample % 2 == 0 ? 2 : 1 + static_cast<int>(6 * uni(rng));
      for (int j = 1; j < pieces; ++j) cuts.push_back(k * kPeriod + kPeriod * uni(rng));
      std::sort(cuts.begin(), cuts.end());
      cuts.push_back((k + 1) * kPeriod);
      for (std::size_t j = 0; j + 1 < cuts.size(); ++j) {
        const double level =
            sample % 2 == 0 ? (j == 0 ? 1.0 : -1.0) * (sample % 4 == 0 ? 1 : -1) : 2 * uni(rng) - 1;
        rotate(sx, sy, level, cuts[j + 1] - cuts[j]);
        t = cuts[j + 1];
        if (j + 2 < cuts.size()) {
          const std::vector<Interval> at = tube.at(t);
          EXPECT_TRUE(contains(at, {sx, sy}, 1e-12)) << "t " << t;
        }
      }
      EXPECT_TRUE(contains(ends[static_cast<std::size_t>(k)], {sx, sy}, 1e-12))
          << "period " << k << " x " << sx << " not in " << ends[static_cast<std::size_t>(k)][0];
      ++checked;
    }
  }
  EXPECT_EQ(checked, 2000 * periods);
  std::printf(
      "[figure] varying-input oscillator, one turn per period: x width %.3g after one "
      "period (held %.3g; the switched input reaches %.3g)\n",
      ends[0][0].width(), held.box[0].width(), 4.0 / kOmega);
}

/// The Furuta pendulum with a disturbance torque of +-w on the arm that switches inside the 2 ms
/// sample periods, against RK4 at 1/40 of a period (switches on its grid).
TEST(VaryingInput, FurutaTubesHoldADisturbanceThatSwitchesInsideEachSamplePeriod) {
  ModelOf<FurutaPendulumDynamics> model;
  ValidatedIntegrator integ(model);
  const ParameterSet paper = paper_parameters();
  std::vector<Interval> p;  // 2 % of the paper's widths around its centre
  for (const auto& x : paper.values) p.push_back(x.mid() + Interval(-0.01, 0.01) * x.rad());
  const double w = 0.01, h = 0.002;
  const int periods = 100, sub = 40;
  const std::vector<Interval> u = {Interval(-w, w)};
  const std::vector<double> variation = {2 * w};
  const std::vector<Interval> y0 = {Interval(0.0), Interval(0.0), Interval(1.0), Interval(0.0)};

  SetState st = integ.initial(y0, p), held = integ.initial(y0, p);
  std::vector<std::vector<Interval>> ends;
  for (int k = 1; k <= periods; ++k) {
    ASSERT_TRUE(integ.advance(st, p, u, k * h, nullptr, nullptr, &variation).ok()) << k;
    ASSERT_TRUE(integ.advance(held, p, u, k * h).ok()) << k;
    ends.push_back(st.box);
  }
  std::printf(
      "[figure] varying-input Furuta, +-%g N m over %d periods of %g s: y2 width %.4g "
      "(held %.4g), y4 %.4g (held %.4g)\n",
      w, periods, h, st.box[1].width(), held.box[1].width(), st.box[3].width(),
      held.box[3].width());
  EXPECT_LT(st.box[1].width(), 2.0 * held.box[1].width());  // the second-order bound at work

  std::mt19937 rng(11);
  std::uniform_int_distribution<int> cut(1, sub - 1);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  auto rk4 = [&](std::vector<double>& y, const std::vector<double>& pv, double tau, double dt) {
    auto f = [&](const std::vector<double>& a) {
      std::vector<double> d(4);
      model.rhs(a.data(), &tau, pv.data(), d.data());
      return d;
    };
    std::vector<double> k1 = f(y), t(4);
    for (int i = 0; i < 4; ++i) t[i] = y[i] + 0.5 * dt * k1[i];
    std::vector<double> k2 = f(t);
    for (int i = 0; i < 4; ++i) t[i] = y[i] + 0.5 * dt * k2[i];
    std::vector<double> k3 = f(t);
    for (int i = 0; i < 4; ++i) t[i] = y[i] + dt * k3[i];
    std::vector<double> k4 = f(t);
    for (int i = 0; i < 4; ++i) y[i] += dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  };
  int outside_held = 0;
  for (int sample = 0; sample < 60; ++sample) {
    std::vector<double> pv;
    for (const auto& x : p) pv.push_back(x.lo() + uni(rng) * x.width());
    std::vector<double> y = {0.0, 0.0, 1.0, 0.0};
    for (int k = 0; k < periods; ++k) {
      const int c = cut(rng);
      const double sign = uni(rng) < 0.5 ? 1.0 : -1.0;
      for (int j = 0; j < sub; ++j) rk4(y, pv, (j < c ? w : -w) * sign, h / sub);
      ASSERT_TRUE(contains(ends[static_cast<std::size_t>(k)], y, 1e-9))
          << "sample " << sample << " period " << k;
    }
    outside_held += contains(held.box, y, 0.0) ? 0 : 1;
  }
  std::printf(
      "[soundness] varying-input Furuta: 60 switched disturbances x %d periods inside the "
      "varying tube; %d of them end outside the held one\n",
      periods, outside_held);
}

}  // namespace
}  // namespace vnmpc
