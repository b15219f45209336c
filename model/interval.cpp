#include "model/interval.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <ostream>
#include <stdexcept>

namespace vnmpc {

using internal::kInf;
using internal::kMax;

namespace {

// Joins the parts of a message (std::string's operator+ trips GCC 12's -Wrestrict, PR 105329).
template <class... Parts>
std::string join(const Parts&... parts) {
  std::string out;
  (out.append(parts), ...);
  return out;
}

[[noreturn]] void precondition(const std::string& what) { throw std::invalid_argument(what); }

std::string show(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Enclosure of f(x) for a libm function with at most kLibmUlps of error.
Interval libm_point(double fx) noexcept {
  return Interval::unchecked(internal::step_down(fx, kLibmUlps), internal::step_up(fx, kLibmUlps));
}

Interval clamp_unit(const Interval& x) noexcept {
  return Interval::unchecked(std::max(x.lo(), -1.0), std::min(x.hi(), 1.0));
}

// sin or cos of [a, b] with b - a <= 1.01, from the enclosures of f and its derivative at the
// ends. Since the width is below pi/2, the derivative has at most one (simple) zero in [a, b]:
// equal strict signs at the ends mean f is monotone there. Otherwise f may have an extremum
// inside, whose value is +1 or -1 with the sign f has at the ends (|f| >= 1 - (1 - cos 1.01) > 0.5
// within 1.01 of an extremum).
template <class F, class DF>
Interval periodic_piece(double a, double b, F f, DF df) noexcept {
  const Interval fa = clamp_unit(libm_point(f(a)));
  const Interval fb = clamp_unit(libm_point(f(b)));
  const Interval da = libm_point(df(a));
  const Interval db = libm_point(df(b));
  double lo = std::min(fa.lo(), fb.lo());
  double hi = std::max(fa.hi(), fb.hi());
  const bool monotone = (da.lo() > 0.0 && db.lo() > 0.0) || (da.hi() < 0.0 && db.hi() < 0.0);
  if (!monotone) {
    if (fa.lo() > 0.0 || fb.lo() > 0.0) hi = 1.0;
    if (fa.hi() < 0.0 || fb.hi() < 0.0) lo = -1.0;
    if (fa.contains_zero() && fb.contains_zero()) {  // cannot happen for width <= 1.01; be safe.
      lo = -1.0;
      hi = 1.0;
    }
  }
  return Interval::unchecked(lo, hi);
}

template <class F, class DF>
Interval periodic(const Interval& x, F f, DF df) noexcept {
  if (x.is_empty()) return x;
  if (!x.is_bounded()) return Interval::unchecked(-1.0, 1.0);
  const double w = x.width();
  if (w > 6.28) return Interval::unchecked(-1.0, 1.0);
  Interval result = Interval::empty();
  double t = x.lo();
  while (true) {
    const double next = std::min(x.hi(), t + 1.0);
    if (!(next > t) && next != x.hi()) return Interval::unchecked(-1.0, 1.0);  // huge arguments
    result = hull(result, periodic_piece(t, next, f, df));
    if (next >= x.hi()) break;
    t = next;
  }
  return result;
}

// True if the decimal `text` (already known to parse as v) equals v exactly. Conservative: false
// when unsure (then the caller encloses v by its neighbours).
bool decimal_is_exact(const std::string& text, double v) {
  std::size_t i = 0;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
  std::string digits;
  int exponent = 0;
  bool seen_point = false;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (c >= '0' && c <= '9') {
      if (!(digits.empty() && c == '0')) digits.push_back(c);
      if (seen_point) --exponent;
    } else if (c == '.' && !seen_point) {
      seen_point = true;
    } else {
      break;
    }
  }
  if (i < text.size()) {
    if (text[i] != 'e' && text[i] != 'E') return false;
    char* end = nullptr;
    const long e = std::strtol(text.c_str() + i + 1, &end, 10);
    if (*end != '\0' || e > 400 || e < -400) return false;
    exponent += static_cast<int>(e);
  }
  while (!digits.empty() && digits.back() == '0') {
    digits.pop_back();
    ++exponent;
  }
  if (digits.empty()) return v == 0.0;
  if (digits.size() > 18) return false;
  std::uint64_t m = std::stoull(digits);
  constexpr std::uint64_t kExact = std::uint64_t{1} << 53;
  if (exponent >= 0) {
    for (int k = 0; k < exponent; ++k) {
      if (m > kExact) return false;
      m *= 10;
    }
    return m <= kExact && static_cast<double>(m) == std::fabs(v);
  }
  const int f = -exponent;
  if (f > 27) return false;
  std::uint64_t five = 1;
  for (int k = 0; k < f; ++k) five *= 5;
  if (m % five != 0) return false;
  m /= five;
  return m <= kExact && std::ldexp(static_cast<double>(m), -f) == std::fabs(v);
}

std::uint64_t power_of_ten(int n) {
  std::uint64_t p = 1;
  for (int i = 0; i < n; ++i) p *= 10;
  return p;
}

}  // namespace

Interval::Interval(double v) : lo_(v), hi_(v) {
  if (!std::isfinite(v))
    precondition(join("expected a finite number for a point interval, got ", show(v)));
}

Interval::Interval(double lo, double hi) : lo_(lo), hi_(hi) {
  if (std::isnan(lo) || std::isnan(hi) || lo > hi || lo == kInf || hi == -kInf) {
    precondition(join("expected an interval with lo <= hi, got [", show(lo), ", ", show(hi), "]"));
  }
}

Interval Interval::decimal(std::string_view text) {
  const std::string s(text);
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || std::isnan(v)) {
    precondition(join("expected a decimal number, got '", s, "'"));
  }
  if (decimal_is_exact(s, v)) return Interval(v);
  // strtod rounds to nearest, so the real value lies between the neighbours of v.
  return unchecked(internal::next_down(v), internal::next_up(v));
}

