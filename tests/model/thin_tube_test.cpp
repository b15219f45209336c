// Thin tubes checked at their own scale (issue: a dopri5 reference at 1e-12 cannot check a tube
// of width 1e-11). The reference here is Boost.Odeint's Runge-Kutta-Fehlberg 7(8) on 50-digit
// binary floats (boost::multiprecision::cpp_bin_float_50) at a tolerance of 1e-26, integrating
// the model's own templated dynamics; every check allows it 1e-20 of error.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <boost/multiprecision/cpp_bin_float.hpp>
#include <boost/numeric/odeint.hpp>

#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "model/validated_integrator.h"

// odeint finds a state's scalar through nested value_type typedefs; a multiprecision number
// names itself there, so the scalar is given directly.
namespace boost::numeric::odeint::detail {
template <>
struct extract_value_type<boost::multiprecision::cpp_bin_float_50, void> {
  using type = boost::multiprecision::cpp_bin_float_50;
};
}  // namespace boost::numeric::odeint::detail

namespace vnmpc {
namespace {

using Real = boost::multiprecision::cpp_bin_float_50;
using RState = std::vector<Real>;
constexpr double kMargin = 1e-20;

/// The reference states at increasing `times` from y0 (exact doubles) with parameters p.
std::vector<RState> reference(const std::vector<double>& y0, const std::vector<double>& p, double u,
                              const std::vector<double>& times) {
  namespace odeint = boost::numeric::odeint;
  RState x(y0.begin(), y0.end());
  const std::vector<Real> pr(p.begin(), p.end());
  const Real ur(u);
  auto rhs = [&](const RState& s, RState& ds, Real) {
    ds.resize(4);
    FurutaPendulumDynamics::rhs(s.data(), &ur, pr.data(), ds.data());
  };
  using Stepper = odeint::runge_kutta_fehlberg78<RState, Real, RState, Real>;
  auto stepper = odeint::make_controlled(Real(1e-26), Real(1e-26), Stepper());
  std::vector<RState> out;
  Real t = 0;
  for (double target : times) {
    if (Real(target) > t) {
      odeint::integrate_adaptive(stepper, rhs, x, t, Real(target), Real(1e-4));
      t = Real(target);
    }
    out.push_back(x);
  }
  return out;
}

bool inside(const Interval& box, const Real& v) {
  return Real(box.lo()) - kMargin <= v && v <= Real(box.hi()) + kMargin;
}

struct Thin {
  std::vector<Interval> y0;
  std::vector<double> p;
};

TEST(ThinTubes, ContainTheMultiprecisionReferenceAndAShrunkTubeIsCaught) {
  const FurutaPendulum model;
  const auto paper = paper_parameters();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Thin> cases;
  const Interval deg = pi() / Interval(180.0);
  // B1p: y0 = [0, 0, -100 deg, 0] (an enclosure of -100 deg), the box midpoints.
  {
    std::vector<double> mid;
    for (const auto& x : paper.midpoint().values) mid.push_back(x.mid());
    cases.push_back({{Interval(0.0), Interval(0.0), Interval(-100.0) * deg, Interval(0.0)}, mid});
  }
  // Small boxes (1e-9 wide) at other angles, parameters drawn in the paper's box.
#ifdef VNMPC_SANITIZE
  const std::vector<double> angles{0.4};  // the sanitizer build is about 10x slower
#else
  const std::vector<double> angles{-2.5, -0.7, 0.4, 1.9};
#endif
  for (double a : angles) {
    std::vector<double> p;
    for (const auto& x : paper.values) p.push_back(x.lo() + unit(rng) * x.width());
    cases.push_back(
        {{Interval(0.0), Interval(0.0), Interval(a, a + 1e-9), Interval(-1e-9, 0.0)}, p});
  }
  long checks = 0, escapes = 0, mutated_escapes = 0;
  double thinnest = 1.0;
  int tubes = 0;
  for (const Thin& c : cases) {
    std::vector<Interval> pi_box;
    for (double v : c.p) pi_box.push_back(Interval(v));
    ValidatedIntegrator integ(model);
    SetState st = integ.initial(c.y0, pi_box);
    Tube tube;
    const ValidatedIntegratorSummary s = integ.advance(st, pi_box, {Interval(0.0)}, 4.0, &tube);
    ASSERT_TRUE(s.ok()) << s.brief_report();
    ++tubes;
    // Check times: every step's end, and a random time inside every step.
    std::vector<std::pair<double, int>> times;  // (t, step index; negative = inner time)
    for (std::size_t k = 0; k < tube.steps.size(); ++k) {
      const TubeStep& ts = tube.steps[k];
      times.emplace_back(ts.t_hi, static_cast<int>(k));
      times.emplace_back(ts.t_lo + unit(rng) * (ts.t_hi - ts.t_lo), -1 - static_cast<int>(k));
      for (const auto& b : ts.end) thinnest = std::min(thinnest, b.width());
    }
    std::sort(times.begin(), times.end());
    std::vector<double> ts;
    for (const auto& [t, k] : times) ts.push_back(t);
    // Reference trajectories from the corners of the initial box (the box is tiny).
    for (int corner = 0; corner < 2; ++corner) {
      std::vector<double> y0;
      for (const auto& x : c.y0) y0.push_back(corner ? x.hi() : x.lo());
      const std::vector<RState> ref = reference(y0, c.p, 0.0, ts);
      for (std::size_t q = 0; q < times.size(); ++q) {
        const int k = times[q].second;
        const TubeStep& step = tube.steps[static_cast<std::size_t>(k >= 0 ? k : -1 - k)];
        const std::vector<Interval>& box = k >= 0 ? step.end : step.all;
        for (int i = 0; i < 4; ++i) {
          ++checks;
          if (!inside(box[static_cast<std::size_t>(i)], ref[q][static_cast<std::size_t>(i)]))
            ++escapes;
          if (k >= 0) {
            // Mutation: the end box shrunk to 60 % of its width about its midpoint.
            const Interval& b = box[static_cast<std::size_t>(i)];
            const double m = b.mid(), h = 0.3 * b.width();
            if (!inside(Interval(m - h, m + h), ref[q][static_cast<std::size_t>(i)]))
              ++mutated_escapes;
          }
        }
      }
    }
  }
  EXPECT_EQ(escapes, 0);
  EXPECT_GT(mutated_escapes, 0);
  EXPECT_LT(thinnest, 1e-11);
  std::printf(
      "[soundness] thin tubes: %d tubes over 4 s, %ld checks against the 50-digit "
      "reference (margin 1e-20), %ld escapes; end boxes shrunk to 60 %%: %ld escapes; "
      "thinnest end box %.3g\n",
      tubes, checks, escapes, mutated_escapes, thinnest);
}

}  // namespace
}  // namespace vnmpc
