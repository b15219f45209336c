// The affine Taylor evaluator against the interval one at sampled points: for every point e of
// the symbol box, the point Taylor coefficients must lie in the affine forms evaluated at e.
// With product symbols (internal::SymbolPair), e_at is set to e_s e_t at each sample.

#include "model/internal/affine_taylor.h"

#include <array>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "model/furuta_pendulum.h"
#include "model/internal/taylor_evaluator.h"
#include "model/ode_model.h"
#include "model/parameter_set.h"

namespace vnmpc {
namespace {

using internal::AffineTaylorEvaluator;

struct Scenario {
  const char* name;
  std::vector<double> y0, y_rad;  // state centres and radii
  double u0, u_rad;
  double p_scale;  // parameter radius relative to the paper box radius
  // Each state's dependence on each parameter's symbol, relative to the state's radius: the
  // integrator's sets after the first step, where sin, cos and 1/x see the parameters.
  double coupling = 0.0;
};

void check(const Scenario& sc, int order, int samples, bool with_pairs = false) {
  FurutaPendulum model;
  const ParameterSet paper = paper_parameters();
  const int n = model.n_states(), np = model.n_params();
  // Symbols: one per state, one for the input, one per parameter; with pairs, then one product
  // symbol for each parameter with each other symbol.
  const int base = n + 1 + np;
  std::vector<internal::SymbolPair> pairs;
  if (with_pairs) {
    for (int j = n + 1; j < base; ++j) {
      for (int c = 0; c < j; ++c) pairs.push_back({j, c, base + static_cast<int>(pairs.size())});
    }
  }
  const int N = base + static_cast<int>(pairs.size());
  std::vector<AffineTaylorEvaluator::Input> y(n), u(1), p(np);
  for (int i = 0; i < n; ++i) {
    y[i].c = sc.y0[i];
    y[i].l.assign(N, 0.0);
    y[i].l[i] = sc.y_rad[i];
    for (int j = 0; j < np; ++j) y[i].l[n + 1 + j] = sc.coupling * sc.y_rad[i];
  }
  u[0].c = sc.u0;
  u[0].l.assign(N, 0.0);
  u[0].l[n] = sc.u_rad;
  for (int j = 0; j < np; ++j) {
    p[j].c = paper.values[j].mid();
    p[j].l.assign(N, 0.0);
    p[j].l[n + 1 + j] = sc.p_scale * paper.values[j].rad();
  }
  AffineTaylorEvaluator affine(model.graph(), order, N);
  ASSERT_TRUE(affine.run(y, u, p, N, order, pairs)) << sc.name;
  internal::TaylorEvaluator point(model.graph(), order, 0);
  internal::TaylorEvaluator boxed(model.graph(), order, 0);
  // The interval evaluator over the whole box, for the tightness figure.
  {
    std::vector<Interval> yb(n), ub(1), pb(np);
    for (int i = 0; i < n; ++i) {
      const double r = sc.y_rad[i] * (1.0 + np * sc.coupling);
      yb[i] = Interval(sc.y0[i] - r, sc.y0[i] + r);
    }
    ub[0] = Interval(sc.u0 - sc.u_rad, sc.u0 + sc.u_rad);
    for (int j = 0; j < np; ++j) {
      const double r = sc.p_scale * paper.values[j].rad();
      pb[j] = Interval(paper.values[j].mid() - r, paper.values[j].mid() + r);
    }
    boxed.run(yb.data(), ub.data(), pb.data(), order);
    double worst = 0.0, best = 1e300;
    for (int i = 0; i < n; ++i) {
      for (int k = 1; k <= order; ++k) {
        const double wa = affine.coef(i, k).range().width(), wi = boxed.coef(i, k).width();
        if (wi > 0.0) worst = std::max(worst, wa / wi), best = std::min(best, wa / wi);
      }
    }
    std::printf("[figure] %s%s: affine range width / interval width, orders 1..%d: %.3g .. %.3g\n",
                sc.name, with_pairs ? " (product symbols)" : "", order, best, worst);
  }
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int checked = 0;
  for (int s = 0; s < samples; ++s) {
    std::vector<double> e(N);
    for (int c = 0; c < base; ++c) e[c] = s < 8 ? ((s >> (c % 3)) & 1 ? 1.0 : -1.0) : unit(rng);
    for (const auto& q : pairs) e[q.at] = e[q.s] * e[q.t];
    auto at_e = [&](const AffineTaylorEvaluator::Input& in) {
      Interval v(in.c);
      for (int c = 0; c < N; ++c) {
        if (in.l[c] != 0.0) v += Interval(in.l[c]) * Interval(e[c]);
      }
      return v;
    };
    std::vector<Interval> yp(n), up(1), pp(np);
    for (int i = 0; i < n; ++i) yp[i] = at_e(y[i]);
    up[0] = at_e(u[0]);
    for (int j = 0; j < np; ++j) pp[j] = at_e(p[j]);
    point.run(yp.data(), up.data(), pp.data(), order);
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k <= order; ++k) {
        const internal::AffineView f = affine.coef(i, k);
        Interval at(*f.c);
        for (int c = 0; c < N; ++c) at += Interval(f.l[c]) * Interval(e[c]);
        at += Interval(-*f.r, *f.r);
        const Interval truth = point.coef(i, k);
        ASSERT_FALSE(intersect(at, truth).is_empty())
            << sc.name << " sample " << s << " state " << i << " order " << k << ": affine "
            << to_string(at, 17) << ", point " << to_string(truth, 17);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 0);
}

// The evaluator's radius of dy2/dt over the wide box (order 1), with or without product symbols.
double first_order_radius(bool with_pairs) {
  FurutaPendulum model;
  const ParameterSet paper = paper_parameters();
  const int n = model.n_states(), np = model.n_params(), base = n + 1 + np;
  std::vector<internal::SymbolPair> pairs;
  if (with_pairs) {
    for (int j = n + 1; j < base; ++j) {
      for (int c = 0; c < j; ++c) pairs.push_back({j, c, base + static_cast<int>(pairs.size())});
    }
  }
  const int N = base + static_cast<int>(pairs.size());
  const double y0[] = {0.0, 0.5, 2.6, -1.0}, y_rad[] = {0.05, 0.3, 0.1, 0.5};
  std::vector<AffineTaylorEvaluator::Input> y(n), u(1), p(np);
  for (int i = 0; i < n; ++i) {
    y[i] = {y0[i], std::vector<double>(N, 0.0), 0.0};
    y[i].l[i] = y_rad[i];
  }
  u[0] = {0.0, std::vector<double>(N, 0.0), 0.0};
  u[0].l[n] = 0.125;
  for (int j = 0; j < np; ++j) {
    p[j] = {paper.values[j].mid(), std::vector<double>(N, 0.0), 0.0};
    p[j].l[n + 1 + j] = paper.values[j].rad();
  }
  AffineTaylorEvaluator affine(model.graph(), 2, N);
  if (!affine.run(y, u, p, N, 2, pairs)) return -1.0;
  return *affine.coef(1, 1).r;
}

TEST(AffineTaylor, PointCoefficientsLieInTheFormsAtTheirSymbols) {
  check({"near rest", {0.0, 0.0, 0.01, 0.0}, {1e-3, 1e-3, 1e-2, 1e-2}, 0.1, 0.1, 0.0}, 16, 400);
  check({"hanging -100 deg", {0.1, 0.3, -1.745, 0.5}, {1e-4, 1e-4, 1e-4, 1e-4}, 0.0, 0.0, 0.05}, 16,
        400);
  check({"wide", {0.0, 0.5, 2.6, -1.0}, {0.05, 0.3, 0.1, 0.5}, 0.0, 0.125, 1.0}, 12, 400);
}

TEST(AffineTaylor, ProductSymbolsHoldAtEveryPointOfTheirManifold) {
  check({"near rest", {0.0, 0.0, 0.01, 0.0}, {1e-3, 1e-3, 1e-2, 1e-2}, 0.1, 0.1, 1.0}, 12, 300,
        true);
  check({"wide", {0.0, 0.5, 2.6, -1.0}, {0.05, 0.3, 0.1, 0.5}, 0.0, 0.125, 1.0}, 12, 400, true);
  // States that depend on the parameters: sin, cos and the reciprocal take their second-order
  // expansion, whose quadratic part goes onto the product symbols.
  check({"coupled", {0.0, 0.5, 2.6, -1.0}, {0.02, 0.1, 0.04, 0.2}, 0.0, 0.125, 0.5, 0.4}, 12, 400,
        true);
  check({"coupled, near the top",
         {0.1, -0.3, 0.05, 0.8},
         {0.01, 0.1, 0.1, 0.3},
         0.05,
         0.05,
         0.2,
         0.3},
        12, 400, true);
}

TEST(AffineTaylor, ProductSymbolsCarryWhatTheErrorRadiusHeld) {
  // The bilinear parameter terms move from r to the product symbols: dy2/dt's error radius over
  // the wide box must shrink markedly.
  const double without = first_order_radius(false), with = first_order_radius(true);
  std::printf("[figure] dy2/dt error radius over the wide box: %.4g without, %.4g with products\n",
              without, with);
  ASSERT_GT(without, 0.0);
  ASSERT_GT(with, 0.0);
  EXPECT_LT(with, 0.6 * without);
}

// The three functions the evaluator expands at order 0, alone: y' = (sin y1, cos y1, 1 / y2)
// with y1, y2 depending on three parameters, so y^[1] is the function's form itself.
struct FunctionsDynamics {
  static constexpr const char* kName = "functions";
  static std::vector<Variable> states() { return {{"a", "-"}, {"b", "-"}, {"c", "-"}}; }
  static std::vector<Variable> inputs() { return {}; }
  static std::vector<Variable> params() { return {{"p", "-"}, {"q", "-"}, {"s", "-"}}; }
  template <class T>
  static void rhs(const T* y, const T*, const T*, T* dy) {
    using std::cos;
    using std::sin;
    dy[0] = sin(y[0]);
    dy[1] = cos(y[0]);
    dy[2] = T(1.0) / y[1];
  }
};

// Error radius of sin, cos and 1/x of forms over three parameter symbols, with or without
// their product symbols; every sampled point of the pairs' manifold must lie in the forms.
// `remainder`: the arguments' error radii, relative to the spread (sampled at both ends).
std::array<double, 3> function_radii(bool with_pairs, double spread, double remainder = 0.002) {
  ModelOf<FunctionsDynamics> model;
  const int n = 3, np = 3;
  std::vector<internal::SymbolPair> pairs;
  if (with_pairs) {
    for (int s = 0; s < np; ++s) {
      for (int t = 0; t < s; ++t) pairs.push_back({s, t, np + static_cast<int>(pairs.size())});
    }
  }
  const int N = np + static_cast<int>(pairs.size());
  const double centre[] = {0.7, 1.3, 0.0}, weight[3][3] = {{0.5, -0.3, 0.2}, {0.2, 0.4, -0.1}};
  std::vector<AffineTaylorEvaluator::Input> y(n), p(np);
  for (int i = 0; i < n; ++i) {
    y[i] = {centre[i], std::vector<double>(N, 0.0), i == 2 ? 0.0 : remainder * spread};
    for (int j = 0; j < np; ++j) y[i].l[j] = spread * weight[i][j];
  }
  if (with_pairs) y[0].l[np] = 0.05 * spread;  // a state that already holds a product symbol
  for (int j = 0; j < np; ++j) p[j] = {1.0, std::vector<double>(N, 0.0), 0.0};
  AffineTaylorEvaluator affine(model.graph(), 1, N);
  EXPECT_TRUE(affine.run(y, {}, p, N, 1, pairs));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    std::vector<double> e(N);
    for (int j = 0; j < np; ++j) e[j] = k < 8 ? ((k >> j) & 1 ? 1.0 : -1.0) : unit(rng);
    for (const auto& q : pairs) e[q.at] = e[q.s] * e[q.t];
    auto value = [&](int i, double extra) {
      Interval v(y[i].c);
      for (int c = 0; c < N; ++c) v += Interval(y[i].l[c]) * Interval(e[c]);
      return v + Interval(extra);
    };
    const double r0 = y[0].r * (k % 3 == 0 ? 1.0 : k % 3 == 1 ? -1.0 : unit(rng));
    const double r1 = y[1].r * (k % 3 == 0 ? -1.0 : k % 3 == 1 ? 1.0 : unit(rng));
    const Interval truth[] = {sin(value(0, r0)), cos(value(0, r0)), Interval(1.0) / value(1, r1)};
    for (int i = 0; i < n; ++i) {
      const internal::AffineView f = affine.coef(i, 1);
      Interval at(*f.c);
      for (int c = 0; c < N; ++c) at += Interval(f.l[c]) * Interval(e[c]);
      at += Interval(-*f.r, *f.r);
      EXPECT_FALSE(intersect(at, truth[i]).is_empty())
          << "function " << i << " sample " << k << ": form " << to_string(at, 17) << ", point "
          << to_string(truth[i], 17);
    }
  }
  return {*affine.coef(0, 1).r, *affine.coef(1, 1).r, *affine.coef(2, 1).r};
}

TEST(AffineTaylor, SinCosAndTheReciprocalCarryTheirQuadraticPartOnTheProductSymbols) {
  for (double spread : {0.02, 0.1, 0.3}) {
    const auto without = function_radii(false, spread), with = function_radii(true, spread);
    std::printf(
        "[figure] spread %.2f: error radius of sin, cos, 1/x: %.3g %.3g %.3g without "
        "product symbols, %.3g %.3g %.3g with\n",
        spread, without[0], without[1], without[2], with[0], with[1], with[2]);
    // Never wider; and where the second-order term dominates the error (not the third-order
    // one, as for 1/x over a range of +-30 %, where its min-max line is kept), markedly tighter:
    // what stays is the diagonal sum l_s^2 e_s^2 (3 symbols here, 7 parameters in the
    // integrator) and the one unpaired product symbol.
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(with[i], without[i] * (1.0 + 1e-9)) << "function " << i;
      if (spread <= 0.1) {
        EXPECT_LT(with[i], 0.75 * without[i]) << "function " << i;
      }
    }
  }
  // Arguments with a wide error radius of their own: the cross term (2 L + R) R of X^2 is then
  // a large part of the bound, and the samples at R's ends test it. The second-order form must
  // still be the one taken (narrower), or this would test the first-order one.
  const auto without = function_radii(false, 0.1, 0.06), with = function_radii(true, 0.1, 0.06);
  std::printf(
      "[figure] spread 0.10, argument radius 0.006: %.3g %.3g %.3g without, %.3g %.3g %.3g with\n",
      without[0], without[1], without[2], with[0], with[1], with[2]);
  for (int i = 0; i < 3; ++i) EXPECT_LT(with[i], without[i]) << "function " << i;
}

}  // namespace
}  // namespace vnmpc