double Interval::mid() const noexcept {
  if (is_empty()) return lo_;
  if (lo_ == -kInf) return hi_ == kInf ? 0.0 : -kMax;
  if (hi_ == kInf) return kMax;
  const double m = 0.5 * lo_ + 0.5 * hi_;
  return std::min(std::max(m, lo_), hi_);
}

double Interval::rad() const noexcept {
  const double m = mid();
  return std::max(internal::sub_up(m, lo_), internal::sub_up(hi_, m));
}

double Interval::mig() const noexcept {
  if (contains_zero()) return 0.0;
  return std::min(std::fabs(lo_), std::fabs(hi_));
}

std::pair<Interval, Interval> Interval::bisect() const {
  if (is_empty()) precondition("expected a non-empty interval to bisect, got the empty interval");
  const double m = mid();
  return {unchecked(lo_, m), unchecked(m, hi_)};
}

Interval pi() noexcept {
  constexpr double kPiLo = 0x1.921fb54442d18p+1;  // the double just below pi
  return Interval::unchecked(kPiLo, internal::next_up(kPiLo));
}

Interval hull(const Interval& x, const Interval& y) noexcept {
  if (x.is_empty()) return y;
  if (y.is_empty()) return x;
  return Interval::unchecked(std::min(x.lo(), y.lo()), std::max(x.hi(), y.hi()));
}

Interval intersect(const Interval& x, const Interval& y) noexcept {
  if (x.is_empty() || y.is_empty()) return Interval::empty();
  const double lo = std::max(x.lo(), y.lo());
  const double hi = std::min(x.hi(), y.hi());
  if (lo > hi) return Interval::empty();
  return Interval::unchecked(lo, hi);
}

Interval sqr(const Interval& x) noexcept {
  if (x.is_empty()) return x;
  const double lo = x.mig();
  const double hi = x.mag();
  return Interval::unchecked(internal::mul_down(lo, lo), internal::mul_up(hi, hi));
}

Interval sqrt(const Interval& x) noexcept {
  const Interval d = intersect(x, Interval::unchecked(0.0, kInf));
  if (d.is_empty()) return d;
  return Interval::unchecked(internal::sqrt_down(d.lo()), internal::sqrt_up(d.hi()));
}

namespace {
// Bounds of v^n for v >= 0 and n >= 1 by square-and-multiply with directed rounding.
double pow_pos(double v, int n, bool up) noexcept {
  double result = 1.0;
  double base = v;
  while (n > 0) {
    if (n & 1) result = up ? internal::mul_up(result, base) : internal::mul_down(result, base);
    n >>= 1;
    if (n > 0) base = up ? internal::mul_up(base, base) : internal::mul_down(base, base);
  }
  return result;
}
}  // namespace

Interval pow(const Interval& x, int n) noexcept {
  if (x.is_empty()) return x;
  if (n == 0) return Interval::unchecked(1.0, 1.0);
  if (n < 0) return Interval(1.0) / pow(x, -n);
  const double m = x.mig();
  const double M = x.mag();
  if (n % 2 == 0) return Interval::unchecked(pow_pos(m, n, false), pow_pos(M, n, true));
  // Odd n: monotone increasing.
  const auto odd = [n](double v, bool up) {
    return v >= 0.0 ? pow_pos(v, n, up) : -pow_pos(-v, n, !up);
  };
  return Interval::unchecked(odd(x.lo(), false), odd(x.hi(), true));
}

Interval exp(const Interval& x) noexcept {
  if (x.is_empty()) return x;
  const double lo = x.lo() == -kInf ? 0.0 : std::max(0.0, libm_point(std::exp(x.lo())).lo());
  const double hi = x.hi() == kInf ? kInf : libm_point(std::exp(x.hi())).hi();
  return Interval::unchecked(lo, hi);
}

