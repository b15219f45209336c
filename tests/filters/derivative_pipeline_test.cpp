// The derivative pipeline on synthetic recordings with known truth: quantised encoder angles of
// a simulated pendulum (floor convention, so the truth is within one count of the reading).

#include "filters/derivative_pipeline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace vnmpc
