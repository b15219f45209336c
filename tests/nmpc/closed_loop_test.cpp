// The validated NMPC in closed loop: swing-up and hold, the guarantees checked against the
// plant at every step, and the refutation of a plant outside the model.

#include <cmath>
#include <iostream>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "nmpc/closed_loop.h"

namespace vnmpc {
namespace {

#ifdef VNMPC_SANITIZE
constexpr int kGuaranteeSteps = 1200;  // the sanitizer build is about 10x slower
#else
constexpr int kGuaranteeSteps = 10000;
#endif

const FurutaPendulum& model() {
  static const FurutaPendulum m;
  return m;
}

/// The paper's box shrunk about its centre to `share` of its widths (an identified box).
std::vector<Interval> shrunk_box(double share) {
  std::vector<Interval> out;
  for (const auto& x : paper_parameters().values) {
    const double c = x.mid(), r = 0.5 * share * x.width();
    out.push_back(share == 0.0 ? Interval(c) : Interval(c - r, c + r));
  }
  return out;
}

struct Run {
  ClosedLoopResult result;
};

/// The closed loop of `m` with the model box `params` (swing-up weights, the LQR terminal cost)
/// under `input_limits` and the bisection tolerance `tolerance` (0: the problem's default), the
/// plant `m` at `plant` read through 8192-count encoders.
ClosedLoopResult run_model(const OdeModel& m, const std::vector<Interval>& params,
                           const std::vector<Interval>& input_limits, double tolerance,
                           const std::vector<double>& plant, const std::vector<Interval>& y0_box,
                           const std::vector<double>& y0, double t_end, NmpcOptions o = {},
                           bool rate_differences = true, double counts = 8192) {
  NmpcProblem problem =
      make_nmpc_problem(m, params, FurutaPendulumDynamics::state_limits(), input_limits,
                        FurutaPendulumDynamics::upright_reference());
  if (tolerance > 0.0) problem.tolerance = tolerance;
  problem.state_weights = FurutaPendulumDynamics::swing_up_state_weights();
  problem.terminal_weights = lqr_terminal_weights(problem, {0.0});
  ValidatedNmpc controller(problem, o);
  GuaranteedObserver observer(m, params, {0, 2}, o.integrator);
  observer.set_rate_differences(rate_differences);
  ClosedLoopOptions c;
  c.t_end = t_end;
  c.y0_box = y0_box;
  c.y0 = y0;
  const double step = 2 * M_PI / counts;
  c.encoders.measured = {0, 2};
  c.encoders.step = {step, step};
  return run_closed_loop(controller, observer, model_plant(m, plant), c);
}

/// The SPEC model under the paper's limits.
ClosedLoopResult run(const std::vector<Interval>& params, const std::vector<double>& plant,
                     const std::vector<Interval>& y0_box, const std::vector<double>& y0,
                     double t_end, int threads = 1, Fallback fallback = Fallback::kBaseline) {
  NmpcOptions o;
  o.threads = threads;
  o.fallback = fallback;
  return run_model(model(), params, FurutaPendulumDynamics::input_limits(), 0.0, plant, y0_box, y0,
                   t_end, o);
}

std::vector<double> mids(const std::vector<Interval>& box) {
  std::vector<double> out;
  for (const auto& x : box) out.push_back(x.mid());
  return out;
}

std::vector<Interval> hanging() {
  return {Interval(0.0), Interval(0.0), Interval(0.0), Interval(0.0)};
}
std::vector<Interval> near_top() {
  const Interval deg = pi() / Interval(180.0);
  return {Interval(0.0), Interval(0.0), hull(Interval(149.0) * deg, Interval(150.0) * deg),
          Interval(0.0)};
}

void expect_swing_up(const ClosedLoopSummary& s, const std::string& what) {
  EXPECT_GE(s.reached_reference_at, 0.0) << what;
  EXPECT_LE(s.reached_reference_at, 0.3) << what;
  EXPECT_TRUE(s.constraints_held) << what;
  EXPECT_EQ(s.prediction_escapes + s.plan_escapes + s.box_escapes, 0) << what;
  EXPECT_FALSE(s.model_refuted) << what;
}

TEST(ClosedLoop, PointModelSwingsUpFromHangingAndHoldsWithEveryStepProved) {
  const auto p = shrunk_box(0.0);
  const ClosedLoopResult r = run(p, mids(p), hanging(), {0, 0, 0, 0}, 1.5);
  expect_swing_up(r.summary, "hanging");
  EXPECT_EQ(r.summary.proved_steps, r.summary.steps);
  std::cout << "[figure] point model from 0: reached " << r.summary.reached_reference_at
            << " s, median step " << r.summary.median_step_seconds * 1e3 << " ms\n";
}

TEST(ClosedLoop, PointModelCatchesThePendulumFrom149To150Degrees) {
  const auto p = shrunk_box(0.0);
  const auto box = near_top();
  for (double y3 : {box[2].lo(), box[2].mid(), box[2].hi()}) {
    const ClosedLoopResult r = run(p, mids(p), box, {0, 0, y3, 0}, 1.5);
    expect_swing_up(r.summary, "y3 = " + std::to_string(y3));
    EXPECT_GE(r.summary.proved_steps, r.summary.steps - 2);
  }
}

// The QUBE-Servo 2's least-squares point with the arm's spring (`vnmpc identify --format
// qube-servo2 --arm-spring 0.02` on the training files, rounded to 3 digits) under the torque its
// motor gives at 10 V at every arm speed within the limits: a tenth of the paper's inertias under
// 1/200 of its torque. Under the paper's 8.05 N m this point got 3 of 63 steps proved (a kick of
// 0.3 N m on an arm of 2.8e-4 kg m^2); here it pumps the swing up in about 1.5 s.
TEST(ClosedLoop, AQubeSizedPendulumUnderItsMotorsTenVoltsSwingsUpWithEveryStepProved) {
  const std::vector<Interval> limits =
      FurutaPendulumDynamics::motor_input_limits(10.0, 0.042, 0.042, 8.4);
  const double exact = 0.042 * (10.0 - 0.042 * 52.4) / 8.4;  // 0.038996
  ASSERT_EQ(limits.size(), 1u);
  EXPECT_LE(limits[0].hi(), exact);
  EXPECT_GT(limits[0].hi(), exact - 1e-12);
  EXPECT_EQ(limits[0].lo(), -limits[0].hi());
  EXPECT_TRUE(FurutaPendulumDynamics::motor_input_limits(2.0, 0.042, 0.042, 8.4)[0].is_empty())
      << "2 V is less than the back-EMF at 52.4 rad/s";

  const FurutaPendulumSpring spring;
  const std::vector<double> p{8.18e-5, 2.77e-4, 1.28e-4, 1.23e-4,
                              1.49e-2, 1.55e-4, 1.03e-5, 1.71e-3};
  std::vector<Interval> point;
  for (double v : p) point.push_back(Interval(v));
  const ClosedLoopResult r =
      run_model(spring, point, limits, limits[0].width() / 64.0, p, hanging(), {0, 0, 0, 0}, 2.0);
  const ClosedLoopSummary& s = r.summary;
  EXPECT_GE(s.reached_reference_at, 1.0) << "not a one-swing kick: the torque is the motor's";
  EXPECT_LE(s.reached_reference_at, 1.8);
  EXPECT_TRUE(s.constraints_held);  // the applied inputs within the motor's torque too
  EXPECT_EQ(s.proved_steps, s.steps);
  EXPECT_EQ(s.prediction_escapes + s.plan_escapes + s.box_escapes, 0);
  EXPECT_FALSE(s.model_refuted);
  double largest = 0.0;
  for (const auto& st : r.steps) largest = std::max(largest, std::fabs(st.applied[0]));
  EXPECT_LE(largest, limits[0].hi());
  std::cout << "[figure] QUBE point at 10 V: reached " << s.reached_reference_at << " s, "
            << s.proved_steps << " of " << s.steps << " proved, largest |u| " << largest
            << " N m, median step " << s.median_step_seconds * 1e3 << " ms\n";
}

// The voltage-driven model: the torque model's right-hand side at tau = kt (V - km y2) / rm (the
// back-EMF in the model), in doubles and enclosed in intervals; and the controller commanding
// the voltage of the QUBE point above within +-10 V, every step proved (the search budgeted in
// simulations, not seconds, so that the count does not depend on the machine).
TEST(ClosedLoop, TheVoltageDrivenQubePointSwingsUpWithEveryStepProved) {
  const double kt = 0.042, km = 0.042, rm = 8.4;
  const FurutaPendulumSpring spring;
  const std::unique_ptr<OdeModel> volts = furuta_pendulum_voltage_model(kt, km, rm, true, false);
  ASSERT_EQ(volts->n_inputs(), 1);
  EXPECT_EQ(volts->inputs()[0].unit, "V");
  EXPECT_EQ(volts->n_params(), spring.n_params());
  const std::vector<double> p{8.18e-5, 2.77e-4, 1.28e-4, 1.23e-4,
                              1.49e-2, 1.55e-4, 1.03e-5, 1.71e-3};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> d(-3.0, 3.0);
  for (int i = 0; i < 50; ++i) {
    const double y[4] = {d(rng), 10 * d(rng), d(rng), 10 * d(rng)}, v[1] = {3 * d(rng)};
    const double tau[1] = {kt * (v[0] - km * y[1]) / rm};
    double want[4], got[4];
    spring.rhs(y, tau, p.data(), want);
    volts->rhs(y, v, p.data(), got);
    Interval yi[4], vi[1] = {Interval(v[0])}, pi[8], gi[4];
    for (int j = 0; j < 4; ++j) yi[j] = Interval(y[j]);
    for (int j = 0; j < 8; ++j) pi[j] = Interval(p[static_cast<std::size_t>(j)]);
    volts->rhs(yi, vi, pi, gi);
    for (int j = 0; j < 4; ++j) {
      EXPECT_NEAR(got[j], want[j], 1e-9 * (1.0 + std::fabs(want[j]))) << i << " " << j;
      EXPECT_TRUE(gi[j].contains(got[j])) << i << " " << j;
    }
  }

  std::vector<Interval> point;
  for (double v : p) point.push_back(Interval(v));
  const std::vector<Interval> limits{Interval(-10.0, 10.0)};
  const ClosedLoopResult r =
      run_model(*volts, point, limits, 20.0 / 64.0, p, hanging(), {0, 0, 0, 0}, 1.0);
  const ClosedLoopSummary& s = r.summary;
  EXPECT_GE(s.reached_reference_at, 0.0);
  EXPECT_LE(s.reached_reference_at, 0.6);
  EXPECT_TRUE(s.constraints_held);
  EXPECT_EQ(s.proved_steps, s.steps);
  EXPECT_EQ(s.prediction_escapes + s.plan_escapes + s.box_escapes, 0);
  EXPECT_FALSE(s.model_refuted);
  std::cout << "[figure] QUBE point, voltage-driven, 10 V: reached " << s.reached_reference_at
            << " s, " << s.proved_steps << " of " << s.steps << " proved, median step "
            << s.median_step_seconds * 1e3 << " ms\n";
}

// A box of +-4 % about that point, the plant inside it, read through the QUBE's 2048-count
// encoders: the observer's prediction alone loses
// the speeds within a tenth of a second (+-30 rad/s and more), and no step is proved. With each
// speed also bounded by its angle's difference over the period (bound_rates_by_differences) they
// stay within a few rad/s, and most steps are proved.
TEST(ClosedLoop, AFourPercentQubeVoltageBoxProvesOnceTheSpeedsComeFromTheAnglesDifferences) {
  const std::unique_ptr<OdeModel> volts =
      furuta_pendulum_voltage_model(0.042, 0.042, 8.4, true, false);
  const std::vector<double> p{8.18e-5, 2.77e-4, 1.28e-4, 1.23e-4,
                              1.49e-2, 1.55e-4, 1.03e-5, 1.71e-3};
  std::vector<Interval> box;
  for (const double v : p) box.push_back(Interval(0.96 * v, 1.04 * v));
  // The plant `vnmpc control --plant-seed 1` drew in the box about the full-digit point. (The
  // prediction alone loses the speeds for some plants and not for others: one at +2.5 % and -2 %
  // in alternate parameters proves 42 of 63 either way.)
  const std::vector<double> plant{
      7.936208088027152e-05, 0.00026852527094558865, 0.00012750713921813866, 0.00011839636889434668,
      0.014683160016642972,  0.00015969570099653231, 1.024618160619597e-05,  0.0016499459696963656};
  for (std::size_t j = 0; j < p.size(); ++j) ASSERT_TRUE(box[j].contains(plant[j])) << j;
  const std::vector<Interval> limits{Interval(-10.0, 10.0)};
  NmpcOptions o;
  o.max_simulations = 30;  // what the real-time budget allows here (8-10 at 0.8 Tc on this machine)
  int proved[2] = {0, 0};
  for (int with = 1; with >= 0; --with) {
    const ClosedLoopResult r = run_model(*volts, box, limits, 20.0 / 64.0, plant, hanging(),
                                         {0, 0, 0, 0}, 1.0, o, with == 1, 2048);
    const ClosedLoopSummary& s = r.summary;
    EXPECT_TRUE(s.constraints_held) << with;
    EXPECT_EQ(s.prediction_escapes + s.plan_escapes + s.box_escapes, 0) << with;
    EXPECT_FALSE(s.model_refuted) << with;
    proved[with] = s.proved_steps;
    if (with == 1) {
      double widest = 0.0;
      for (const auto& st : r.steps)
        widest = std::max({widest, st.box[1].width(), st.box[3].width()});
      std::cout << "[figure] QUBE +-4 % voltage box: widest observer speed box " << widest
                << " rad/s\n";
      EXPECT_LT(widest, 10.0);
    }
  }
  std::cout << "[figure] QUBE +-4 % voltage box, 1 s from rest: " << proved[1]
            << " of 63 steps proved, " << proved[0] << " with the prediction alone\n";
  EXPECT_GE(proved[1], 30);
  EXPECT_LT(proved[0], 5);
}

/// The tail fallback's claims, checked on a finished loop: each step an earlier proof covers
/// (unproved, covered) sent an input inside that proof's interval for its period, with no proof
/// in between, and got that proof's tube for its period; and the plant is inside the state
/// limits at every sample of every covered period (it may leave them only where no proof covers
/// it). Returns the samples of the tail-covered periods (the plant was checked against the
/// proof's tube at each of them).
long expect_limits_held_while_covered(const ClosedLoopResult& r, const std::string& what) {
  const int np = NmpcProblem{}.horizon;
  const double tc = NmpcProblem{}.period;
  const std::vector<Interval> x = FurutaPendulumDynamics::state_limits();
  auto outside = [&](const std::vector<double>& y) {
    for (std::size_t i = 0; i < y.size(); ++i)
      if (!x[i].contains(y[i])) return true;
    return false;
  };
  long tail_samples = 0;
  for (std::size_t k = 0; k < r.steps.size(); ++k) {
    const ClosedLoopStep& st = r.steps[k];
    if (st.covered && !st.proved) {
      const long j = std::lround((st.covered_until - np * tc) / tc);
      EXPECT_GE(j, 0) << what;
      EXPECT_LT(j, static_cast<long>(k)) << what;
      if (j < 0 || j >= static_cast<long>(k)) return tail_samples;
      const ClosedLoopStep& proof = r.steps[static_cast<std::size_t>(j)];
      EXPECT_TRUE(proof.proved) << what << " step " << k;
      for (std::size_t i = static_cast<std::size_t>(j) + 1; i < k; ++i)
        EXPECT_FALSE(r.steps[i].proved) << what;
      const std::size_t idx = k - static_cast<std::size_t>(j);
      EXPECT_LT(idx, proof.inputs.size()) << what;
      if (idx >= proof.inputs.size()) return tail_samples;
      EXPECT_TRUE(proof.inputs[idx][0].contains(st.applied[0])) << what << " step " << k;
      EXPECT_FALSE(st.planned.steps.empty()) << what << " step " << k;
      tail_samples += static_cast<long>(st.samples.size());
    }
    if (st.covered) {
      EXPECT_GE(st.covered_until, st.t + tc - 1e-12) << what;
      for (const auto& [t, y] : st.samples)
        EXPECT_FALSE(outside(y)) << what << ": left the limits at " << t << ", a covered period";
    }
  }
  return tail_samples;
}

// An unproved step keeps the last proof's guarantee while that proof's horizon lasts: the
// fallback sends a point of its interval for the period, so every input sent since the proof
// lies in its intervals and the plant stays in its tube, inside the limits, to its horizon's end.
// The case: the voltage-driven QUBE point (the spring model's least-squares point of the
// training files, to the last digit: the rounded one above keeps the pendulum up) within 5 V
// from 149-150 deg. Its proved plans let the pendulum fall past the top, where no 0.16 s plan
// within 5 V keeps y3 below 2 pi. The last proof's tail covers the next 9 periods, and the plant
// leaves the limits only after them; with the baseline's input as the fallback, the guarantee
// ends at the first unproved step.
TEST(ClosedLoop, AnUnprovedStepSendsTheLastProofsTailAndTheLimitsHoldToItsHorizon) {
  const std::unique_ptr<OdeModel> volts =
      furuta_pendulum_voltage_model(0.042, 0.042, 8.4, true, false);
  const std::vector<double> p{
      8.175672459080995e-05, 0.00027656998292509966, 0.00012800672484856128, 0.00012311385311751063,
      0.014860417316795547,  0.0001546077689929451,  1.0270212150538061e-05, 0.0017080999345939051};
  std::vector<Interval> point;
  for (double v : p) point.push_back(Interval(v));
  const std::vector<Interval> limits{Interval(-5.0, 5.0)};
  // The CLI's --y0=0,0,2.6005:2.618,0 (the case of docs/nmpc.md), the plant at its midpoint.
  const std::vector<Interval> box{Interval(0.0), Interval(0.0), Interval(2.6005, 2.618),
                                  Interval(0.0)};
  const std::vector<double> y0{0, 0, box[2].mid(), 0};
  const int np = NmpcProblem{}.horizon;
  for (Fallback f : {Fallback::kProvedTail, Fallback::kBaseline}) {
    const std::string what = to_string(f);
    NmpcOptions o;
    o.fallback = f;
    const ClosedLoopResult r = run_model(*volts, point, limits, 10.0 / 64.0, p, box, y0, 3.0, o);
    const ClosedLoopSummary& s = r.summary;
    EXPECT_EQ(s.prediction_escapes + s.plan_escapes + s.box_escapes, 0) << what;
    EXPECT_FALSE(s.model_refuted) << what;
    EXPECT_FALSE(s.constraints_held) << what << ": the case is one whose proofs lapse";
    EXPECT_GT(s.uncovered_steps, 0) << what;
    EXPECT_EQ(s.proved_steps + s.tail_steps + s.uncovered_steps, s.steps) << what;
    const long tail_samples = expect_limits_held_while_covered(r, what);
    if (f == Fallback::kBaseline) {
      EXPECT_EQ(s.tail_steps, 0) << what;
    } else {
      EXPECT_GE(s.tail_steps, np - 1) << what;
      EXPECT_GT(tail_samples, 0) << what;
    }
    std::cout << "[figure] QUBE point, 5 V from 150 deg, fallback " << what << ": "
              << s.proved_steps << " proved, " << s.tail_steps << " covered by a tail, "
              << s.uncovered_steps << " uncovered of " << s.steps << "; " << s.checks
              << " checks, 0 escapes\n";
  }
}

// The observer carries its corrected set from step to step, and that set can degrade: with a box
// of 5 % of the paper's widths and this plant inside it (`vnmpc control --plant-seed 4`), the
// carried set's speeds grew to +-288 rad/s within 0.42 s, its prediction then failed, and no
// step was proved. Each step now also predicts afresh from the box and keeps the intersection.
TEST(ClosedLoop, TheObserversFreshPredictionKeepsAFivePercentBoxProving) {
  // The box as `vnmpc control --params` read it from a file written by Python (the 5 % box to
  // 17 digits; shrunk_box(0.05) differs in the last bits, and this loop is sensitive to them).
  const std::vector<Interval> p{Interval(0.00108811095, 0.00110124705),
                                Interval(0.0024803085, 0.0025102515),
                                Interval(0.0007989849999999999, 0.0008070149999999999),
                                Interval(0.0012229679999999998, 0.0012377319999999999),
                                Interval(0.072896145, 0.073997855),
                                Interval(0.0843408, 0.0886912),
                                Interval(0.0007959999999999999, 0.000832)};
  const std::vector<double> plant{
      0.0010984299908913349, 0.002493897524040154, 0.0008037568325562596, 0.0012238879428680173,
      0.07349986251321315,   0.08458610340832894,  0.0008262835088399846};
  int proved[2] = {0, 0};
#ifdef VNMPC_SANITIZE
  const std::vector<bool> runs{true};  // the carried set alone takes 10x longer, and 10x there
#else
  const std::vector<bool> runs{true, false};
#endif
  for (bool afresh : runs) {
    NmpcProblem problem = make_nmpc_problem(model(), p, FurutaPendulumDynamics::state_limits(),
                                            FurutaPendulumDynamics::input_limits(),
                                            FurutaPendulumDynamics::upright_reference());
    problem.state_weights = FurutaPendulumDynamics::swing_up_state_weights();
    problem.terminal_weights = lqr_terminal_weights(problem, {0.0});
    ValidatedNmpc controller(problem, NmpcOptions{});
    GuaranteedObserver observer(model(), p, {0, 2}, NmpcOptions{}.integrator);
    observer.set_predict_afresh(afresh);
    // The carried set alone as before both corrections: the speeds' differences alone prove 11.
    observer.set_rate_differences(afresh);
    ClosedLoopOptions c;
    c.t_end = 1.0;
    c.y0_box = hanging();
    c.y0 = {0, 0, 0, 0};
    c.encoders.measured = {0, 2};
    c.encoders.step = {2 * M_PI / 8192, 2 * M_PI / 8192};
    const ClosedLoopResult r =
        run_closed_loop(controller, observer, model_plant(model(), plant), c);
    const ClosedLoopSummary& s = r.summary;
    EXPECT_EQ(s.prediction_escapes + s.plan_escapes + s.box_escapes, 0) << afresh;
    EXPECT_FALSE(s.model_refuted) << afresh;
    proved[afresh ? 0 : 1] = s.proved_steps;
    if (afresh) {
      expect_swing_up(s, "afresh");
      EXPECT_GE(s.proved_steps, 50);
      for (const auto& st : r.steps) EXPECT_EQ(st.observer, ObserverStatus::kOk) << st.t;
    }
  }
  if (runs.size() > 1) {
    EXPECT_LT(proved[1], 10) << "the carried set alone: the case shows what the fresh one adds";
  }
  std::cout << "[figure] 5 % box, plant of seed 4, from hanging: " << proved[0]
            << " of 63 steps proved with the fresh prediction, " << proved[1] << " without\n";
}

TEST(ClosedLoop, IdentifiedSizeBoxesSwingUpPlantsDrawnInside) {
  // Boxes of 2 % of the paper's widths (what output-error identification gives, issue 11), the
  // plant drawn inside by seed: proved most of the time, and always safe.
  const auto p = shrunk_box(0.02);
  std::mt19937_64 rng(3);
  for (int seed = 0; seed < 3; ++seed) {
    std::vector<double> plant;
    for (const auto& x : p)
      plant.push_back(x.lo() + std::uniform_real_distribution<double>(0, 1)(rng) * x.width());
    for (const auto& y0 : {hanging(), near_top()}) {
      const ClosedLoopResult r = run(p, plant, y0, mids(y0), 1.0);
      expect_swing_up(r.summary, "seed " + std::to_string(seed));
      EXPECT_GE(r.summary.proved_steps, r.summary.steps * 3 / 4) << seed;
    }
  }
}

TEST(ClosedLoop, GuaranteesHoldOverTenThousandStepsAndAShrunkTubeIsCaught) {
  // Many closed loops, each plant inside its model box, each initial state inside its box:
  // every sampled plant state inside every proved tube and box.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  long steps = 0, checks = 0, escapes = 0, proved = 0, mutated_escapes = 0;
  long tail_steps = 0, tail_samples = 0;
  int runs = 0;
  while (steps < kGuaranteeSteps) {
    const double share = std::vector<double>{0.0, 0.005, 0.02}[runs % 3];
    const auto p = shrunk_box(share);
    std::vector<double> plant;
    for (const auto& x : p) plant.push_back(x.lo() + unit(rng) * x.width());
    const double y3 = runs % 2 ? 2.6 + 0.02 * unit(rng) : 0.3 * (unit(rng) - 0.5);
    const std::vector<Interval> box{Interval(-0.01, 0.01), Interval(-0.05, 0.05),
                                    Interval(y3 - 0.005, y3 + 0.005), Interval(-0.05, 0.05)};
    std::vector<double> y0;
    for (const auto& x : box) y0.push_back(x.lo() + unit(rng) * x.width());
    // Every other pair of runs sends the last proof's tail when a step finds no proof.
    const bool tail = (runs / 2) % 2 == 1;
    ClosedLoopResult r =
        run(p, plant, box, y0, 1.0, 1, tail ? Fallback::kProvedTail : Fallback::kBaseline);
    ++runs;
    steps += r.summary.steps;
    proved += r.summary.proved_steps;
    checks += r.summary.checks;
    escapes += r.summary.prediction_escapes + r.summary.plan_escapes + r.summary.box_escapes;
    if (tail) {
      tail_steps += r.summary.tail_steps;
      tail_samples += expect_limits_held_while_covered(r, "run " + std::to_string(runs));
    } else {
      EXPECT_TRUE(r.summary.constraints_held) << "run " << runs;
    }
    EXPECT_FALSE(r.summary.model_refuted) << "run " << runs;
    // Mutation: every predicted and planned tube box shrunk to 30 % about its centre.
    for (auto& s : r.steps) {
      for (Tube* t : {&s.predicted, &s.planned}) {
        for (auto& ts : t->steps) {
          for (auto& x : ts.all) {
            const double c = x.mid(), h = 0.15 * x.width();
            x = Interval(c - h, c + h);
          }
        }
      }
    }
    mutated_escapes += check_guarantees(r.steps, 1e-8).escapes();
  }
  EXPECT_EQ(escapes, 0);
  EXPECT_GT(mutated_escapes, 0);
  EXPECT_GT(proved, steps / 2);
  EXPECT_GT(tail_steps, 0);
  std::cout << "[soundness] closed loop: " << runs << " runs, " << steps << " steps (" << proved
            << " proved), " << checks << " checks, " << escapes
            << " escapes; shrunk tubes: " << mutated_escapes << " escapes; " << tail_steps
            << " steps covered by a proof's tail, " << tail_samples << " plant samples in them\n";
}

TEST(ClosedLoop, APlantOutsideThePointModelIsRefutedNotProved) {
  const auto p = shrunk_box(0.0);
  std::vector<double> plant = mids(p);
  plant[FurutaPendulumDynamics::kFv1] *= 1.3;  // 30 % more arm friction than the model says
  plant[FurutaPendulumDynamics::kMug] *= 0.9;
  const ClosedLoopResult r = run(p, plant, hanging(), {0, 0, 0, 0}, 0.5);
  EXPECT_TRUE(r.summary.model_refuted);
  EXPECT_GT(r.summary.refuted_steps, 0);
  // No step after the refutation counts as proved.
  bool after = false;
  for (const auto& s : r.steps) {
    if (after) {
      EXPECT_FALSE(s.proved) << "t = " << s.t;
    }
    if (s.observer == ObserverStatus::kRefuted) after = true;
  }
  EXPECT_TRUE(after);
}

TEST(ClosedLoop, TwoThreadsGiveTheSameInputs) {
  const auto p = shrunk_box(0.0);
  const ClosedLoopResult a = run(p, mids(p), hanging(), {0, 0, 0, 0}, 0.2, 1);
  const ClosedLoopResult b = run(p, mids(p), hanging(), {0, 0, 0, 0}, 0.2, 2);
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (std::size_t k = 0; k < a.steps.size(); ++k)
    EXPECT_EQ(a.steps[k].applied, b.steps[k].applied);
}

}  // namespace
}  // namespace vnmpc
