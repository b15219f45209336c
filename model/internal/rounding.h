#pragma once
// Directed rounding without touching the FPU rounding mode.
//
// Every helper computes the IEEE-754 round-to-nearest result and, where it may be inexact,
// steps one unit in the last place outward. Because round-to-nearest is within half an ulp of
// the exact value, the exact value lies strictly between the neighbours of the computed result,
// so one step is always enough. This relies on: binary64 arithmetic in round-to-nearest (the
// C++ default, never changed by vnmpc), no x87 excess precision (x86-64 uses SSE2), and no
// contraction of a*b+c into an FMA (the build passes -ffp-contract=off). It does not depend on
// the optimiser preserving a rounding mode, which is why it is correct at -O0 and -O3 alike.
//
// Addition and subtraction use Knuth's TwoSum to learn the sign of the rounding error, so they
// are exact (correctly rounded outward); products, quotients and square roots step
// unconditionally (at most one ulp wider than correctly rounded).

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace vnmpc::internal {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kMax = std::numeric_limits<double>::max();

/// The smallest double strictly greater than x (x for +inf and NaN; -max for -inf).
inline double next_up(double x) noexcept {
  if (!(x < kInf)) return x;
  if (x == 0.0) return std::numeric_limits<double>::denorm_min();
  auto bits = std::bit_cast<std::int64_t>(x);
  bits += (x > 0.0) ? 1 : -1;
  return std::bit_cast<double>(bits);
}

/// The largest double strictly smaller than x.
inline double next_down(double x) noexcept { return -next_up(-x); }

/// An upper bound of the successor of a finite x, without branches: x + (2^-52 |x| + eta).
/// 2^-52 |x| >= ulp(x) for normal x and eta = ulp for subnormals, so by monotonicity of
/// rounding the sum rounds to at least succ(x) (and at most two ulps above x).
inline double succ_bound(double x) noexcept {
  return x + (0x1p-52 * std::fabs(x) + std::numeric_limits<double>::denorm_min());
}

/// A lower bound of the predecessor of a finite x.
inline double pred_bound(double x) noexcept {
  return x - (0x1p-52 * std::fabs(x) + std::numeric_limits<double>::denorm_min());
}

/// Lower bound of a+b: TwoSum gives the exact rounding error, and the result steps down only
/// when the rounded sum is above the exact one.
inline double add_down(double a, double b) noexcept {
  const double s = a + b;
  if (!std::isfinite(s)) {
    // Finite operands overflowing to +inf: the exact sum is at least max.
    return (s == kInf && a != kInf && b != kInf) ? kMax : s;
  }
  const double bb = s - a;
  const double err = (a - (s - bb)) + (b - bb);
  if (!std::isfinite(err)) return next_down(s);
  const double stepped = pred_bound(s);
  return err < 0.0 ? stepped : s;
}

/// Upper bound of a+b (exact: the smallest double >= a+b).
inline double add_up(double a, double b) noexcept { return -add_down(-a, -b); }

inline double sub_down(double a, double b) noexcept { return add_down(a, -b); }
inline double sub_up(double a, double b) noexcept { return add_up(a, -b); }

/// Lower bound of a*b, with 0 * inf taken as 0 (interval endpoint convention).
inline double mul_down(double a, double b) noexcept {
  if (a == 0.0 || b == 0.0) return 0.0;
  return next_down(a * b);
}

inline double mul_up(double a, double b) noexcept {
  if (a == 0.0 || b == 0.0) return 0.0;
  return next_up(a * b);
}

/// Lower bound of a/b for b != 0 (callers never pass inf/inf).
inline double div_down(double a, double b) noexcept {
  if (a == 0.0) return 0.0;
  return next_down(a / b);
}

inline double div_up(double a, double b) noexcept {
  if (a == 0.0) return 0.0;
  return next_up(a / b);
}

/// Lower bound of sqrt(x) for x >= 0 (IEEE sqrt is correctly rounded).
inline double sqrt_down(double x) noexcept {
  const double s = std::sqrt(x);
  return s > 0.0 ? next_down(s) : 0.0;
}

inline double sqrt_up(double x) noexcept { return next_up(std::sqrt(x)); }

/// x stepped n ulps down / up.
inline double step_down(double x, int n) noexcept {
  for (int i = 0; i < n; ++i) x = next_down(x);
  return x;
}

inline double step_up(double x, int n) noexcept {
  for (int i = 0; i < n; ++i) x = next_up(x);
  return x;
}

}  // namespace vnmpc::internal
