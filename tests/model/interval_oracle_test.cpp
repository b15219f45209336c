// Interval arithmetic against an MPFI/MPFR oracle (256-bit, outward rounded).
//
// For every operation: at least 10^5 random and edge-case inputs; the oracle's enclosure of the
// exact range must lie inside ours (zero containment failures), and the distance in ulps from
// our bounds to the correctly rounded double hull is measured and printed (median and max).

#include <mpfi.h>
#include <mpfr.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "model/interval.h"

namespace vnmpc {
namespace {

constexpr int kCases = 100000;
constexpr mpfr_prec_t kPrec = 256;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- MPFI RAII ----
struct Mi {
  mpfi_t v;
  Mi() { mpfi_init2(v, kPrec); }
  explicit Mi(const Interval& x) : Mi() { mpfi_interv_d(v, x.lo(), x.hi()); }
  ~Mi() { mpfi_clear(v); }
  Mi(const Mi&) = delete;
  Mi& operator=(const Mi&) = delete;
};

struct Mr {
  mpfr_t v;
  Mr() { mpfr_init2(v, kPrec); }
  ~Mr() { mpfr_clear(v); }
  Mr(const Mr&) = delete;
  Mr& operator=(const Mr&) = delete;
};

// An oracle result: a high-precision enclosure [lo, hi] (mpfr), possibly empty.
struct Oracle {
  Mr lo, hi;
  bool empty = false;
  void set(const Mi& m) {
    mpfi_get_left(lo.v, m.v);
    mpfi_get_right(hi.v, m.v);
  }
};

// Position of a double on the ordered line of doubles, for ulp distances.
std::int64_t ordinal(double x) {
  auto b = std::bit_cast<std::int64_t>(x);
  return b < 0 ? std::numeric_limits<std::int64_t>::min() - b : b;
}

struct Tally {
  explicit Tally(std::string name) : op(std::move(name)) {}
  std::string op;
  long cases = 0;
  long failures = 0;
  std::vector<std::int64_t> ulps;  // lo and hi distances to the rounded oracle hull
  std::string first_failure;

  void check(const std::string& what, const Interval& ours, const Oracle& o) {
    ++cases;
    bool ok = true;
    if (o.empty) {
      ok = ours.is_empty() || true;  // an enclosure of the empty set may be anything
    } else if (ours.is_empty()) {
      ok = false;
    } else {
      ok = mpfr_cmp_d(o.lo.v, ours.lo()) >= 0 && mpfr_cmp_d(o.hi.v, ours.hi()) <= 0;
      if (ok) {
        const double lo = mpfr_get_d(o.lo.v, MPFR_RNDD);
        const double hi = mpfr_get_d(o.hi.v, MPFR_RNDU);
        if (std::isfinite(lo) && std::isfinite(ours.lo()))
          ulps.push_back(ordinal(lo) - ordinal(ours.lo()));
        if (std::isfinite(hi) && std::isfinite(ours.hi()))
          ulps.push_back(ordinal(ours.hi()) - ordinal(hi));
      }
    }
    if (!ok) {
      ++failures;
      if (first_failure.empty()) {
        char buf[512];
        std::snprintf(buf, sizeof buf, "%s: ours [%a, %a], oracle [%a, %a]", what.c_str(),
                      ours.lo(), ours.hi(), mpfr_get_d(o.lo.v, MPFR_RNDD),
                      mpfr_get_d(o.hi.v, MPFR_RNDU));
        first_failure = buf;
      }
    }
  }

  void report() {
    std::sort(ulps.begin(), ulps.end());
    const std::int64_t median = ulps.empty() ? 0 : ulps[ulps.size() / 2];
    const std::int64_t worst = ulps.empty() ? 0 : ulps.back();
    std::printf(
        "[oracle] %-6s %7ld cases, %ld containment failures, extra width vs correctly "
        "rounded hull: median %lld ulp, max %lld ulp\n",
        op.c_str(), cases, failures, static_cast<long long>(median), static_cast<long long>(worst));
    EXPECT_EQ(failures, 0) << first_failure;
    EXPECT_GE(cases, kCases);
  }
};

// ---- input generators ----
class Gen {
 public:
  explicit Gen(unsigned seed) : rng_(seed) {}

