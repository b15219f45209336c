#include "filters/butterworth.h"

#include <cmath>
#include <complex>
#include <fstream>
#include <numbers>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace vnmpc {
namespace {

nlohmann::json fixture(const std::string& name) {
  std::ifstream in(std::string(VNMPC_FIXTURES) + "/" + name);
  return nlohmann::json::parse(in);
}

TEST(Butterworth, ZeroPhaseFilteringEqualsScipySosfiltfilt) {
  const auto doc = fixture("butterworth.json");
  int cases = 0;
  double worst = 0.0;
  for (const auto& c : doc["cases"]) {
    const Sos sos = butterworth_lowpass(c["order"], c["cutoff"], c["fs"]);
    const auto x = c["x"].get<std::vector<double>>();
    const auto want = c["y"].get<std::vector<double>>();
    const auto got = sosfiltfilt(sos, x);
    ASSERT_EQ(got.size(), want.size());
    double scale = 0.0;
    for (double v : want) scale = std::max(scale, std::fabs(v));
    for (std::size_t i = 0; i < got.size(); ++i) {
      const double rel = std::fabs(got[i] - want[i]) / scale;
      worst = std::max(worst, rel);
      ASSERT_LE(rel, 1e-9) << "order " << c["order"] << " sample " << i;
    }
    ++cases;
  }
  std::printf("[figure] sosfiltfilt vs scipy %s: %d cases, max relative difference %.2e\n",
              doc["scipy"].get<std::string>().c_str(), cases, worst);
}

TEST(Butterworth, HasUnitDcGainAndHalfPowerAtTheCutoff) {
  for (int order : {1, 2, 3, 8}) {
    const Sos sos = butterworth_lowpass(order, 10.0, 100.0);
    // |H(e^{jw})| at w = 0 and at the cut-off.
    auto mag = [&](double f) {
      const std::complex<double> z =
          std::exp(std::complex<double>(0, 2 * std::numbers::pi * f / 100.0));
      std::complex<double> h = 1.0;
      for (const auto& q : sos)
        h *= (q[0] + q[1] / z + q[2] / (z * z)) / (q[3] + q[4] / z + q[5] / (z * z));
      return std::abs(h);
    };
    EXPECT_NEAR(mag(0.0), 1.0, 1e-12) << order;
    EXPECT_NEAR(mag(10.0), 1.0 / std::sqrt(2.0), 1e-12) << order;
  }
}

TEST(Butterworth, RejectsBadDesignsAndShortSignals) {
  EXPECT_THROW(butterworth_lowpass(0, 1.0, 10.0), std::invalid_argument);
  EXPECT_THROW(butterworth_lowpass(4, 5.0, 10.0), std::invalid_argument);
  const Sos sos = butterworth_lowpass(8, 1.0, 10.0);
  EXPECT_EQ(sosfiltfilt_padlen(sos), 27);
  EXPECT_THROW(sosfiltfilt(sos, std::vector<double>(27, 0.0)), std::invalid_argument);
}

}  // namespace
}  // namespace vnmpc
