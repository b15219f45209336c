#include "model/parameter_set.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "model/furuta_pendulum.h"

namespace vnmpc {
namespace {

const char* kGood = R"({"model": "furuta-pendulum", "parameters": {
  "mu1": [9e-4, 1e-3], "mu2": [2e-3, 3e-3], "mu3": [7e-4, 8e-4], "mu4": [1e-3, 1.1e-3],
  "mug": [0.06, 0.07], "fv1": [0.05, 0.06], "fv2": [0.0005, 0.0006]}})";

std::string error_of(const std::string& text) {
  FurutaPendulum m;
  try {
    parse_parameter_set(text, "p.json", m);
  } catch (const ParameterFileError& e) {
    return e.what();
  }
  return "";
}

TEST(ParameterSet, PaperSetEnclosesTable1) {
  const ParameterSet p = paper_parameters();
  ASSERT_EQ(p.values.size(), 7u);
  EXPECT_TRUE(p["mu1"].contains(9.63318e-4));
  EXPECT_TRUE(p["mu1"].contains(1.22604e-3));
  EXPECT_LE(p["fv2"].lo(), 0.000454);
  EXPECT_GE(p["fv2"].hi(), 0.001174);
  EXPECT_TRUE(p.midpoint()["mug"].is_point());
}

TEST(ParameterSet, ParsesTheSpecFormatAndRoundTrips) {
  FurutaPendulum m;
  const ParameterSet p = parse_parameter_set(kGood, "p.json", m);
  EXPECT_EQ(p["mug"], Interval(0.06, 0.07));
  const ParameterSet again = parse_parameter_set(to_json(p), "again.json", m);
  for (std::size_t i = 0; i < p.values.size(); ++i)
    EXPECT_TRUE(p.values[i].subset(again.values[i]));
}

TEST(ParameterSet, BadFilesNameFileLineAndColumn) {
  EXPECT_EQ(
      error_of("{\"model\": \"furuta-pendulum\",\n \"parameters\": {\"mu1\": [1, }").substr(0, 9),
      "p.json:2:");
  EXPECT_NE(error_of("[]").find("p.json:1:1: expected a JSON object"), std::string::npos);
  EXPECT_NE(error_of(R"({"model": "other", "parameters": {}})")
                .find("expected model \"furuta-pendulum\""),
            std::string::npos);
  std::string missing = kGood;
  missing.replace(missing.find("\"fv2\""), 5, "\"fv9\"");
  EXPECT_NE(error_of(missing).find("missing parameter \"fv2\""), std::string::npos);
  std::string reversed = kGood;
  reversed.replace(reversed.find("[0.06, 0.07]"), 12, "[0.07, 0.06]");
  const std::string e = error_of(reversed);
  EXPECT_NE(e.find("lo <= hi for \"mug\""), std::string::npos) << e;
  EXPECT_EQ(e.substr(0, 9), "p.json:3:") << e;
}

// nlohmann reports a number beyond double's range as out_of_range, with no position: it was
// caught as a generic error (exit status 1, no file, line or column).
TEST(ParameterSet, ANumberBeyondDoublesRangeNamesItsLineAndColumn) {
  std::string huge = kGood;
  huge.replace(huge.find("0.07]"), 4, "7e999");
  const std::string e = error_of(huge);
  EXPECT_EQ(e, "p.json:3:17: expected a number within double's range") << e;
  EXPECT_EQ(json_overflow_offset("[1, -5e400]", "number overflow parsing '-5e400'"), 4u);
  EXPECT_EQ(json_overflow_offset("[1]", "number overflow parsing '-5e400'"), 0u);
  EXPECT_EQ(json_overflow_offset("[1]", "something else"), 0u);
}

