#include "filters/remez.h"

#include <cmath>
#include <fstream>
#include <numbers>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace vnmpc {
namespace {

TEST(Remez, DifferentiatorIsNoWorseThanScipy) {
  std::ifstream in(std::string(VNMPC_FIXTURES) + "/differentiator.json");
  const auto doc = nlohmann::json::parse(in);
  for (const auto& c : doc["cases"]) {
    const int n = c["numtaps"];
    const double fs = c["fs"], fp = c["pass"], fst = c["stop"];
    const std::vector<double> bands{0.0, fp, fst, fs / 2}, desired{2 * std::numbers::pi * fs, 0.0};
    const RemezResult ours = remez(n, bands, desired, {}, RemezType::kDifferentiator, fs);
    const auto theirs = c["h"].get<std::vector<double>>();
    const double e_ours =
        weighted_error(ours.taps, bands, desired, {}, RemezType::kDifferentiator, fs);
    const double e_scipy =
        weighted_error(theirs, bands, desired, {}, RemezType::kDifferentiator, fs);
    std::printf(
        "[figure] remez differentiator N=%d fs=%g pass=%g stop=%g: weighted error %.6e (scipy "
        "%.6e), %d iterations\n",
        n, fs, fp, fst, e_ours, e_scipy, ours.iterations);
    EXPECT_LE(e_ours, e_scipy * (1 + 1e-6)) << n;
  }
}

TEST(Remez, DifferentiatorTapsEstimateTheDerivativeInPerSecond) {
  const double fs = 100.0;
  const RemezResult d = remez(21, {0, 10, 20, 50}, {2 * std::numbers::pi * fs, 0}, {},
                              RemezType::kDifferentiator, fs);
  // y[n] = sum_k h[k] x[n + (N-1)/2 - k] on x = sin(2 pi f t).
  const double f = 2.0;
  const int n0 = 100, half = 10;
  double y = 0.0;
  for (int k = 0; k < 21; ++k)
    y += d.taps[k] * std::sin(2 * std::numbers::pi * f * (n0 + half - k) / fs);
  const double truth = 2 * std::numbers::pi * f * std::cos(2 * std::numbers::pi * f * n0 / fs);
  EXPECT_NEAR(y, truth, 0.01 * std::fabs(truth));
  for (int k = 0; k < 21; ++k) EXPECT_NEAR(d.taps[k], -d.taps[20 - k], 1e-12);  // antisymmetric
}

TEST(Remez, LowpassBandpassDesignIsEquiripple) {
  const RemezResult lp = remez(31, {0, 0.1, 0.2, 0.5}, {1, 0}, {}, RemezType::kBandpass, 1.0);
  EXPECT_TRUE(lp.converged);
  const double e =
      weighted_error(lp.taps, {0, 0.1, 0.2, 0.5}, {1, 0}, {}, RemezType::kBandpass, 1.0);
  EXPECT_NEAR(e, lp.max_weighted_error, 1e-2 * e);  // design grid vs dense grid
  EXPECT_THROW(remez(2, {0, 0.1, 0.2, 0.5}, {1, 0}, {}, RemezType::kBandpass, 1.0),
               std::invalid_argument);
  EXPECT_THROW(remez(11, {0, 0.3, 0.2, 0.5}, {1, 0}, {}, RemezType::kBandpass, 1.0),
               std::invalid_argument);
}

}  // namespace
}  // namespace vnmpc