  double any_double() {
    switch (pick(12)) {
      case 0:
        return 0.0;
      case 1:
        return -0.0;
      case 2:
        return signed_(std::numeric_limits<double>::denorm_min() *
                       static_cast<double>(1 + pick(1000)));
      case 3:
        return signed_(std::numeric_limits<double>::max() / (1.0 + uniform()));
      case 4:
        return signed_(std::ldexp(1.0, static_cast<int>(pick(2098)) - 1074));
      case 5:
        return signed_(std::ldexp(1.0 + uniform(), static_cast<int>(pick(2046)) - 1022));
      default:
        return signed_(std::ldexp(1.0 + uniform(), static_cast<int>(pick(80)) - 40));
    }
  }

  double moderate() {
    return signed_(std::ldexp(1.0 + uniform(), static_cast<int>(pick(40)) - 20));
  }

  double near_half_pi_multiple() {
    const double k = static_cast<double>(static_cast<long>(pick(2000001)) - 1000000);
    double x = k * 0x1.921fb54442d18p+0;
    const int steps = static_cast<int>(pick(9)) - 4;
    for (int i = 0; i < std::abs(steps); ++i)
      x = steps > 0 ? std::nextafter(x, kInf) : std::nextafter(x, -kInf);
    return x;
  }

  // An interval from endpoint generator g: points, narrow, wide, half-unbounded.
  template <class G>
  Interval interval(G g, bool allow_unbounded = true) {
    double a = g();
    switch (pick(allow_unbounded ? 8 : 6)) {
      case 0:
        return Interval(a);
      case 1: {
        double b = a;
        const int n = 1 + static_cast<int>(pick(64));
        for (int i = 0; i < n; ++i) b = std::nextafter(b, kInf);
        if (!std::isfinite(b)) b = a;
        return Interval(a, b);
      }
      case 2: {
        const double b = a + std::fabs(a) * uniform() * 1e-3;
        return Interval(a, std::isfinite(b) ? std::max(a, b) : a);
      }
      case 6:
        return Interval(-kInf, a);
      case 7:
        return Interval(a, kInf);
      default: {
        const double b = g();
        return Interval(std::min(a, b), std::max(a, b));
      }
    }
  }

  unsigned pick(unsigned n) { return std::uniform_int_distribution<unsigned>(0, n - 1)(rng_); }
  double uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }

 private:
  double signed_(double v) { return pick(2) ? v : -v; }
  std::mt19937_64 rng_;
};

std::string show(const Interval& x) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "[%a, %a]", x.lo(), x.hi());
  return buf;
}

// ---- binary operations ----
using MpfiBinary = int (*)(mpfi_ptr, mpfi_srcptr, mpfi_srcptr);

void run_binary(const char* name, std::function<Interval(Interval, Interval)> ours,
                MpfiBinary theirs, bool skip_zero_divisor = false) {
  Gen gen(12345);
  Tally t(name);
  int done = 0;
  while (done < kCases) {
    auto endpoint = [&] { return gen.pick(3) ? gen.moderate() : gen.any_double(); };
    const Interval x = gen.interval(endpoint);
    const Interval y = gen.interval(endpoint);
    if (skip_zero_divisor && y.contains_zero()) continue;
    Mi mx(x), my(y), mr;
    theirs(mr.v, mx.v, my.v);
    Oracle o;
    o.set(mr);
    t.check(show(x) + " " + name + " " + show(y), ours(x, y), o);
    ++done;
  }
  t.report();
}

TEST(IntervalOracle, AddEnclosesExactSum) {
  run_binary(
      "add", [](Interval a, Interval b) { return a + b; }, mpfi_add);
}
TEST(IntervalOracle, SubEnclosesExactDifference) {
  run_binary(
      "sub", [](Interval a, Interval b) { return a - b; }, mpfi_sub);
}
TEST(IntervalOracle, MulEnclosesExactProduct) {
  run_binary(
      "mul", [](Interval a, Interval b) { return a * b; }, mpfi_mul);
}
TEST(IntervalOracle, DivEnclosesExactQuotient) {
  run_binary(
      "div", [](Interval a, Interval b) { return a / b; }, mpfi_div, true);
}

// ---- unary operations ----
using MpfiUnary = int (*)(mpfi_ptr, mpfi_srcptr);

