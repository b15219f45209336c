// The affine Taylor evaluator against the interval one at sampled points: for every point e of
// the symbol box, the point Taylor coefficients must lie in the affine forms evaluated at e.
// With product symbols (internal::SymbolPair), e_at is set to e_s e_t at each sample.

#include "model/internal/affine_taylor.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "model/furuta_pendulum.h"
#include "model/internal/taylor_evaluator.h"
#include "model/parameter_set.h"

namespace vnmpc {
namespace {

using internal::AffineTaylorEvaluator;

struct Scenario {
  const char* name;
  std::vector<double> y0, y_rad;  // state centres and radii
  double u0, u_rad;
  double p_scale;  // parameter radius relative to the paper box radius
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
    for (int i = 0; i < n; ++i) yb[i] = Interval(sc.y0[i] - sc.y_rad[i], sc.y0[i] + sc.y_rad[i]);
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
    std::vector<Interval> yp(n), up(1), pp(np);
    for (int i = 0; i < n; ++i) yp[i] = Interval(y[i].c) + Interval(y[i].l[i]) * Interval(e[i]);
    up[0] = Interval(u[0].c) + Interval(u[0].l[n]) * Interval(e[n]);
    for (int j = 0; j < np; ++j) {
      pp[j] = Interval(p[j].c) + Interval(p[j].l[n + 1 + j]) * Interval(e[n + 1 + j]);
    }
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

}  // namespace
}  // namespace vnmpc
