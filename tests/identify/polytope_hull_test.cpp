// The LP hull of the IDM polytope: against brute-force vertex enumeration in 2-D, against
// sampled consistent points (including boxes that straddle zero), on infeasible data, and on
// the synthetic pendulum recordings (the truth stays inside; tighter than the box contractors).

#include "identify/polytope_hull.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "filters/derivative_pipeline.h"
#include "filters/synthetic_plant.h"
#include "identify/sivia.h"

namespace vnmpc {
namespace {

// Random interval rows consistent with `truth` (so the set is not empty).
IdmData random_rows(const std::vector<double>& truth, int count, double coef_rad, double b_rad,
                    std::mt19937_64& rng) {
  IdmData d;
  for (std::size_t j = 0; j < truth.size(); ++j) d.param_names.push_back("p" + std::to_string(j));
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int r = 0; r < count; ++r) {
    IdmRow row;
    double dot = 0.0;
    for (double t : truth) {
      const double c = n(rng);
      const double off = coef_rad * (2 * u(rng) - 1);  // the true coefficient is c + off
      row.a.emplace_back(c - coef_rad, c + coef_rad);
      dot += (c + off) * t;
    }
    const double b_true = -dot + 0.5 * b_rad * (2 * u(rng) - 1);
    row.b = Interval(b_true - b_rad * u(rng), b_true + b_rad * u(rng));
    row.equation = r % 2;
    d.rows.push_back(row);
  }
  return d;
}

// Every p of the box is inside when [a].p + [b] meets [-eps, eps] with a margin (a sure point).
bool surely_consistent(const IdmData& d, const std::vector<double>& eps,
                       const std::vector<double>& p) {
  for (const IdmRow& row : d.rows) {
    Interval s = row.b;
    for (std::size_t j = 0; j < p.size(); ++j) s += row.a[j] * Interval(p[j]);
    const double e = eps[row.equation];
    if (s.lo() > e - 1e-9 || s.hi() < -e + 1e-9) return false;
  }
  return true;
}

TEST(PolytopeHull, EqualsVertexEnumerationIn2D) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<double> truth{0.3 + 0.4 * (trial % 3), 1.7};
    const IdmData d = random_rows(truth, 30, 0.05, 0.2, rng);
    const std::vector<double> eps{0.05, 0.1};
    const ParamBox box{Interval(0.0, 3.0), Interval(0.5, 4.0)};
    // Oettli-Prager inequalities n.p <= h in the positive orthant, plus the box.
    std::vector<std::array<double, 3>> ineq;
    for (const IdmRow& row : d.rows) {
      const double e = eps[row.equation];
      ineq.push_back({row.a[0].lo(), row.a[1].lo(), e - row.b.lo()});
      ineq.push_back({-row.a[0].hi(), -row.a[1].hi(), e + row.b.hi()});
    }
    ineq.push_back({1, 0, box[0].hi()});
    ineq.push_back({-1, 0, -box[0].lo()});
    ineq.push_back({0, 1, box[1].hi()});
    ineq.push_back({0, -1, -box[1].lo()});
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (std::size_t i = 0; i < ineq.size(); ++i) {
      for (std::size_t j = i + 1; j < ineq.size(); ++j) {
        const auto& a = ineq[i];
        const auto& b = ineq[j];
        const double det = a[0] * b[1] - a[1] * b[0];
        if (std::fabs(det) < 1e-12) continue;
        const double x = (a[2] * b[1] - a[1] * b[2]) / det;
        const double y = (a[0] * b[2] - a[2] * b[0]) / det;
        bool ok = true;
        for (const auto& c : ineq) ok &= c[0] * x + c[1] * y <= c[2] + 1e-10;
        if (!ok) continue;
        lo[0] = std::min(lo[0], x), hi[0] = std::max(hi[0], x);
        lo[1] = std::min(lo[1], y), hi[1] = std::max(hi[1], y);
      }
    }
    ASSERT_LT(lo[0], hi[0]) << "trial " << trial << ": the test set is empty";
    PolytopeHull hull(d, eps);
    PolytopeHullStats stats;
    const ParamBox h = hull.hull(box, &stats);
    EXPECT_TRUE(stats.exact);
    for (int j = 0; j < 2; ++j) {
      EXPECT_LE(h[j].lo(), lo[j] + 1e-12) << "trial " << trial;  // sound
      EXPECT_GE(h[j].hi(), hi[j] - 1e-12) << "trial " << trial;
      EXPECT_NEAR(h[j].lo(), lo[j], 1e-9) << "trial " << trial;  // and exact
      EXPECT_NEAR(h[j].hi(), hi[j], 1e-9) << "trial " << trial;
      EXPECT_TRUE(h[j].contains(truth[static_cast<std::size_t>(j)]));
    }
    EXPECT_LT(stats.max_relative_gap, 1e-9);
  }
}

