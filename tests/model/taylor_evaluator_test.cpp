#include "model/internal/taylor_evaluator.h"

#include <cmath>

#include <gtest/gtest.h>

#include "model/ode_model.h"

namespace vnmpc {
namespace {

// y1' = y2, y2' = -y1 (harmonic oscillator): y1 = sin t, y2 = cos t from (0, 1).
struct Harmonic {
  static constexpr const char* kName = "harmonic";
  static std::vector<Variable> states() { return {{"x", ""}, {"v", ""}}; }
  static std::vector<Variable> inputs() { return {{"u", ""}}; }
  static std::vector<Variable> params() { return {{"k", ""}}; }
  template <class T>
  static void rhs(const T* y, const T* u, const T* p, T* dy) {
    dy[0] = y[1];
    dy[1] = u[0] - p[0] * y[0];
  }
};

// y' = sin(y) * y / (1 + y*y): exercises sin/cos pairs, division and squares.
struct Mixed {
  static constexpr const char* kName = "mixed";
  static std::vector<Variable> states() { return {{"y", ""}}; }
  static std::vector<Variable> inputs() { return {}; }
  static std::vector<Variable> params() { return {}; }
  template <class T>
  static void rhs(const T* y, const T*, const T*, T* dy) {
    using std::cos;
    using std::sin;
    dy[0] = sin(y[0]) * y[0] / (T(1.0) + y[0] * y[0]) + cos(y[0]);
  }
};

TEST(TaylorEvaluator, HarmonicOscillatorCoefficientsAreSineAndCosine) {
  ModelOf<Harmonic> m;
  internal::TaylorEvaluator ev(m.graph(), 12, 2);
  const Interval y0[] = {Interval(0.0), Interval(1.0)}, u[] = {Interval(0.0)},
                 p[] = {Interval(1.0)};
  internal::TaylorEvaluator::Seeds seeds{{0, 1}, {-1}, {-1}};
  ev.run(y0, u, p, 12, 2, &seeds);
  double fact = 1.0;
  for (int k = 0; k <= 12; ++k) {
    if (k > 0) fact *= k;
    const double s = (k % 2 == 1) ? ((k / 2) % 2 == 0 ? 1.0 : -1.0) / fact : 0.0;  // sin
    const double c = (k % 2 == 0) ? ((k / 2) % 2 == 0 ? 1.0 : -1.0) / fact : 0.0;  // cos
    EXPECT_TRUE(ev.coef(0, k).contains(s)) << k;
    EXPECT_TRUE(ev.coef(1, k).contains(c)) << k;
    EXPECT_LT(ev.coef(0, k).width(), 1e-14);
    // d y1^[k] / d y1(0) is the coefficient of cos t, d / d y2(0) that of sin t.
    EXPECT_TRUE(ev.grad(0, k)[0].contains(c)) << k;
    EXPECT_TRUE(ev.grad(0, k)[1].contains(s)) << k;
  }
}

TEST(TaylorEvaluator, CoefficientsMatchFiniteDifferencesOfTheFlow) {
  // Compare the Taylor polynomial with a fine RK4 solution at small t.
  ModelOf<Mixed> m;
  internal::TaylorEvaluator ev(m.graph(), 20, 1);
  const double y0 = 0.7;
  const Interval y[] = {Interval(y0)};
  ev.run(y, nullptr, nullptr, 20);
  const double t = 0.1;
  double poly = 0.0;
  for (int k = 20; k >= 0; --k) poly = poly * t + ev.coef(0, k).mid();
  auto f = [](double v) { return std::sin(v) * v / (1 + v * v) + std::cos(v); };
  double v = y0;
  const int n = 10000;
  const double h = t / n;
  for (int i = 0; i < n; ++i) {
    const double k1 = f(v), k2 = f(v + h / 2 * k1), k3 = f(v + h / 2 * k2), k4 = f(v + h * k3);
    v += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  EXPECT_NEAR(poly, v, 1e-12);
}

TEST(TaylorEvaluator, FirstCoefficientIsTheGraphsNaturalEvaluation) {
  ModelOf<Mixed> m;
  internal::TaylorEvaluator ev(m.graph(), 1, 0);
  const Interval y[] = {Interval(0.5, 0.9)};
  ev.run(y, nullptr, nullptr, 1);
  std::vector<Interval> values;
  m.graph().evaluate(y, nullptr, nullptr, values);
  // Two rounding paths (accumulated sums vs term-by-term), the same enclosure up to rounding.
  const Interval a = ev.coef(0, 1), b = values[m.graph().outputs()[0]];
  EXPECT_NEAR(a.lo(), b.lo(), 1e-14);
  EXPECT_NEAR(a.hi(), b.hi(), 1e-14);
  for (double v : {0.5, 0.6, 0.75, 0.9}) {
    const double f = std::sin(v) * v / (1 + v * v) + std::cos(v);
    EXPECT_TRUE(a.contains(f) && b.contains(f)) << v;
  }
}

TEST(TaylorEvaluator, IntervalCoefficientsEnclosePointCoefficients) {
  ModelOf<Mixed> m;
  internal::TaylorEvaluator box(m.graph(), 10, 0), point(m.graph(), 10, 0);
  const Interval wide[] = {Interval(0.5, 0.9)};
  box.run(wide, nullptr, nullptr, 10);
  for (double y0 : {0.5, 0.6, 0.77, 0.9}) {
    const Interval y[] = {Interval(y0)};
    point.run(y, nullptr, nullptr, 10);
    for (int k = 0; k <= 10; ++k)
      EXPECT_TRUE(point.coef(0, k).subset(box.coef(0, k))) << k << " " << y0;
  }
}

}  // namespace
}  // namespace vnmpc
