#include "model/internal/affine_taylor.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "model/internal/rounding.h"

namespace vnmpc::internal {

namespace {

constexpr double kU = 0x1p-52;  // twice the unit roundoff: a factor two of margin throughout
constexpr double kTiny = std::numeric_limits<double>::denorm_min();

// An upper bound of a non-negative quantity computed in round-to-nearest with at most `ops`
// roundings, each of relative error <= u: (1 + u)^ops <= 1 + (ops + 1) u, and the factor's
// own rounding and a factor two of margin are covered by (ops + 2) 2u; kTiny covers underflow.
inline double inflate(double x, double ops) { return x * (1.0 + (ops + 2.0) * kU) + 4.0 * kTiny; }

// A mutable affine form in the evaluator's storage.
struct Form {
  double* c;
  double* l;
  double* r;
};

// Sums of products of affine forms  sum_t w_t x_t y_t,  accumulated in round-to-nearest.
//
// For x = xc + X, y = yc + Y (X, Y the deviations, |X| <= rad x): x y = xc yc + xc Y + yc X + X Y.
// The centre and the linear coefficients are summed in round-to-nearest; their rounding errors
// are below gamma times the sum of the magnitudes of their terms (each term has at most two
// roundings, the sums at most T additions: (T + 4) 2u covers both with a factor two, Higham
// Thm 3.1), and since every symbol is in [-1, 1], the errors of all coefficients add up to at
// most gamma times the sum over all of them. The nonlinear part |xc| ry + |yc| rx + rad x rad y
// is a sum of non-negative terms, rounded up by a relative factor at the end.
//
// The diagonal of X Y, sum_s x_s y_s e_s^2 with e_s^2 in [0, 1], lies in [D - A, D + A] / 2
// (D = sum x_s y_s, A = sum |x_s y_s|), while rad x rad y counted A for it: its centre D / 2
// moves to c and A / 2 (a lower bound of it) is taken off the radius at the end.
//
// convolve() evaluates the convolution sum_{j=j0}^{j1} w_j x_j y_{k-j} of two coefficient
// sequences (centres xc, coefficient rows xl with the given stride, error radii xr, radii xd)
// into z symbol by symbol, so that each linear coefficient and each diagonal sum stays in a
// register across the terms. The diagonal totals D, A are sums of T n products: their rounding
// slack is (T n + 5) 2u. A single product is the case j0 = j1 = k = 0.
enum class Weights { kOne, kIndex, kSquare };  // w_j = 1; w_j = j; 2 (1 where j = k - j)

//
// Product symbols (SymbolPair): the bilinear part of a pair, sum_j w_j (x_s y_t + x_t y_s),
// goes to z's coefficient of e_at; its magnitude P (a lower bound of it) comes off the radius,
// where rad x rad y counted it, and its rounding (at most 2 T + 4 roundings per term, and the
// final addition to the linear coefficient, whose own magnitude is below the al sum) goes to e.
void convolve(const double* xc, const double* xl, const double* xr, const double* xd,
              const double* yc, const double* yl, const double* yr, const double* yd,
              std::size_t stride, int j0, int j1, int k, Weights weights, int n,
              const SymbolPair* pairs, int n_pairs, Form z) {
  auto weight = [&](int j) {
    switch (weights) {
      case Weights::kOne:
        return 1.0;
      case Weights::kIndex:
        return static_cast<double>(j);
      case Weights::kSquare:
        return 2 * j == k ? 1.0 : 2.0;
    }
    return 1.0;
  };
  double c = 0.0, ac = 0.0, al = 0.0, e = 0.0;
  for (int j = j0; j <= j1; ++j) {
    const int q = k - j;
    const double w = weight(j);
    const double xcw = w * xc[j];
    const double p = xcw * yc[q];
    c += p;
    ac += std::fabs(p);
    al += std::fabs(xcw) * yd[q] + std::fabs(yc[q]) * (w * xd[j]);
    e += std::fabs(xcw) * yr[q] + std::fabs(yc[q]) * (w * xr[j]) + w * xd[j] * yd[q];
  }
  double dsum = 0.0, dabs = 0.0;
  for (int s = 0; s < n; ++s) {
    double ls = 0.0, ds = 0.0, da = 0.0;
    for (int j = j0; j <= j1; ++j) {
      const int q = k - j;
      const double w = weight(j);
      const double xs = xl[static_cast<std::size_t>(j) * stride + s];
      const double ys = yl[static_cast<std::size_t>(q) * stride + s];
      ls += (w * xc[j]) * ys + (yc[q] * w) * xs;
      const double d = (w * xs) * ys;
      ds += d;
      da += std::fabs(d);
    }
    z.l[s] = ls;
    dsum += ds;
    dabs += da;
  }
  double pabs = 0.0;
  for (int x = 0; x < n_pairs; ++x) {
    const int s = pairs[x].s, u = pairs[x].t;
    double acc = 0.0, aabs = 0.0;
    for (int j = j0; j <= j1; ++j) {
      const int q = k - j;
      const double w = weight(j);
      const double* xj = xl + static_cast<std::size_t>(j) * stride;
      const double* yq = yl + static_cast<std::size_t>(q) * stride;
      const double p1 = (w * xj[s]) * yq[u];
      const double p2 = (w * xj[u]) * yq[s];
      acc += p1 + p2;
      aabs += std::fabs(p1) + std::fabs(p2);
    }
    z.l[pairs[x].at] += acc;
    pabs += aabs;
  }
  const double half = 0.5 * dsum;
  c += half;
  ac += std::fabs(half);
  const double t = static_cast<double>(j1 - j0 + 1);
  const double pair_slack = (2.0 * t + 2.0 * n_pairs + 8.0) * kU;
  e += pair_slack * pabs + kU * al;
  const double slack = (t * n + 5.0) * kU;
  e += slack * (0.5 * dabs);
  const double reduction = (0.5 * dabs) * (1.0 - slack);
  *z.c = c;
  const double gamma = (2.0 * t + 4.0) * kU;
  const double upper =
      inflate(e * (1.0 + (3.0 * t + 8.0) * kU) + gamma * (ac + al), 6.0) + (4.0 * t + 4.0) * kTiny;
  const double cut = (reduction + pabs * (1.0 - pair_slack)) * (1.0 - 4.0 * kU);
  *z.r = std::max(succ_bound(upper - cut), 0.0);
}

// sum_s |v_s|, in round-to-nearest. Four independent partial sums, so that the additions
// pipeline: each term takes at most n roundings on its way (any order of the sum does).
double abs_sum(const double* v, int n) {
  double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0;
  int s = 0;
  for (; s + 4 <= n; s += 4) {
    a0 += std::fabs(v[s]);
    a1 += std::fabs(v[s + 1]);
    a2 += std::fabs(v[s + 2]);
    a3 += std::fabs(v[s + 3]);
  }
  for (; s < n; ++s) a0 += std::fabs(v[s]);
  return (a0 + a1) + (a2 + a3);
}

double radius_of(const double* l, double r, int n) { return inflate(r + abs_sum(l, n), n + 1.0); }

// z = x * w for an interval w: xc wm + X wm + (x - ... ) with |w - wm| <= wr.
void scale(const AffineView& x, double xrad, const Interval& w, Form z, int n) {
  const double wm = w.mid(), wr = w.rad();
  *z.c = *x.c * wm;
  for (int s = 0; s < n; ++s) z.l[s] = x.l[s] * wm;
  const double mag = std::fabs(*z.c) + abs_sum(z.l, n);
  *z.r = inflate(*x.r * std::fabs(wm) + (std::fabs(*x.c) + xrad) * wr + mag * (2.0 * kU),
                 static_cast<double>(n) + 8.0);
}

// z = x + sign * y.
void add_forms(const AffineView& x, const AffineView& y, double sign, Form z, int n) {
  *z.c = *x.c + sign * *y.c;
  for (int s = 0; s < n; ++s) z.l[s] = x.l[s] + sign * y.l[s];
  const double mag = std::fabs(*z.c) + abs_sum(z.l, n);
  *z.r = inflate(*x.r + *y.r + mag * (2.0 * kU), static_cast<double>(n) + 6.0);
}

// z = f(x) by the linearisation f(xc) + f'(xc) X + remainder, where f(xc) and f'(xc) are given
// as intervals and the remainder lies in the interval `rem` (the Lagrange form f''(xi) X^2 / 2
// is one-sided where f'' keeps its sign, and its centre moves to c); or the plain interval
// `whole` (the range of f over the range of x) when that is tighter.
void linearised(const AffineView& x, const Interval& f0, const Interval& f1, const Interval& rem,
                const Interval& whole, Form z, int n) {
  const double dm = f1.mid();
  for (int s = 0; s < n; ++s) z.l[s] = x.l[s] * dm;
  const double lin_abs = abs_sum(x.l, n), mag = abs_sum(z.l, n);
  const Interval constant = f0 + rem;
  *z.c = constant.mid();
  double e = constant.rad();
  e = inflate(e + f1.rad() * lin_abs + f1.mag() * *x.r + (mag + std::fabs(*z.c)) * (2.0 * kU),
              2.0 * n + 12.0);
  *z.r = e;
  // Fallback: the range alone, once the error part alone is wider than the whole range (the
  // linear part is then no use; otherwise it is kept, as it carries the dependencies).
  if (whole.is_bounded() && whole.rad() < e) {
    *z.c = whole.mid();
    std::fill_n(z.l, n, 0.0);
    *z.r = whole.rad();
  }
}

// z = f(x) by the second-order expansion at the centre, for when x has product symbols:
// f(x) = f(xc) + f'(xc) X + f''(xc)/2 X^2 + E3 with |E3| <= e3 rad^3 (e3 an upper bound of
// |f'''| / 6 over the range). With X = L + R (L = sum_s l_s e_s, |R| <= r):
//     X^2 = sum_s l_s^2 e_s^2 + sum_{s != t} l_s l_t e_s e_t + (2 L + R) R,
// the diagonal in [0, D] (D = sum l_s^2: D / 2 to the centre, D / 2 to the radius), the pairs
// that have a product symbol exactly on it (2 l_s l_t e_at), the other pairs and the R terms
// into the radius: |.| <= Lmag^2 - D - P + (2 Lmag + r) r (Lmag = sum |l_s|, P = sum over the
// paired 2 |l_s l_t|). So the quadratic dependence on the parameters, which the first-order
// linearisation bounds afresh at every step as rad^2 / 2, is carried as a product's is. f0, f1
// and f2 enclose f(xc), f'(xc) and f''(xc) / 2. Returns false, z untouched, when the error
// radius would not be below `than` (the caller keeps its first-order form).
bool quadratic(const AffineView& x, double xrad, const Interval& f0, const Interval& f1,
               const Interval& f2, double e3, const SymbolPair* pairs, int n_pairs, double than,
               Form z, int n) {
  // Sums in four partial sums each (they pipeline; no term takes more roundings than in order).
  const double lmag = abs_sum(x.l, n);
  double d4[4] = {0.0, 0.0, 0.0, 0.0}, p4[4] = {0.0, 0.0, 0.0, 0.0};
  for (int s = 0; s < n; ++s) d4[s & 3] += x.l[s] * x.l[s];
  const double dsum = (d4[0] + d4[1]) + (d4[2] + d4[3]);
  for (int q = 0; q < n_pairs; ++q)  // sum over the paired of 2 |l_s l_t|
    p4[q & 3] += std::fabs(2.0 * x.l[pairs[q].s] * x.l[pairs[q].t]);
  const double pabs = (p4[0] + p4[1]) + (p4[2] + p4[3]);
  const double lmag_up = inflate(lmag, n + 1.0);
  const double d_lo = dsum * (1.0 - (n + 4.0) * kU), d_up = inflate(dsum, 2.0 * n + 2.0);
  const double p_lo = pabs * (1.0 - (n_pairs + 4.0) * kU), p_up = inflate(pabs, n_pairs + 2.0);
  const double r = *x.r;
  // |the unpaired part of X^2|, an upper bound.
  const double other = std::max(sub_up(mul_up(lmag_up, lmag_up), add_down(d_lo, p_lo)), 0.0);
  const double q_bound = inflate(0.5 * d_up + other + (2.0 * lmag_up + r) * r, 8.0) +
                         (n + n_pairs + 4.0) * kTiny;  // underflow in the lower bounds
  const double rad3 = inflate(xrad * xrad * xrad, 4.0);
  const Interval constant = f0 + f2 * Interval(0.5 * d_lo, 0.5 * d_up);
  const double m1 = f1.mid(), m2 = f2.mid();
  // The error radius first, so that nothing is written when the result would be worse. The
  // coefficients below have at most four roundings each (8 kU of their magnitude covers them).
  const double mag = std::fabs(m2) * p_up + std::fabs(constant.mid()) + std::fabs(m1) * lmag_up;
  const double e = inflate(constant.rad() + f1.rad() * lmag_up + f1.mag() * r + f2.rad() * p_up +
                               f2.mag() * q_bound + e3 * rad3 + mag * (8.0 * kU),
                           2.0 * n + 16.0);
  if (!(e < than)) return false;
  *z.c = constant.mid();
  for (int s = 0; s < n; ++s) z.l[s] = x.l[s] * m1;
  for (int q = 0; q < n_pairs; ++q)
    z.l[pairs[q].at] += m2 * (2.0 * x.l[pairs[q].s] * x.l[pairs[q].t]);
  *z.r = e;
  return true;
}

}  // namespace

void AffineTaylorEvaluator::polynomial(int state, int order, const Interval& h, Input& out) const {
  const int n = n_;
  out.l.resize(static_cast<std::size_t>(n));
  std::vector<double>& tmp = poly_scratch_;
  tmp.resize(static_cast<std::size_t>(n) + 2);  // no allocation after the first call
  const AffineView top = coef(state, order);
  out.c = *top.c;
  std::copy_n(top.l, n, out.l.begin());
  out.r = *top.r;
  for (int k = order - 1; k >= 0; --k) {
    // out = out * h + y^[k]
    const AffineView acc{&out.c, out.l.data(), &out.r, n};
    Form scaled{&tmp[0], &tmp[2], &tmp[1]};
    scale(acc, radius_of(out.l.data(), out.r, n), h, scaled, n);
    const AffineView sv{scaled.c, scaled.l, scaled.r, n};
    add_forms(sv, coef(state, k), 1.0, Form{&out.c, out.l.data(), &out.r}, n);
  }
}

Interval AffineView::range() const {
  const double rad = radius_of(l, *r, n);
  return Interval::unchecked(sub_down(*c, rad), add_up(*c, rad));
}

AffineTaylorEvaluator::AffineTaylorEvaluator(const ExprGraph& graph, int max_order, int max_symbols)
    : graph_(graph), max_order_(max_order), max_symbols_(max_symbols) {
  if (max_order < 0 || max_symbols < 0) throw std::invalid_argument("expected order, symbols >= 0");
  state_node_ = graph.state_nodes();
  const auto& nodes = graph.nodes();
  const std::size_t slots = nodes.size() * static_cast<std::size_t>(max_order + 1);
  c_.assign(slots, 0.0);
  r_.assign(slots, 0.0);
  rad_.assign(slots, 0.0);
  l_.assign(slots * static_cast<std::size_t>(std::max(max_symbols, 1)), 0.0);
  recip_c_.assign(nodes.size(), 0.0);
  recip_r_.assign(nodes.size(), 0.0);
  recip_l_.assign(nodes.size() * static_cast<std::size_t>(std::max(max_symbols, 1)), 0.0);
}

void AffineTaylorEvaluator::set_input(int node, const Input& in) {
  const std::size_t at = slot(node, 0);
  c_[at] = in.c;
  r_[at] = in.r;
  double* l = &l_[at * stride_];
  for (int s = 0; s < n_; ++s) l[s] = s < static_cast<int>(in.l.size()) ? in.l[s] : 0.0;
  rad_[at] = radius_of(l, in.r, n_);
}

bool AffineTaylorEvaluator::run(const std::vector<Input>& y0, const std::vector<Input>& u,
                                const std::vector<Input>& p, int symbols, int order,
                                const std::vector<SymbolPair>& pairs) {
  if (order > max_order_ || symbols > max_symbols_) {
    throw std::invalid_argument("AffineTaylorEvaluator::run: order or symbols beyond capacity");
  }
  for (const SymbolPair& q : pairs) {
    if (q.s < 0 || q.t < 0 || q.at < 0 || q.s >= symbols || q.t >= symbols || q.at >= symbols ||
        q.s == q.t) {
      throw std::invalid_argument("AffineTaylorEvaluator::run: a symbol pair out of range");
    }
  }
  // Each unordered pair at most once: the second-order expansions (quadratic()) subtract the
  // paired terms from the unpaired part's bound.
  pair_keys_.clear();
  for (const SymbolPair& q : pairs) {
    pair_keys_.push_back(static_cast<std::uint64_t>(std::min(q.s, q.t)) << 32 |
                         static_cast<std::uint64_t>(std::max(q.s, q.t)));
  }
  std::sort(pair_keys_.begin(), pair_keys_.end());
  if (std::adjacent_find(pair_keys_.begin(), pair_keys_.end()) != pair_keys_.end()) {
    throw std::invalid_argument("AffineTaylorEvaluator::run: a symbol pair named twice");
  }
  n_ = symbols;
  stride_ = std::max(symbols, 1);
  pairs_ = pairs.data();
  n_pairs_ = static_cast<int>(pairs.size());
  ok_ = true;
  const auto& nodes = graph_.nodes();
  const int count = static_cast<int>(nodes.size());
  // Every slot that is read is written first, except the zero coefficients of time-constant
  // nodes at k > 0: clear those once per run.
  for (int i = 0; i < count; ++i) {
    const ExprNode& nd = nodes[i];
    if (!nd.time_constant) continue;
    for (int k = 1; k <= order; ++k) {
      const std::size_t at = slot(i, k);
      c_[at] = r_[at] = rad_[at] = 0.0;
      std::fill_n(&l_[at * stride_], n_, 0.0);
    }
  }
  for (int i = 0; i < count; ++i) {
    const ExprNode& nd = nodes[i];
    switch (nd.op) {
      case ExprOp::kConst: {
        const std::size_t at = slot(i, 0);
        c_[at] = nd.value.mid();
        r_[at] = nd.value.rad();
        std::fill_n(&l_[at * stride_], n_, 0.0);
        rad_[at] = r_[at];
        break;
      }
      case ExprOp::kState:
        set_input(i, y0.at(static_cast<std::size_t>(nd.index)));
        break;
      case ExprOp::kInput:
        set_input(i, u.at(static_cast<std::size_t>(nd.index)));
        break;
      case ExprOp::kParam:
        set_input(i, p.at(static_cast<std::size_t>(nd.index)));
        break;
      default:
        break;
    }
  }
  for (int k = 0; k <= order; ++k) {
    if (k > 0) {
      // States: y^[k] = f^[k-1] / k.
      const Interval inv_k = Interval(1.0) / Interval(static_cast<double>(k));
      for (int s = 0; s < graph_.states(); ++s) {
        const int sn = state_node_[s];
        const int fn = graph_.outputs()[s];
        const AffineView f = view(fn, k - 1);
        const std::size_t at = slot(sn, k);
        Form z{&c_[at], &l_[at * stride_], &r_[at]};
        if (k == 1) {
          *z.c = *f.c;
          std::copy_n(f.l, n_, z.l);
          *z.r = *f.r;
        } else {
          scale(f, rad_[slot(fn, k - 1)], inv_k, z, n_);
        }
        rad_[at] = radius_of(z.l, *z.r, n_);
      }
    }
    if (k == order) break;
    for (int i = 0; i < count; ++i) {
      const ExprNode& nd = nodes[i];
      if (nd.op == ExprOp::kConst || nd.op == ExprOp::kState || nd.op == ExprOp::kInput ||
          nd.op == ExprOp::kParam) {
        continue;
      }
      if (k > 0 && nd.time_constant) continue;
      if ((nd.op == ExprOp::kSin || nd.op == ExprOp::kCos) && nd.b < i) continue;
      node_order(i, k);
      if (!ok_) return false;
    }
  }
  return ok_;
}

void AffineTaylorEvaluator::node_order(int i, int k) {
  const ExprNode& nd = graph_.nodes()[i];
  const auto& nodes = graph_.nodes();
  const int n = n_;
  auto form = [&](int node, int order) {
    const std::size_t at = slot(node, order);
    return Form{&c_[at], &l_[at * stride_], &r_[at]};
  };
  auto rad = [&](int node, int order) { return rad_[slot(node, order)]; };
  auto finish = [&](int node, int order) {
    const std::size_t at = slot(node, order);
    if (!std::isfinite(c_[at]) || !std::isfinite(r_[at])) ok_ = false;
    rad_[at] = radius_of(&l_[at * stride_], r_[at], n);
    if (!std::isfinite(rad_[at])) ok_ = false;
  };
  // sum_{j=j0}^{j1} w_j x_j y_{k-j} into z (the Weights say which w_j).
  auto conv_into = [&](int xa, int yb, int j0, int j1, Weights weights, Form z) {
    const std::size_t xs = slot(xa, 0), ys = slot(yb, 0);
    convolve(&c_[xs], &l_[xs * stride_], &r_[xs], &rad_[xs], &c_[ys], &l_[ys * stride_], &r_[ys],
             &rad_[ys], static_cast<std::size_t>(stride_), j0, j1, k, weights, n, pairs_, n_pairs_,
             z);
  };
  auto product_into = [&](const AffineView& x, double xrad, const AffineView& y, double yrad,
                          Form z) {  // x, y must not alias z (callers use scratch forms)
    convolve(x.c, x.l, x.r, &xrad, y.c, y.l, y.r, &yrad, 0, 0, 0, 0, Weights::kOne, n, pairs_,
             n_pairs_, z);
  };
  Form z = form(i, k);
  switch (nd.op) {
    case ExprOp::kAdd:
    case ExprOp::kSub:
      add_forms(view(nd.a, k), view(nd.b, k), nd.op == ExprOp::kAdd ? 1.0 : -1.0, z, n);
      break;
    case ExprOp::kNeg: {
      const AffineView x = view(nd.a, k);
      *z.c = -*x.c;
      for (int s = 0; s < n; ++s) z.l[s] = -x.l[s];
      *z.r = *x.r;
      break;
    }
    case ExprOp::kMul:
      if (nodes[nd.a].time_constant) {
        conv_into(nd.a, nd.b, 0, 0, Weights::kOne, z);
      } else if (nodes[nd.b].time_constant) {
        conv_into(nd.a, nd.b, k, k, Weights::kOne, z);
      } else {
        conv_into(nd.a, nd.b, 0, k, Weights::kOne, z);
      }
      break;
    case ExprOp::kSqr:
      // sum_j a_j a_{k-j} = 2 sum_{j < k/2} a_j a_{k-j} (+ a_{k/2}^2): half the products.
      conv_into(nd.a, nd.a, 0, k / 2, Weights::kSquare, z);
      break;
    case ExprOp::kDiv: {
      Form rc{&recip_c_[i], &recip_l_[static_cast<std::size_t>(i) * stride_], &recip_r_[i]};
      if (k == 0) {
        const AffineView b = view(nd.b, 0);
        const Interval range = b.range();
        if (range.contains_zero()) {
          ok_ = false;
          return;
        }
        // 1 / b0 by the min-max (Chebyshev) linearisation over the range. With u = |x| in
        // [lo, hi] and sigma = sign x: 1/x = alpha x + sigma g(u), alpha ~ -1/(lo hi) (any
        // double), g(u) = 1/u - alpha u convex, so g <= max(g(lo), g(hi)), and g >= 2 sqrt(-alpha)
        // (AM-GM). Its error is about a third of the Lagrange remainder of the linearisation at
        // the centre on wide ranges (range 0.6..1.4: 0.10 against 0.37 of 1/xc).
        const double sigma = range.lo() > 0.0 ? 1.0 : -1.0;
        const double lo = sigma > 0.0 ? range.lo() : -range.hi();
        const double hi = sigma > 0.0 ? range.hi() : -range.lo();
        const double alpha = -1.0 / (lo * hi);
        const Interval whole = Interval(1.0) / range;
        if (std::isfinite(alpha) && alpha < 0.0) {
          const Interval a(alpha), ulo(lo), uhi(hi);
          const Interval g_lo = Interval(1.0) / ulo - a * ulo;
          const Interval g_hi = Interval(1.0) / uhi - a * uhi;
          const double g_max = std::max(g_lo.hi(), g_hi.hi());
          const double g_min = std::min((Interval(2.0) * sqrt(-a)).lo(), g_max);
          const Interval g = Interval(g_min, g_max) * Interval(sigma);
          linearised(b, a * Interval(*b.c) + g, a, Interval(0.0), whole, rc, n);
        } else {
          // Linearisation at the centre: 1/x = 1/xc - X/xc^2 + X^2/xi^3, X^2 in [0, brad^2].
          const double brad = rad(nd.b, 0);
          const Interval f0 = Interval(1.0) / Interval(*b.c);
          const Interval rem = Interval(0.0, sqr(Interval(brad)).hi()) / pow(range, 3);
          linearised(b, f0, -sqr(f0), rem, whole, rc, n);
        }
        if (n_pairs_ > 0) {
          // 1/x = 1/xc - X/xc^2 + X^2/xc^3 - X^3/xi^4: |f'''| / 6 <= 1 / min|x|^4.
          const Interval f0 = Interval(1.0) / Interval(*b.c);
          const double e3 = (Interval(1.0) / pow(Interval(lo), 4)).hi();
          quadratic(b, rad(nd.b, 0), f0, -sqr(f0), f0 * sqr(f0), e3, pairs_, n_pairs_, *rc.r, rc,
                    n);
        }
      }
      const AffineView recip{rc.c, rc.l, rc.r, n};
      const double recip_rad = radius_of(rc.l, *rc.r, n);
      if (k == 0 || nodes[nd.b].time_constant) {
        product_into(view(nd.a, k), rad(nd.a, k), recip, recip_rad, z);
      } else {
        // (a_k - sum_{j>=1} b_j c_{k-j}) / b_0, the numerator formed in scratch storage (the
        // slot itself: it is overwritten by the product below, so copy it first).
        std::vector<double>& scratch = scratch_;
        scratch.assign(static_cast<std::size_t>(n) + 2, 0.0);
        conv_into(nd.b, i, 1, k, Weights::kOne, z);
        Form num{&scratch[0], &scratch[2], &scratch[1]};
        add_forms(view(nd.a, k), AffineView{z.c, z.l, z.r, n}, -1.0, num, n);
        const AffineView numv{num.c, num.l, num.r, n};
        product_into(numv, radius_of(num.l, *num.r, n), recip, recip_rad, z);
      }
      break;
    }
    case ExprOp::kSin:
    case ExprOp::kCos: {
      const int si = nd.op == ExprOp::kSin ? i : nd.b;
      const int ci = nd.op == ExprOp::kSin ? nd.b : i;
      Form zs = form(si, k), zc = form(ci, k);
      if (k == 0) {
        const AffineView x = view(nd.a, 0);
        const double xrad = rad(nd.a, 0);
        const Interval range = x.range();
        const Interval xc(*x.c);
        const Interval s0 = sin(xc), c0 = cos(xc);
        const Interval half_sq = sqr(Interval(xrad)) * 0.5;
        const Interval sr = sin(range), cr = cos(range);
        // sin x = s0 + c0 X - sin(xi) X^2 / 2, cos x = c0 - s0 X - cos(xi) X^2 / 2.
        const Interval sq(0.0, half_sq.hi());
        linearised(x, s0, c0, -(sq * sr), sr, zs, n);
        linearised(x, c0, -s0, -(sq * cr), cr, zc, n);
        if (n_pairs_ > 0) {  // sin''' = -cos, cos''' = sin: |f'''| / 6 over the range
          const Interval half(0.5);
          quadratic(x, xrad, s0, c0, -(s0 * half), div_up(cr.mag(), 6.0), pairs_, n_pairs_, *zs.r,
                    zs, n);
          quadratic(x, xrad, c0, -s0, -(c0 * half), div_up(sr.mag(), 6.0), pairs_, n_pairs_, *zc.r,
                    zc, n);
        }
      } else {
        // s_k = (1/k) sum j a_j c_{k-j},  c_k = -(1/k) sum j a_j s_{k-j}
        std::vector<double>& scratch = scratch_;
        scratch.assign(2 * (static_cast<std::size_t>(n) + 2), 0.0);
        Form ts{&scratch[0], &scratch[2], &scratch[1]};
        Form tc{&scratch[n + 2], &scratch[n + 4], &scratch[n + 3]};
        conv_into(nd.a, ci, 1, k, Weights::kIndex, ts);
        conv_into(nd.a, si, 1, k, Weights::kIndex, tc);
        const Interval inv_k = Interval(1.0) / Interval(static_cast<double>(k));
        const AffineView vs{ts.c, ts.l, ts.r, n}, vc{tc.c, tc.l, tc.r, n};
        scale(vs, radius_of(ts.l, *ts.r, n), inv_k, zs, n);
        scale(vc, radius_of(tc.l, *tc.r, n), -inv_k, zc, n);
      }
      finish(si, k);
      finish(ci, k);
      return;
    }
    default:
      break;
  }
  finish(i, k);
}

}  // namespace vnmpc::internal
