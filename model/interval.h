#pragma once
// Closed intervals of doubles with rigorous outward rounding.
//
// Guarantee: for every operation op and all reals x in X, y in Y (where the real operation is
// defined), op(x, y) lies in op(X, Y). Results that are sets (division by an interval
// containing zero, sqrt or log of a partly negative interval) are enclosed by their hull; an
// operation with no defined point gives the empty interval. Rounding never relies on the FPU
// rounding mode (see internal/rounding.h); elementary functions rely on glibc's documented
// accuracy, see kLibmUlps.

#include <algorithm>
#include <cmath>
#include <iosfwd>
#include <limits>
#include <string>
#include <string_view>
#include <utility>

#include "model/internal/rounding.h"

namespace vnmpc {

class Interval {
 public:
  /// The point 0 (Eigen and containers need a default).
  constexpr Interval() noexcept = default;

  /// The point v. Throws std::invalid_argument if v is NaN or infinite.
  Interval(double v);  // NOLINT(google-explicit-constructor): intervals mix with doubles.

  /// [lo, hi]. Throws std::invalid_argument on NaN, lo > hi, lo = +inf or hi = -inf.
  Interval(double lo, double hi);

  static Interval empty() noexcept { return unchecked(kNaN, kNaN); }
  static Interval entire() noexcept { return unchecked(-internal::kInf, internal::kInf); }

  /// An interval enclosing the real number written in decimal `text` (e.g. "0.1", "pi" is
  /// not accepted: use pi()). Throws std::invalid_argument when `text` is not a number.
  static Interval decimal(std::string_view text);

  /// Builds [lo, hi] without checks; for code that has already established lo <= hi.
  static constexpr Interval unchecked(double lo, double hi) noexcept {
    Interval r;
    r.lo_ = lo;
    r.hi_ = hi;
    return r;
  }

  double lo() const noexcept { return lo_; }
  double hi() const noexcept { return hi_; }
  bool is_empty() const noexcept { return lo_ != lo_; }
  bool is_bounded() const noexcept { return std::isfinite(lo_) && std::isfinite(hi_); }
  bool is_point() const noexcept { return lo_ == hi_; }

  /// A point of the interval near its centre (0 for the entire line, +-max for half lines).
  double mid() const noexcept;
  /// An upper bound of hi - lo (inf if unbounded, NaN if empty).
  double width() const noexcept { return internal::sub_up(hi_, lo_); }
  /// An upper bound of the distance from mid() to either end.
  double rad() const noexcept;
  /// The largest absolute value, i.e. max(|lo|, |hi|).
  double mag() const noexcept { return std::max(std::fabs(lo_), std::fabs(hi_)); }
  /// The smallest absolute value.
  double mig() const noexcept;

  bool contains(double x) const noexcept { return lo_ <= x && x <= hi_; }
  bool contains_zero() const noexcept { return lo_ <= 0.0 && 0.0 <= hi_; }
  /// This interval is a subset of `other` (the empty set is a subset of everything).
  bool subset(const Interval& other) const noexcept {
    return is_empty() || (other.lo_ <= lo_ && hi_ <= other.hi_);
  }
  /// This interval lies in the interior of `other`.
  bool interior(const Interval& other) const noexcept {
    return is_empty() || ((other.lo_ < lo_ || other.lo_ == -internal::kInf) &&
                          (hi_ < other.hi_ || other.hi_ == internal::kInf));
  }

  /// Halves at mid(): {[lo, m], [m, hi]}. Precondition: not empty.
  std::pair<Interval, Interval> bisect() const;

  Interval operator-() const noexcept { return unchecked(-hi_, -lo_); }
  Interval& operator+=(const Interval& y) noexcept;
  Interval& operator-=(const Interval& y) noexcept;
  Interval& operator*=(const Interval& y) noexcept;
  Interval& operator/=(const Interval& y) noexcept;

