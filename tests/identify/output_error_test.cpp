// Output-error set inversion: every row holds at the true parameters (many random boxes,
// windows, sampling rates), a mutation that drops the linearisation remainder breaks that, and
// the contracted box keeps the truth.

#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "filters/derivative_pipeline.h"
#include "filters/synthetic_plant.h"
#include "identify/internal/oe_rows.h"
#include "identify/output_error.h"
#include "model/parameter_set.h"

namespace vnmpc {
namespace {

struct Case {
  SyntheticRecording rec;
  DerivativeEstimate est;
  OeProblem problem;
};

Case make_case(std::uint64_t seed, double fs) {
  PlantOptions o;
  o.seed = seed;
  o.ideal = true;
  o.fs_hz = fs;
  Case c{generate_recording("identification", o), {}, {}};
  c.est = estimate_derivatives(c.rec.recording);
  c.problem = pendulum_oe_problem({&c.rec.recording}, {&c.est}, {0.0, 0.0});
  return c;
}

/// A box of `share` of the paper's widths holding the truth at a random place in it.
ParamBox box_around(const std::vector<double>& truth, double share, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  ParamBox b;
  const auto paper = paper_parameters().values;
  for (std::size_t j = 0; j < truth.size(); ++j) {
    const double w = share * paper[j].width();
    const double lo = truth[j] - unit(rng) * w;
    b.push_back(Interval(std::max(lo, 1e-9), lo + w));
  }
  return b;
}

/// Rows that exclude p (0 not in a.p + b), and rows checked.
std::pair<long, long> violations(const std::vector<IdmRow>& rows, const std::vector<double>& p) {
  long bad = 0;
  for (const auto& r : rows) {
    Interval v = r.b;
    for (std::size_t j = 0; j < p.size(); ++j) v += r.a[j] * Interval(p[j]);
    bad += v.contains(0.0) ? 0 : 1;
  }
  return {bad, static_cast<long>(rows.size())};
}

TEST(OutputError, EveryRowHoldsAtTheTruthAndDroppingTheRemainderBreaksIt) {
  std::mt19937_64 rng(5);
  long checks = 0, bad = 0, mutated_bad = 0, cases = 0;
  for (double fs : {500.0, 1000.0}) {
    for (std::uint64_t seed : {1, 2}) {
      const Case c = make_case(seed, fs);
      ValidatedIntegrator integ(*c.problem.model, OutputErrorOptions::default_integrator());
      for (double window : {0.02, 0.05, 0.1}) {
        const auto windows = internal::make_windows(c.problem, window);
        for (int trial = 0; trial < 8; ++trial) {
          const double share = std::vector<double>{0.05, 0.2, 0.5, 1.0}[trial % 4];
          const ParamBox box = box_around(c.rec.truth.params, share, rng);
          const auto& w =
              windows[std::uniform_int_distribution<std::size_t>(0, windows.size() - 1)(rng)];
          const auto rows = internal::window_rows(c.problem, w, box, integ);
          const auto [b, n] = violations(rows.rows, c.rec.truth.params);
          bad += b;
          checks += n;
          const auto mutated = internal::window_rows(c.problem, w, box, integ, false);
          mutated_bad += violations(mutated.rows, c.rec.truth.params).first;
          ++cases;
        }
      }
    }
  }
  EXPECT_EQ(bad, 0);
  EXPECT_GT(checks, 5000);
  EXPECT_GT(mutated_bad, 0);
  std::printf(
      "[soundness] output-error rows: %ld cases, %ld rows at the truth, %ld excluded it; "
      "without the remainder %ld excluded it\n",
      cases, checks, bad, mutated_bad);
}

TEST(OutputError, TheContractedBoxKeepsTheTruth) {
  std::mt19937_64 rng(9);
  for (std::uint64_t seed : {1, 3}) {
    const Case c = make_case(seed, 1000.0);
    const ParamBox prior = box_around(c.rec.truth.params, 0.3, rng);
    OutputErrorOptions o;
    o.max_seconds = 20.0;
    o.max_passes = 4;
    o.max_windows = 30;
    OutputErrorSummary s;
    const ParamBox box = output_error_hull(c.problem, prior, nullptr, {}, o, s);
    ASSERT_FALSE(box.empty() || box[0].is_empty()) << s.message;
    double narrowest = 1.0;
    for (std::size_t j = 0; j < box.size(); ++j) {
      EXPECT_TRUE(box[j].contains(c.rec.truth.params[j])) << "seed " << seed << " param " << j;
      EXPECT_TRUE(box[j].subset(prior[j]));
      narrowest = std::min(narrowest, box[j].width() / prior[j].width());
    }
    EXPECT_LT(narrowest, 0.9);  // it contracts something (fv1)
    std::printf(
        "[figure] output error from a 0.3x paper box, seed %llu: %zu passes, narrowest "
        "parameter at %.3f of the prior\n",
        static_cast<unsigned long long>(seed), s.passes.size(), narrowest);
  }
}

TEST(OutputError, MinimalModelErrorIsTheConsistencyThreshold) {
  const Case c = make_case(1, 500.0);
  IdmData idm;
  append_pendulum_idm(c.rec.recording, c.est, idm);
  ParamBox prior;
  for (const auto& b : paper_parameters().values) prior.push_back(Interval(0.0, 10 * b.hi()));
  // The ideal plant's IDM rows hold at the truth with no allowance.
  EXPECT_EQ(minimal_model_error(idm, prior, 0, {1.0, 1.0}), 0.0);
  // A torque offset of 0.05 N*m needs about that much on the arm equation.
  Recording biased = c.rec.recording;
  for (double& u : biased.input) u += 0.05;
  IdmData shifted;
  append_pendulum_idm(biased, c.est, shifted);
  const double e = minimal_model_error(shifted, prior, 0, {1.0, 1.0});
  EXPECT_GT(e, 0.0);
  EXPECT_LT(e, 0.06);
}

}  // namespace
}  // namespace vnmpc
