// The NMPC building blocks: problem validation, the sensitivity model, the observer's
// correction, the baseline.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "model/furuta_pendulum.h"
#include "model/graph_model.h"
#include "model/observer.h"
#include "model/parameter_set.h"
#include "model/point_integrator.h"
#include "model/validated_integrator.h"
#include "nmpc/baseline_nmpc.h"
#include "nmpc/validated_nmpc.h"

namespace vnmpc {
namespace {

NmpcProblem pendulum_problem(const OdeModel& model, std::vector<Interval> params) {
  NmpcProblem p = make_nmpc_problem(
      model, std::move(params), FurutaPendulumDynamics::state_limits(),
      FurutaPendulumDynamics::input_limits(), FurutaPendulumDynamics::upright_reference());
  p.state_weights = FurutaPendulumDynamics::swing_up_state_weights();
  p.terminal_weights = lqr_terminal_weights(p, {0.0});
  return p;
}

TEST(NmpcProblem, DefaultsAreThePapersAndValidateExplainsWhatIsWrong) {
  FurutaPendulum model;
  NmpcProblem p = make_nmpc_problem(
      model, paper_parameters().values, FurutaPendulumDynamics::state_limits(),
      FurutaPendulumDynamics::input_limits(), FurutaPendulumDynamics::upright_reference());
  EXPECT_EQ(p.validate(), "");
  EXPECT_EQ(p.horizon, 10);
  EXPECT_DOUBLE_EQ(p.period, 0.016);
  EXPECT_DOUBLE_EQ(p.tolerance, 0.25);
  EXPECT_EQ(p.state_weights, std::vector<double>(4, 1000.0));
  EXPECT_EQ(p.input_weights, std::vector<double>(1, 1.0));
  // The limits are rounded inward: inside the paper's.
  EXPECT_LT(p.state_limits[1].hi(), 52.4 + 1e-12);
  EXPECT_LE(p.state_limits[0].hi(), 2 * M_PI);
  EXPECT_GT(p.state_limits[0].hi(), 2 * M_PI - 1e-12);
  NmpcProblem bad = p;
  bad.state_weights.pop_back();
  EXPECT_EQ(bad.validate(), "expected 4 state weights, got 3");
  bad = p;
  bad.horizon = 0;
  EXPECT_EQ(bad.validate(), "expected horizon in 1..200, got 0");
  bad = p;
  bad.terminal_weights = {1, 2, 3};
  EXPECT_EQ(bad.validate(), "expected 16 terminal weights (n x n), got 3");
  NmpcOptions o;
  EXPECT_EQ(o.validate(), "");
  o.threads = 3;
  EXPECT_EQ(o.validate(), "expected threads in 1..2, got 3");
  EXPECT_THROW(ValidatedNmpc(bad, {}), std::invalid_argument);
  EXPECT_THROW(parse_guide("best"), std::invalid_argument);
  EXPECT_EQ(parse_applied_input(to_string(AppliedInput::kLowerBound)), AppliedInput::kLowerBound);
}

TEST(NmpcProblem, LqrTerminalWeightsAreSymmetricPositive) {
  FurutaPendulum model;
  const NmpcProblem p = pendulum_problem(model, paper_parameters().midpoint().values);
  ASSERT_EQ(p.terminal_weights.size(), 16u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(p.terminal_weights[i * 4 + i], 0.0);
    for (int j = 0; j < 4; ++j)
      EXPECT_DOUBLE_EQ(p.terminal_weights[i * 4 + j], p.terminal_weights[j * 4 + i]);
  }
}

TEST(SensitivityModel, MatchesFiniteDifferencesAndItsTubeEnclosesThem) {
  FurutaPendulum model;
  const auto sens = sensitivity_model(model);
  ASSERT_EQ(sens->n_states(), 8);
  std::vector<double> p;
  for (const auto& x : paper_parameters().midpoint().values) p.push_back(x.mid());
  const std::vector<double> y0{0.1, 2.0, 2.5, -3.0};
  const double u = 1.5, h = 1e-4, t = 0.016;
  auto at = [&](double v) {
    return simulate_point(model, y0, p, PiecewiseConstantInput{t, {{v}}}, {t}).back();
  };
  const auto plus = at(u + h), minus = at(u - h);
  std::vector<double> x0 = y0;
  x0.resize(8, 0.0);
  const auto x = simulate_point(*sens, x0, p, PiecewiseConstantInput{t, {{u}}}, {t}).back();
  ValidatedIntegrator integ(*sens);
  std::vector<Interval> b0;
  for (double v : x0) b0.push_back(Interval(v));
  std::vector<Interval> pi;
  for (double v : p) pi.push_back(Interval(v));
  SetState st = integ.initial(b0, pi);
  ASSERT_TRUE(integ.advance(st, pi, {Interval(u)}, t).ok());
  for (int i = 0; i < 4; ++i) {
    const double fd = (plus[i] - minus[i]) / (2 * h);
    EXPECT_NEAR(x[4 + i], fd, 1e-5 * (1 + std::fabs(fd))) << i;
    // (dopri5 at 1e-12 is less accurate than a point tube: compare with its error allowed.)
    EXPECT_TRUE(st.box[4 + i].lo() - 1e-8 <= x[4 + i] && x[4 + i] <= st.box[4 + i].hi() + 1e-8)
        << i;
    EXPECT_TRUE(st.box[i].lo() - 1e-8 <= x[i] && x[i] <= st.box[i].hi() + 1e-8) << i;
    EXPECT_LT(st.box[4 + i].width(), 1e-6) << i;
  }
}

TEST(Observer, CorrectionKeepsEveryPointOfTheSetThatMatchesTheReadings) {
  // Random affine sets y = c + A s + B r; points drawn in them; readings (intervals) around two
  // components of each point: the corrected box must still hold the point.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 4, s = 5;
  int checks = 0, narrowed = 0;
  for (int trial = 0; trial < 400; ++trial) {
    SetState st;
    st.center.resize(n);
    st.a.resize(n * s);
    st.b.resize(n * n);
    for (auto& v : st.center) v = u(rng);
    for (auto& v : st.a) v = u(rng);
    for (auto& v : st.b) v = 0.3 * u(rng);
    for (int c = 0; c < s; ++c) st.symbols.push_back(Interval(-0.5 - 0.5 * std::fabs(u(rng)), 0.5));
    for (int l = 0; l < n; ++l) st.r.push_back(Interval(-0.1, 0.1 + 0.1 * std::fabs(u(rng))));
    // The box: the hull of the form.
    for (int i = 0; i < n; ++i) {
      Interval y(st.center[i]);
      for (int c = 0; c < s; ++c) y += Interval(st.a[i * s + c]) * st.symbols[c];
      for (int l = 0; l < n; ++l) y += Interval(st.b[i * n + l]) * st.r[l];
      st.box.push_back(y);
    }
    for (int k = 0; k < 20; ++k) {
      std::vector<double> sv(s), rv(n), y(n);
      for (int c = 0; c < s; ++c)
        sv[c] = st.symbols[c].lo() + (u(rng) + 1) / 2 * st.symbols[c].width();
      for (int l = 0; l < n; ++l) rv[l] = st.r[l].lo() + (u(rng) + 1) / 2 * st.r[l].width();
      for (int i = 0; i < n; ++i) {
        y[i] = st.center[i];
        for (int c = 0; c < s; ++c) y[i] += st.a[i * s + c] * sv[c];
        for (int l = 0; l < n; ++l) y[i] += st.b[i * n + l] * rv[l];
      }
      SetState copy = st;
      const double w = 0.01;
      std::vector<Interval> readings{Interval(y[0] - w * std::fabs(u(rng)) - 1e-9, y[0] + w),
                                     Interval(y[2] - w, y[2] + w * std::fabs(u(rng)) + 1e-9)};
      ASSERT_TRUE(correct_with_readings(copy, {0, 2}, readings));
      for (int i = 0; i < n; ++i) {
        ++checks;
        EXPECT_TRUE(copy.box[i].lo() <= y[i] + 1e-12 && y[i] - 1e-12 <= copy.box[i].hi())
            << "trial " << trial << " component " << i;
      }
      narrowed += copy.box[1].width() < 0.9 * st.box[1].width();
    }
  }
  EXPECT_GT(narrowed, 1000);  // the readings do narrow the unmeasured components
  std::cout << "[soundness] observer correction: " << checks << " checks, unmeasured y2 narrowed "
            << "in " << narrowed << " of 8000\n";
}

TEST(Observer, ReportsReadingsThatContradictThePrediction) {
  FurutaPendulum model;
  const auto mid = paper_parameters().midpoint().values;
  GuaranteedObserver obs(model, mid, {0, 2});
  const std::vector<Interval> box{Interval(0.0), Interval(0.0), Interval(0.0), Interval(0.0)};
  // The model at rest stays at rest; a reading of 0.1 rad contradicts it.
  ObserverUpdate up =
      obs.update(box, {Interval(0.0)}, 0.0, 0.016, {Interval(-1e-3, 1e-3), Interval(0.099, 0.101)});
  EXPECT_EQ(up.status, ObserverStatus::kRefuted);
  up = obs.update(box, {Interval(0.0)}, 0.0, 0.016, {Interval(-1e-3, 1e-3), Interval(-1e-3, 1e-3)});
  EXPECT_EQ(up.status, ObserverStatus::kOk);
  EXPECT_THROW(GuaranteedObserver(model, mid, {4}), std::invalid_argument);
}

// A period the whole box cannot be predicted over (speeds within +-40 rad/s, a box of 30 % of the
// paper's widths) is predicted from pieces of the box (4 here, set_max_pieces(8); the default is
// 1, no split), and the update is the hull of the pieces that agree with the readings: every
// sampled plant, its parameters and start drawn in the boxes, ends inside it. Without pieces the
// same update fails.
TEST(Observer, APeriodTheWholeBoxCannotPredictIsPredictedFromPieces) {
  FurutaPendulum model;
  std::vector<Interval> p;
  for (const auto& x : paper_parameters().values) {
    const double c = x.mid(), r = 0.15 * x.width();
    p.push_back(Interval(c - r, c + r));
  }
  const std::vector<Interval> box{Interval(-0.01, 0.01), Interval(-40.0, 40.0), Interval(2.0, 2.1),
                                  Interval(-40.0, 40.0)};
  const double t1 = 0.016;
  {
    GuaranteedObserver whole(model, p, {0, 2});
    whole.set_max_pieces(1);
    const ObserverUpdate up =
        whole.update(box, {Interval(0.0)}, 0.0, t1, {Interval(-10, 10), Interval(-10, 10)});
    EXPECT_EQ(up.status, ObserverStatus::kIntegratorFailure);
  }
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto draw = [&](const Interval& x) { return x.lo() + unit(rng) * x.width(); };
  int inside = 0, pieces = 0, narrowed = 0;
  const int samples = 60;
  for (int k = 0; k < samples; ++k) {
    std::vector<double> pv, y0;
    for (const auto& x : p) pv.push_back(draw(x));
    for (const auto& x : box) y0.push_back(draw(x));
    const double tau[1] = {0.0};
    const auto traj =
        integrate_point([&](const double* y, double* dy) { model.rhs(y, tau, pv.data(), dy); }, y0,
                        {0.0, t1}, {}, "the sampled plant");
    const std::vector<double>& y1 = traj.back();
    // Readings: each angle within 2 mrad, the true value placed at random inside.
    std::vector<Interval> readings;
    for (int i : {0, 2}) {
      const double off = 0.002 * unit(rng);
      readings.push_back(Interval(y1[i] - off, y1[i] + 0.002 - off));
    }
    GuaranteedObserver obs(model, p, {0, 2});
    obs.set_max_pieces(8);
    const ObserverUpdate up = obs.update(box, {Interval(0.0)}, 0.0, t1, readings);
    ASSERT_EQ(up.status, ObserverStatus::kOk) << k;
    pieces = std::max(pieces, up.pieces);
    bool in = true;
    for (int i = 0; i < 4; ++i) in &= up.box[i].lo() <= y1[i] && y1[i] <= up.box[i].hi();
    inside += in;
    narrowed += up.box[3].width() < up.predicted[3].width();
  }
  EXPECT_EQ(inside, samples);
  EXPECT_GE(pieces, 2);
  EXPECT_GT(narrowed, 0);  // the readings narrow the hull's speeds too
  std::cout << "[soundness] observer from pieces: " << inside << " of " << samples
            << " sampled plants inside, up to " << pieces << " pieces\n";
}

// The speeds from their angles' differences (bound_rates_by_differences): plants drawn in a box
// of 40 % of the paper's widths, driven by a torque switching between +-0.6 N m every 3 periods
// for 0.64 s from rest and read through 8192-count encoders. The observer's box holds every
// plant's state at every period, and the bound keeps the speeds narrow where the prediction
// alone lets them grow (the ratio is measured below). A sign slip in the bound's integral, or
// the rate taken at t0 instead of t1, puts plants outside.
TEST(Observer, TheSpeedsFromTheirAnglesDifferencesHoldEveryPlantAndStayNarrow) {
  FurutaPendulum model;
  EXPECT_EQ(measured_rates(model, {0, 2}), (std::vector<std::pair<int, int>>{{0, 1}, {2, 3}}));
  std::vector<Interval> p;
  for (const auto& x : paper_parameters().values) {
    const double c = x.mid(), r = 0.2 * x.width();
    p.push_back(Interval(c - r, c + r));
  }
  const double tc = 0.016, count = 2.0 * M_PI / 8192.0;
  const int periods = 40;
  auto reading = [&](double y) {
    const double k = std::floor(y / count);
    return Interval(k * count, (k + 1.0) * count);
  };
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double widest[2] = {0.0, 0.0};
  int checked = 0, outside = 0, failed = 0, observed[2] = {0, 0};
  for (int plant = 0; plant < 6; ++plant) {
    std::vector<double> pv;
    for (const auto& x : p) pv.push_back(plant == 0 ? x.lo() : x.lo() + unit(rng) * x.width());
    for (int with = 0; with < 2; ++with) {
      GuaranteedObserver obs(model, p, {0, 2});
      obs.set_rate_differences(with == 1);
      std::vector<double> y{0.0, 0.0, 0.0, 0.0};
      std::vector<Interval> box{Interval(0.0), Interval(0.0), Interval(0.0), Interval(0.0)};
      for (int k = 0; k < periods; ++k) {
        const double tau[1] = {(k / 3) % 2 == 0 ? 0.6 : -0.6};
        y = integrate_point([&](const double* x, double* dy) { model.rhs(x, tau, pv.data(), dy); },
                            y, {k * tc, (k + 1) * tc}, {}, "the plant")
                .back();
        const ObserverUpdate up = obs.update(box, {Interval(tau[0])}, k * tc, (k + 1) * tc,
                                             {reading(y[0]), reading(y[2])});
        if (up.status != ObserverStatus::kOk) {
          ASSERT_EQ(with, 0) << plant << " " << k << " " << to_string(up.status);
          ++failed;  // the prediction alone lost the speeds
          break;
        }
        ++observed[with];
        box = up.box;
        for (int i = 0; i < 4; ++i) {
          ++checked;
          outside += box[i].contains(y[i]) ? 0 : 1;
        }
        widest[with] = std::max({widest[with], box[1].width(), box[3].width()});
      }
    }
  }
  std::cout << "[soundness] speeds from angle differences: " << checked << " plant states, "
            << outside << " outside; " << observed[1] << " periods observed, widest speed box "
            << widest[1] << " rad/s; without: " << observed[0] << " periods (" << failed
            << " runs lost), widest " << widest[0] << "\n";
  EXPECT_EQ(outside, 0);
  EXPECT_EQ(observed[1], 6 * periods);
  EXPECT_LT(widest[1], widest[0] / 2.0);
}

TEST(Baseline, SwingsThePointModelUpInItsPrediction) {
  FurutaPendulum model;
  const NmpcProblem p = pendulum_problem(model, paper_parameters().midpoint().values);
  BaselineNmpc b(p);
  const BaselineResult r = b.solve({0, 0, 0, 0});
  ASSERT_EQ(r.inputs.size(), 10u);
  for (const auto& u : r.inputs) EXPECT_LE(std::fabs(u[0]), 8.05);
  // Over the horizon the pendulum is pushed well away from hanging.
  double most = 0.0;
  for (const auto& y : r.prediction.states) most = std::max(most, std::fabs(y[2]));
  EXPECT_GT(most, 1.5);
}

TEST(ValidatedNmpc, TheTimeBudgetIsADeadlineForThePeriodAndTheFallbackIsTheGuidesPlan) {
  FurutaPendulum model;
  const NmpcProblem p = pendulum_problem(model, paper_parameters().midpoint().values);
  const std::vector<Interval> box{Interval(0.0), Interval(0.0), Interval(-0.01, 0.01),
                                  Interval(0.0)};
  const std::vector<double> centre{0.0, 0.0, 0.0, 0.0};
  const BaselineResult plan = BaselineNmpc(p, NmpcOptions{}.baseline).solve(centre);

  // The observer used the whole period already: no simulation starts, and the input sent is
  // the guide's plan (not solved a second time, and the same as solving it again).
  NmpcOptions o;
  o.time_budget = 0.016;
  ValidatedNmpc late(p, o);
  const NmpcStepSummary s = late.step(box, 0.0, nullptr, 0.016);
  EXPECT_EQ(s.status, NmpcStatus::kBudget);
  EXPECT_EQ(s.simulations, 0);
  EXPECT_FALSE(s.proved);
  ASSERT_EQ(s.applied.size(), 1u);
  EXPECT_EQ(s.applied[0], plan.inputs[0][0]);

  // With the period left to it, the same step searches.
  ValidatedNmpc on_time(p, o);
  const NmpcStepSummary t = on_time.step(box, 0.0, nullptr, 0.0);
  EXPECT_GT(t.simulations, 0);

  // A budget in simulations is never overrun, even by a bisection's pair.
  for (int budget : {1, 2, 3, 5, 8}) {
    NmpcOptions c;
    c.max_simulations = budget;
    ValidatedNmpc capped(pendulum_problem(model, paper_parameters().values), c);
    const NmpcStepSummary r = capped.step(box);
    EXPECT_LE(r.simulations, budget) << budget;
    EXPECT_EQ(r.status, NmpcStatus::kBudget) << budget;
    ASSERT_EQ(r.applied.size(), 1u);
  }
}

// The search's time budget predicts what a simulation will cost from the last ones. A step
// whose simulations ran slow (here every one: steps of at most 1 us, so that a period takes far
// longer than the period; on a real machine, a busy one) must not leave a prediction that stops
// every later step from starting one: the first simulation of a step starts while time is left,
// and the period's hard stop bounds it. (Before, a prediction above the budget was never measured
// again: under load one QUBE run proved 2 of 188 steps, the last 181 with 0 simulations each.)
TEST(ValidatedNmpc, AStepAfterASlowOneStillSearches) {
  FurutaPendulum model;
  const NmpcProblem p = pendulum_problem(model, paper_parameters().midpoint().values);
  const std::vector<Interval> box{Interval(0.0), Interval(0.0), Interval(-0.01, 0.01),
                                  Interval(0.0)};
  NmpcOptions o;
  o.time_budget = NmpcOptions::real_time_budget(p.period);
  o.integrator.max_step = 1e-6;
  ValidatedNmpc c(p, o);
  const NmpcStepSummary first = c.step(box, 0.0);
  EXPECT_FALSE(first.proved);
  EXPECT_GE(first.simulations, 1);
  for (int k = 1; k <= 3; ++k) {
    const NmpcStepSummary next = c.step(box, k * p.period);
    EXPECT_FALSE(next.proved);
    EXPECT_GE(next.simulations, 1) << "step " << k;
    ASSERT_EQ(next.applied.size(), 1u);
  }
}

}  // namespace
}  // namespace vnmpc