TEST(ParameterSet, ConstraintsRoundTripExactlyAndBadRowsNameTheirLine) {
  FurutaPendulum m;
  ParameterSet p = parse_parameter_set(kGood, "p.json", m);
  LinearConstraint c;
  for (int j = 0; j < 7; ++j) c.a.emplace_back(0.1 * j - 0.3, 0.1 * j - 0.2);
  c.b = Interval(-1.0 / 3.0, 1e-17);
  p.constraints = {c, c};
  p.constraints[1].b = Interval(2.0 / 3.0);
  const std::string text = to_json(p);
  const ParameterSet again = parse_parameter_set(text, "again.json", m);
  ASSERT_EQ(again.constraints.size(), 2u);
  for (std::size_t r = 0; r < 2; ++r) {
    for (int j = 0; j < 7; ++j) EXPECT_EQ(again.constraints[r].a[j], p.constraints[r].a[j]);
    EXPECT_EQ(again.constraints[r].b, p.constraints[r].b);  // the doubles themselves
  }
  // One row per line, each error naming the row's line.
  const std::size_t second = text.find("],\n", text.find("\"rows\"")) + 3;
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + second, '\n'));
  std::string short_row = text;
  short_row.replace(short_row.find(',', second), 1, "],[");
  std::string e = error_of(short_row);
  EXPECT_NE(e.find("\"constraints\" row 2: expected 16 numbers"), std::string::npos) << e;
  EXPECT_EQ(e.substr(0, 7 + std::to_string(line).size() + 1),
            "p.json:" + std::to_string(line) + ":")
      << e;
  std::string reversed = text;
  const std::size_t last = reversed.find("0.6666666666666666", second);  // row 2: b_lo
  reversed.replace(last, 18, "0.7");
  e = error_of(reversed);
  EXPECT_NE(e.find("\"constraints\" row 2: expected lo <= hi in pair 8"), std::string::npos) << e;
  EXPECT_NE(
      error_of(std::string(kGood).insert(std::string(kGood).size() - 1, ", \"constraints\": [1]"))
          .find("expected \"constraints\": {\"rows\""),
      std::string::npos);
}

TEST(ParameterSet, LoadNamesMissingFiles) {
  FurutaPendulum m;
  EXPECT_THROW(load_parameter_set("/nonexistent/p.json", m), ParameterFileError);
  EXPECT_EQ(load_parameter_set("paper", m).values.size(), 7u);
}

// The pendulum's two models: a file names which (furuta-pendulum+spring adds ks, the arm's
// spring), load_pendulum_parameter_set reads either, and the spring model with ks = 0 is the
// SPEC's model while ks adds the torque -ks y1 on the arm.
TEST(ParameterSet, ThePendulumFilesNameTheirModelWithOrWithoutTheArmSpring) {
  const std::string dir = ::testing::TempDir();
  const std::string spring_file = dir + "/spring.json", plain_file = dir + "/plain.json";
  std::string spring_text = kGood;
  spring_text.replace(spring_text.find("furuta-pendulum"), 15, "furuta-pendulum+spring");
  spring_text.insert(spring_text.rfind("}}"), ", \"ks\": [1e-3, 2e-3]");
  {
    std::ofstream(spring_file) << spring_text;
    std::ofstream(plain_file) << kGood;
  }
  const ParameterSet s = load_pendulum_parameter_set(spring_file);
  EXPECT_EQ(s.model, "furuta-pendulum+spring");
  ASSERT_EQ(s.values.size(), 8u);
  EXPECT_EQ(s["ks"], Interval(1e-3, 2e-3));
  EXPECT_EQ(load_pendulum_parameter_set(plain_file).values.size(), 7u);
  EXPECT_EQ(load_pendulum_parameter_set("paper").values.size(), 7u);
  // The SPEC's model refuses a spring file, naming where.
  try {
    load_parameter_set(spring_file, FurutaPendulum());
    ADD_FAILURE() << "a spring file read as the SPEC's model";
  } catch (const ParameterFileError& e) {
    EXPECT_NE(std::string(e.what()).find("spring.json:1:"), std::string::npos) << e.what();
  }
  ASSERT_NE(furuta_pendulum_model("furuta-pendulum+spring"), nullptr);
  EXPECT_EQ(furuta_pendulum_model("furuta-pendulum+spring")->n_params(), 8);
  EXPECT_EQ(furuta_pendulum_model("nope"), nullptr);

  const FurutaPendulum plain;
  const FurutaPendulumSpring spring;
  const double p[8] = {1e-4, 3.2e-4, 1.45e-4, 1.4e-4, 0.017, 1.5e-4, 1.3e-5, 0.0};
  const double y[4] = {0.7, -1.3, 2.1, 0.4}, u[1] = {0.05};
  double a[4], b[4];
  plain.rhs(y, u, p, a);
  spring.rhs(y, u, p, b);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a[i], b[i]) << i;
  // With ks, the same as the SPEC's model under the input tau - ks y1.
  double pk[8];
  std::copy(p, p + 8, pk);
  pk[7] = 2e-3;
  const double u_spring[1] = {u[0] - pk[7] * y[0]};
  plain.rhs(y, u_spring, p, a);
  spring.rhs(y, u, pk, b);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(a[i], b[i], 1e-12 * (1.0 + std::fabs(a[i]))) << i;
}

}  // namespace
}  // namespace vnmpc