  /// Set equality (two empty intervals are equal).
  friend bool operator==(const Interval& x, const Interval& y) noexcept {
    return (x.is_empty() && y.is_empty()) || (x.lo_ == y.lo_ && x.hi_ == y.hi_);
  }

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double lo_ = 0.0;
  double hi_ = 0.0;
};

/// Ulps of error assumed for glibc's exp, log, sin, cos, tan, atan on x86-64. glibc documents
/// at most 1 ulp for these (manual, "Known Maximum Errors in Math Functions"); we step twice
/// that, and tests/model/interval_oracle_test.cpp measures the real error against MPFR.
inline constexpr int kLibmUlps = 2;

/// An enclosure of pi.
Interval pi() noexcept;

inline Interval operator+(const Interval& x, const Interval& y) noexcept {
  return Interval::unchecked(internal::add_down(x.lo(), y.lo()), internal::add_up(x.hi(), y.hi()));
}

inline Interval operator-(const Interval& x, const Interval& y) noexcept {
  return Interval::unchecked(internal::sub_down(x.lo(), y.hi()), internal::sub_up(x.hi(), y.lo()));
}

inline Interval operator*(const Interval& x, const Interval& y) noexcept {
  using internal::mul_down;
  using internal::mul_up;
  const double a = x.lo(), b = x.hi(), c = y.lo(), d = y.hi();
  if (std::isfinite(a) && std::isfinite(b) && std::isfinite(c) && std::isfinite(d)) {
    // Bounded (the common case): branch-free, the extreme corner products bounded outward.
    const double p1 = a * c, p2 = a * d, p3 = b * c, p4 = b * d;
    const double lo = std::min(std::min(p1, p2), std::min(p3, p4));
    const double hi = std::max(std::max(p1, p2), std::max(p3, p4));
    if (std::isfinite(lo) && std::isfinite(hi)) {
      return Interval::unchecked(internal::pred_bound(lo), internal::succ_bound(hi));
    }  // overflow: the exact case analysis below
  }
  if (x.is_empty() || y.is_empty()) return Interval::empty();
  if (a >= 0.0) {
    if (c >= 0.0) return Interval::unchecked(mul_down(a, c), mul_up(b, d));
    if (d <= 0.0) return Interval::unchecked(mul_down(b, c), mul_up(a, d));
    return Interval::unchecked(mul_down(b, c), mul_up(b, d));
  }
  if (b <= 0.0) {
    if (c >= 0.0) return Interval::unchecked(mul_down(a, d), mul_up(b, c));
    if (d <= 0.0) return Interval::unchecked(mul_down(b, d), mul_up(a, c));
    return Interval::unchecked(mul_down(a, d), mul_up(a, c));
  }
  if (c >= 0.0) return Interval::unchecked(mul_down(a, d), mul_up(b, d));
  if (d <= 0.0) return Interval::unchecked(mul_down(b, c), mul_up(a, c));
  return Interval::unchecked(std::min(mul_down(a, d), mul_down(b, c)),
                             std::max(mul_up(a, c), mul_up(b, d)));
}

inline Interval operator*(const Interval& x, double y) noexcept {
  if (x.is_empty() || std::isnan(y)) return Interval::empty();
  if (y >= 0.0) {
    return Interval::unchecked(internal::mul_down(x.lo(), y), internal::mul_up(x.hi(), y));
  }
  return Interval::unchecked(internal::mul_down(x.hi(), y), internal::mul_up(x.lo(), y));
}

inline Interval operator/(const Interval& x, const Interval& y) noexcept {
  using internal::div_down;
  using internal::div_up;
  if (x.is_empty() || y.is_empty()) return Interval::empty();
  const double a = x.lo(), b = x.hi(), c = y.lo(), d = y.hi();
  if (c > 0.0) {
    if (a >= 0.0) return Interval::unchecked(div_down(a, d), div_up(b, c));
    if (b <= 0.0) return Interval::unchecked(div_down(a, c), div_up(b, d));
    return Interval::unchecked(div_down(a, c), div_up(b, c));
  }
  if (d < 0.0) {
    if (a >= 0.0) return Interval::unchecked(div_down(b, d), div_up(a, c));
    if (b <= 0.0) return Interval::unchecked(div_down(b, c), div_up(a, d));
    return Interval::unchecked(div_down(b, d), div_up(a, d));
  }
  // 0 in y.
  if (c == 0.0 && d == 0.0) return Interval::empty();
  if (x.contains_zero()) return Interval::entire();
  if (c == 0.0) {  // y = [0, d], d > 0
    if (a > 0.0) return Interval::unchecked(div_down(a, d), internal::kInf);
    return Interval::unchecked(-internal::kInf, div_up(b, d));
  }
  if (d == 0.0) {  // y = [c, 0], c < 0
    if (a > 0.0) return Interval::unchecked(-internal::kInf, div_up(a, c));
    return Interval::unchecked(div_down(b, c), internal::kInf);
  }
  return Interval::entire();  // c < 0 < d: two half lines, whose hull is everything.
}

inline Interval& Interval::operator+=(const Interval& y) noexcept { return *this = *this + y; }
inline Interval& Interval::operator-=(const Interval& y) noexcept { return *this = *this - y; }
inline Interval& Interval::operator*=(const Interval& y) noexcept { return *this = *this * y; }
inline Interval& Interval::operator/=(const Interval& y) noexcept { return *this = *this / y; }

inline Interval operator+(const Interval& x, double y) noexcept {
  return Interval::unchecked(internal::add_down(x.lo(), y), internal::add_up(x.hi(), y));
}
inline Interval operator+(double x, const Interval& y) noexcept { return y + x; }
inline Interval operator-(const Interval& x, double y) noexcept { return x + (-y); }
inline Interval operator-(double x, const Interval& y) noexcept { return (-y) + x; }
inline Interval operator*(double x, const Interval& y) noexcept { return y * x; }
inline Interval operator/(const Interval& x, double y) noexcept { return x / Interval(y); }
inline Interval operator/(double x, const Interval& y) noexcept { return Interval(x) / y; }

/// The smallest interval containing both (the hull of a union).
Interval hull(const Interval& x, const Interval& y) noexcept;
/// The intersection (empty if disjoint).
Interval intersect(const Interval& x, const Interval& y) noexcept;

Interval sqr(const Interval& x) noexcept;
Interval sqrt(const Interval& x) noexcept;
Interval pow(const Interval& x, int n) noexcept;
Interval exp(const Interval& x) noexcept;
Interval log(const Interval& x) noexcept;
Interval sin(const Interval& x) noexcept;
Interval cos(const Interval& x) noexcept;
Interval tan(const Interval& x) noexcept;
Interval atan(const Interval& x) noexcept;
Interval abs(const Interval& x) noexcept;
Interval min(const Interval& x, const Interval& y) noexcept;
Interval max(const Interval& x, const Interval& y) noexcept;

/// Decimal text "[lo, hi]" whose decimal bounds enclose x (rounded outward), with
/// `digits` significant digits (1..17).
std::string to_string(const Interval& x, int digits = 17);
/// A decimal string <= v (round_up = false) or >= v (true), `digits` significant digits.
std::string format_bound(double v, bool round_up, int digits = 17);

std::ostream& operator<<(std::ostream& os, const Interval& x);

}  // namespace vnmpc
