// Soundness and genericity of the validated integrator.
//
// Soundness: trajectories sampled in the boxes (initial state, parameters, per-segment inputs,
// corners included) are integrated by a non-validated reference (Boost.Odeint dopri5 at 1e-12);
// each must lie in the tube's end box at every segment end and in the step box at random times
// inside steps. The reference's own error is allowed for by a margin of 1e-8 (absolute) plus
// 1e-8 relative, far below the widths of the wide cases.

#include "model/validated_integrator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "model/benchmark_problems.h"
#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "model/point_integrator.h"

namespace vnmpc {
namespace {

constexpr double kMargin = 1e-8;

struct Case {
  std::string name;
  std::vector<Interval> y0, params;
  std::vector<std::vector<Interval>> inputs;  // per segment
  double dt;
  double t_end;
  int samples;
};

double sample(std::mt19937_64& rng, const Interval& x, int mode) {
  if (x.is_point()) return x.lo();
  if (mode == 0) return x.lo();
  if (mode == 1) return x.hi();
  return std::uniform_real_distribution<double>(x.lo(), x.hi())(rng);
}

bool inside(const Interval& box, double v) {
  const double m = kMargin * (1.0 + std::fabs(v));
  return box.lo() - m <= v && v <= box.hi() + m;
}

// Integrates the case (one advance per segment), then checks `samples` trajectories.
void check_case(const OdeModel& model, const Case& c, const ValidatedIntegratorOptions& options,
                long& total_trajectories, bool state_symbols = false) {
  ValidatedIntegrator integrator(model, options);
  SetState state = integrator.initial(c.y0, c.params, 0.0, state_symbols);
  Tube tube;
  std::vector<double> seg_end;
  ValidatedIntegratorSummary last;
  for (std::size_t j = 0; j < c.inputs.size() && state.t < c.t_end; ++j) {
    const double end = std::min(c.t_end, (j + 1) * c.dt);
    last = integrator.advance(state, c.params, c.inputs[j], end, &tube);
    if (!last.ok()) break;
    seg_end.push_back(end);
  }
  ASSERT_FALSE(tube.steps.empty()) << c.name << ": " << last.brief_report();
  const double reached = tube.steps.back().t_hi;
  std::mt19937_64 rng(42);
  long checks = 0, escapes = 0;
  std::string first;
  for (int s = 0; s < c.samples; ++s) {
    const int mode = s < 8 ? s % 2 : 2;  // a few all-corner samples, then uniform
    std::vector<double> y0, p;
    for (const auto& x : c.y0) y0.push_back(sample(rng, x, mode));
    for (const auto& x : c.params) p.push_back(sample(rng, x, mode));
    PiecewiseConstantInput u;
    u.dt = c.dt;
    for (const auto& seg : c.inputs) {
      std::vector<double> v;
      for (const auto& x : seg)
        v.push_back(sample(rng, x, s % 3 == 0 ? static_cast<int>(rng() % 2) : mode));
      u.values.push_back(v);
    }
    // Times: every step end up to the time reached, and random times inside steps.
    std::vector<double> times;
    std::vector<const TubeStep*> step_of;
    std::vector<bool> is_end;
    for (const auto& step : tube.steps) {
      if (rng() % 4 == 0) {
        times.push_back(std::uniform_real_distribution<double>(step.t_lo, step.t_hi)(rng));
        step_of.push_back(&step);
        is_end.push_back(false);
      }
      times.push_back(step.t_hi);
      step_of.push_back(&step);
      is_end.push_back(true);
    }
    const auto ys = simulate_point(model, y0, p, u, times);
    for (std::size_t k = 0; k < times.size(); ++k) {
      if (times[k] > reached) break;
      const auto& box = is_end[k] ? step_of[k]->end : step_of[k]->all;
      for (std::size_t i = 0; i < box.size(); ++i) {
        ++checks;
        if (!inside(box[i], ys[k][i])) {
          ++escapes;
          if (first.empty()) {
            first = c.name + ": sample " + std::to_string(s) + " y" + std::to_string(i + 1) +
                    " = " + std::to_string(ys[k][i]) + " outside " + to_string(box[i]) +
                    " at t = " + std::to_string(times[k]);
          }
        }
      }
    }
  }
  total_trajectories += c.samples;
  std::printf(
      "[soundness] %-14s %5d trajectories, %8ld checks, %ld escapes (tube to t = %.4g s, %s)\n",
      c.name.c_str(), c.samples, checks, escapes, reached, to_string(last.status).c_str());
  EXPECT_EQ(escapes, 0) << first;
}

std::vector<Interval> scaled(const std::vector<Interval>& box, double fraction) {
  std::vector<Interval> out;
  for (const auto& x : box) {
    const double m = x.mid(), r = x.rad() * fraction;
    out.emplace_back(m - r, m + r);
  }
  return out;
}

TEST(ValidatedIntegrator, EverySampledTrajectoryLiesInTheTube) {
  FurutaPendulum model;
  const auto boxes = paper_parameters().values;
  const auto mid = paper_parameters().midpoint().values;
  const Interval deg = pi() / Interval(180.0);
  const Interval z(0.0);
  const std::vector<Interval> rest{z, z, z, z};
  std::vector<Case> cases = {
      {"B3", rest, mid, {{Interval(0.0, 0.25)}}, 0.16, 0.16, 2000},
      {"B3i", rest, mid, std::vector<std::vector<Interval>>(10, {Interval(0.0, 0.25)}), 0.016, 0.16,
       2000},
      {"B1p-small",
       {z, z, hull(Interval(-100.01) * deg, Interval(-99.99) * deg), z},
       scaled(boxes, 0.002),
       {{z}},
       2.0,
       2.0,
       1500},
      // Thin: the set stays below jacobian_split_width for a while, so the steps use thin_order.
      {"B1p-thin",
       {z, z, hull(Interval(-100.0) * deg - 1e-7, Interval(-100.0) * deg + 1e-7), z},
       mid,
       {{z}},
       1.0,
       1.0,
       500},
      {"B4-2%",
       {z, z, hull(Interval(149.0) * deg, Interval(150.0) * deg), z},
       scaled(boxes, 0.02),
       std::vector<std::vector<Interval>>(10, {Interval(-0.125, 0.125)}),
       0.016,
       0.16,
       2000},
      {"B2-mid", rest, mid, {{Interval(-8.05, 8.05)}}, 0.016, 0.016, 1500},
      {"B4 (full)",
       {z, z, hull(Interval(149.0) * deg, Interval(150.0) * deg), z},
       boxes,
       std::vector<std::vector<Interval>>(10, {Interval(-0.125, 0.125)}),
       0.016,
       0.16,
       1000},
  };
  long trajectories = 0;
  for (const auto& c : cases) check_case(model, c, {}, trajectories);
  std::printf("[soundness] total %ld sampled trajectories\n", trajectories);
  EXPECT_GE(trajectories, 10000);
}

// The initial box's deviations carried as symbols of their own (simulate's and coverage's
// default): sound on the wide cases; a component only a decimal's rounding wide stays in the
// remainder, so a point-like start keeps the thin steps' width (B1p's 7.9e-12 at 4 s).
TEST(ValidatedIntegrator, InitialStateSymbolsAreSoundAndSkipRoundingWideComponents) {
  FurutaPendulum model;
  const auto boxes = paper_parameters().values;
  const auto mid = paper_parameters().midpoint().values;
  const Interval deg = pi() / Interval(180.0);
  const Interval z(0.0);
  const std::vector<Interval> y0{Interval(-0.01, 0.01), z,
                                 hull(Interval(149.0) * deg, Interval(150.0) * deg),
                                 Interval(-0.05, 0.05)};
  std::vector<Case> cases = {
      {"B4-2%/sym", y0, scaled(boxes, 0.02),
       std::vector<std::vector<Interval>>(10, {Interval(-0.125, 0.125)}), 0.016, 0.16, 1500},
      {"B1p-small/sym",
       {z, z, hull(Interval(-100.01) * deg, Interval(-99.99) * deg), z},
       scaled(boxes, 0.002),
       {{z}},
       2.0,
       2.0,
       1000},
  };
  long trajectories = 0;
  for (const auto& c : cases) check_case(model, c, {}, trajectories, true);

  ValidatedIntegrator integrator(model);
  auto count_state_symbols = [](const SetState& st) {
    return std::count(st.symbol_param.begin(), st.symbol_param.end(), SetState::kInitialSymbol);
  };
  EXPECT_EQ(count_state_symbols(integrator.initial(y0, mid, 0.0, true)), 3);
  const Interval decimal = Interval(-100.0) * deg;  // a few ulps wide
  ASSERT_FALSE(decimal.is_point());
  const SetState thin = integrator.initial({z, z, decimal, z}, mid, 0.0, true);
  EXPECT_EQ(count_state_symbols(thin), 0);
  EXPECT_EQ(thin.box[2], decimal);
  EXPECT_FALSE(thin.r[2].is_point());
}

// The flow representations on their own: affine forms never restarted from the box, the
// mixed mode (mean-value form where the affine error share exceeds 0.2), the mean-value form.
TEST(ValidatedIntegrator, EachFlowFormIsSoundOnItsOwn) {
  FurutaPendulum model;
  const auto boxes = paper_parameters().values;
  const auto mid = paper_parameters().midpoint().values;
  const Interval deg = pi() / Interval(180.0);
  const Interval z(0.0);
  const std::vector<Interval> rest{z, z, z, z};
  const std::vector<Case> cases = {
      {"B3", rest, mid, {{Interval(0.0, 0.25)}}, 0.16, 0.16, 400},
      {"B3i", rest, mid, std::vector<std::vector<Interval>>(10, {Interval(0.0, 0.25)}), 0.016, 0.16,
       600},
      {"B4-2%",
       {z, z, hull(Interval(149.0) * deg, Interval(150.0) * deg), z},
       scaled(boxes, 0.02),
       std::vector<std::vector<Interval>>(10, {Interval(-0.125, 0.125)}),
       0.016,
       0.16,
       600},
      {"B4-25%",
       {z, z, hull(Interval(149.0) * deg, Interval(150.0) * deg), z},
       scaled(boxes, 0.25),
       std::vector<std::vector<Interval>>(10, {Interval(-0.125, 0.125)}),
       0.016,
       0.16,
       400},
  };
  ValidatedIntegratorOptions affine_only;  // never restarted from the box
  affine_only.affine_box_reset = std::numeric_limits<double>::infinity();
  ValidatedIntegratorOptions mixed;  // falls back to the mean-value form on wide steps
  mixed.affine_max_error_share = 0.2;
  ValidatedIntegratorOptions mean_value_only;
  mean_value_only.affine = false;
  ValidatedIntegratorOptions wrapped;  // the remainder wrapped into the QR basis on every step
  wrapped.remainder_symbol_steps = 0;
  ValidatedIntegratorOptions remainder_symbols;  // four steps' remainders kept, older folded
  remainder_symbols.remainder_symbol_steps = 4;
  ValidatedIntegratorOptions no_products;  // bilinear parameter terms bounded into r
  no_products.product_symbols = false;
  long trajectories = 0;
  for (const auto& c : cases) {
    for (const auto* o :
         {&affine_only, &mixed, &mean_value_only, &wrapped, &remainder_symbols, &no_products})
      check_case(model, c, *o, trajectories);
  }
  EXPECT_GE(trajectories, 9000);
}

// A second model, defined here and nowhere in the library: the integrator takes it unchanged.
struct DampedPendulumDynamics {
  static constexpr const char* kName = "damped-pendulum";
  static std::vector<Variable> states() { return {{"theta", "rad"}, {"omega", "rad/s"}}; }
  static std::vector<Variable> inputs() { return {{"torque", "N*m"}}; }
  static std::vector<Variable> params() { return {{"g_over_l", "1/s^2"}, {"damping", "1/s"}}; }
  template <class T>
  static void rhs(const T* y, const T* u, const T* p, T* dy) {
    using std::sin;
    dy[0] = y[1];
    dy[1] = u[0] - p[0] * sin(y[0]) - p[1] * y[1];
  }
};

TEST(ValidatedIntegrator, AcceptsASecondModelWithoutChanges) {
  ModelOf<DampedPendulumDynamics> model;
  EXPECT_EQ(model.n_states(), 2);
  EXPECT_EQ(model.name(), "damped-pendulum");
  Case c{"damped-pendulum",
         {Interval(0.9, 1.0), Interval(-0.1, 0.1)},
         {Interval(9.7, 9.9), Interval(0.4, 0.6)},
         std::vector<std::vector<Interval>>(20, {Interval(-0.2, 0.2)}),
         0.1,
         2.0,
         1000};
  long trajectories = 0;
  check_case(model, c, {}, trajectories);
}

TEST(ValidatedIntegrator, StopsAtTheCallersDeadlineWithTheTubeSoFar) {
  ModelOf<DampedPendulumDynamics> model;
  const std::vector<Interval> p{Interval(9.7, 9.9), Interval(0.4, 0.6)};
  const std::vector<Interval> u{Interval(-0.2, 0.2)};
  ValidatedIntegrator vi(model);
  SetState st = vi.initial({Interval(0.9, 1.0), Interval(-0.1, 0.1)}, p);
  vi.set_deadline(std::chrono::steady_clock::now() - std::chrono::seconds(1));
  Tube tube;
  const ValidatedIntegratorSummary late = vi.advance(st, p, u, 1.0, &tube);
  EXPECT_EQ(late.status, IntegrationStatus::kDeadline);
  EXPECT_FALSE(late.ok());
  EXPECT_EQ(late.steps, 0);
  EXPECT_EQ(st.t, 0.0);
  EXPECT_TRUE(tube.steps.empty());
  // Without it the same call completes, from where the stopped one left the set.
  vi.set_deadline(std::nullopt);
  const ValidatedIntegratorSummary done = vi.advance(st, p, u, 1.0, &tube);
  EXPECT_TRUE(done.ok()) << done.brief_report();
  EXPECT_EQ(st.t, 1.0);
}

TEST(ValidatedIntegrator, PointProblemIsTightAndMatchesTheReference) {
  FurutaPendulum model;
  for (const auto& p : benchmark_problems()) {
    if (p.name != "B1p") continue;
    const BenchmarkRun run = run_benchmark(p, model, {});
    ASSERT_TRUE(run.summary.ok()) << run.summary.brief_report();
    std::vector<double> y0, params;
    for (const auto& x : p.y0) y0.push_back(x.mid());
    for (const auto& x : p.params) params.push_back(x.mid());
    const auto ref = simulate_point(model, y0, params, {0.0, {{0.0}}}, {4.0}, {1e-13, 1e-13, 1e-5});
    for (int i = 0; i < 4; ++i) {
      EXPECT_TRUE(inside(run.end[i], ref[0][i]))
          << i << ": " << to_string(run.end[i]) << " vs " << ref[0][i];
      EXPECT_LT(run.end[i].width(), 1e-9) << i;
    }
  }
}

TEST(ValidatedIntegrator, StopsAndReportsWhenItCannotValidate) {
  FurutaPendulum model;
  ValidatedIntegratorOptions o;
  o.max_steps = 3;
  ValidatedIntegrator integrator(model, o);
  const Interval z(0.0);
  SetState s = integrator.initial({z, z, Interval(-1.75, -1.74), z}, paper_parameters().values);
  Tube tube;
  const auto summary = integrator.advance(s, paper_parameters().values, {z}, 4.0, &tube);
  EXPECT_FALSE(summary.ok());
  EXPECT_EQ(summary.status, IntegrationStatus::kMaxSteps);
  EXPECT_EQ(static_cast<int>(tube.steps.size()), 3);
  EXPECT_NEAR(summary.t_reached, tube.steps.back().t_hi, 0.0);
  EXPECT_FALSE(summary.brief_report().empty());
}

TEST(ValidatedIntegrator, PiecewiseIntegrateEqualsSuccessiveAdvances) {
  FurutaPendulum model;
  const auto params = paper_parameters().midpoint().values;
  const Interval z(0.0);
  const std::vector<Interval> y0{z, z, Interval(0.1, 0.11), z};
  const std::vector<std::vector<Interval>> inputs{{Interval(0.0, 0.1)}, {Interval(-0.1, 0.0)}};
  ValidatedIntegrator a(model), b(model);
  Tube ta, tb;
  ASSERT_TRUE(a.integrate(y0, params, inputs, 0.016, 0.032, &ta).ok());
  SetState s = b.initial(y0, params);
  ASSERT_TRUE(b.advance(s, params, inputs[0], 0.016, &tb).ok());
  ASSERT_TRUE(b.advance(s, params, inputs[1], 0.032, &tb).ok());
  ASSERT_EQ(ta.steps.size(), tb.steps.size());
  for (int i = 0; i < 4; ++i) EXPECT_EQ(ta.steps.back().end[i], tb.steps.back().end[i]);
  EXPECT_FALSE(ta.at(0.02).empty());
  EXPECT_TRUE(ta.at(1.0).empty());
}

TEST(ValidatedIntegrator, RejectsBadOptionsAndSizes) {
  FurutaPendulum model;
  ValidatedIntegratorOptions o;
  o.order = 1;
  EXPECT_NE(o.validate(), "");
  EXPECT_THROW(ValidatedIntegrator(model, o), std::invalid_argument);
  ValidatedIntegrator ok(model);
  EXPECT_THROW(ok.initial({Interval(0.0)}, paper_parameters().values), std::invalid_argument);
}

// Coverage's setting: a free swing from a measured state box (the filters' bounds at scenario
// (a)'s first filtered sample), point parameters, the recorded input's +-0.002 N*m held per 4 ms
// step, 16 steps of remainder symbols. Folding the symbol with the least share of the width
// (Options::fold_smallest) instead of the oldest is sound either way and carries the tube
// further: the oldest symbols are the ones the swing has stretched.
TEST(ValidatedIntegrator, FoldingTheSmallestSymbolIsSoundAndCarriesTheTubeFurther) {
  FurutaPendulum model;
  const auto mid = paper_parameters().midpoint().values;
  const std::vector<Interval> y0{Interval(0.0453, 0.0461), Interval(-0.23, -0.14),
                                 Interval(-0.3353, -0.3343), Interval(-8.36, -8.03)};
  const double dt = 0.004, t_end = 2.0;
  const std::vector<std::vector<Interval>> inputs(static_cast<std::size_t>(t_end / dt),
                                                  {Interval(-0.002, 0.002)});
  double reached[2] = {0.0, 0.0};
  long trajectories = 0;
  for (int smallest = 0; smallest < 2; ++smallest) {
    ValidatedIntegratorOptions o;
    o.min_step = 1e-7;
    o.remainder_symbol_steps = 16;
    o.fold_smallest = smallest == 1;
    ValidatedIntegrator integrator(model, o);
    SetState st = integrator.initial(y0, mid, 0.0, true);
    for (std::size_t j = 0; j < inputs.size(); ++j) {
      if (!integrator.advance(st, mid, inputs[j], std::min(t_end, (j + 1) * dt)).ok()) break;
    }
    reached[smallest] = st.t;
    check_case(model,
               {smallest ? "swing/smallest" : "swing/oldest", y0, mid, inputs, dt, t_end, 150}, o,
               trajectories, true);
  }
  std::printf("[folding] tube reached %.3f s folding the oldest, %.3f s the smallest (of %.1f)\n",
              reached[0], reached[1], t_end);
  EXPECT_GE(reached[1], t_end);         // measured: the whole 2 s
  EXPECT_LT(reached[0], 0.75 * t_end);  // measured: 1.09 s
}

// min_order: on a recording's sample grid (the input held per 2 ms period, uncertain by
// +-0.002 N m, as in output error and coverage) most steps need far fewer Taylor terms than
// order 15. The reduced orders must be sound and give the same tube.
TEST(ValidatedIntegrator, ReducedOrdersOnTheSampleGridAreSoundAndAsTight) {
  FurutaPendulum model;
  const auto box = scaled(paper_parameters().values, 0.05);
  const std::vector<Interval> y0{Interval(-0.001, 0.001), Interval(-0.05, 0.05),
                                 Interval(-1.746, -1.744), Interval(-0.05, 0.05)};
  const double dt = 0.002, t_end = 0.5;
  std::vector<std::vector<Interval>> inputs;
  for (int j = 0; j < static_cast<int>(t_end / dt); ++j) {
    const double u = 0.3 * std::sin(12.0 * j * dt);
    inputs.push_back({Interval(u - 0.002, u + 0.002)});
  }
  std::vector<Interval> end[2];
  int reduced[2] = {0, 0}, steps[2] = {0, 0};
  long trajectories = 0;
  for (int adaptive = 0; adaptive < 2; ++adaptive) {
    ValidatedIntegratorOptions o;
    o.min_step = 1e-7;
    o.remainder_symbol_steps = 16;
    o.min_order = adaptive ? 6 : 0;
    ValidatedIntegrator integrator(model, o);
    SetState st = integrator.initial(y0, box, 0.0, true);
    for (std::size_t j = 0; j < inputs.size(); ++j) {
      const auto s = integrator.advance(st, box, inputs[j], std::min(t_end, (j + 1) * dt));
      reduced[adaptive] += s.reduced_order_steps;
      steps[adaptive] += s.steps;
      ASSERT_TRUE(s.ok()) << s.brief_report();
    }
    end[adaptive] = st.box;
    check_case(model,
               {adaptive ? "grid/min-order" : "grid/order-15", y0, box, inputs, dt, t_end, 300}, o,
               trajectories, true);
  }
  std::printf("[min-order] %d of %d steps below order 15; end widths (order 15 / adaptive):",
              reduced[1], steps[1]);
  for (std::size_t i = 0; i < end[0].size(); ++i) {
    std::printf(" %.4g/%.4g", end[0][i].width(), end[1][i].width());
    EXPECT_LE(end[1][i].width(), 1.02 * end[0][i].width()) << "y" << i + 1;
  }
  std::printf("\n");
  EXPECT_EQ(reduced[0], 0);
  EXPECT_GE(reduced[1], steps[1] / 2);
}

TEST(ValidatedIntegrator, PartitioningTightensTheConstantInputCase) {
  FurutaPendulum model;
  for (const auto& p : benchmark_problems()) {
    if (p.name != "B3") continue;
    PartitionOptions po;
    po.initial_pieces = 8;
    ValidatedIntegratorOptions one_piece;
    one_piece.jacobian_pieces = 1;
    const PartitionedRun split = run_partitioned(p, model, one_piece, po);
    ASSERT_TRUE(split.hull.summary.ok()) << split.hull.summary.brief_report();
    // Lower bounds of the true widths: the hull of 41 sampled constant inputs (BENCHMARKS.md
    // gives 0.39, 2.78, 0.20, 0.84 to two digits). Sound enclosures are at least this wide.
    std::vector<double> y0, params, lower(4), lo(4, 1e300), hi(4, -1e300);
    for (const auto& x : p.y0) y0.push_back(x.mid());
    for (const auto& x : p.params) params.push_back(x.mid());
    for (int k = 0; k <= 40; ++k) {
      const double tau = p.inputs[0][0].lo() + p.inputs[0][0].width() * k / 40.0;
      const auto y =
          simulate_point(model, y0, params, {p.dt, {{tau}}}, {p.t_end}, {1e-13, 1e-13, 1e-5})[0];
      for (int i = 0; i < 4; ++i) lo[i] = std::min(lo[i], y[i]), hi[i] = std::max(hi[i], y[i]);
    }
    for (int i = 0; i < 4; ++i) lower[i] = hi[i] - lo[i] - 1e-9;  // the reference's own error
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(split.hull.end[i].width(), lower[i]) << i;
      EXPECT_LE(split.hull.end[i].width(), lower[i] * 1.5) << i;
    }
  }
}

}  // namespace
}  // namespace vnmpc