TEST(PolytopeHull, SampledConsistentPointsStayInsideEvenAcrossZero) {
  std::mt19937_64 rng(5);
  int checked = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const std::vector<double> truth{0.2, -0.4, 0.9};
    const IdmData d = random_rows(truth, 12, 0.1, 0.3, rng);
    const std::vector<double> eps{0.2, 0.2};
    // Components 0 and 1 straddle zero: the chord relaxation (sound, not exact).
    const ParamBox box{Interval(-1.0, 1.5), Interval(-2.0, 1.0), Interval(0.0, 2.0)};
    PolytopeHull hull(d, eps);
    PolytopeHullStats stats;
    const ParamBox h = hull.hull(box, &stats);
    EXPECT_FALSE(stats.exact);
    ASSERT_FALSE(h[0].is_empty());
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int s = 0; s < 20000; ++s) {
      std::vector<double> p;
      for (const auto& x : box) p.push_back(x.lo() + u(rng) * (x.hi() - x.lo()));
      if (!surely_consistent(d, eps, p)) continue;
      ++checked;
      for (std::size_t j = 0; j < p.size(); ++j) {
        ASSERT_TRUE(h[j].contains(p[j])) << "trial " << trial << " component " << j;
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(PolytopeHull, ProvesAnInconsistentBoxEmpty) {
  std::mt19937_64 rng(3);
  IdmData d = random_rows({1.0, 2.0}, 20, 0.01, 0.01, rng);
  // Two rows that no p satisfies together: p0 + p1 in [9.9, 10.1] and in [-0.1, 0.1].
  for (double target : {10.0, 0.0}) {
    IdmRow row;
    row.a = {Interval(1.0), Interval(1.0)};
    row.b = Interval(-target);
    d.rows.push_back(row);
  }
  PolytopeHull hull(d, {0.1, 0.1});
  const ParamBox h = hull.hull({Interval(-20.0, 20.0), Interval(-20.0, 20.0)});
  EXPECT_TRUE(h[0].is_empty());
}

TEST(PolytopeHull, PendulumTruthInsideAndTighterThanTheBoxContractors) {
  for (std::uint64_t seed : {1, 2}) {
    for (bool ideal : {true, false}) {
      PlantOptions o;
      o.seed = seed;
      o.ideal = ideal;
      const SyntheticRecording rec = generate_recording("identification", o);
      IdmData data;
      append_pendulum_idm(rec.recording, estimate_derivatives(rec.recording), data);
      const std::vector<double> eps{0.002, 0.0005};
      ParamBox prior;
      for (double t : rec.truth.params) prior.emplace_back(0.0, 10.0 * t);
      PolytopeHull lp(data, eps);
      PolytopeHullStats stats;
      const ParamBox h = lp.hull(prior, &stats);
      ParamBox boxed = prior;
      PreconditionedIdmContractor(data, eps).contract(boxed);
      IdmContractor(data, eps).contract(boxed);
      ASSERT_FALSE(h[0].is_empty());
      for (std::size_t j = 0; j < h.size(); ++j) {
        EXPECT_TRUE(h[j].contains(rec.truth.params[j])) << data.param_names[j];
        EXPECT_LE(h[j].width(), boxed[j].width() * (1 + 1e-9)) << data.param_names[j];
        std::printf(
            "[figure] seed %llu %s %s: LP hull [%.6g, %.6g] = %.1f %% of the truth; box "
            "contractors %.1f %%\n",
            static_cast<unsigned long long>(seed), ideal ? "ideal" : "rich",
            data.param_names[j].c_str(), h[j].lo(), h[j].hi(),
            100 * h[j].width() / rec.truth.params[j], 100 * boxed[j].width() / rec.truth.params[j]);
      }
      std::printf("[figure]   %d programs, %d pivots, %d at the pivot limit, gap %.2g\n",
                  stats.lp_solved, stats.iterations, stats.iteration_limit, stats.max_relative_gap);
      EXPECT_TRUE(stats.exact);
      // A child box started from the parent's optimal bases: the same hull in fewer pivots.
      PolytopeHull::Bases bases;
      lp.hull(prior, nullptr, nullptr, &bases);
      ParamBox child = h;
      child[5] = child[5].bisect().first;
      PolytopeHullStats cold_stats, warm_stats;
      const ParamBox cold = lp.hull(child, &cold_stats);
      const ParamBox warm = lp.hull(child, &warm_stats, &bases);
      ASSERT_EQ(cold[0].is_empty(), warm[0].is_empty());
      for (std::size_t j = 0; j < h.size() && !cold[0].is_empty(); ++j) {
        EXPECT_NEAR(warm[j].lo(), cold[j].lo(), 1e-12 * prior[j].width());
        EXPECT_NEAR(warm[j].hi(), cold[j].hi(), 1e-12 * prior[j].width());
      }
      EXPECT_LE(warm_stats.iterations, cold_stats.iterations);
      std::printf("[figure]   child box: %d pivots cold, %d warm\n", cold_stats.iterations,
                  warm_stats.iterations);
    }
  }
}

}  // namespace
}  // namespace vnmpc
