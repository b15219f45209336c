// The refined hull (branch and bound over the uncertainty box) must contain every sampled
// trajectory, and its own sampled hull, wherever it says it completed.

#include "model/refined_hull.h"

#include <random>

#include <gtest/gtest.h>

#include "model/furuta_pendulum.h"

namespace vnmpc {
namespace {

const BenchmarkProblem& problem(const std::string& name) {
  static const auto all = benchmark_problems();
  for (const auto& p : all)
    if (p.name == name) return p;
  throw std::logic_error("no problem " + name);
}

// Trajectories with every uncertain quantity drawn in its box (a third at a random vertex),
// each checked at t_end against the hull with a margin for the reference's own error.
int escapes(const OdeModel& model, const BenchmarkProblem& p, const std::vector<Interval>& hull,
            int samples) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto draw = [&](const Interval& x, bool vertex) {
    const double s = unit(rng);
    return vertex ? (s < 0.5 ? x.lo() : x.hi()) : x.lo() + s * x.width();
  };
  int out = 0;
  for (int k = 0; k < samples; ++k) {
    const bool vertex = k % 3 == 0;
    std::vector<double> y0, params;
    for (const auto& x : p.y0) y0.push_back(draw(x, vertex));
    for (const auto& x : p.params) params.push_back(draw(x, vertex));
    PiecewiseConstantInput input{p.dt, {}};
    for (const auto& seg : p.inputs) input.values.push_back({draw(seg[0], vertex)});
    const auto y = simulate_point(model, y0, params, input, {p.t_end}, {1e-12, 1e-12, 1e-5})[0];
    for (std::size_t i = 0; i < y.size(); ++i) {
      const double margin = 1e-8 * (1.0 + std::fabs(y[i]));
      if (!(hull[i].lo() - margin <= y[i] && y[i] <= hull[i].hi() + margin)) {
        ++out;
        break;
      }
    }
  }
  return out;
}

TEST(RefinedHull, ConvergesOnB3AndContainsTheSamples) {
  FurutaPendulum model;
  ValidatedIntegrator integrator(model);
  const auto& p = problem("B3");
  RefineOptions o;
  o.max_seconds = 1e6;  // the integration budget decides, not the machine
  o.tolerance = 0.02;
  const RefinedRun r = refine_hull(p, integrator, o);
  ASSERT_TRUE(r.hull.summary.ok()) << r.hull.summary.message;
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r.worst_excess, o.tolerance);
  EXPECT_GT(r.pieces, 1);
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(r.sampled_end[i].subset(r.hull.end[i])) << i;
    EXPECT_LE(r.hull.end[i].width(), r.sampled_end[i].width() * (1.0 + 2.0 * o.tolerance)) << i;
  }
  EXPECT_EQ(escapes(model, p, r.hull.end, 600), 0);
}

TEST(RefinedHull, CompletesB2WhereOneIntegrationFails) {
  // Without product symbols one integration of B2 fails (with them it completes, below).
  FurutaPendulum model;
  ValidatedIntegratorOptions options;
  options.product_symbols = false;
  ValidatedIntegrator integrator(model, options);
  const auto& p = problem("B2");
  ASSERT_FALSE(run_benchmark(p, integrator).summary.ok());
  RefineOptions o;
  o.max_seconds = 1e6;  // the integration budget decides, not the machine
  o.max_integrations = 300;
  const RefinedRun r = refine_hull(p, integrator, o);
  ASSERT_TRUE(r.hull.summary.ok()) << r.hull.summary.message;
  EXPECT_LE(r.integrations, 300);
  EXPECT_GT(r.completed_integrations, 1);  // one integration fails, so it took cuts
  EXPECT_LE(r.completed_integrations, r.integrations);
  EXPECT_GE(r.completed_seconds, 0.0);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(r.sampled_end[i].subset(r.hull.end[i])) << i;
  EXPECT_EQ(escapes(model, p, r.hull.end, 600), 0);
}

TEST(RefinedHull, OneIntegrationWithProductSymbolsCompletesB2) {
  FurutaPendulum model;
  ValidatedIntegrator integrator(model);
  const auto& p = problem("B2");
  const BenchmarkRun run = run_benchmark(p, integrator);
  ASSERT_TRUE(run.summary.ok()) << run.summary.message;
  EXPECT_EQ(escapes(model, p, run.end, 600), 0);
}

TEST(RefinedHull, ReportsWhereItStopsWhenTheBudgetRunsOut) {
  FurutaPendulum model;
  ValidatedIntegrator integrator(model);
  RefineOptions o;
  o.max_seconds = 1e6;  // the integration budget decides, not the machine
  o.max_integrations = 9;
  const RefinedRun r = refine_hull(problem("B4"), integrator, o);
  EXPECT_FALSE(r.hull.summary.ok());
  EXPECT_FALSE(r.converged);
  EXPECT_LE(r.integrations, 9);
  EXPECT_GT(r.hull.summary.t_reached, 0.0);
  EXPECT_NE(r.hull.summary.message.find("pieces"), std::string::npos);
  EXPECT_LT(r.completed_seconds, 0.0);
  EXPECT_EQ(r.completed_integrations, -1);
}

}  // namespace
}  // namespace vnmpc
