// Coverage (identify/coverage.h) on recordings of the ideal plant, whose model is the one the
// tubes run: a sound tube of the true parameters covers every sample it reaches, in one tube from
// rest and in horizon mode; the same count with a wrong parameter misses samples (so the count
// can fail); and the one tube of the true point with the recorded input's uncertainty spans the
// whole recording (folding the oldest symbol first instead of the least significant, it stopped
// at 1.76 s of 4).

#include "identify/coverage.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "filters/derivative_pipeline.h"
#include "filters/synthetic_plant.h"
#include "identify/idm_data.h"
#include "identify/integral_rows.h"
#include "identify/output_error.h"
#include "identify/polytope_hull.h"
#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "model/point_integrator.h"
#include "tests/support/box_sampling.h"

namespace vnmpc {
namespace {

SyntheticRecording ideal_recording(const std::string& scenario) {
  PlantOptions o;
  o.seed = 3;
  o.ideal = true;
  SyntheticRecording r = generate_recording(scenario, o);
  // The exact torque, declared +-0.002 N*m uncertain as the bundled recordings are: sound (the
  // intervals hold it) and it gives every sample period an input symbol of its own.
  r.recording.meta.input_uncertainty = 0.002;
  return r;
}

std::vector<Interval> point(const std::vector<double>& p) {
  std::vector<Interval> out;
  for (double v : p) out.emplace_back(v);
  return out;
}

// Drops the samples after t_end (s), to keep a test short.
void keep_first_seconds(Recording& rec, double t_end) {
  std::size_t keep = 0;
  while (keep < rec.t.size() && rec.t[keep] <= t_end) ++keep;
  rec.t.resize(keep);
  rec.y1.resize(keep);
  rec.y3.resize(keep);
  rec.input.resize(keep);
}

// Released at rest: the angles within a count of the true start, the speeds 0.
OeProblem from_rest(const SyntheticRecording& r) {
  const auto& y = r.truth.states.front();
  const double count = 2.0 * std::acos(-1.0) / r.recording.meta.encoder_cpr_y3;
  const std::vector<Interval> y0{Interval(y[0] - count, y[0] + count), Interval(0.0),
                                 Interval(y[2] - count, y[2] + count), Interval(0.0)};
  return pendulum_oe_problem_from_start({&r.recording}, y0, {0.0, 0.0});
}

using testing::sample_point;

// The point state y at sample i - 1 carried to sample i under the centre of that period's input.
std::vector<double> step_to_sample(const OeProblem& problem, const OeSeries& s, std::size_t i,
                                   const std::vector<double>& y, const std::vector<double>& p) {
  PiecewiseConstantInput in;
  in.dt = 1.0;
  in.values.emplace_back();
  for (const Interval& x : s.inputs[i - 1]) in.values.back().push_back(x.mid());
  return simulate_point(*problem.model, y, p, in, {s.t[i] - s.t[i - 1]}).front();
}

// A point trajectory of p from a random state of the series' first box (released at rest),
// carried sample by sample while t <= t_to: counts its states, and those whose y3 is outside
// `tube` at their sample.
void check_from_rest(const OeProblem& problem, const std::vector<double>& p, double t_to,
                     const std::vector<Interval>& tube, std::mt19937& rng, int& checked,
                     int& escaped) {
  const OeSeries& s = problem.series.front();
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto& y0 = s.states.front();
  std::vector<double> y{y0[0].lo() + u01(rng) * y0[0].width(), 0.0,
                        y0[2].lo() + u01(rng) * y0[2].width(), 0.0};
  for (std::size_t i = 1; i < s.t.size() && s.t[i] <= t_to; ++i) {
    y = step_to_sample(problem, s, i, y, p);
    ++checked;
    escaped += tube[i].contains(y[2]) ? 0 : 1;
  }
}

// Every restart's window of horizon `horizon`, as coverage() cuts them: `draws` point trajectories
// per window, parameters from `draw(k)` and the start at random in the restart's state box,
// carried sample by sample under the input's centre while `tube` has a box; counts the states
// and those whose y3 is outside `tube`.
void check_horizon_tubes(const OeProblem& problem, double horizon,
                         const std::vector<Interval>& tube, int draws,
                         const std::function<std::vector<double>(int)>& draw, std::mt19937& rng,
                         int& checked, int& escaped) {
  const OeSeries& s = problem.series.front();
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (std::size_t first = 0; first + 1 < s.t.size();) {
    std::size_t last = first + 1;
    while (last + 1 < s.t.size() && s.t[last + 1] - s.t[first] <= horizon + 1e-12) ++last;
    for (int k = 0; k < draws; ++k) {
      const std::vector<double> p = draw(k);
      std::vector<double> y;
      for (const Interval& x : s.states[first]) y.push_back(x.lo() + u01(rng) * x.width());
      for (std::size_t i = first + 1; i <= last && !tube[i].is_empty(); ++i) {
        y = step_to_sample(problem, s, i, y, p);
        ++checked;
        escaped += tube[i].contains(y[2]) ? 0 : 1;
      }
    }
    first = last;
  }
}

TEST(Coverage, TheTrueModelsTubeCoversEverySampleOfTheWholeRecording) {
  for (const std::string scenario : {"a"}) {
    const SyntheticRecording r = ideal_recording(scenario);
    const OeProblem problem = from_rest(r);
    CoverageOptions o;
    o.max_pieces = 1;
    const std::vector<CoverageResult> res = coverage(problem, point(r.truth.params), o);
    ASSERT_EQ(res.size(), 1u);
    const CoverageResult& c = res.front();
    std::printf(
        "[coverage] scenario %s, true point, one tube: %ld of %ld samples covered, tube to "
        "%.3f of %.3f s, %.2f s\n",
        scenario.c_str(), c.n_q, c.n_t, c.t_reached, c.t_end, c.seconds);
    EXPECT_EQ(c.n_q, c.n_t) << scenario;
    EXPECT_EQ(c.n_t, c.samples) << scenario;  // measured: the whole 4 s
    EXPECT_DOUBLE_EQ(c.t_reached, c.t_end) << scenario;

    // A wrong model: mug 3 % high (the swing's frequency 1.5 % off). Its tube is as narrow, so
    // the same count must miss samples.
    std::vector<double> wrong = r.truth.params;
    wrong[4] *= 1.03;
    const CoverageResult w = coverage(problem, point(wrong), o).front();
    std::printf("[coverage] scenario %s, mug 3 %% high: %ld of %ld covered\n", scenario.c_str(),
                w.n_q, w.n_t);
    EXPECT_LT(w.n_q, w.n_t) << scenario;
  }
}

TEST(Coverage, HorizonTubesFromTheFiltersBoundsCoverTheirSamples) {
  SyntheticRecording r = ideal_recording("c");
  // Its first 2.5 s (1 s left once the filters' edges are dropped), to keep the test short.
  keep_first_seconds(r.recording, 2.5);
  const DerivativeEstimate est = estimate_derivatives(r.recording);
  const OeProblem problem = pendulum_oe_problem({&r.recording}, {&est}, {0.0, 0.0});
  CoverageOptions o;
  o.horizon = 0.16;
  // A box of 2 % of the paper's widths around the truth.
  std::vector<Interval> box;
  const auto paper = paper_parameters().values;
  for (std::size_t j = 0; j < paper.size(); ++j)
    box.emplace_back(r.truth.params[j] - 0.02 * paper[j].rad(),
                     r.truth.params[j] + 0.02 * paper[j].rad());
  const CoverageResult c = coverage(problem, box, o).front();
  std::printf(
      "[coverage] scenario c, horizon 0.16 s, 2 %% box: %ld of %ld covered, %ld of %ld samples "
      "reached, %d of %d restarts cut short\n",
      c.n_q, c.n_t, c.n_t, c.samples, c.failed_restarts, c.restarts);
  EXPECT_EQ(c.n_q, c.n_t);
  EXPECT_GE(c.n_t, c.samples * 99 / 100);

  // Restarting every 0.08 s: the tubes overlap, each sample is counted once per tube that should
  // reach it (twice, but near the end), and every one of those pairs is covered.
  o.restart_every = 0.08;
  const CoverageResult half = coverage(problem, box, o).front();
  std::printf("[coverage] the same, restarted every 0.08 s: %ld of %ld covered, %d restarts\n",
              half.n_q, half.n_t, half.restarts);
  EXPECT_EQ(half.n_q, half.n_t);
  EXPECT_GE(half.n_t, half.samples * 99 / 100);
  EXPECT_LE(half.samples, 2 * c.samples);  // measured: 1004 (the last windows end early)
  EXPECT_GE(half.samples, 18 * c.samples / 10);
  EXPECT_GE(half.restarts, 2 * c.restarts - 1);
}

// A voltage held per sample as white noise (a scipy simulation, tests/identify/
// make_white_noise.py): the filters' speed bounds do not hold, so the restarts start from the
// guaranteed observer's boxes, run from rest. The true point covers every sample of the 15 s;
// with mug 3 % high the observer is refuted within 0.2 s and the few restarts before miss.
TEST(Coverage, HorizonTubesFromTheObserverCoverAWhiteNoiseRecording) {
  const std::string path = std::string(VNMPC_FIXTURES) + "/white_noise_100hz";
  const Recording rec = load_recording(path + ".csv", "spec");
  FurutaPendulum model;
  const std::vector<Interval> truth = load_parameter_set(path + ".truth.json", model).values;
  const std::vector<Interval> at_rest(4, Interval(0.0));
  const OeProblem problem = pendulum_oe_problem_from_start({&rec}, at_rest, {0.0, 0.0});
  CoverageOptions o;
  o.horizon = 0.16;
  o.observer = true;
  const CoverageResult c = coverage(problem, truth, o).front();
  std::printf(
      "[coverage] white noise at 100 Hz, the truth from the observer: %ld of %ld covered, "
      "%ld of %ld samples reached, observed to %.3f s of %.3f\n",
      c.n_q, c.n_t, c.n_t, c.samples, c.observed_to, c.t_end);
  EXPECT_TRUE(c.observer_stop.empty()) << c.observer_stop;
  EXPECT_EQ(c.n_q, c.n_t);
  EXPECT_EQ(c.n_t, c.samples);
  EXPECT_EQ(c.n_t, static_cast<long>(rec.t.size()) - 1);

  std::vector<Interval> wrong = truth;
  wrong[4] = wrong[4] * Interval(1.03);
  const CoverageResult w = coverage(problem, wrong, o).front();
  std::printf("[coverage] the same with mug 3 %% high: %ld of %ld covered, observer: %s\n", w.n_q,
              w.n_t, w.observer_stop.c_str());
  EXPECT_FALSE(w.observer_stop.empty());
  EXPECT_LT(w.observed_to, 0.5);
  EXPECT_LT(w.n_q, w.n_t);
}

// The arm's spring (tests/identify/fixtures/spring_100hz: scipy, ks = 2 mN m/rad): the spring
// model's true point from the observer covers every sample of the 15 s; the SPEC model's (the
// same parameters, no spring) is refuted by the readings.
TEST(Coverage, TheSpringModelsTubesHoldARecordingOfASpringPlant) {
  const std::string path = std::string(VNMPC_FIXTURES) + "/spring_100hz";
  const Recording rec = load_recording(path + ".csv", "spec");
  const ParameterSet truth = load_pendulum_parameter_set(path + ".truth.json");
  ASSERT_EQ(truth.model, "furuta-pendulum+spring");
  const std::vector<Interval> at_rest(4, Interval(0.0));
  CoverageOptions o;
  o.horizon = 0.16;
  o.observer = true;
  const OeProblem problem =
      pendulum_oe_problem_from_start({&rec}, at_rest, {0.0, 0.0}, false, /*arm_spring=*/true);
  ASSERT_EQ(problem.model->n_params(), 8);
  const CoverageResult c = coverage(problem, truth.values, o).front();
  std::printf(
      "[coverage] spring_100hz, the spring model's truth from the observer: %ld of %ld "
      "covered, %ld of %ld samples reached\n",
      c.n_q, c.n_t, c.n_t, c.samples);
  EXPECT_TRUE(c.observer_stop.empty()) << c.observer_stop;
  EXPECT_EQ(c.n_q, c.n_t);
  EXPECT_EQ(c.n_t, static_cast<long>(rec.t.size()) - 1);

  const OeProblem spec = pendulum_oe_problem_from_start({&rec}, at_rest, {0.0, 0.0});
  const std::vector<Interval> no_spring(truth.values.begin(), truth.values.begin() + 7);
  const CoverageResult w = coverage(spec, no_spring, o).front();
  std::printf("[coverage] the SPEC model (no spring): %ld of %ld covered, observer: %s\n", w.n_q,
              w.n_t, w.observer_stop.c_str());
  EXPECT_FALSE(w.observer_stop.empty());
  EXPECT_LT(w.n_t, c.n_t);
}

// A model error that is not held: the scipy recording's arm is pushed by +-10 mN m switching sign
// at 3 random times inside every 10 ms sample period (its first 3 s). With that allowance declared
// varying, the true point's observer is never refuted and its tubes cover every sample they
// reach; with a quarter of it the readings refute the observer (the check has teeth).
TEST(Coverage, AVaryingModelErrorWithinItsAllowanceIsNeverRefuted) {
  const std::string path = std::string(VNMPC_FIXTURES) + "/disturbed_100hz";
  Recording rec = load_recording(path + ".csv", "spec");
  keep_first_seconds(rec, 3.0);  // of 6 s, to keep the test short
  FurutaPendulum model;
  const std::vector<Interval> truth = load_parameter_set(path + ".truth.json", model).values;
  const std::vector<Interval> at_rest = {Interval(-1e-3, 1e-3), Interval(-0.01, 0.01),
                                         Interval(-1e-3, 1e-3), Interval(-0.01, 0.01)};
  CoverageOptions o;
  o.horizon = 0.16;
  o.observer = true;
  const OeProblem problem = pendulum_oe_problem_from_start({&rec}, at_rest, {0.01, 0.0}, true);
  ASSERT_EQ(problem.series.front().variation.size(), 2u);
  const CoverageResult c = coverage(problem, truth, o).front();
  std::printf(
      "[coverage] varying +-10 mN m at 100 Hz, the truth from the observer: %ld of %ld "
      "samples reached, %ld covered, observed to %.2f s (%.1f s)\n",
      c.n_t, c.samples, c.n_q, c.observed_to, c.seconds);
  EXPECT_TRUE(c.observer_stop.empty()) << c.observer_stop;
  EXPECT_EQ(c.n_q, c.n_t);
  EXPECT_GT(c.n_t, c.samples / 2);  // measured: 203 of 300

  const OeProblem less = pendulum_oe_problem_from_start({&rec}, at_rest, {0.0025, 0.0}, true);
  const CoverageResult w = coverage(less, truth, o).front();
  std::printf("[coverage] the same with +-2.5 mN m declared: observer %s\n",
              w.observer_stop.c_str());
  EXPECT_FALSE(w.observer_stop.empty());
}

// Horizon mode over a box too wide for one tube per restart: cutting each restart into pieces
// reaches more samples, and the joint tube holds every trajectory sampled from the box and the
// restart's state box.
TEST(Coverage, HorizonPiecesReachFurtherAndHoldEverySampledTrajectory) {
  SyntheticRecording r = ideal_recording("c");
  keep_first_seconds(r.recording, 2.5);
  const DerivativeEstimate est = estimate_derivatives(r.recording);
  const OeProblem problem = pendulum_oe_problem({&r.recording}, {&est}, {0.0, 0.0});
  // A box of the paper's widths around the truth.
  std::vector<Interval> box;
  const auto paper = paper_parameters().values;
  for (std::size_t j = 0; j < paper.size(); ++j)
    box.emplace_back(r.truth.params[j] - paper[j].rad(), r.truth.params[j] + paper[j].rad());
  CoverageOptions o;
  o.horizon = 0.16;
  o.horizon_pieces = 1;
  const CoverageResult one = coverage(problem, box, o).front();
  o.horizon_pieces = 4;
  std::vector<int> done;  // restarts finished, as reported (from the workers, one at a time)
  o.progress = [&](const CoverageProgress& p) {
    EXPECT_EQ(p.restarts, one.restarts);
    done.push_back(p.restarts_done);
  };
  const CoverageResult four = coverage(problem, box, o).front();
  ASSERT_EQ(static_cast<int>(done.size()), four.restarts);
  for (std::size_t k = 0; k < done.size(); ++k) EXPECT_EQ(done[k], static_cast<int>(k) + 1);
  std::printf(
      "[coverage] scenario c, horizon 0.16 s, box of the paper's widths: %ld of %ld samples "
      "reached (%d of %d restarts cut short, %.1f s), with 4 pieces %ld (%d cut short, %.1f s)\n",
      one.n_t, one.samples, one.failed_restarts, one.restarts, one.seconds, four.n_t,
      four.failed_restarts, four.seconds);
  EXPECT_EQ(four.n_q, four.n_t);
  EXPECT_GT(four.n_t, one.n_t + 40);  // measured: 522 against 440 of 522
  EXPECT_EQ(four.restarts, one.restarts);

  // Every restart's window, as coverage() cuts them; trajectories from random points of the
  // parameter box (its corners first) and of the restart's state box, under the input's centre.
  std::mt19937 rng(11);
  int checked = 0, escaped = 0;
  check_horizon_tubes(
      problem, o.horizon, four.tube, 160, [&](int k) { return sample_point(box, k, rng); }, rng,
      checked, escaped);
  std::printf("[coverage] %d sampled states checked against the horizon tubes, %d outside\n",
              checked, escaped);
  EXPECT_GT(checked, 15000);
  EXPECT_EQ(escaped, 0);
}

// Paper mode over the paper's whole box, released at rest in the first 0.6 s of scenario (a): the
// joint tube of the pieces holds every trajectory sampled from the box (corners and random
// points), and cutting each piece where its width is carries the union further than cutting the
// relatively widest parameter with the same number of pieces.
TEST(Coverage, PiecesOfTheWholeBoxHoldEverySampledTrajectoryAndCutWhereTheWidthIs) {
  SyntheticRecording r = ideal_recording("a");
  keep_first_seconds(r.recording, 0.6);
  const OeProblem problem = from_rest(r);
  const std::vector<Interval> box = paper_parameters().values;
  CoverageOptions o;
  o.max_pieces = 8;
  // Fewer symbols than coverage's default, to keep the test short (the reach is much the same).
  o.integrator.max_input_symbols = 16;
  o.integrator.remainder_symbol_steps = 8;
  std::vector<CoverageProgress> rounds;
  o.progress = [&](const CoverageProgress& p) { rounds.push_back(p); };
  const CoverageResult share = coverage(problem, box, o).front();
  // The progress reports: a round at a time, never losing ground, the last one the result's.
  ASSERT_FALSE(rounds.empty());
  for (std::size_t k = 1; k < rounds.size(); ++k) {
    EXPECT_GE(rounds[k].pieces, rounds[k - 1].pieces);
    EXPECT_GE(rounds[k].t_reached, rounds[k - 1].t_reached);
    EXPECT_GE(rounds[k].seconds, rounds[k - 1].seconds);
  }
  EXPECT_EQ(rounds.back().pieces, share.pieces);
  EXPECT_EQ(rounds.back().t_reached, share.t_reached);
  EXPECT_EQ(rounds.back().t_end, share.t_end);
  o.progress = nullptr;
  o.cut_by_share = false;
  const CoverageResult widest = coverage(problem, box, o).front();
  std::printf(
      "[coverage] paper's box from rest, 8 pieces: cut by share to %.3f s (%.1f s), by relative "
      "width to %.3f s (%.1f s)\n",
      share.t_reached, share.seconds, widest.t_reached, widest.seconds);
  EXPECT_EQ(share.pieces, 8);
  EXPECT_GT(share.t_reached, widest.t_reached + 0.01);  // measured: 0.238 against 0.216 s

  std::mt19937 rng(5);
  int checked = 0, escaped = 0;
  for (int k = 0; k < 160; ++k)
    check_from_rest(problem, sample_point(box, k, rng), share.t_reached, share.tube, rng, checked,
                    escaped);
  std::printf("[coverage] %d sampled states checked against the joint tube, %d outside\n", checked,
              escaped);
  EXPECT_GT(checked, 10000);
  EXPECT_EQ(escaped, 0);
}

// A paving stopped at 3 pieces and resumed from its checkpoint to 6 ends exactly as one run to 6
// (the same pieces, bit for bit, and the same counts); a checkpoint of another box or window is
// refused.
TEST(Coverage, APavingResumedFromItsCheckpointEndsAsOneRunThatDidNotStop) {
  SyntheticRecording r = ideal_recording("a");
  keep_first_seconds(r.recording, 0.4);
  const OeProblem problem = from_rest(r);
  const std::vector<Interval> box = paper_parameters().values;
  CoverageOptions o;
  o.integrator.max_input_symbols = 16;
  o.integrator.remainder_symbol_steps = 8;
  o.max_pieces = 6;
  const CoverageResult straight = coverage(problem, box, o).front();
  ASSERT_EQ(straight.pieces, 6);

  PavingState saved;
  int rounds = 0, ends = 0;
  o.max_pieces = 3;
  o.checkpoint = [&](const PavingState& st, bool done) {
    saved = st;
    ++(done ? ends : rounds);
  };
  const CoverageResult first = coverage(problem, box, o).front();
  EXPECT_EQ(ends, 1);
  EXPECT_GE(rounds, 2);
  ASSERT_EQ(saved.pieces.size(), 3u);
  EXPECT_EQ(first.pieces, 3);

  o.checkpoint = nullptr;
  o.max_pieces = 6;
  o.resume = &saved;
  const CoverageResult resumed = coverage(problem, box, o).front();
  std::printf("[coverage] paving to 6 pieces in one run: %.3f s; 3 pieces then resumed: %.3f s\n",
              straight.t_reached, resumed.t_reached);
  EXPECT_EQ(resumed.pieces, straight.pieces);
  EXPECT_EQ(resumed.t_reached, straight.t_reached);
  EXPECT_EQ(resumed.n_t, straight.n_t);
  EXPECT_EQ(resumed.n_q, straight.n_q);
  ASSERT_EQ(resumed.piece_params.size(), straight.piece_params.size());
  for (std::size_t k = 0; k < straight.piece_params.size(); ++k) {
    for (std::size_t j = 0; j < box.size(); ++j)
      EXPECT_TRUE(resumed.piece_params[k][j] == straight.piece_params[k][j]);
  }
  ASSERT_EQ(resumed.tube.size(), straight.tube.size());
  int differ = 0;
  for (std::size_t i = 0; i < straight.tube.size(); ++i)
    differ += resumed.tube[i] == straight.tube[i] ? 0 : 1;
  EXPECT_EQ(differ, 0);

  // Another box (one parameter wider): its pieces would not cover it.
  std::vector<Interval> wider = box;
  wider[0] = Interval(wider[0].lo() * 0.99, wider[0].hi());
  EXPECT_THROW(coverage(problem, wider, o), std::invalid_argument);
  // Another window (a shorter recording).
  SyntheticRecording shorter = ideal_recording("a");
  keep_first_seconds(shorter.recording, 0.3);
  EXPECT_THROW(coverage(from_rest(shorter), box, o), std::invalid_argument);
  // Horizon mode has no paving to resume.
  CoverageOptions horizon = o;
  horizon.horizon = 0.16;
  horizon.observer = true;  // (from rest: the restarts' boxes from the observer)
  EXPECT_THROW(coverage(problem, box, horizon), std::invalid_argument);
  // A piece outside the box.
  PavingState bad = saved;
  bad.pieces[1].box[2] = Interval(bad.whole[2].hi(), bad.whole[2].hi() * 2.0);
  o.resume = &bad;
  EXPECT_THROW(coverage(problem, box, o), std::invalid_argument);
}

// Whether p satisfies every row: inf([a].p + b) <= 0 <= sup([a].p + b), in floating point (for
// sampling; the rows' own intervals are outward).
bool satisfies(const std::vector<LinearConstraint>& rows, const std::vector<double>& p) {
  for (const auto& r : rows) {
    double lo = r.b.lo(), hi = r.b.hi();
    for (std::size_t j = 0; j < p.size(); ++j) {
      lo += std::min(r.a[j].lo() * p[j], r.a[j].hi() * p[j]);
      hi += std::max(r.a[j].lo() * p[j], r.a[j].hi() * p[j]);
    }
    if (lo > 0.0 || hi < 0.0) return false;
  }
  return true;
}

// The identified set of an ideal-plant identification recording (IDM and integrated rows, their
// exact polytope hull as the box), then scenario (a) of the same plant released at rest: the
// rows that can cut the box describe the same set as all of them; pieces of the set (each cut's
// halves contracted by the rows) carry the one tube further than pieces of the box; they hold
// every parameter sampled from the set, and its trajectories lie in the tube.
TEST(Coverage, PiecesOfTheIdentifiedSetReachFurtherThanPiecesOfItsBoxAndHoldItsTrajectories) {
  PlantOptions po;
  po.seed = 3;
  po.ideal = true;
  const SyntheticRecording id = generate_recording("identification", po);
  const DerivativeEstimate est = estimate_derivatives(id.recording);
  IdmData data;
  append_pendulum_idm(id.recording, est, data);
  const ParamBox prior = default_identification_prior();
  const IntegralRowOptions io;
  append_pendulum_integral_rows(id.recording, est, io, data,
                                integral_rows_allowance({&id.recording}, {&est}, io, prior));
  const ParamBox box = PolytopeHull(data, {0.0, 0.0}).hull(prior);
  ASSERT_FALSE(box[0].is_empty());
  const std::vector<LinearConstraint> kept = cutting_constraints(data, {0.0, 0.0}, box);
  std::vector<LinearConstraint> all;
  for (const IdmRow& row : data.rows) all.push_back({row.a, row.b});
  std::printf("[coverage] %zu of %zu rows can cut the identified box\n", kept.size(), all.size());
  EXPECT_LT(kept.size(), all.size() / 4);
  EXPECT_TRUE(satisfies(kept, id.truth.params));
  std::mt19937 rng(7);
  int in_set = 0;
  for (int k = 0; k < 2000; ++k) {
    const std::vector<double> p = sample_point(box, 128 + k, rng);
    const bool by_kept = satisfies(kept, p);
    ASSERT_EQ(by_kept, satisfies(all, p)) << k;
    in_set += by_kept ? 1 : 0;
  }
  std::printf("[coverage] %d of 2000 random points of the box are in the set\n", in_set);
  EXPECT_GT(in_set, 0);
  EXPECT_LT(in_set, 200);  // the set is a small part of its box

  SyntheticRecording r = ideal_recording("a");
  ASSERT_EQ(r.truth.params, id.truth.params);  // the same plant (seed 3)
  keep_first_seconds(r.recording, 1.2);
  const OeProblem problem = from_rest(r);
  const IdmData rows = constraint_data(kept, data.param_names);
  const PolytopeHull set(rows, {0.0, 0.0});
  CoverageOptions o;
  o.max_pieces = 4;
  o.integrator.max_input_symbols = 16;
  o.integrator.remainder_symbol_steps = 8;
  const CoverageResult of_box = coverage(problem, box, o).front();
  o.parameter_set = &set;
  const CoverageResult of_set = coverage(problem, box, o).front();
  std::printf(
      "[coverage] identified box from rest in (a), 4 pieces: of the box to %.3f s (%.1f s), of "
      "the set to %.3f s (%.1f s)\n",
      of_box.t_reached, of_box.seconds, of_set.t_reached, of_set.seconds);
  EXPECT_GT(of_set.t_reached, of_box.t_reached + 0.05);
  EXPECT_EQ(of_set.n_q, of_set.n_t);

  // The pieces hold the set: 400 parameters drawn from it, each in some piece's box.
  ASSERT_EQ(of_set.piece_params.size(), static_cast<std::size_t>(of_set.pieces));
  int drawn = 0, uncovered = 0;
  for (int k = 0; drawn < 400 && k < 2000000; ++k) {
    const std::vector<double> p = sample_point(box, 128 + k, rng);
    if (!satisfies(kept, p)) continue;
    ++drawn;
    bool in_some = false;
    for (const auto& piece : of_set.piece_params) {
      bool in = true;
      for (std::size_t j = 0; j < p.size(); ++j) in = in && piece[j].contains(p[j]);
      in_some = in_some || in;
    }
    uncovered += in_some ? 0 : 1;
  }
  std::printf("[coverage] %d parameters drawn from the set, %d in no piece\n", drawn, uncovered);
  EXPECT_EQ(drawn, 400);
  EXPECT_EQ(uncovered, 0);

  // And their trajectories lie in the tube.
  int checked = 0, escaped = 0, sampled = 0;
  for (int k = 0; sampled < 40 && k < 200000; ++k) {
    const std::vector<double> p = sample_point(box, 128 + k, rng);
    if (!satisfies(kept, p)) continue;
    ++sampled;
    check_from_rest(problem, p, of_set.t_reached, of_set.tube, rng, checked, escaped);
  }
  std::printf("[coverage] %d states of %d parameters of the set checked, %d outside\n", checked,
              sampled, escaped);
  EXPECT_EQ(sampled, 40);
  EXPECT_GT(checked, 40 * 300);
  EXPECT_EQ(escaped, 0);
}

// A set whose box holds singular mass matrices while none of its parameters do: the truth scaled
// by lambda in [0.6, 1.4], every parameter's ratio to the truth within 0.005 of the same lambda
// (the shape of the QUBE's identified set, long along the scale). Over the box the elimination's
// denominator mu2 + mu1 sin^2 - mu3^2 cos^2 / mu4 holds 0, so no restart's tube can take a step,
// and at the first sample no share says where the width is (the shares of the initial state's
// symbols would be cut, for nothing, and only the restarts where cos y3 is near 0 start). The cut
// then goes where the halves' denominators stop holding 0, and the set's rows contract each half to
// a part of the set that is regular throughout.
TEST(Coverage, APieceWhoseTubeCannotStartIsCutWhereItsModelIsSingular) {
  SyntheticRecording r = ideal_recording("a");
  keep_first_seconds(r.recording, 2.5);
  const DerivativeEstimate est = estimate_derivatives(r.recording);
  const OeProblem problem = pendulum_oe_problem({&r.recording}, {&est}, {0.0, 0.0});
  const std::vector<double>& t = r.truth.params;
  const std::size_t np = t.size(), mu4 = 3;
  const double spread = 0.005;
  std::vector<LinearConstraint> rows;
  for (std::size_t j = 0; j < np; ++j) {
    if (j == mu4) continue;
    LinearConstraint c;
    c.a.assign(np, Interval(0.0));
    c.a[j] = Interval(1.0 / t[j]);
    c.a[mu4] = Interval(-1.0 / t[mu4]);
    c.b = Interval(-spread, spread);
    rows.push_back(c);
  }
  std::vector<Interval> box;
  for (double v : t) box.emplace_back(0.6 * (1.0 - spread) * v, 1.4 * (1.0 + spread) * v);
  // The premise: the box's corner (mu2, mu4 low, mu3 high) has a singular mass matrix at y3 = 0.
  ASSERT_LT(box[1].lo() * box[3].lo(), box[2].hi() * box[2].hi());
  const IdmData data = constraint_data(rows, pendulum_idm_data(false).param_names);
  const PolytopeHull set(data, {0.0, 0.0});
  CoverageOptions o;
  o.horizon = 0.16;
  o.horizon_pieces = 4;
  o.parameter_set = &set;
  const CoverageResult cut = coverage(problem, box, o).front();
  std::printf(
      "[coverage] a set regular throughout in a singular box, horizon 0.16 s, 4 pieces: %ld of "
      "%ld samples reached, %ld covered (%d of %d restarts cut short, %.1f s)\n",
      cut.n_t, cut.samples, cut.n_q, cut.failed_restarts, cut.restarts, cut.seconds);
  EXPECT_EQ(cut.n_q, cut.n_t);
  // Measured: 522 of 522; cutting by the shares at the first sample (the initial state's
  // components), 282: the restarts where the pendulum is near the horizontal, cos y3 ~ 0.
  EXPECT_GT(cut.n_t, cut.samples * 9 / 10);

  // Parameters of the set (lambda at random, each within the spread) from random states of each
  // restart's box, under the input's centre: every state in the tube.
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int checked = 0, escaped = 0, outside_set = 0;
  check_horizon_tubes(
      problem, o.horizon, cut.tube, 40,
      [&](int k) {
        const double lambda = k == 0 ? 0.6 : k == 1 ? 1.4 : 0.6 + 0.8 * u01(rng);
        std::vector<double> p;
        for (std::size_t j = 0; j < np; ++j)
          p.push_back(t[j] * (lambda + (j == mu4 ? 0.0 : 0.9 * spread * (2.0 * u01(rng) - 1.0))));
        outside_set += satisfies(rows, p) ? 0 : 1;
        return p;
      },
      rng, checked, escaped);
  EXPECT_EQ(outside_set, 0);
  std::printf("[coverage] %d sampled states checked against the horizon tubes, %d outside\n",
              checked, escaped);
  EXPECT_GT(checked, 10000);
  EXPECT_EQ(escaped, 0);
}

// Past where the paper's box's one tube stops, the energy's level set carries it over the driven
// scenario (c) (0.05 N*m from -90 deg): the samples it bounds are counted apart, every sampled
// trajectory of the box lies in the joint enclosure up to where the level set stops bounding
// y3, and N_t and N_q stay the tube's.
TEST(Coverage, PastTheTubeTheEnergysLevelSetHoldsEverySampledTrajectory) {
  const SyntheticRecording r = ideal_recording("c");
  const OeProblem problem = from_rest(r);
  const std::vector<Interval> box = paper_parameters().values;
  CoverageOptions o;
  o.max_pieces = 1;
  const CoverageResult c = coverage(problem, box, o).front();
  o.storage_bound = false;
  const CoverageResult tube_only = coverage(problem, box, o).front();
  std::printf(
      "[coverage] paper's box, (c) from rest, one piece: tube to %.3f s (%ld samples), the "
      "energy's level set %ld more to %.3f s (%ld covered, y3 width <= %.2f rad)\n",
      c.t_reached, tube_only.n_t, c.bounded_t, c.bounded_to, c.bounded_q, c.bounded_width);
  EXPECT_DOUBLE_EQ(c.t_reached, tube_only.t_reached);
  EXPECT_EQ(tube_only.bounded_t, 0);
  EXPECT_EQ(c.n_t, tube_only.n_t);  // N_t and N_q stay the tube's
  EXPECT_EQ(c.n_q, tube_only.n_q);
  EXPECT_EQ(c.bounded_q, c.bounded_t);  // sound, and it holds the truth
  // Measured: to 4 s, y3 within 3.72 rad, with the frames turning with the arm; the energy
  // alone reached 3.97 s and 6.26 rad.
  EXPECT_GT(c.bounded_to, 3.99);
  EXPECT_LT(c.bounded_width, 4.5);
  EXPECT_LT(c.t_reached, 0.5);

  std::mt19937 rng(9);
  int checked = 0, escaped = 0;
#ifdef VNMPC_SANITIZE
  const int points = 6;
#else
  const int points = 24;
#endif
  for (int k = 0; k < points; ++k)
    check_from_rest(problem, sample_point(box, k * 37 % 128, rng), c.bounded_to, c.tube, rng,
                    checked, escaped);
  std::printf("[coverage] %d sampled states checked against the tube and level set, %d outside\n",
              checked, escaped);
  EXPECT_GT(checked, 5 * 1500);
  EXPECT_EQ(escaped, 0);
}

}  // namespace
}  // namespace vnmpc
