// The derivative pipeline on synthetic recordings with known truth: quantised encoder angles of
// a simulated pendulum (floor convention, so the truth is within one count of the reading).

#include "filters/derivative_pipeline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

#include "filters/csv_table.h"
#include "filters/synthetic_plant.h"
#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "model/point_integrator.h"

namespace vnmpc {
namespace {

struct Truth {
  Recording rec;
  std::vector<std::vector<double>> y;  // true states per sample
  std::vector<double> ddy1, ddy3;
};

Truth synthetic(double fs, double seconds, double cpr) {
  FurutaPendulum model;
  std::vector<double> p;
  for (const auto& v : paper_parameters().midpoint().values) p.push_back(v.mid());
  const int n = static_cast<int>(seconds * fs) + 1;
  // Smooth torque: a sum of sines, held every 1 ms (fine enough to be smooth at the recording
  // rate; a torque held per recording sample makes ddq jump at every sample, which no filter
  // can follow: that is model error for the identification, not filter error).
  const auto torque = [](double t) {
    return 0.25 * std::sin(2 * std::numbers::pi * 0.7 * t) +
           0.15 * std::sin(2 * std::numbers::pi * 1.9 * t + 1.0);
  };
  PiecewiseConstantInput u;
  u.dt = 1e-3;
  for (int j = 0; j * u.dt <= seconds + 1e-9; ++j) u.values.push_back({torque(j * u.dt)});
  std::vector<double> times;
  for (int i = 0; i < n; ++i) times.push_back(i / fs);
  Truth tr;
  tr.y = simulate_point(model, {0.0, 0.0, 0.3, 0.0}, p, u, times);
  const double step = 2 * std::numbers::pi / cpr;
  tr.rec.source = "synthetic";
  tr.rec.meta.encoder_cpr_y1 = tr.rec.meta.encoder_cpr_y3 = cpr;
  for (int i = 0; i < n; ++i) {
    tr.rec.t.push_back(times[i]);
    tr.rec.y1.push_back(std::floor(tr.y[i][0] / step) * step);
    tr.rec.y3.push_back(std::floor(tr.y[i][2] / step) * step);
    const std::vector<double> ui = u.at(times[i]);
    tr.rec.input.push_back(ui[0]);
    tr.rec.lines.push_back(i + 2);
    double dy[4];
    model.rhs(tr.y[i].data(), ui.data(), p.data(), dy);
    tr.ddy1.push_back(dy[1]);
    tr.ddy3.push_back(dy[3]);
  }
  return tr;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(DerivativePipeline, TruthLiesInTheBoundsOnSyntheticRecordings) {
  for (double fs : {100.0, 500.0}) {
    const Truth tr = synthetic(fs, 20.0, 8192);
    const DerivativeEstimate e = estimate_derivatives(tr.rec);
    long total = 0, inside = 0;
    long per[6] = {0, 0, 0, 0, 0, 0};
    std::vector<double> wq, wdq, wddq;
    for (std::size_t k = 0; k < e.t.size(); ++k) {
      const int i = e.index[k];
      const double truth[6] = {tr.y[i][0], tr.y[i][1], tr.ddy1[i],
                               tr.y[i][2], tr.y[i][3], tr.ddy3[i]};
      const Interval* est[6] = {&e.y1.q[k], &e.y1.dq[k], &e.y1.ddq[k],
                                &e.y3.q[k], &e.y3.dq[k], &e.y3.ddq[k]};
      for (int c = 0; c < 6; ++c) {
        ++total;
        inside += est[c]->contains(truth[c]);
        per[c] += est[c]->contains(truth[c]);
      }
      wq.push_back(e.y3.q[k].width());
      wdq.push_back(e.y3.dq[k].width());
      wddq.push_back(e.y3.ddq[k].width());
    }
    const double coverage = 100.0 * inside / total;
    std::printf(
        "[figure] pipeline fs=%g Hz: %zu samples kept, %d dropped at the ends; truth inside %.3f "
        "%% of %ld bounds; "
        "median widths y3: q %.2e rad, dq %.2e rad/s, ddq %.2e rad/s^2; gains %.3f, %.1f /s, %.0f "
        "/s^2\n",
        fs, e.t.size(), e.dropped, coverage, total, median(wq), median(wdq), median(wddq), e.gain_q,
        e.gain_dq, e.gain_ddq);
    std::printf("[figure]   per bound (y1 q dq ddq, y3 q dq ddq): %ld %ld %ld %ld %ld %ld of %zu\n",
                per[0], per[1], per[2], per[3], per[4], per[5], e.t.size());
    EXPECT_GE(coverage, 99.9) << fs;
  }
}

TEST(DerivativePipeline, GainsAgainstAnalyticDerivativesFrom500HzTo2kHz) {
  // A two-sine motion (1.3 and 3.1 Hz) sampled without quantisation: the least-squares gain of
  // the estimates against the analytic derivatives must be 1 within 0.1 %.
  for (double fs : {500.0, 1000.0, 2000.0}) {
    Recording rec;
    rec.source = "sines";
    const int n = static_cast<int>(8 * fs);
    const double w1 = 2 * M_PI * 1.3, w2 = 2 * M_PI * 3.1;
    for (int i = 0; i < n; ++i) {
      const double t = i / fs;
      rec.t.push_back(t);
      rec.y1.push_back(0.3 * std::sin(w1 * t) + 0.2 * std::sin(w2 * t + 1));
      rec.y3.push_back(rec.y1.back());
      rec.input.push_back(0.0);
    }
    rec.meta.encoder_cpr_y1 = rec.meta.encoder_cpr_y3 = 1e12;
    const DerivativeEstimate e = estimate_derivatives(rec);
    double n1 = 0, d1 = 0, n2 = 0, d2 = 0;
    for (std::size_t k = 0; k < e.t.size(); ++k) {
      const double t = e.t[k];
      const double dq = 0.3 * w1 * std::cos(w1 * t) + 0.2 * w2 * std::cos(w2 * t + 1);
      const double ddq = -0.3 * w1 * w1 * std::sin(w1 * t) - 0.2 * w2 * w2 * std::sin(w2 * t + 1);
      n1 += e.y1.dq[k].mid() * dq;
      d1 += dq * dq;
      n2 += e.y1.ddq[k].mid() * ddq;
      d2 += ddq * ddq;
      ASSERT_TRUE(e.y1.dq[k].contains(dq) && e.y1.ddq[k].contains(ddq)) << fs << " Hz, t = " << t;
    }
    EXPECT_NEAR(n1 / d1, 1.0, 1e-3) << fs << " Hz: speed gain";
    EXPECT_NEAR(n2 / d2, 1.0, 1e-3) << fs << " Hz: acceleration gain";
    std::printf("[figure] %g Hz: %zu taps, speed gain %.6f, acceleration gain %.6f\n", fs,
                e.differentiator.size(), n1 / d1, n2 / d2);
  }
}

TEST(DerivativePipeline, SplitsAtIrregularIntervalsAndDropsTheEnds) {
  Truth tr = synthetic(100.0, 12.0, 8192);
  // A 6.6 ms interval in the middle, as in the real QUBE recordings.
  for (std::size_t i = 600; i < tr.rec.t.size(); ++i) tr.rec.t[i] -= 0.0034;
  const DerivativeEstimate e = estimate_derivatives(tr.rec);
  EXPECT_EQ(e.segments, 2);
  EXPECT_GT(e.dropped, 0);
  for (std::size_t k = 1; k < e.t.size(); ++k) EXPECT_GT(e.t[k], e.t[k - 1]);
  EXPECT_EQ(e.t.size() + e.dropped, tr.rec.t.size());
}

TEST(DerivativePipeline, RealQubeRecordingsFilterEndToEnd) {
  const std::filesystem::path dir =
      std::filesystem::path(VNMPC_SHARED_DATA) / "qube-servo2" / "train";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << dir << " is absent";
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const Recording rec = import_qube_servo2(entry.path().string());
    const DerivativeEstimate e = estimate_derivatives(rec);
    EXPECT_GT(e.t.size(), 400u) << entry.path();
    for (std::size_t k = 0; k < e.t.size(); ++k) ASSERT_TRUE(e.y3.dq[k].is_bounded());
    ++files;
  }
  EXPECT_EQ(files, 15);
}

// Percentage of the q and dq bounds (both joints) that hold the synthetic plant's true state.
double percent_inside_q_dq(const DerivativeEstimate& e, const PlantTruth& truth) {
  long inside = 0;
  for (std::size_t k = 0; k < e.t.size(); ++k) {
    const auto& y = truth.states[static_cast<std::size_t>(e.index[k])];
    inside += e.y1.q[k].contains(y[0]) + e.y1.dq[k].contains(y[1]) + e.y3.q[k].contains(y[2]) +
              e.y3.dq[k].contains(y[3]);
  }
  return 100.0 * static_cast<double>(inside) / (4.0 * static_cast<double>(e.t.size()));
}

TEST(DerivativePipeline, BandCheckPassesAtTheDefaultCutoffAndCatchesALowOne) {
  // The check compares each q bound with the reading's own interval, which holds the truth: a
  // miss proves the bound wrong. At the default cut-off nothing misses (100 Hz to 2 kHz, every
  // scenario, ideal and rich); on the identification experiment a 6 Hz cut-off removes motion
  // the bounds assume absent, and the check must say so, at a sample where the bound really
  // excludes the truth.
  int recordings = 0;
  double worst_coverage = 100.0;
  for (double fs : {100.0, 500.0, 2000.0}) {
    for (const char* scenario : {"identification", "a", "b", "c", "d"}) {
      for (bool ideal : {true, false}) {
        PlantOptions po;
        po.seed = 2;
        po.fs_hz = fs;
        po.ideal = ideal;
        const SyntheticRecording r = generate_recording(scenario, po);
        const DerivativeEstimate e = estimate_derivatives(r.recording);
        EXPECT_EQ(e.y1.check.refuted + e.y3.check.refuted, 0) << scenario << " at " << fs;
        // The same recordings, the bounds against the truth (the rich plant's time stamps carry
        // its jitter, which must not split the recording into pieces too short to filter).
        EXPECT_EQ(e.segments, 1) << scenario << " at " << fs;
        const double inside = percent_inside_q_dq(e, r.truth);
        EXPECT_GE(inside, 99.9) << scenario << " at " << fs;
        worst_coverage = std::min(worst_coverage, inside);
        ++recordings;
      }
    }
  }
  PlantOptions po;
  po.seed = 1;
  po.ideal = true;
  const SyntheticRecording r = generate_recording("identification", po);
  DerivativePipelineOptions low;
  low.cutoff_hz = 6.0;
  const DerivativeEstimate e = estimate_derivatives(r.recording, low);
  const BandCheck& c = e.y1.check;
  ASSERT_GT(c.refuted, 0);
  const double count = 2 * std::numbers::pi / r.recording.meta.encoder_cpr_y1;
  EXPECT_GT(c.worst_miss, count);
  const int i = e.index[static_cast<std::size_t>(c.worst)];
  EXPECT_FALSE(e.y1.q[static_cast<std::size_t>(c.worst)].contains(
      r.truth.states[static_cast<std::size_t>(i)][0]));
  // At 40 Hz (below the 100 Hz-2 kHz the pipeline is made for) the default 8 Hz is refuted by
  // the readings: the automatic cut-off rises until they no longer refute it, then one step more.
  // The check is necessary, not sufficient: the truth's coverage there is printed, not required
  // (99.3 % when measured; the 5.8 Hz sine is too close to the 20 Hz Nyquist rate).
  PlantOptions slow = po;
  slow.seed = 2;
  slow.fs_hz = 40.0;
  const SyntheticRecording r40 = generate_recording("identification", slow);
  const DerivativeEstimate e40 = estimate_derivatives(r40.recording);
  ASSERT_FALSE(e40.refuted_cutoffs.empty());
  EXPECT_DOUBLE_EQ(e40.refuted_cutoffs.front(), 8.0);
  EXPECT_GT(e40.cutoff_hz, e40.refuted_cutoffs.back());
  EXPECT_EQ(e40.y1.check.refuted + e40.y3.check.refuted, 0);
  const double inside40 = percent_inside_q_dq(e40, r40.truth);
  std::printf("[figure] 40 Hz: cut-off %.3g Hz refuted, %.3g Hz used, truth in %.2f %% of q, dq\n",
              e40.refuted_cutoffs.back(), e40.cutoff_hz, inside40);
  std::printf(
      "[figure] band check: 0 misses on %d recordings at the default cut-off (truth in "
      "at least %.3f %% of their q, dq bounds); at 6 Hz on the identification experiment "
      "%d y1 samples miss, the widest by %.1f counts\n",
      recordings, worst_coverage, c.refuted, c.worst_miss / count);
}

// Held voltages that the filters' band does not hold, simulated by scipy
// (tests/identify/make_white_noise.py, with the true states and the one-sided accelerations at
// each sample): the bounds break, and the input's check must flag every sample where they do.
TEST(DerivativePipeline, TheInputFlagsEverySampleWhoseBoundsAHeldWhiteNoiseBreaks) {
  for (const char* name : {"white_noise_100hz", "white_noise_500hz", "steps_500hz"}) {
    const std::string path = std::string(VNMPC_INPUT_FIXTURES) + "/" + name;
    const Recording rec = load_recording(path + ".csv", "spec");
    const CsvTable truth = read_csv(path + ".states.csv");
    const DerivativeEstimate e = estimate_derivatives(rec);
    ASSERT_EQ(e.input_check.at.size(), e.t.size());
    const auto col = [&](const char* c) { return static_cast<std::size_t>(truth.column(c)); };
    int violated = 0, missed = 0, flagged = 0;
    for (std::size_t k = 0; k < e.t.size(); ++k) {
      const auto& row = truth.rows[static_cast<std::size_t>(e.index[k])];
      ASSERT_NEAR(row[col("t")], e.t[k], 1e-9);
      bool bad = false;
      const JointEstimate* joints[] = {&e.y1, &e.y3};
      const char* speeds[] = {"y2", "y4"};
      const char* before[] = {"ddy1_before", "ddy3_before"};
      const char* after[] = {"ddy1_after", "ddy3_after"};
      for (int j = 0; j < 2; ++j) {
        bad |= !joints[j]->dq[k].contains(row[col(speeds[j])]);
        // The true acceleration at a switch is one of the two one-sided values.
        bad |= !joints[j]->ddq[k].contains(row[col(before[j])]) &&
               !joints[j]->ddq[k].contains(row[col(after[j])]);
      }
      const bool held = e.input_check.acceleration_ok(k);
      violated += bad ? 1 : 0;
      flagged += held ? 0 : 1;
      missed += bad && held ? 1 : 0;
    }
    std::printf(
        "[figure] %s: bounds broken at %d of %zu samples, %d flagged by the input, %d "
        "broken and not flagged\n",
        name, violated, e.t.size(), flagged, missed);
    if (std::string(name) == "steps_500hz") {
      // Out-of-band content only around the switches: most samples keep their bounds. (7 samples
      // of a fast pendulum swing break the ddq bound's 4 % allowance without any switch nearby:
      // the motion's own band, which the readings cannot check; their rows still hold the truth,
      // tests/identify/identify_test.cpp.)
      EXPECT_LT(flagged, static_cast<int>(e.t.size()) / 3);
      EXPECT_LE(missed, 7);
    } else {
      EXPECT_GT(violated, static_cast<int>(e.t.size()) / 3);  // the bounds do break
      EXPECT_EQ(missed, 0);
    }
  }
  // A smooth input leaves every sample's bounds alone.
  const Truth smooth = synthetic(500.0, 4.0, 8192.0);
  const DerivativeEstimate e = estimate_derivatives(smooth.rec);
  EXPECT_EQ(e.input_check.refuted, 0);
  EXPECT_EQ(e.input_check.refuted_dq, 0);
}

}  // namespace
}  // namespace vnmpc
