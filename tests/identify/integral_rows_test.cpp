// The integrated equations of motion (identify/integral_rows.h): every row holds at the true
// parameters (ideal plants, four sampling rates, every scenario); claiming a finer encoder than
// the one that made the data breaks that; on the rich plant the automatic allowance keeps the
// truth; the rows bring the hull below the paper's widths on the ideal plant; and on the real
// QUBE recordings (skipped where ../shared/data is absent) they fix the pendulum group's scale.

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "filters/derivative_pipeline.h"
#include "filters/synthetic_plant.h"
#include "identify/idm_data.h"
#include "identify/integral_rows.h"
#include "identify/polytope_hull.h"
#include "identify/sivia.h"
#include "model/parameter_set.h"

namespace vnmpc {
namespace {

SyntheticRecording make_recording(const std::string& scenario, std::uint64_t seed, bool ideal,
                                  double fs) {
  PlantOptions o;
  o.seed = seed;
  o.ideal = ideal;
  o.fs_hz = fs;
  return generate_recording(scenario, o);
}

// Largest distance of a row's residual at p from 0, per equation, with no allowance.
std::array<double, 2> needed(const IdmData& data, const std::vector<double>& p) {
  std::array<double, 2> worst{0.0, 0.0};
  for (const auto& [d, row] : most_violated(data, p, {0.0, 0.0}, data.rows.size()))
    worst[static_cast<std::size_t>(row->equation)] =
        std::max(worst[static_cast<std::size_t>(row->equation)], d);
  return worst;
}

TEST(IntegralRows, EveryRowHoldsAtTheTruthOnIdealPlantsFrom100HzTo2kHz) {
  long rows = 0, broken = 0;
  for (double fs : {100.0, 500.0, 1000.0, 2000.0}) {
    for (std::uint64_t seed : {1, 2, 3}) {
      const SyntheticRecording r = make_recording("identification", seed, true, fs);
      const DerivativeEstimate est = estimate_derivatives(r.recording);
      IdmData data;
      const int n = append_pendulum_integral_rows(r.recording, est, {}, data);
      ASSERT_GT(n, 100);
      for (const auto& row : data.rows) ASSERT_TRUE(row.integrated);
      const auto eps = needed(data, r.truth.params);
      EXPECT_EQ(eps[0], 0.0) << fs << " Hz seed " << seed;
      EXPECT_EQ(eps[1], 0.0) << fs << " Hz seed " << seed;
      for (const auto& [d, row] : most_violated(data, r.truth.params, {0.0, 0.0}, data.rows.size()))
        broken += d > 0.0 ? 1 : 0;
      rows += n;
    }
  }
  std::printf(
      "[figure] integrated rows, ideal plant, 100 Hz-2 kHz, seeds 1-3: %ld rows, %ld "
      "exclude the truth\n",
      rows, broken);
}

TEST(IntegralRows, HoldOnTheFreeSwingScenariosAndFailWhenTheEncoderIsClaimedFiner) {
  long rows = 0, held_broken = 0, broken = 0;
  for (const std::string scenario : {"a", "b", "c", "d"}) {
    SyntheticRecording r = make_recording(scenario, 1, true, 500.0);
    IntegralRowOptions o;
    o.windows = {0.1, 0.2, 0.4, 0.8};
    {
      const DerivativeEstimate est = estimate_derivatives(r.recording);
      IdmData data;
      rows += append_pendulum_integral_rows(r.recording, est, o, data);
      const auto eps = needed(data, r.truth.params);
      EXPECT_EQ(eps[0], 0.0) << scenario;
      EXPECT_EQ(eps[1], 0.0) << scenario;
      for (const auto& [d, row] : most_violated(data, r.truth.params, {0.0, 0.0}, data.rows.size()))
        held_broken += d > 0.0 ? 1 : 0;
    }
    // The mutation: the same readings said to come from a 16x finer encoder, so each angle's
    // interval is 16x too narrow. The rows are then wrong, and the truth must fail some.
    r.recording.meta.encoder_cpr_y1 *= 16.0;
    r.recording.meta.encoder_cpr_y3 *= 16.0;
    const DerivativeEstimate est = estimate_derivatives(r.recording);
    IdmData data;
    append_pendulum_integral_rows(r.recording, est, o, data);
    for (const auto& [d, row] : most_violated(data, r.truth.params, {0.0, 0.0}, data.rows.size()))
      broken += d > 0.0 ? 1 : 0;
  }
  std::printf(
      "[figure] integrated rows, scenarios a-d at 500 Hz: %ld rows, %ld exclude the "
      "truth; with a 16x finer encoder claimed, %ld exclude it\n",
      rows, held_broken, broken);
  EXPECT_GT(broken, 10);
}

TEST(IntegralRows, RichPlantTruthInsideWithTheAutomaticAllowance) {
  for (double fs : {500.0, 1000.0, 2000.0}) {
    for (std::uint64_t seed : {1, 2, 3}) {
      const SyntheticRecording r = make_recording("identification", seed, false, fs);
      const DerivativeEstimate est = estimate_derivatives(r.recording);
      const IntegralRowOptions o;
      const ParamBox prior = default_identification_prior();
      IntegralAllowance centres;
      const IntegralAllowance allowance =
          integral_rows_allowance({&r.recording}, {&est}, o, prior, &centres);
      ASSERT_EQ(allowance.size(), o.windows.size());
      IdmData data;
      append_pendulum_integral_rows(r.recording, est, o, data, allowance);
      const auto eps = needed(data, r.truth.params);
      EXPECT_EQ(eps[0], 0.0) << fs << " Hz seed " << seed;
      EXPECT_EQ(eps[1], 0.0) << fs << " Hz seed " << seed;
      // Without the allowance the rows refute the truth: Coulomb friction and the input lag
      // are not in the model.
      IdmData bare;
      append_pendulum_integral_rows(r.recording, est, o, bare);
      const auto bare_eps = needed(bare, r.truth.params);
      EXPECT_GT(bare_eps[0], 0.0) << fs << " Hz seed " << seed;
      std::printf(
          "[figure] rich plant %g Hz seed %llu: arm allowance %.3g / %.3g / %.3g N*m "
          "(%g / %g / %g s kernels); the truth needs %.3g without it\n",
          fs, static_cast<unsigned long long>(seed), allowance[0][0], allowance[1][0],
          allowance[2][0], o.windows[0], o.windows[1], o.windows[2], bare_eps[0]);
    }
  }
}

TEST(IntegralRows, BringTheIdealPlantsHullBelowThePapersWidths) {
  const auto paper = paper_parameters().values;
  for (double fs : {500.0, 1000.0})
    for (std::uint64_t seed : {1, 2, 3}) {
      const SyntheticRecording r = make_recording("identification", seed, true, fs);
      const DerivativeEstimate est = estimate_derivatives(r.recording);
      IdmData data;
      append_pendulum_idm(r.recording, est, data);
      const ParamBox prior = default_identification_prior();
      const ParamBox idm = PolytopeHull(data, {0.0, 0.0}).hull(prior);
      const IntegralRowOptions o;
      const IntegralAllowance allowance = integral_rows_allowance({&r.recording}, {&est}, o, prior);
      append_pendulum_integral_rows(r.recording, est, o, data, allowance);
      const ParamBox both = PolytopeHull(data, {0.0, 0.0}).hull(prior);
      std::printf("[figure] %g Hz ideal seed %llu, width / paper, IDM -> IDM + integrated:", fs,
                  static_cast<unsigned long long>(seed));
      for (std::size_t j = 0; j < both.size(); ++j) {
        ASSERT_FALSE(both[j].is_empty());
        EXPECT_TRUE(both[j].contains(r.truth.params[j])) << j;
        EXPECT_LT(both[j].width(), paper[j].width()) << j;
        EXPECT_LE(both[j].width(), idm[j].width()) << j;
        std::printf(" %.3g->%.3g", idm[j].width() / paper[j].width(),
                    both[j].width() / paper[j].width());
      }
      std::printf("\n");
    }
}

// The QUBE's training recordings in `dir`, each with its filtered estimate.
std::pair<std::vector<Recording>, std::vector<DerivativeEstimate>> load_qube_training(
    const std::filesystem::path& dir) {
  std::vector<Recording> recs;
  std::vector<DerivativeEstimate> ests;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    recs.push_back(import_qube_servo2(entry.path().string()));
    ests.push_back(estimate_derivatives(recs.back()));
  }
  return {std::move(recs), std::move(ests)};
}

TEST(IntegralRows, NarrowTheRealQubeBoxThroughTheMotorModel) {
  const std::filesystem::path dir =
      std::filesystem::path(VNMPC_SHARED_DATA) / "qube-servo2" / "train";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << dir << " is absent";
  auto [recs, ests] = load_qube_training(dir);
  std::vector<const Recording*> rp;
  std::vector<const DerivativeEstimate*> ep;
  IdmData data;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    rp.push_back(&recs[i]);
    ep.push_back(&ests[i]);
    append_pendulum_idm(recs[i], ests[i], data);
  }
  const ParamBox prior = default_identification_prior();
  const ParamBox idm = PolytopeHull(data, {0.0, 0.0}).hull(prior);
  const IntegralRowOptions o;
  const IntegralAllowance allowance = integral_rows_allowance(rp, ep, o, prior);
  // The white-noise files' held-input rows need an allowance of their own: under the falls'
  // (2.6 mN m) the rows are inconsistent, so the model does not explain those files with it.
  const IntegralAllowance held = integral_rows_allowance(rp, ep, o, prior, nullptr, true);
  int rows = 0;
  IdmData falls_allowance = data;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    rows += append_pendulum_integral_rows(recs[i], ests[i], o, data, allowance, held);
    append_pendulum_integral_rows(recs[i], ests[i], o, falls_allowance, allowance);
  }
  EXPECT_TRUE(PolytopeHull(falls_allowance, {0.0, 0.0}).hull(prior)[0].is_empty());
  const ParamBox both = PolytopeHull(data, {0.0, 0.0}).hull(prior);
  ASSERT_FALSE(both[0].is_empty()) << "the QUBE rows are inconsistent";
  // The voltage actuator's rows (tau = kt (V - km dq1) / Rm) fix the pendulum group's scale,
  // which the IDM rows alone leave at the prior's bound.
  std::printf(
      "[figure] QUBE train, %d integrated rows, arm allowance %.3g N*m (0.2 s; the held-input "
      "rows' %.3g): upper bounds mu2 %.3g -> %.3g, mu3 %.3g -> %.3g, mug %.3g -> %.3g\n",
      rows, allowance[0][0], held[0][0], idm[1].hi(), both[1].hi(), idm[2].hi(), both[2].hi(),
      idm[4].hi(), both[4].hi());
  for (int j : {1, 2, 4})
    EXPECT_LT(both[static_cast<std::size_t>(j)].hi(), 0.1 * idm[static_cast<std::size_t>(j)].hi());
}

