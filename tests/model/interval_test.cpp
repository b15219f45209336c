#include "model/interval.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "model/interval_eigen.h"

namespace vnmpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// x encloses [lo, hi] and is at most `ulps` wider on each side.
::testing::AssertionResult Tight(const Interval& x, double lo, double hi, int ulps = 1) {
  double l = lo, h = hi;
  for (int i = 0; i < ulps; ++i) {
    l = std::nextafter(l, -kInf);
    h = std::nextafter(h, kInf);
  }
  if (x.lo() <= lo && x.hi() >= hi && x.lo() >= l && x.hi() <= h) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << to_string(x) << " is not a tight enclosure of [" << lo << ", " << hi << "]";
}

TEST(Interval, ConstructorRejectsReversedBoundsWithAClearMessage) {
  try {
    const Interval bad(2.0, 1.0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected an interval with lo <= hi, got [2, 1]"),
              std::string::npos)
        << e.what();
  }
}

TEST(Interval, ConstructorRejectsNaNAndInvertedInfinities) {
  EXPECT_THROW(Interval{kNaN}, std::invalid_argument);
  EXPECT_THROW(Interval(0.0, kNaN), std::invalid_argument);
  EXPECT_THROW(Interval(kInf, kInf), std::invalid_argument);
  EXPECT_THROW(Interval(-kInf, -kInf), std::invalid_argument);
  EXPECT_THROW(Interval{kInf}, std::invalid_argument);
  EXPECT_NO_THROW(Interval(-kInf, kInf));
}

TEST(Interval, DecimalConstantsAreEnclosedNotRounded) {
  const Interval tenth = Interval::decimal("0.1");
  EXPECT_LT(tenth.lo(), tenth.hi());
  EXPECT_TRUE(tenth.contains(0.1));
  EXPECT_THROW(Interval::decimal("0.1x"), std::invalid_argument);
  EXPECT_TRUE(Interval::decimal("0").is_point());
  EXPECT_TRUE(Interval::decimal("-2.5e1").is_point());
  EXPECT_EQ(Interval::decimal("0.125"), Interval(0.125));
  EXPECT_EQ(Interval::decimal("1.5E-3").lo() < Interval::decimal("1.5E-3").hi(), true);
  EXPECT_TRUE(Interval::decimal("1.5E-3").contains(1.5e-3));
  EXPECT_TRUE(Interval::decimal("100.000").is_point());
  EXPECT_THROW(Interval::decimal(""), std::invalid_argument);
  const Interval three_tenths = tenth + tenth + tenth;
  EXPECT_TRUE(three_tenths.contains(0.3));
  EXPECT_FALSE(Interval(0.1) + Interval(0.1) + Interval(0.1) == Interval(0.3));
}

TEST(Interval, AdditionIsExactWhenTheSumIsRepresentable) {
  EXPECT_EQ(Interval(1.0, 2.0) + Interval(0.5, 0.25 + 0.5), Interval(1.5, 2.75));
  const Interval s = Interval(1.0) + Interval(1e-30);
  EXPECT_EQ(s.lo(), 1.0);
  EXPECT_EQ(s.hi(), std::nextafter(1.0, 2.0));
}

TEST(Interval, EmptyPropagatesThroughEveryOperation) {
  const Interval e = Interval::empty();
  const Interval x(1.0, 2.0);
  EXPECT_TRUE((e + x).is_empty());
  EXPECT_TRUE((x - e).is_empty());
  EXPECT_TRUE((e * x).is_empty());
  EXPECT_TRUE((x / e).is_empty());
  EXPECT_TRUE(sqr(e).is_empty());
  EXPECT_TRUE(sin(e).is_empty());
  EXPECT_TRUE(exp(e).is_empty());
  EXPECT_TRUE(intersect(x, Interval(3.0, 4.0)).is_empty());
  EXPECT_EQ(hull(e, x), x);
  EXPECT_TRUE(e.subset(x));
}

TEST(Interval, DivisionByAnIntervalContainingZeroFollowsSetSemantics) {
  EXPECT_TRUE((Interval(1.0, 2.0) / Interval(0.0)).is_empty());
  EXPECT_TRUE(Tight(Interval(1.0, 2.0) / Interval(0.0, 4.0), 0.25, kInf));
  EXPECT_TRUE(Tight(Interval(1.0, 2.0) / Interval(-4.0, 0.0), -kInf, -0.25));
  EXPECT_TRUE(Tight(Interval(-2.0, -1.0) / Interval(0.0, 4.0), -kInf, -0.25));
  EXPECT_EQ(Interval(1.0, 2.0) / Interval(-1.0, 1.0), Interval::entire());
  EXPECT_EQ(Interval(-1.0, 1.0) / Interval(0.0, 1.0), Interval::entire());
}