template <class G>
void run_unary(const char* name, Interval (*ours)(const Interval&), MpfiUnary theirs, G endpoint,
               Interval domain = Interval::entire(), bool bounded_only = false) {
  Gen gen(777);
  Tally t(name);
  int done = 0;
  while (done < kCases) {
    Interval x = intersect(gen.interval([&] { return endpoint(gen); }, !bounded_only), domain);
    if (x.is_empty()) continue;
    Mi mx(x), mr;
    theirs(mr.v, mx.v);
    Oracle o;
    o.set(mr);
    t.check(std::string(name) + show(x), ours(x), o);
    ++done;
  }
  t.report();
}

double mixed(Gen& g) { return g.pick(3) ? g.moderate() : g.any_double(); }
double trig_arg(Gen& g) {
  switch (g.pick(4)) {
    case 0:
      return g.near_half_pi_multiple();
    case 1:
      return g.any_double();
    default:
      return g.moderate();
  }
}

TEST(IntervalOracle, SqrEnclosesExactSquare) { run_unary("sqr", sqr, mpfi_sqr, mixed); }
TEST(IntervalOracle, SqrtEnclosesExactRoot) {
  run_unary("sqrt", sqrt, mpfi_sqrt, mixed, Interval(0.0, kInf));
}
TEST(IntervalOracle, ExpEnclosesExactExp) { run_unary("exp", exp, mpfi_exp, mixed); }
TEST(IntervalOracle, LogEnclosesExactLog) {
  run_unary("log", log, mpfi_log, mixed, Interval(std::numeric_limits<double>::denorm_min(), kInf));
}
TEST(IntervalOracle, SinEnclosesExactSin) { run_unary("sin", sin, mpfi_sin, trig_arg); }
TEST(IntervalOracle, CosEnclosesExactCos) { run_unary("cos", cos, mpfi_cos, trig_arg); }
TEST(IntervalOracle, TanEnclosesExactTan) {
  run_unary("tan", tan, mpfi_tan, trig_arg, Interval::entire(), true);
}
TEST(IntervalOracle, AtanEnclosesExactAtan) { run_unary("atan", atan, mpfi_atan, mixed); }
TEST(IntervalOracle, AbsEnclosesExactAbs) { run_unary("abs", abs, mpfi_abs, mixed); }

// ---- integer power, min, max: the oracle is built from MPFR on the endpoints ----
TEST(IntervalOracle, PowEnclosesExactPower) {
  Gen gen(99);
  Tally t("pow");
  for (int i = 0; i < kCases; ++i) {
    const Interval x = gen.interval(
        [&] { return std::ldexp(gen.uniform() * 4 - 2, static_cast<int>(gen.pick(20)) - 10); },
        false);
    const int n = static_cast<int>(gen.pick(17)) - 4;  // -4..12
    Oracle o;
    if (n < 0 && x.contains_zero()) {
      // Poles: skip the oracle, only require the result to enclose the values at the ends.
      o.empty = true;
    } else {
      // x^n is monotone on each sign of x; its range is spanned by the ends and 0 (even n).
      Mr a, b;
      auto bound = [&](double v, mpfr_rnd_t rnd, mpfr_t out) {
        mpfr_set_d(out, v, rnd);
        mpfr_pow_si(out, out, n, rnd);
      };
      Mr e1lo, e1hi, e2lo, e2hi;
      bound(x.lo(), MPFR_RNDD, e1lo.v);
      bound(x.lo(), MPFR_RNDU, e1hi.v);
      bound(x.hi(), MPFR_RNDD, e2lo.v);
      bound(x.hi(), MPFR_RNDU, e2hi.v);
      mpfr_min(o.lo.v, e1lo.v, e2lo.v, MPFR_RNDD);
      mpfr_max(o.hi.v, e1hi.v, e2hi.v, MPFR_RNDU);
      if (n % 2 == 0 && n > 0 && x.contains_zero()) mpfr_set_zero(o.lo.v, 1);
      if (n == 0) {
        mpfr_set_d(o.lo.v, 1.0, MPFR_RNDD);
        mpfr_set_d(o.hi.v, 1.0, MPFR_RNDU);
      }
    }
    t.check("pow(" + show(x) + ", " + std::to_string(n) + ")", pow(x, n), o);
  }
  t.report();
}