// The QUBE's arm spring: with ks as the 8th parameter (furuta-pendulum+spring, ks in [0, 20]
// mN m/rad) the automatic allowances fall by more than half, the set's ks excludes 0, and its
// box holds the least-squares scale (mu2 2.6e-4) that the SPEC model's box excludes.
TEST(IntegralRows, TheQubeArmSpringIsProvedAndHalvesTheAllowances) {
  const std::filesystem::path dir =
      std::filesystem::path(VNMPC_SHARED_DATA) / "qube-servo2" / "train";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << dir << " is absent";
  auto [recs, ests] = load_qube_training(dir);
  std::vector<const Recording*> rp;
  std::vector<const DerivativeEstimate*> ep;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    rp.push_back(&recs[i]);
    ep.push_back(&ests[i]);
  }
  const IntegralRowOptions o;
  struct Model {
    ParamBox prior;
    IntegralAllowance falls, held;
    ParamBox box;
  };
  auto identify = [&](bool spring) {
    Model m;
    m.prior = default_identification_prior();
    if (spring) m.prior.push_back(Interval(0.0, 0.02));
    m.falls = integral_rows_allowance(rp, ep, o, m.prior);
    m.held = integral_rows_allowance(rp, ep, o, m.prior, nullptr, true);
    IdmData data = pendulum_idm_data(spring);
    for (std::size_t i = 0; i < recs.size(); ++i) {
      append_pendulum_idm(recs[i], ests[i], data);
      append_pendulum_integral_rows(recs[i], ests[i], o, data, m.falls, m.held);
    }
    m.box = PolytopeHull(data, {0.0, 0.0}).hull(m.prior);
    return m;
  };
  const Model spec = identify(false), spring = identify(true);
  ASSERT_FALSE(spec.box[0].is_empty());
  ASSERT_FALSE(spring.box[0].is_empty());
  std::printf(
      "[figure] QUBE train, arm allowances at 0.2 s (falls, held input): SPEC model %.3g, %.3g; "
      "with the spring %.3g, %.3g N*m; ks [%.3g, %.3g] N*m/rad; mu2 [%.3g, %.3g] against [%.3g, "
      "%.3g]\n",
      spec.falls[0][0], spec.held[0][0], spring.falls[0][0], spring.held[0][0], spring.box[7].lo(),
      spring.box[7].hi(), spring.box[1].lo(), spring.box[1].hi(), spec.box[1].lo(),
      spec.box[1].hi());
  EXPECT_LT(spring.falls[0][0], 0.5 * spec.falls[0][0]);
  EXPECT_LT(spring.held[0][0], 0.5 * spec.held[0][0]);
  EXPECT_GT(spring.box[7].lo(), 2e-4);
  EXPECT_LT(spec.box[1].hi(), 2.6e-4);
  EXPECT_TRUE(spring.box[1].contains(2.6e-4));
}

}  // namespace
}  // namespace vnmpc