TEST(Interval, MultiplicationTreatsZeroTimesInfinityAsZero) {
  EXPECT_EQ(Interval(0.0) * Interval(-kInf, kInf), Interval(0.0));
  EXPECT_EQ(Interval(0.0, 1.0) * Interval(2.0, kInf), Interval(0.0, kInf));
}

TEST(Interval, SqrtAndLogIntersectTheirDomain) {
  EXPECT_TRUE(Tight(sqrt(Interval(-4.0, 4.0)), 0.0, 2.0));
  EXPECT_TRUE(sqrt(Interval(-4.0, -1.0)).is_empty());
  EXPECT_TRUE(log(Interval(-4.0, 0.0)).is_empty());
  EXPECT_EQ(log(Interval(0.0, 1.0)).lo(), -kInf);
  EXPECT_TRUE(log(Interval(0.0, 1.0)).contains(0.0));
}

TEST(Interval, SquareOfASymmetricIntervalStartsAtZero) {
  EXPECT_TRUE(Tight(sqr(Interval(-3.0, 2.0)), 0.0, 9.0));
  EXPECT_EQ(sqr(Interval(-3.0, 2.0)).lo(), 0.0);
  EXPECT_TRUE(Tight(Interval(-3.0, 2.0) * Interval(-3.0, 2.0), -6.0, 9.0, 2));  // dependency
  EXPECT_TRUE(Tight(pow(Interval(-3.0, 2.0), 2), 0.0, 9.0, 2));
  EXPECT_TRUE(pow(Interval(-2.0, 1.0), 3).contains(-8.0));
  EXPECT_TRUE(pow(Interval(2.0), -2).contains(0.25));
  EXPECT_EQ(pow(Interval(-5.0, 5.0), 0), Interval(1.0));
}

TEST(Interval, TrigonometryFindsInteriorExtrema) {
  const Interval s = sin(Interval(1.0, 2.0));  // contains pi/2
  EXPECT_EQ(s.hi(), 1.0);
  EXPECT_LE(s.lo(), std::sin(1.0));
  const Interval c = cos(Interval(3.0, 3.5));  // contains pi
  EXPECT_EQ(c.lo(), -1.0);
  EXPECT_EQ(sin(Interval(-100.0, 100.0)), Interval(-1.0, 1.0));
  EXPECT_TRUE(sin(pi()).contains(0.0));
  EXPECT_LT(sin(pi()).width(), 1e-15);
  EXPECT_EQ(tan(Interval(1.0, 2.0)), Interval::entire());  // pole at pi/2
  EXPECT_TRUE(tan(Interval(0.5, 1.0)).contains(std::tan(0.75)));
  EXPECT_LE(atan(Interval(-kInf, kInf)).hi(), 1.5707963267948968);
}

TEST(Interval, MidRadWidthAndBisect) {
  const Interval x(1.0, 3.0);
  EXPECT_EQ(x.mid(), 2.0);
  EXPECT_EQ(x.rad(), 1.0);
  EXPECT_EQ(x.width(), 2.0);
  const auto [l, r] = x.bisect();
  EXPECT_EQ(l, Interval(1.0, 2.0));
  EXPECT_EQ(r, Interval(2.0, 3.0));
  EXPECT_EQ(Interval::entire().mid(), 0.0);
  EXPECT_EQ(Interval(-kInf, 0.0).mid(), -std::numeric_limits<double>::max());
  EXPECT_THROW(Interval::empty().bisect(), std::invalid_argument);
  const double big = std::numeric_limits<double>::max();
  EXPECT_TRUE(Interval(-big, big).contains(Interval(-big, big).mid()));
}

TEST(Interval, PrintedIntervalContainsItsValue) {
  const Interval tenth = Interval::decimal("0.1");
  EXPECT_EQ(to_string(Interval(1.0, 2.0), 5), "[9.9999e-1, 2.0001]");
  std::ostringstream os;
  os << tenth;
  EXPECT_EQ(os.str().front(), '[');
  EXPECT_EQ(to_string(Interval::empty()), "[empty]");
  EXPECT_EQ(to_string(Interval::entire()), "[-inf, inf]");
  EXPECT_EQ(format_bound(0.0, false), "0");
}

TEST(Interval, EigenMatrixProductEnclosesThePointProduct) {
  Eigen::Matrix<Interval, 2, 2> a;
  a << Interval(1.0, 1.1), Interval(0.0), Interval(-1.0), Interval(2.0, 2.5);
  Eigen::Matrix<Interval, 2, 1> v;
  v << Interval(1.0), Interval(-1.0, 1.0);
  const Eigen::Matrix<Interval, 2, 1> r = a * v;
  EXPECT_TRUE(r(0).contains(1.05));
  EXPECT_TRUE(r(1).contains(-1.0 + 2.2 * 0.5));
  EXPECT_TRUE(Tight(r(1), -3.5, 1.5, 4));
  EXPECT_TRUE(subset(v, hull(v, r)));
}

}  // namespace
}  // namespace vnmpc
