// Identification: the IDM rows, the contractors, SIVIA and LSMI, against synthetic truth; and
// the real QUBE recordings (skipped where ../shared/data is absent).

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "filters/csv_table.h"
#include "filters/derivative_pipeline.h"
#include "filters/synthetic_plant.h"
#include "identify/idm_data.h"
#include "identify/integral_rows.h"
#include "identify/lsmi.h"
#include "identify/polytope_hull.h"
#include "identify/sivia.h"
#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"

namespace vnmpc {
namespace {

struct Case {
  SyntheticRecording rec;
  IdmData data;
};

Case make_case(std::uint64_t seed, bool ideal, double fs = 500.0) {
  PlantOptions o;
  o.seed = seed;
  o.ideal = ideal;
  o.fs_hz = fs;
  Case c{generate_recording("identification", o), {}};
  const DerivativeEstimate e = estimate_derivatives(c.rec.recording);
  append_pendulum_idm(c.rec.recording, e, c.data);
  return c;
}

// Largest distance of a row's residual at p from 0, per equation: the model error p needs.
std::array<double, 2> needed_eps(const IdmData& data, const std::vector<double>& p) {
  std::array<double, 2> worst{0.0, 0.0};
  for (const auto& [d, row] : most_violated(data, p, {0.0, 0.0}, data.rows.size())) {
    worst[row->equation] = std::max(worst[row->equation], d);
  }
  return worst;
}

TEST(Identify, IdmRowsHoldTheTruthOnTheIdealPlant) {
  for (std::uint64_t seed : {1, 2, 3}) {
    const Case c = make_case(seed, true);
    const auto eps = needed_eps(c.data, c.rec.truth.params);
    std::printf(
        "[figure] seed %llu ideal plant: %zu IDM rows, model error needed at the truth %.3g, %.3g "
        "N*m\n",
        static_cast<unsigned long long>(seed), c.data.rows.size(), eps[0], eps[1]);
    EXPECT_EQ(eps[0], 0.0);
    EXPECT_EQ(eps[1], 0.0);
  }
}

TEST(Identify, RichPlantTruthIsCoveredWithinTheDefaultModelError) {
  for (std::uint64_t seed : {1, 2, 3}) {
    const Case c = make_case(seed, false);
    const auto eps = needed_eps(c.data, c.rec.truth.params);
    std::printf(
        "[figure] rich plant seed %llu (Coulomb, lag, noise, jitter): model error needed at the "
        "truth %.3g, %.3g N*m\n",
        static_cast<unsigned long long>(seed), eps[0], eps[1]);
    EXPECT_LE(eps[0], 0.002);  // the default --model-error
    EXPECT_LE(eps[1], 0.0005);
    const LsmiResult l = lsmi_pendulum(c.data);
    for (std::size_t j = 0; j < l.p.size(); ++j) {
      std::printf("[figure]   LSMI bias %s %+.1f %%\n", c.data.param_names[j].c_str(),
                  100 * (l.p[j] / c.rec.truth.params[j] - 1));
    }
  }
}

TEST(Identify, LsmiIsWithinTwoPercentOnTheIdealPlantFrom500HzTo2kHz) {
  // The differentiator's length follows the sampling rate (filters/derivative_pipeline.h): with
  // a fixed 31 taps the inertias came out 4-5 % low at 1 and 2 kHz.
  for (double fs : {500.0, 1000.0, 2000.0}) {
    for (std::uint64_t seed : {1, 2, 3}) {
      const Case c = make_case(seed, true, fs);
      const LsmiResult l = lsmi_pendulum(c.data);
      ASSERT_TRUE(l.converged) << l.report;
      EXPECT_EQ(l.rank, 7);
      EXPECT_EQ(l.residuals, static_cast<int>(c.data.rows.size()));
      for (double s : l.std) EXPECT_TRUE(std::isfinite(s) && s > 0.0);
      double worst = 0.0;
      for (std::size_t j = 0; j < l.p.size(); ++j) {
        const double err = std::fabs(l.p[j] / c.rec.truth.params[j] - 1.0);
        worst = std::max(worst, err);
        EXPECT_LE(err, 0.02) << c.data.param_names[j] << " seed " << seed << " fs " << fs;
      }
      std::printf("[figure] LSMI ideal plant %g Hz seed %llu: worst relative error %.2f %%\n", fs,
                  static_cast<unsigned long long>(seed), 100 * worst);
    }
  }
}

TEST(Identify, LsmiSaysItIsRankDeficientWhereTheDataDoNotDetermineThePoint) {
  // At rest every row's derivative in the parameters is (nearly) zero: least squares "converges"
  // on whatever point it began from, which is why its rank is reported. The arm held still while
  // the pendulum swings leaves mu1, mu2 and fv1 out of every row's derivative too.
  Recording rest;
  for (int i = 0; i < 2001; ++i) {
    rest.t.push_back(0.002 * i);
    rest.y1.push_back(0.0);
    rest.y3.push_back(0.0);
    rest.input.push_back(0.0);
    rest.lines.push_back(i + 2);
  }
  IdmData at_rest;
  append_pendulum_idm(rest, estimate_derivatives(rest), at_rest, true);
  const LsmiResult l = lsmi_pendulum(at_rest);
  EXPECT_LE(l.rank, 1);  // at most mug: sin of the reading's half-count offset
  EXPECT_EQ(l.residuals, static_cast<int>(at_rest.rows.size()));
  for (double s : l.std) EXPECT_TRUE(std::isnan(s));

  const Case c = make_case(1, true);
  IdmData pendulum_only;
  for (IdmRow row : c.data.rows) {
    row.center[0] = row.center[1] = row.center[4] = 0.0;  // y1, y2 (y1 dot), ddy1
    pendulum_only.rows.push_back(row);
  }
  pendulum_only.param_names = c.data.param_names;
  const LsmiResult p = lsmi_pendulum(pendulum_only);
  EXPECT_EQ(p.rank, 4);  // mu3, mu4, mug, fv2
}

TEST(Identify, ContractorsNeverRemoveTheTruth) {
  const Case c = make_case(2, true);
  const std::vector<double> eps{0.0005, 0.0005};
  const IdmContractor rows(c.data, eps);
  const PreconditionedIdmContractor combined(c.data, eps);
  std::mt19937_64 rng(7);
  int contracted = 0;
  for (int trial = 0; trial < 60; ++trial) {
    ParamBox box;
    for (double t : c.rec.truth.params) {
      const double lo = t * std::uniform_real_distribution<double>(0.3, 1.0)(rng);
      const double hi = t * std::uniform_real_distribution<double>(1.0, 2.0)(rng);
      box.emplace_back(lo, hi);
    }
    const ParamBox before = box;
    combined.contract(box);
    rows.contract(box);
    for (std::size_t j = 0; j < box.size(); ++j) {
      ASSERT_TRUE(box[j].contains(c.rec.truth.params[j]))
          << "trial " << trial << " " << c.data.param_names[j];
      contracted += box[j].width() < 0.99 * before[j].width();
    }
  }
  EXPECT_GT(contracted, 0);  // they do something
}

TEST(Identify, SiviaEnclosesTheTruthOnSeveralSeeds) {
  for (std::uint64_t seed : {1, 2}) {
    const Case c = make_case(seed, true);
    ParamBox prior;
    for (double t : c.rec.truth.params) prior.emplace_back(0.6 * t, 1.5 * t);
    SiviaOptions o;
    o.eps = {0.001, 0.0005};
    o.max_boxes = 400;
    SiviaSummary summary;
    const Paving paving = sivia(c.data, prior, o, summary);
    const ParamBox hull = paving.hull();
    ASSERT_EQ(hull.size(), prior.size());
    bool narrower = false;
    for (std::size_t j = 0; j < hull.size(); ++j) {
      EXPECT_TRUE(hull[j].contains(c.rec.truth.params[j]))
          << c.data.param_names[j] << " seed " << seed;
      narrower |= hull[j].width() < 0.9 * prior[j].width();
    }
    EXPECT_TRUE(narrower) << "SIVIA did not shrink the prior at all";
    std::printf(
        "[figure] SIVIA seed %llu: %s, %d boxes, hull/prior width fv1 %.2f mu2 %.2f mug %.2f\n",
        static_cast<unsigned long long>(seed), to_string(summary.status).c_str(),
        summary.boxes_processed, hull[5].width() / prior[5].width(),
        hull[1].width() / prior[1].width(), hull[4].width() / prior[4].width());
  }
}

TEST(Identify, InconsistentDataIsAnAnswer) {
  Case c = make_case(1, true);
  for (auto& row : c.data.rows) row.b = row.b + Interval(5.0);  // a torque offset no p explains
  ParamBox prior;
  for (double t : c.rec.truth.params) prior.emplace_back(0.5 * t, 2 * t);
  SiviaOptions o;
  SiviaSummary summary;
  const Paving paving = sivia(c.data, prior, o, summary);
  EXPECT_EQ(summary.status, SiviaStatus::kInconsistent);
  EXPECT_TRUE(paving.hull().empty());
  EXPECT_FALSE(most_violated(c.data, c.rec.truth.params, o.eps, 3).empty());
}

// A scipy recording of tests/identify/fixtures: its path without the extension, the recording and
// its true parameters.
struct Fixture {
  std::string path;
  Recording rec;
  std::vector<double> truth;
};
Fixture load_fixture(const std::string& name) {
  Fixture f{std::string(VNMPC_FIXTURES) + "/" + name, {}, {}};
  f.rec = load_recording(f.path + ".csv", "spec");
  for (const Interval& x : load_pendulum_parameter_set(f.path + ".truth.json").values)
    f.truth.push_back(x.mid());
  return f;
}

// Voltage-driven recordings simulated by scipy (tests/identify/make_white_noise.py): held steps
// the filters' band does not hold. The input's check (InputCheck) must keep every row that the
// box is built from true at the true parameters; least squares keeps all samples.
TEST(Identify, RowsStayTrueWhereTheInputBreaksTheFiltersBand) {
  for (const char* name : {"steps_500hz", "white_noise_100hz", "white_noise_500hz"}) {
    const auto [path, rec, p] = load_fixture(name);
    const DerivativeEstimate est = estimate_derivatives(rec);
    IdmData kept, every;
    append_pendulum_idm(rec, est, kept);
    append_pendulum_idm(rec, est, every, true);
    const IntegralRowOptions io;
    const int integrated = append_pendulum_integral_rows(rec, est, io, kept);
    const auto eps_kept = needed_eps(kept, p), eps_every = needed_eps(every, p);
    std::printf(
        "[figure] %s: %zu of %zu samples' rows kept (%d integrated rows); model error needed at "
        "the truth: kept rows %.3g, %.3g N*m, every sample's %.3g, %.3g N*m\n",
        name, every.rows.size() == 0 ? 0 : (kept.rows.size() - integrated) / 2,
        every.rows.size() / 2, integrated, eps_kept[0], eps_kept[1], eps_every[0], eps_every[1]);
    EXPECT_EQ(eps_kept[0], 0.0) << name;
    EXPECT_EQ(eps_kept[1], 0.0) << name;
    // Without the check the 500 Hz white noise's rows exclude the truth (they need 7 mN m on the
    // arm): the guaranteed box was 1.7x too high in mu2 (docs/identification.md). What is kept
    // there is the held-input windows' integrated rows alone.
    if (std::string(name) == "white_noise_500hz") {
      EXPECT_GT(eps_every[0], 0.003) << name << ": the check has no work";
      EXPECT_EQ(kept.rows.size(), static_cast<std::size_t>(integrated));
    }
    if (std::string(name) == "steps_500hz") {
      EXPECT_GT(integrated, 100) << name;
    }
  }
}

IntegralRowOptions defaults_of(IntegralRowOptions o) {
  o.held_acceleration = IntegralRowOptions{}.held_acceleration;
  return o;
}

// The held-input windows' rows (IntegralRowOptions::held_rows) on the scipy simulations driven by
// a held voltage, whose filtered bounds break: the automatic acceleration bound lies above the
// true accelerations, every row holds at the truth with no allowance, and a wrong motor constant
// makes rows exclude it. On the 100 Hz white noise, where no other guaranteed row stands, they
// give a box around the truth.
TEST(Identify, HeldInputRowsHoldTheTruthWhereTheFiltersBoundsBreak) {
  const ParamBox prior = default_identification_prior();
  for (const char* name : {"white_noise_100hz", "white_noise_500hz", "steps_500hz"}) {
    const auto [path, rec, p] = load_fixture(name);
    const CsvTable states = read_csv(path + ".states.csv");
    std::array<double, 2> largest{0.0, 0.0};
    const char* columns[2][2] = {{"ddy1_before", "ddy1_after"}, {"ddy3_before", "ddy3_after"}};
    for (const auto& row : states.rows)
      for (std::size_t j = 0; j < 2; ++j)
        for (const char* c : columns[j])
          largest[j] =
              std::max(largest[j], std::abs(row[static_cast<std::size_t>(states.column(c))]));
    const DerivativeEstimate est = estimate_derivatives(rec);
    IntegralRowOptions io;
    IdmData rows;
    HeldRowsReport held;
    append_pendulum_integral_rows(rec, est, io, rows, {}, {}, &held);
    const auto eps = needed_eps(rows, p);
    std::printf(
        "[figure] %s: %d held-input rows; automatic acceleration bound %.0f, %.0f rad/s^2, %.2fx "
        "and %.2fx the truth's largest at the samples; needed at the truth %.3g N*m\n",
        name, held.rows, held.acceleration[0], held.acceleration[1],
        held.acceleration[0] / largest[0], held.acceleration[1] / largest[1], eps[0]);
    EXPECT_GT(held.rows, 100) << name;
    EXPECT_GT(held.acceleration[0], 1.5 * largest[0]) << name;
    EXPECT_GT(held.acceleration[1], 1.5 * largest[1]) << name;
    EXPECT_EQ(eps[0], 0.0) << name;
    EXPECT_EQ(eps[1], 0.0) << name;
    // The readings never refute the automatic bound, nor the truth's own. At 100 Hz a bound a
    // tenth of the truth's is refuted where they prove a mean acceleration above it, never above
    // the truth's; at 500 Hz one count in a second difference is 1534 rad/s^2, and nothing is.
    EXPECT_FALSE(refute_held_acceleration(rec, est, held.acceleration)) << name;
    EXPECT_FALSE(refute_held_acceleration(rec, est, largest)) << name;
    const auto miss = refute_held_acceleration(rec, est, {largest[0] / 10.0, largest[1] / 10.0});
    if (std::string(name) == "white_noise_100hz") {
      ASSERT_TRUE(miss) << name;
      EXPECT_LE(miss->at_least, largest[static_cast<std::size_t>(miss->joint)]) << name;
      std::printf(
          "[figure]   a bound of 1/10 of the truth's: refuted at sample %zu (joint %d, "
          "%.1f rad/s^2 proved)\n",
          miss->sample, miss->joint, miss->at_least);
    } else if (miss) {
      EXPECT_LE(miss->at_least, largest[static_cast<std::size_t>(miss->joint)]) << name;
    }
    // How much the acceleration bound matters: a millionth of the truth's still keeps every row
    // true here (its error terms lie far below the readings' intervals; a figure, not a claim).
    io.held_acceleration = {largest[0] / 1e6, largest[1] / 1e6};
    auto broken = [&](const Recording& r, const IntegralRowOptions& o) {
      IdmData d;
      append_pendulum_integral_rows(r, estimate_derivatives(r), o, d);
      int n = 0;
      for (const auto& [dist, row] : most_violated(d, p, {0.0, 0.0}, d.rows.size()))
        n += dist > 0.0 ? 1 : 0;
      return n;
    };
    const int tiny = broken(rec, io);
    // The mutation: the motor's torque constant claimed 30 % high, so every row's input is
    // wrong; the truth must then fail some.
    Recording mutated = rec;
    mutated.meta.kt *= 1.3;
    const int wrong_kt = broken(mutated, defaults_of(io));
    std::printf(
        "[figure]   rows excluding the truth: %d with a bound of 1e-6 of the truth's, %d with kt "
        "claimed 30 %% high\n",
        tiny, wrong_kt);
    EXPECT_GT(wrong_kt, 10) << name;
    if (std::string(name) != "white_noise_100hz") continue;
    // The box: held rows under their own automatic allowance, the exact hull in the prior.
    const IntegralRowOptions defaults;
    const IntegralAllowance allowance =
        integral_rows_allowance({&rec}, {&est}, defaults, prior, nullptr, true);
    IdmData data;
    append_pendulum_integral_rows(rec, est, defaults, data, {}, allowance);
    const ParamBox box = PolytopeHull(data, {0.0, 0.0}).hull(prior);
    ASSERT_FALSE(box[0].is_empty());
    std::printf("[figure]   box (width / truth):");
    for (std::size_t j = 0; j < box.size(); ++j)
      std::printf(" [%.3g, %.3g] (%.2f)", box[j].lo(), box[j].hi(), box[j].width() / p[j]);
    std::printf("\n");
    for (std::size_t j = 0; j < box.size(); ++j) EXPECT_TRUE(box[j].contains(p[j])) << j;
    EXPECT_LT(box[1].width(), 0.3 * p[1]);  // mu2
    EXPECT_LT(box[2].width(), 0.3 * p[2]);  // mu3
    EXPECT_LT(box[3].width(), p[3]);        // mu4
    EXPECT_LT(box[4].width(), 2.0 * p[4]);  // mug
  }
}

// A model error the model lacks (tests/identify/fixtures/disturbed_100hz: +-10 mN m on the arm,
// switching sign 3 times inside every 10 ms period, on a held white-noise voltage): the held-input
// rows' automatic allowance keeps the truth, which needs some allowance without it.
TEST(Identify, HeldInputRowsKeepTheTruthUnderTheirAllowanceWithAModelError) {
  const auto [path, rec, p] = load_fixture("disturbed_100hz");
  const DerivativeEstimate est = estimate_derivatives(rec);
  const IntegralRowOptions io;
  const IntegralAllowance allowance =
      integral_rows_allowance({&rec}, {&est}, io, default_identification_prior(), nullptr, true);
  IdmData bare, with;
  HeldRowsReport held;
  append_pendulum_integral_rows(rec, est, io, bare);
  append_pendulum_integral_rows(rec, est, io, with, {}, allowance, &held);
  const auto bare_eps = needed_eps(bare, p), eps = needed_eps(with, p);
  std::printf(
      "[figure] disturbed_100hz: %d held-input rows; their arm allowance %.3g N*m (0.2 s "
      "kernels) to %.3g (1.2 s), pendulum %.3g; the truth needs %.3g, %.3g N*m without it, %.3g, "
      "%.3g with it\n",
      held.rows, allowance.front()[0], allowance.back()[0], allowance.front()[1], bare_eps[0],
      bare_eps[1], eps[0], eps[1]);
  EXPECT_GT(held.rows, 100);
  EXPECT_GT(bare_eps[0], 0.0);
  EXPECT_EQ(eps[0], 0.0);
  EXPECT_EQ(eps[1], 0.0);
}

// The held-input rows of one recording (all of its windows, as on a held white-noise voltage)
// under their own automatic allowance, for the model with the arm's spring or without, and the
// exact hull of their set in `prior`.
struct SpringCase {
  IdmData data;
  IntegralAllowance allowance;
  ParamBox box;
};
SpringCase held_rows_box(const Recording& rec, const DerivativeEstimate& est, const ParamBox& prior,
                         bool spring) {
  SpringCase c;
  const IntegralRowOptions io;
  c.allowance = integral_rows_allowance({&rec}, {&est}, io, prior, nullptr, true);
  c.data = pendulum_idm_data(spring);
  append_pendulum_integral_rows(rec, est, io, c.data, {}, c.allowance);
  c.box = PolytopeHull(c.data, {0.0, 0.0}).hull(prior);
  return c;
}

ParamBox spring_prior(double largest) {
  ParamBox prior = default_identification_prior();
  prior.push_back(Interval(0.0, largest));
  return prior;
}

// furuta-pendulum+spring (the torque -ks y1 on the arm) on scipy's recording of a plant with
// ks = 2 mN m/rad (tests/identify/fixtures/spring_100hz): its rows hold the truth with no
// allowance, its box holds all 8 parameters and proves the spring there; the SPEC's model takes
// the spring it lacks into its automatic allowance, and its box is the wider for it. On the plant
// without a spring (white_noise_100hz) the spring model's box holds ks = 0 and is as narrow as
// the SPEC model's; with ks in [0, 0] its rows are the SPEC model's.
TEST(Identify, TheArmSpringModelFindsTheSpringAndHoldsTheTruth) {
  const auto [path, rec, p] = load_fixture("spring_100hz");
  ASSERT_EQ(p.size(), 8u);
  const DerivativeEstimate est = estimate_derivatives(rec);
  const SpringCase with = held_rows_box(rec, est, spring_prior(0.02), true);
  EXPECT_EQ(with.data.param_names.back(), "ks");
  const auto eps = needed_eps(with.data, p);
  EXPECT_EQ(eps[0], 0.0);
  EXPECT_EQ(eps[1], 0.0);
  ASSERT_FALSE(with.box[0].is_empty());
  std::printf(
      "[figure] spring_100hz, the spring model: arm allowance %.3g N*m (0.2 s); box (width "
      "/ truth):",
      with.allowance.front()[0]);
  for (std::size_t j = 0; j < with.box.size(); ++j)
    std::printf(" [%.3g, %.3g] (%.2f)", with.box[j].lo(), with.box[j].hi(),
                with.box[j].width() / p[j]);
  std::printf("\n");
  for (std::size_t j = 0; j < with.box.size(); ++j) EXPECT_TRUE(with.box[j].contains(p[j])) << j;
  EXPECT_GT(with.box[7].lo(), 0.5 * p[7]);     // the spring is proved
  EXPECT_LT(with.box[7].width(), 0.5 * p[7]);  // ks
  EXPECT_LT(with.box[1].width(), 0.4 * p[1]);  // mu2
  // The SPEC's model lacks the spring: its automatic allowance takes it in (the rows' own
  // intervals at the truth are wide enough for 2 mN m/rad), and its box is wider.
  const std::vector<double> p7(p.begin(), p.begin() + 7);
  const SpringCase without = held_rows_box(rec, est, default_identification_prior(), false);
  const auto eps7 = needed_eps(without.data, p7);
  std::printf(
      "[figure]   the SPEC model: the truth needs %.3g N*m on the arm; automatic %.3g; mu2 "
      "[%.3g, %.3g]\n",
      eps7[0], without.allowance.front()[0], without.box[1].lo(), without.box[1].hi());
  EXPECT_GT(without.allowance.front()[0], 5.0 * with.allowance.front()[0]);
  EXPECT_GT(without.box[1].width(), 3.0 * with.box[1].width());
  // Least squares with the spring finds it (its IDM centres come from filters the held input
  // refutes, so its inertias are biased: mu2 23 % low here).
  IdmData every = pendulum_idm_data(true);
  append_pendulum_idm(rec, est, every, true);
  const LsmiResult lsmi = lsmi_pendulum(every);
  ASSERT_EQ(lsmi.p.size(), 8u);
  EXPECT_EQ(lsmi.parameters, 8);
  std::printf("[figure]   LSMI with the spring: ks %.3g, mu2 %.3g\n", lsmi.p[7], lsmi.p[1]);
  EXPECT_NEAR(lsmi.p[7], p[7], 0.15 * p[7]);

  // No spring in the plant: ks's box holds 0, and the rest is as narrow as without it.
  const auto [path0, rec0, p0] = load_fixture("white_noise_100hz");
  const DerivativeEstimate est0 = estimate_derivatives(rec0);
  const SpringCase s0 = held_rows_box(rec0, est0, spring_prior(0.02), true);
  const SpringCase n0 = held_rows_box(rec0, est0, default_identification_prior(), false);
  ASSERT_FALSE(s0.box[0].is_empty());
  EXPECT_EQ(s0.box[7].lo(), 0.0);
  EXPECT_LT(s0.box[7].hi(), 0.05 * p[7]);
  for (std::size_t j = 0; j < 7; ++j) EXPECT_TRUE(s0.box[j].contains(p0[j])) << j;
  EXPECT_LT(s0.box[1].width(), 1.05 * n0.box[1].width());
  // ks in [0, 0]: the SPEC model's rows, its hull (up to the certificates' last bits).
  const SpringCase zero = held_rows_box(rec0, est0, spring_prior(0.0), true);
  for (std::size_t j = 0; j < 7; ++j) {
    EXPECT_NEAR(zero.box[j].lo(), n0.box[j].lo(), 1e-9 * n0.box[j].hi()) << j;
    EXPECT_NEAR(zero.box[j].hi(), n0.box[j].hi(), 1e-9 * n0.box[j].hi()) << j;
  }
}

TEST(Identify, RealQubeRecordingsGiveABoxAndTheFreeArmFrequency) {
  const std::filesystem::path dir =
      std::filesystem::path(VNMPC_SHARED_DATA) / "qube-servo2" / "train";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << dir << " is absent";
  IdmData data, every;  // the guaranteed rows (the falls: the white-noise files' input refutes
                        // the filters' bounds at every sample), and every sample's for LSMI
  std::vector<double> periods;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const Recording rec = import_qube_servo2(entry.path().string());
    const DerivativeEstimate est = estimate_derivatives(rec);
    append_pendulum_idm(rec, est, data);
    append_pendulum_idm(rec, est, every, true);
    if (entry.path().filename().string().rfind("fall", 0) != 0) continue;
    // The free swing's period from upward zero crossings of y3 in the last 60 % of a fall.
    std::vector<double> ups;
    const std::size_t n = rec.t.size();
    for (std::size_t i = n * 4 / 10; i + 1 < n; ++i) {
      if (rec.y3[i] < 0 && rec.y3[i + 1] >= 0) ups.push_back(rec.t[i]);
    }
    if (ups.size() > 2)
      periods.push_back((ups.back() - ups.front()) / static_cast<double>(ups.size() - 1));
  }
  ASSERT_GE(periods.size(), 5u);
  double mean_period = 0.0;
  for (double p : periods) mean_period += p / static_cast<double>(periods.size());
  LsmiOptions lo;
  lo.scale = {1e-4, 4e-4, 1.3e-4, 1.3e-4, 0.015, 1e-3, 1e-5};  // the README's rough QUBE scale
  const LsmiResult l = lsmi_pendulum(every, lo);
  const double f_model =
      std::sqrt(l.p[4] / (l.p[3] - l.p[2] * l.p[2] / l.p[1])) / (2 * std::numbers::pi);
  std::printf(
      "[figure] QUBE train (%zu IDM rows, %zu guaranteed): LSMI free-arm frequency %.3f Hz, "
      "recorded %.3f Hz (%.1f %%)\n",
      every.rows.size(), data.rows.size(), f_model, 1 / mean_period,
      100 * (f_model * mean_period - 1));
  EXPECT_NEAR(f_model * mean_period, 1.0, 0.10);
  ParamBox prior;
  for (double s : lo.scale) prior.emplace_back(0.0, 100 * s);
  SiviaOptions o;
  o.eps = {0.015, 0.002};  // an allowance of the old white-noise rows' size, on the falls' rows
  o.max_boxes = 3000;
  SiviaSummary summary;
  const Paving paving = sivia(data, prior, o, summary);
  std::printf("[figure] QUBE SIVIA: %s, %d boxes, %zu inside + %zu boundary\n",
              to_string(summary.status).c_str(), summary.boxes_processed, paving.inside.size(),
              paving.boundary.size());
  EXPECT_FALSE(paving.hull().empty());
}

}  // namespace
}  // namespace vnmpc
