// The point integrator (model/point_integrator.h) at observation times that odeint cannot step
// to: a time one rounding past an input switch, or one rounding from the start, is the state
// there, and never a read past the observer's results (which crashed before); and dynamics far
// faster than the time grid end with an error, not a run of hours.

#include "model/point_integrator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"

namespace vnmpc {
namespace {

std::vector<double> midpoint_parameters() {
  std::vector<double> p;
  for (const Interval& x : paper_parameters().midpoint().values) p.push_back(x.mid());
  return p;
}

void expect_near_state(const std::vector<double>& a, const std::vector<double>& b, double tol) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], tol) << "component " << i;
}

TEST(PointIntegrator, ATimeOneRoundingPastAnInputSwitchIsTheStateAtTheSwitch) {
  const FurutaPendulum model;
  const std::vector<double> p = midpoint_parameters();
  const std::vector<double> y0{0.0, 0.0, -1.7, 0.0};
  const PiecewiseConstantInput input{1.0, {{0.0}, {0.01}}};
  const double past = std::nextafter(1.0, 2.0);
  const double before = std::nextafter(1.0, 0.0);
  const auto ys = simulate_point(model, y0, p, input, {0.5, before, 1.0, past, 1.5});
  ASSERT_EQ(ys.size(), 5u);
  const auto reference = simulate_point(model, y0, p, input, {1.0, 1.5});
  expect_near_state(ys[1], reference[0], 1e-9);
  expect_near_state(ys[2], reference[0], 1e-9);
  expect_near_state(ys[3], reference[0], 1e-9);
  expect_near_state(ys[4], reference[1], 1e-9);
  // The input switched at 1 s: the state at 1.5 s is not that of the input held at 0.
  const auto held = simulate_point(model, y0, p, PiecewiseConstantInput{1.0, {{0.0}}}, {1.5});
  EXPECT_GT(std::abs(held[0][0] - ys[4][0]), 1e-4);
}

TEST(PointIntegrator, TimesAtOrOneRoundingFromTheStartAreTheInitialState) {
  const FurutaPendulum model;
  const std::vector<double> y0{0.0, 0.0, 0.4, 0.0};
  const double tiny = std::nextafter(0.0, 1.0);
  const auto ys = simulate_point(model, y0, midpoint_parameters(),
                                 PiecewiseConstantInput{0.002, {{0.0}}}, {0.0, tiny, 1e-300, 0.1});
  ASSERT_EQ(ys.size(), 4u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(ys[i], y0);
  EXPECT_GT(std::abs(ys[3][2] - y0[2]), 1e-3);  // it swings
}

TEST(PointIntegrator, DynamicsFarFasterThanTheTimeGridEndWithAnError) {
  const FurutaPendulum model;
  std::vector<double> p = midpoint_parameters();
  p[FurutaPendulumDynamics::kMug] = -1e30;  // a plant file's typo: 2e16 /s growth
  const PiecewiseConstantInput input{0.016, {{0.0}}};
  PointIntegratorOptions o;
  o.max_steps = 2000;
  try {
    simulate_point(model, {0.0, 0.0, 1.0, 0.0}, p, input, {0.01, 0.02}, o);
    ADD_FAILURE() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("more than 2000 steps") != std::string::npos ||
                what.find("no longer finite") != std::string::npos)
        << what;
  }
  // The same grid at the real parameters stays within the limit.
  EXPECT_EQ(
      simulate_point(model, {0.0, 0.0, 1.0, 0.0}, midpoint_parameters(), input, {0.01, 0.02}, o)
          .size(),
      2u);
}

}  // namespace
}  // namespace vnmpc
