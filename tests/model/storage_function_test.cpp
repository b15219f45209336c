// The Furuta pendulum's energy as a storage function (model/storage_function.h): it is the
// energy of the model's equations (its rate along them is the input power minus the friction's
// losses), and its level sets hold every sampled trajectory for all of 4 s, released at rest or
// driven, while the driven ones really do gain energy (a bound that ignored the input's power
// would fail here).

#include "model/storage_function.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "model/point_integrator.h"
#include "tests/support/box_sampling.h"

namespace vnmpc {
namespace {

std::vector<Interval> point(const std::vector<double>& v) {
  std::vector<Interval> out;
  for (double x : v) out.emplace_back(x);
  return out;
}

using testing::sample_point;

double energy(const StorageFunction& f, const std::vector<double>& y,
              const std::vector<double>& p) {
  return f.value(point(y).data(), point(p).data()).mid();
}

// dS/dt = grad S . f along the model, by a central difference along f.
double rate_along(const OdeModel& model, const StorageFunction& f, const std::vector<double>& y,
                  const double* u, const std::vector<double>& p) {
  double dy[4];
  model.rhs(y.data(), u, p.data(), dy);
  const double h = 1e-7;
  std::vector<double> ahead = y, behind = y;
  for (int i = 0; i < 4; ++i) {
    ahead[i] += h * dy[i];
    behind[i] -= h * dy[i];
  }
  return (energy(f, ahead, p) - energy(f, behind, p)) / (2.0 * h);
}

TEST(Energy, ChangesAtTheInputPowerMinusTheFrictionLossesAlongTheModel) {
  FurutaPendulumDisturbed model;
  const StorageFunction* f = model.storage();
  ASSERT_NE(f, nullptr);
  const std::vector<Interval> box = paper_parameters().values;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-7.0, 7.0), speed(-20.0, 20.0), torque(-1.0, 1.0);
  double worst = 0.0;
  for (int k = 0; k < 500; ++k) {
    const std::vector<double> p = sample_point(box, 128 + k, rng);
    const std::vector<double> y{angle(rng), speed(rng), angle(rng), speed(rng)};
    const double u[2] = {torque(rng), 0.01 * torque(rng)};
    const double rate = rate_along(model, *f, y, u, p);
    const double power =
        (u[0] * y[1] + u[1] * y[3] - p[5] * y[1] * y[1] - p[6] * y[3] * y[3]) / p[4];
    worst = std::max(worst, std::fabs(rate - power) / (std::fabs(power) + 1.0));
  }
  std::printf("[energy] largest relative gap between dS/dt and the power: %.2e\n", worst);
  EXPECT_LT(worst, 1e-5);
}

// Trajectories of parameter vectors of the paper's box (its 128 corners and random points) from
// rest, the input of every 2 ms period drawn within its interval, stay in the level sets of the
// comparison bound: S, y3 and the speeds.
struct Case {
  const char* name;
  double y3, torque, torque_spread, w2;
};

TEST(Energy, LevelSetsHoldEverySampledTrajectoryOverFourSeconds) {
  FurutaPendulumDisturbed model;
  const StorageFunction& f = *model.storage();
  const std::vector<Interval> box = paper_parameters().values;
  ASSERT_TRUE(f.applies(box.data()));
  const double deg = std::acos(-1.0) / 180.0, dt = 0.002, t_end = 4.0;
#ifdef VNMPC_SANITIZE
  const int samples = 24;
#else
  const int samples = 160;
#endif
  for (const Case& c :
       {Case{"released at -100 deg", -100 * deg, 0.0, 0.002, 0.0},
        Case{"driven at 0.05 N*m from -90 deg, w2 within 1 mN*m", -90 * deg, 0.05, 0.002, 0.001}}) {
    const int periods = static_cast<int>(std::lround(t_end / dt));
    std::vector<double> t;
    std::vector<std::vector<Interval>> inputs;
    for (int i = 0; i <= periods; ++i) {
      t.push_back(i * dt);
      inputs.push_back({Interval(c.torque - c.torque_spread, c.torque + c.torque_spread),
                        Interval(-c.w2, c.w2)});
    }
    const double count = 2.0 * std::acos(-1.0) / 8192.0;
    const std::vector<Interval> y0{Interval(-count, count), Interval(0.0),
                                   Interval(c.y3 - count, c.y3 + count), Interval(0.0)};
    const double s0 = f.value(y0.data(), box.data()).hi();
    const std::vector<double> level = storage_bounds(f, box.data(), s0, t, inputs);
    ASSERT_TRUE(std::isfinite(level.back())) << c.name;
    // The energies seen from frames turning with the arm (FurutaEnergy::variants), each on its
    // own: every state must lie in each one's level sets too.
    const auto variants = f.variants(box.data(), inputs);
    std::vector<std::vector<double>> variant_level;
    for (const auto& g : variants)
      variant_level.push_back(
          storage_bounds(*g, box.data(), g->value(y0.data(), box.data()).hi(), t, inputs));
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    int checked = 0, outside = 0;
    double most = 0.0;                                                 // the largest S reached
    std::vector<double> peak(static_cast<std::size_t>(periods), 0.0);  // per sample
    for (int k = 0; k < samples; ++k) {
      const std::vector<double> p = sample_point(box, k < samples / 2 ? k * 5 % 128 : 128 + k, rng);
      PiecewiseConstantInput in;
      in.dt = dt;
      for (int i = 0; i < periods; ++i)
        in.values.push_back({inputs[i][0].lo() + u01(rng) * inputs[i][0].width(),
                             inputs[i][1].lo() + u01(rng) * inputs[i][1].width()});
      const std::vector<double> start{0.0, 0.0, c.y3 + count * (2.0 * u01(rng) - 1.0), 0.0};
      const std::vector<double> times(t.begin() + 1, t.end());
      const auto ys = simulate_point(model, start, p, in, times);
      for (std::size_t i = 0; i < ys.size(); ++i) {
        const double s = energy(f, ys[i], p);
        most = std::max(most, s);
        peak[i] = std::max(peak[i], s);
        const std::vector<Interval> b = f.level_box(level[i + 1], box.data(), y0.data());
        const bool in_box =
            b[1].contains(ys[i][1]) && b[2].contains(ys[i][2]) && b[3].contains(ys[i][3]);
        outside += (s <= level[i + 1] && in_box) ? 0 : 1;
        ++checked;
        for (std::size_t g = 0; g < variants.size(); ++g) {
          const double l = variant_level[g][i + 1];
          const std::vector<Interval> vb = variants[g]->level_box(l, box.data(), y0.data());
          const bool inside = energy(*variants[g], ys[i], p) <= l && vb[1].contains(ys[i][1]) &&
                              vb[2].contains(ys[i][2]) && vb[3].contains(ys[i][3]);
          outside += inside ? 0 : 1;
          ++checked;
        }
      }
    }
    const std::vector<Interval> end = f.level_box(level.back(), box.data(), y0.data());
    std::printf(
        "[energy] %s: S <= %.4f at the start, %.4f bound at 4 s, %.4f reached; y3 within "
        "[%.3f, %.3f] at 4 s; %d states checked, %d outside\n",
        c.name, s0, level.back(), most, end[2].lo(), end[2].hi(), checked, outside);
    EXPECT_EQ(outside, 0) << c.name;
    EXPECT_GT(checked, 10000) << c.name;
    // The narrowest y3 box at 4 s of any of them.
    double narrowest = end[2].width();
    for (std::size_t g = 0; g < variants.size(); ++g)
      narrowest = std::min(
          narrowest,
          variants[g]->level_box(variant_level[g].back(), box.data(), y0.data())[2].width());
    std::printf("[energy] %s: %zu turning frames, y3 width at 4 s at best %.3f rad\n", c.name,
                variants.size(), narrowest);
    if (c.torque == 0.0) {
      EXPECT_TRUE(variants.empty());  // no mean torque: the energy alone
      // No power in but the input's uncertainty: the bound stays within 0.2 % of the start's
      // (measured: 1.1759 against 1.1744).
      EXPECT_LT(level.back(), s0 * 1.002);
    } else {
      // The driven trajectories gain energy: a bound that left out the mean torque's power (the
      // inputs' spread alone) fails on them.
      std::vector<std::vector<Interval>> spread_only = inputs;
      for (auto& u : spread_only) u[0] = u[0] - Interval(c.torque);
      const std::vector<double> without = storage_bounds(f, box.data(), s0, t, spread_only);
      int above = 0;
      for (std::size_t i = 0; i < peak.size(); ++i) above += peak[i] > without[i + 1] ? 1 : 0;
      std::printf("[energy] %s: %d of %zu samples above the bound without the torque's power\n",
                  c.name, above, peak.size());
      EXPECT_GT(most, s0 * 1.01) << c.name;  // measured: 1.0167 against 1.0008
      EXPECT_GT(above, 50) << c.name;        // measured: 108
      // The energy alone may pass the top by 4 s; a frame turning with the arm bounds y3.
      EXPECT_EQ(variants.size(), 5u);
      EXPECT_LT(narrowest, 4.5) << c.name;  // measured: 3.83 rad
    }
  }
}

// The rate bound of the energy and of every turning frame holds at sampled states: the exact
// dS/dt along the model (a central difference) never exceeds rate_bound(S(y)), and it equals the
// frame's power formula (the arm's momentum changes at tau + w1 - fv1 y2).
TEST(Energy, RateBoundsHoldAtSampledStatesOfEveryTurningFrame) {
  FurutaPendulumDisturbed model;
  const auto& energy_fn = static_cast<const FurutaEnergy&>(*model.storage());
  const std::vector<Interval> box = paper_parameters().values;
  const std::vector<Interval> u_box{Interval(0.048, 0.052), Interval(-0.001, 0.001)};
  const auto frames = energy_fn.variants(box.data(), {u_box});
  ASSERT_EQ(frames.size(), 5u);
  std::vector<const FurutaEnergy*> all{&energy_fn};
  for (const auto& g : frames) all.push_back(static_cast<const FurutaEnergy*>(g.get()));
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int checked = 0, above = 0;
  double gap = 0.0, closest = 0.0;  // the formula's largest relative gap; the tightest ratio
  for (const FurutaEnergy* g : all) {
    const double v = g->frame_speed();
    for (int k = 0; k < 2000; ++k) {
      const std::vector<double> p = sample_point(box, 128 + k, rng);
      const std::vector<double> y{0.0, v + 6.0 * u01(rng) - 3.0, 6.0 * u01(rng) - 3.0,
                                  10.0 * u01(rng) - 5.0};
      const double u[2] = {0.048 + 0.004 * u01(rng), 0.002 * u01(rng) - 0.001};
      const double rate = rate_along(model, *g, y, u, p);
      const double power =
          ((y[1] - v) * (u[0] - p[5] * y[1]) +
           (u[1] + 0.5 * v * v * p[0] * std::sin(2.0 * y[2])) * y[3] - p[6] * y[3] * y[3]) /
          p[4];
      gap = std::max(gap, std::fabs(rate - power) / (std::fabs(power) + 1.0));
      const double bound = g->rate_bound(energy(*g, y, p), box.data(), u_box.data());
      above += rate <= bound + 1e-9 ? 0 : 1;
      if (bound > 0.0) closest = std::max(closest, rate / bound);
      ++checked;
    }
  }
  std::printf(
      "[energy] rate bounds of the energy and 5 turning frames: %d states, %d above, the "
      "formula within %.1e, the exact rate up to %.2f of the bound\n",
      checked, above, gap, closest);
  EXPECT_LT(gap, 1e-5);
  EXPECT_EQ(above, 0);
  EXPECT_GT(closest, 0.2);  // the bound is not vacuous at these states
}

TEST(Energy, RefusesBoxesWhereItIsNoEnergyAndLevelsThatReachTheTop) {
  FurutaPendulum model;
  const StorageFunction& f = *model.storage();
  std::vector<Interval> box = paper_parameters().values;
  ASSERT_TRUE(f.applies(box.data()));
  std::vector<Interval> indefinite = box;  // mu2 mu4 < mu3^2 at a corner
  indefinite[2] = Interval(7e-4, 2e-3);
  EXPECT_FALSE(f.applies(indefinite.data()));
  std::vector<Interval> no_gravity = box;
  no_gravity[4] = Interval(0.0, 0.08);
  EXPECT_FALSE(f.applies(no_gravity.data()));
  std::vector<Interval> negative_friction = box;
  negative_friction[5] = Interval(-1e-3, 0.1);
  EXPECT_FALSE(f.applies(negative_friction.data()));

  const std::vector<Interval> hanging{Interval(0.0), Interval(0.0), Interval(0.1, 0.2),
                                      Interval(0.0)};
  // 1 - cos y3 <= 1: within pi / 2 of hanging (rounded out), on the branch of the start.
  const std::vector<Interval> quarter = f.level_box(1.0, box.data(), hanging.data());
  EXPECT_TRUE(quarter[2].contains(std::acos(-1.0) / 2.0));
  EXPECT_LT(quarter[2].hi(), std::acos(-1.0) / 2.0 + 1e-12);
  std::vector<Interval> next_turn = hanging;
  next_turn[2] = Interval(0.1, 0.2) + Interval(4.0) * pi();
  EXPECT_TRUE(f.level_box(1.0, box.data(), next_turn.data())[2].contains(4.0 * std::acos(-1.0)));
  // At level 2 it may pass the top: no bound on y3. Nor from a start that straddles the top.
  EXPECT_FALSE(f.level_box(2.0, box.data(), hanging.data())[2].is_bounded());
  std::vector<Interval> top = hanging;
  top[2] = Interval(3.0, 3.3);
  EXPECT_FALSE(f.level_box(1.5, box.data(), top.data())[2].is_bounded());
}

}  // namespace
}  // namespace vnmpc