Interval log(const Interval& x) noexcept {
  const Interval d = intersect(x, Interval::unchecked(0.0, kInf));
  if (d.is_empty() || d.hi() == 0.0) return Interval::empty();
  const double lo = d.lo() == 0.0 ? -kInf : libm_point(std::log(d.lo())).lo();
  const double hi = d.hi() == kInf ? kInf : libm_point(std::log(d.hi())).hi();
  return Interval::unchecked(lo, hi);
}

Interval sin(const Interval& x) noexcept {
  return periodic(
      x, [](double v) { return std::sin(v); }, [](double v) { return std::cos(v); });
}

Interval cos(const Interval& x) noexcept {
  return periodic(
      x, [](double v) { return std::cos(v); }, [](double v) { return -std::sin(v); });
}

Interval tan(const Interval& x) noexcept {
  if (x.is_empty()) return x;
  if (!x.is_bounded() || x.width() >= 3.0) return Interval::entire();
  // Width < pi: cos has at most one simple zero in x, so equal strict signs of cos at the ends
  // rule out a pole and tan is increasing on x.
  const Interval ca = libm_point(std::cos(x.lo()));
  const Interval cb = libm_point(std::cos(x.hi()));
  const bool no_pole = (ca.lo() > 0.0 && cb.lo() > 0.0) || (ca.hi() < 0.0 && cb.hi() < 0.0);
  if (!no_pole) return Interval::entire();
  return Interval::unchecked(libm_point(std::tan(x.lo())).lo(), libm_point(std::tan(x.hi())).hi());
}

Interval atan(const Interval& x) noexcept {
  if (x.is_empty()) return x;
  const double half_pi_hi = internal::next_up(0x1.921fb54442d18p+0);
  const double lo = std::max(-half_pi_hi, libm_point(std::atan(x.lo())).lo());
  const double hi = std::min(half_pi_hi, libm_point(std::atan(x.hi())).hi());
  return Interval::unchecked(lo, hi);
}

Interval abs(const Interval& x) noexcept {
  if (x.is_empty()) return x;
  return Interval::unchecked(x.mig(), x.mag());
}

Interval min(const Interval& x, const Interval& y) noexcept {
  if (x.is_empty() || y.is_empty()) return Interval::empty();
  return Interval::unchecked(std::min(x.lo(), y.lo()), std::min(x.hi(), y.hi()));
}

Interval max(const Interval& x, const Interval& y) noexcept {
  if (x.is_empty() || y.is_empty()) return Interval::empty();
  return Interval::unchecked(std::max(x.lo(), y.lo()), std::max(x.hi(), y.hi()));
}

std::string format_bound(double v, bool round_up, int digits) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == 0.0) return "0";
  digits = std::clamp(digits, 1, 17);
  // glibc's printf rounds correctly to nearest; one unit in the last printed digit outward
  // then bounds v from the wanted side.
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*e", digits - 1, std::fabs(v));
  std::uint64_t mantissa = 0;
  int exponent = 0;
  {
    const char* p = buf;
    for (; *p != 'e'; ++p) {
      if (*p >= '0' && *p <= '9') mantissa = mantissa * 10 + static_cast<std::uint64_t>(*p - '0');
    }
    exponent = std::atoi(p + 1) - (digits - 1);  // |v| ~ mantissa * 10^exponent
  }
  const bool grow_magnitude = (v > 0) == round_up;
  if (!grow_magnitude && digits > 1 && mantissa == power_of_ten(digits - 1)) {
    // 1.0000e5 rounded down: 9.9999e4 keeps the requested digits (9.999e4 would lose one).
    mantissa = mantissa * 10 - 1;
    exponent -= 1;
  } else {
    mantissa = grow_magnitude ? mantissa + 1 : mantissa - 1;
  }
  if (mantissa == 0) return "0";
  // Scientific form with one leading digit.
  std::string digits_str = std::to_string(mantissa);
  const int exp10 = exponent + static_cast<int>(digits_str.size()) - 1;
  while (digits_str.size() > 1 && digits_str.back() == '0') digits_str.pop_back();
  char out[64];
  const int n = static_cast<int>(digits_str.size());
  std::snprintf(out, sizeof out, "%s%c%s%.*s", v < 0 ? "-" : "", digits_str[0], n > 1 ? "." : "",
                n - 1, digits_str.c_str() + 1);
  std::string result(out);
  if (exp10 != 0) result.append("e").append(std::to_string(exp10));
  return result;
}

std::string to_string(const Interval& x, int digits) {
  if (x.is_empty()) return "[empty]";
  return join("[", format_bound(x.lo(), false, digits), ", ", format_bound(x.hi(), true, digits),
              "]");
}

std::ostream& operator<<(std::ostream& os, const Interval& x) { return os << to_string(x); }

}  // namespace vnmpc