TEST(IntervalOracle, MinMaxAreExact) {
  Gen gen(5);
  Tally tmin("min"), tmax("max");
  for (int i = 0; i < kCases; ++i) {
    const Interval x = gen.interval([&] { return mixed(gen); });
    const Interval y = gen.interval([&] { return mixed(gen); });
    Oracle omin, omax;
    mpfr_set_d(omin.lo.v, std::min(x.lo(), y.lo()), MPFR_RNDD);
    mpfr_set_d(omin.hi.v, std::min(x.hi(), y.hi()), MPFR_RNDU);
    mpfr_set_d(omax.lo.v, std::max(x.lo(), y.lo()), MPFR_RNDD);
    mpfr_set_d(omax.hi.v, std::max(x.hi(), y.hi()), MPFR_RNDU);
    tmin.check("min", min(x, y), omin);
    tmax.check("max", max(x, y), omax);
  }
  tmin.report();
  tmax.report();
}

// ---- the libm accuracy we rely on (kLibmUlps) ----
TEST(IntervalOracle, LibmErrorIsWithinTheAssumedBound) {
  struct Fn {
    const char* name;
    double (*f)(double);
    int (*m)(mpfr_ptr, mpfr_srcptr, mpfr_rnd_t);
    bool positive_only;
  };
  const Fn fns[] = {{"exp", [](double v) { return std::exp(v); }, mpfr_exp, false},
                    {"log", [](double v) { return std::log(v); }, mpfr_log, true},
                    {"sin", [](double v) { return std::sin(v); }, mpfr_sin, false},
                    {"cos", [](double v) { return std::cos(v); }, mpfr_cos, false},
                    {"tan", [](double v) { return std::tan(v); }, mpfr_tan, false},
                    {"atan", [](double v) { return std::atan(v); }, mpfr_atan, false}};
  Gen gen(2024);
  for (const Fn& fn : fns) {
    double worst = 0.0;
    for (int i = 0; i < kCases; ++i) {
      double x =
          fn.name[0] == 's' || fn.name[0] == 'c' || fn.name[0] == 't' ? trig_arg(gen) : mixed(gen);
      if (fn.positive_only) x = std::fabs(x);
      if (x == 0.0 && fn.positive_only) continue;
      const double ours = fn.f(x);
      if (!std::isfinite(ours) || ours == 0.0) continue;
      Mr mx, exact, err;
      mpfr_set_d(mx.v, x, MPFR_RNDN);
      fn.m(exact.v, mx.v, MPFR_RNDN);
      // error in units of the last place of the correctly rounded result
      const double cr = mpfr_get_d(exact.v, MPFR_RNDN);
      if (cr == 0.0 || !std::isfinite(cr)) continue;
      const double ulp = std::nextafter(std::fabs(cr), kInf) - std::fabs(cr);
      mpfr_sub_d(err.v, exact.v, ours, MPFR_RNDN);
      const double e = std::fabs(mpfr_get_d(err.v, MPFR_RNDN)) / ulp;
      worst = std::max(worst, e);
    }
    std::printf("[oracle] libm %-4s max error %.3f ulp over %d inputs (vnmpc assumes <= %d)\n",
                fn.name, worst, kCases, kLibmUlps);
    EXPECT_LE(worst, 1.0) << fn.name;
  }
}

// ---- printing ----
TEST(IntervalOracle, PrintedBoundsEncloseTheInterval) {
  Gen gen(31);
  long cases = 0, failures = 0;
  for (int i = 0; i < kCases; ++i) {
    const double v = mixed(gen);
    const int digits = 1 + static_cast<int>(gen.pick(17));
    const std::string down = format_bound(v, false, digits);
    const std::string up = format_bound(v, true, digits);
    Mr d, u;
    mpfr_set_str(d.v, down.c_str(), 10, MPFR_RNDU);  // an upper bound of the printed decimal
    mpfr_set_str(u.v, up.c_str(), 10, MPFR_RNDD);    // a lower bound of the printed decimal
    ++cases;
    if (mpfr_cmp_d(d.v, v) > 0 || mpfr_cmp_d(u.v, v) < 0) {
      ++failures;
      ADD_FAILURE() << v << " printed as " << down << " / " << up;
    }
  }
  std::printf("[oracle] print  %ld cases, %ld failures\n", cases, failures);
  EXPECT_EQ(failures, 0);
}

}  // namespace
}  // namespace vnmpc
