#include "model/internal/taylor_evaluator.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace vnmpc::internal {

namespace {

// An enclosure of a sum of interval products sum_t w_t x_t y_t (weights w_t small integers),
// accumulated in round-to-nearest with one a-posteriori error bound.
//
// Each term's extreme corner products are computed (one or two roundings, so within 2.02u of
// the exact extreme corner, u = 2^-53) and summed recursively, which adds at most
// (N-1)u(1+Nu) of the sum of magnitudes A (Higham, Accuracy and Stability, Thm 3.1). The total
// error is thus below (N+3)u A + 2N eta; result() widens by (N+4) 2u A + (2N+2) eta, a factor
// two of margin. If anything overflows it reports so and the caller recomputes exactly.
struct DotAccumulator {
  double slo = 0.0, shi = 0.0, alo = 0.0, ahi = 0.0;
  int terms = 0;

  void add(const Interval& x, const Interval& y) { add_bounds(x.lo(), x.hi(), y); }
  void add(const Interval& x, const Interval& y, double w) {
    add_bounds(x.lo() * w, x.hi() * w, y);
  }

  void add_bounds(double xl, double xh, const Interval& y) {
    const double yl = y.lo(), yh = y.hi();
    const double p1 = xl * yl, p2 = xl * yh, p3 = xh * yl, p4 = xh * yh;
    const double mn = std::min(std::min(p1, p2), std::min(p3, p4));
    const double mx = std::max(std::max(p1, p2), std::max(p3, p4));
    slo += mn;
    shi += mx;
    alo += std::fabs(mn);
    ahi += std::fabs(mx);
    ++terms;
  }

  /// False if an intermediate overflowed (then result() must not be used).
  bool finite() const {
    return std::isfinite(slo) && std::isfinite(shi) && std::isfinite(alo) && std::isfinite(ahi);
  }

  Interval result() const {
    if (terms == 0) return Interval(0.0);
    const double factor = static_cast<double>(terms + 4) * 0x1p-52;
    const double tiny =
        static_cast<double>(2 * terms + 2) * std::numeric_limits<double>::denorm_min();
    // One rounding each, then a step of at least one ulp outwards (branch-free).
    return Interval::unchecked(pred_bound(slo - (factor * alo + tiny)),
                               succ_bound(shi + (factor * ahi + tiny)));
  }
};

// Calls f(d) for every set bit d of `bits`, lowest first.
template <class F>
void for_bits(std::uint64_t bits, F&& f) {
  while (bits != 0) {
    f(std::countr_zero(bits));
    bits &= bits - 1;
  }
}

// Encloses sum_{j=j0}^{j1} w_j a[j] b[k-j] (w_j = j if `weighted`, else 1).
Interval conv(const Interval* a, const Interval* b, int j0, int j1, int k, bool weighted) {
  DotAccumulator acc;
  for (int j = j0; j <= j1; ++j) {
    if (weighted) {
      acc.add(a[j], b[k - j], static_cast<double>(j));
    } else {
      acc.add(a[j], b[k - j]);
    }
  }
  if (acc.finite()) return acc.result();
  Interval sum(0.0);
  for (int j = j0; j <= j1; ++j) {
    sum += (weighted ? a[j] * static_cast<double>(j) : a[j]) * b[k - j];
  }
  return sum;
}

}  // namespace

TaylorEvaluator::TaylorEvaluator(const ExprGraph& graph, int max_order, int max_grad)
    : graph_(graph), max_order_(max_order), max_grad_(max_grad) {
  if (max_order < 0 || max_grad < 0) throw std::invalid_argument("expected order, grad >= 0");
  state_node_ = graph.state_nodes();
  const auto& nodes = graph.nodes();
  for (int s = 0; s < graph.states(); ++s) {
    if (state_node_[s] < 0) throw std::invalid_argument("every state needs a node in the graph");
    if (graph.outputs().at(s) < 0) throw std::invalid_argument("every state needs an output");
  }
  val_.assign(nodes.size() * (max_order + 1), Interval(0.0));
  grad_.assign(nodes.size() * (max_order + 1) * static_cast<std::size_t>(max_grad), Interval(0.0));
  mask_.assign(nodes.size(), 0);
}

void TaylorEvaluator::compute_masks(const Seeds& seeds) {
  const auto& nodes = graph_.nodes();
  const int count = static_cast<int>(nodes.size());
  const std::uint64_t all =
      grad_dims_ >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << grad_dims_) - 1;
  if (grad_dims_ > kMaxMaskedGrad) {
    std::fill(mask_.begin(), mask_.end(), all);
    return;
  }
  auto bit = [](int seed) { return seed >= 0 ? std::uint64_t{1} << seed : std::uint64_t{0}; };
  std::fill(mask_.begin(), mask_.end(), 0);
  // A state's higher coefficients depend on what its right-hand side depends on: iterate the
  // (monotone) propagation to its fix point.
  for (bool changed = true; changed;) {
    changed = false;
    for (int i = 0; i < count; ++i) {
      const ExprNode& n = nodes[i];
      std::uint64_t m = 0;
      switch (n.op) {
        case ExprOp::kConst:
          break;
        case ExprOp::kState:
          m = bit(seeds.state[n.index]) | mask_[graph_.outputs()[n.index]];
          break;
        case ExprOp::kInput:
          m = bit(seeds.input[n.index]);
          break;
        case ExprOp::kParam:
          m = bit(seeds.param[n.index]);
          break;
        case ExprOp::kAdd:
        case ExprOp::kSub:
        case ExprOp::kMul:
        case ExprOp::kDiv:
          m = mask_[n.a] | mask_[n.b];
          break;
        default:  // unary; sin/cos: b is the partner, with the same argument
          m = mask_[n.a];
          break;
      }
      m &= all;
      if ((m | mask_[i]) != mask_[i]) {
        mask_[i] |= m;
        changed = true;
      }
    }
  }
}

void TaylorEvaluator::run(const Interval* y0, const Interval* u, const Interval* p, int order,
                          int grad_dims, const Seeds* seeds, int grad_order) {
  if (grad_order < 0 || grad_order > order) grad_order = order;
  if (order > max_order_ || grad_dims > max_grad_ || (grad_dims > 0 && seeds == nullptr)) {
    throw std::invalid_argument("TaylorEvaluator::run: order or gradient size beyond capacity");
  }
  grad_dims_ = grad_dims;
  if (grad_dims > 0) compute_masks(*seeds);
  const auto& nodes = graph_.nodes();
  const int count = static_cast<int>(nodes.size());
  const Interval zero(0.0);
  // Order 0: variables and constants.
  for (int i = 0; i < count; ++i) {
    const ExprNode& n = nodes[i];
    Interval* g = grad_dims ? &grad_[static_cast<std::size_t>(at(i, 0)) * max_grad_] : nullptr;
    int seed = -1;
    switch (n.op) {
      case ExprOp::kConst:
        val_[at(i, 0)] = n.value;
        break;
      case ExprOp::kState:
        val_[at(i, 0)] = y0[n.index];
        if (grad_dims) seed = seeds->state[n.index];
        break;
      case ExprOp::kInput:
        val_[at(i, 0)] = u[n.index];
        if (grad_dims) seed = seeds->input[n.index];
        break;
      case ExprOp::kParam:
        val_[at(i, 0)] = p[n.index];
        if (grad_dims) seed = seeds->param[n.index];
        break;
      default:
        continue;
    }
    if (g) {
      for (int d = 0; d < grad_dims; ++d) g[d] = zero;
      if (seed >= 0) g[seed] = Interval(1.0);
    }
  }
  for (int k = 0; k <= order; ++k) {
    if (k > 0) {
      // States: y^[k] = f^[k-1] / k.
      const Interval inv_k = Interval(1.0) / Interval(static_cast<double>(k));
      for (int s = 0; s < graph_.states(); ++s) {
        const int sn = state_node_[s];
        const int fn = graph_.outputs()[s];
        val_[at(sn, k)] = k == 1 ? val_[at(fn, 0)] : val_[at(fn, k - 1)] * inv_k;
        if (grad_dims && k <= grad_order) {
          Interval* gs = &grad_[static_cast<std::size_t>(at(sn, k)) * max_grad_];
          const Interval* gf = &grad_[static_cast<std::size_t>(at(fn, k - 1)) * max_grad_];
          for (int d = 0; d < grad_dims; ++d) gs[d] = k == 1 ? gf[d] : gf[d] * inv_k;
        }
      }
    }
    if (k == order) break;  // f^[order] is not needed
    for (int i = 0; i < count; ++i) {
      const ExprNode& n = nodes[i];
      if (n.op == ExprOp::kConst || n.op == ExprOp::kState || n.op == ExprOp::kInput ||
          n.op == ExprOp::kParam) {
        continue;
      }
      if (k > 0 && n.time_constant) continue;                                   // stays zero
      if ((n.op == ExprOp::kSin || n.op == ExprOp::kCos) && n.b < i) continue;  // done as a pair
      node_order(i, k);
      if (grad_dims && k < grad_order) node_grad(i, k);
    }
  }
}

void TaylorEvaluator::node_order(int i, int k) {
  const ExprNode& n = graph_.nodes()[i];
  const auto& nodes = graph_.nodes();
  const Interval* a = &val_[at(n.a, 0)];
  Interval& c = val_[at(i, k)];
  switch (n.op) {
    case ExprOp::kAdd:
      c = a[k] + val_[at(n.b, k)];
      break;
    case ExprOp::kSub:
      c = a[k] - val_[at(n.b, k)];
      break;
    case ExprOp::kNeg:
      c = -a[k];
      break;
    case ExprOp::kMul: {
      const Interval* b = &val_[at(n.b, 0)];
      if (nodes[n.a].time_constant) {
        c = a[0] * b[k];
      } else if (nodes[n.b].time_constant) {
        c = a[k] * b[0];
      } else {
        c = conv(a, b, 0, k, k, false);
      }
      break;
    }
    case ExprOp::kDiv: {
      const Interval* b = &val_[at(n.b, 0)];
      const Interval* q = &val_[at(i, 0)];
      if (nodes[n.b].time_constant || k == 0) {
        c = a[k] / b[0];
      } else {
        c = (a[k] - conv(b, q, 1, k, k, false)) / b[0];
      }
      break;
    }
    case ExprOp::kSqr: {
      if (k == 0) {
        c = sqr(a[0]);
        break;
      }
      Interval sum = conv(a, a, 0, (k + 1) / 2 - 1, k, false) * 2.0;
      if (k % 2 == 0) sum += sqr(a[k / 2]);
      c = sum;
      break;
    }
    case ExprOp::kSin:
    case ExprOp::kCos: {
      const int si = n.op == ExprOp::kSin ? i : n.b;
      const int ci = n.op == ExprOp::kSin ? n.b : i;
      Interval* s = &val_[at(si, 0)];
      Interval* co = &val_[at(ci, 0)];
      if (k == 0) {
        s[0] = sin(a[0]);
        co[0] = cos(a[0]);
        break;
      }
      const Interval ss = conv(a, co, 1, k, k, true);
      const Interval cc = conv(a, s, 1, k, k, true);
      const double kd = static_cast<double>(k);
      s[k] = ss / kd;
      co[k] = -(cc / kd);
      break;
    }
    default:
      break;
  }
}

void TaylorEvaluator::node_grad(int i, int k) {
  const ExprNode& n = graph_.nodes()[i];
  const auto& nodes = graph_.nodes();
  const int G = grad_dims_;
  const std::size_t stride = static_cast<std::size_t>(max_grad_);
  auto g = [&](int node, int order) {
    return &grad_[static_cast<std::size_t>(at(node, order)) * stride];
  };
  auto v = [&](int node, int order) -> const Interval& { return val_[at(node, order)]; };
  Interval* gc = g(i, k);
  // Every gradient entry is a sum of products; accumulate them all, then close each with its
  // error bound (and recompute term by term in the rare case of overflow).
  DotAccumulator acc[kMaxGradAccumulators];
  bool exact = G > kMaxGradAccumulators;
  switch (n.op) {
    case ExprOp::kAdd: {
      const Interval *ga = g(n.a, k), *gb = g(n.b, k);
      for (int d = 0; d < G; ++d) gc[d] = ga[d] + gb[d];
      return;
    }
    case ExprOp::kSub: {
      const Interval *ga = g(n.a, k), *gb = g(n.b, k);
      for (int d = 0; d < G; ++d) gc[d] = ga[d] - gb[d];
      return;
    }
    case ExprOp::kNeg: {
      const Interval* ga = g(n.a, k);
      for (int d = 0; d < G; ++d) gc[d] = -ga[d];
      return;
    }
    default:
      break;
  }
  // The terms of each recurrence, as (x, y, weight) triples fed to `emit`.
  auto terms = [&](auto&& emit) {
    switch (n.op) {
      case ExprOp::kMul: {
        const bool ta = nodes[n.a].time_constant, tb = nodes[n.b].time_constant;
        for (int j = 0; j <= k; ++j) {
          if ((ta && j > 0) || (tb && k - j > 0)) continue;
          const Interval& aj = v(n.a, j);
          const Interval& bkj = v(n.b, k - j);
          const Interval *gaj = g(n.a, j), *gbkj = g(n.b, k - j);
          for_bits(mask_[n.a], [&](int d) { emit(d, gaj[d], bkj, 1.0); });
          for_bits(mask_[n.b], [&](int d) { emit(d, aj, gbkj[d], 1.0); });
        }
        break;
      }
      case ExprOp::kDiv: {  // b0 c_k = a_k - sum_{j>=1} b_j c_{k-j}: sum part
        if (nodes[n.b].time_constant) break;
        for (int j = 1; j <= k; ++j) {
          const Interval& bj = v(n.b, j);
          const Interval& ckj = v(i, k - j);
          const Interval *gbj = g(n.b, j), *gckj = g(i, k - j);
          for_bits(mask_[n.b], [&](int d) { emit(d, gbj[d], ckj, 1.0); });
          for_bits(mask_[i], [&](int d) { emit(d, bj, gckj[d], 1.0); });
        }
        break;
      }
      case ExprOp::kSqr: {
        for (int j = 0; j <= k; ++j) {
          const Interval& akj = v(n.a, k - j);
          const Interval* gaj = g(n.a, j);
          for_bits(mask_[n.a], [&](int d) { emit(d, gaj[d], akj, 2.0); });
        }
        break;
      }
      case ExprOp::kSin:
      case ExprOp::kCos:
        break;  // handled below (two outputs)
      default:
        break;
    }
  };
  if (n.op == ExprOp::kSin || n.op == ExprOp::kCos) {
    const int si = n.op == ExprOp::kSin ? i : n.b;
    const int ci = n.op == ExprOp::kSin ? n.b : i;
    Interval* gs = g(si, k);
    Interval* gco = g(ci, k);
    if (k == 0) {
      const Interval* ga = g(n.a, 0);
      const Interval& s0 = v(si, 0);
      const Interval& c0 = v(ci, 0);
      for (int d = 0; d < G; ++d) {
        gs[d] = c0 * ga[d];
        gco[d] = -(s0 * ga[d]);
      }
      return;
    }
    DotAccumulator acc_c[kMaxGradAccumulators];
    auto sincos_terms = [&](auto&& emit_s, auto&& emit_c) {
      for (int j = 1; j <= k; ++j) {
        const double jd = static_cast<double>(j);
        const Interval& aj = v(n.a, j);
        const Interval* gaj = g(n.a, j);
        const Interval& ckj = v(ci, k - j);
        const Interval& skj = v(si, k - j);
        const Interval *gckj = g(ci, k - j), *gskj = g(si, k - j);
        // sin, cos and their argument share one mask.
        for_bits(mask_[n.a], [&](int d) {
          emit_s(d, gaj[d], ckj, jd);
          emit_s(d, aj, gckj[d], jd);
          emit_c(d, gaj[d], skj, jd);
          emit_c(d, aj, gskj[d], jd);
        });
      }
    };
    bool ok = !exact;
    if (ok) {
      sincos_terms(
          [&](int d, const Interval& x, const Interval& y, double w) { acc[d].add(x, y, w); },
          [&](int d, const Interval& x, const Interval& y, double w) { acc_c[d].add(x, y, w); });
      for (int d = 0; d < G && ok; ++d) ok = acc[d].finite() && acc_c[d].finite();
    }
    const double kd = static_cast<double>(k);
    if (ok) {
      for (int d = 0; d < G; ++d) {
        gs[d] = acc[d].result() / kd;
        gco[d] = -(acc_c[d].result() / kd);
      }
      return;
    }
    for (int d = 0; d < G; ++d) {
      gs[d] = Interval(0.0);
      gco[d] = Interval(0.0);
    }
    sincos_terms(
        [&](int d, const Interval& x, const Interval& y, double w) { gs[d] += x * w * y; },
        [&](int d, const Interval& x, const Interval& y, double w) { gco[d] += x * w * y; });
    for (int d = 0; d < G; ++d) {
      gs[d] = gs[d] / kd;
      gco[d] = -(gco[d] / kd);
    }
    return;
  }
  Interval* sum = gc;  // gradient sums are built in place, then finished per operation
  bool ok = !exact;
  if (ok) {
    terms([&](int d, const Interval& x, const Interval& y, double w) { acc[d].add(x, y, w); });
    for (int d = 0; d < G && ok; ++d) ok = acc[d].finite();
  }
  if (ok) {
    for (int d = 0; d < G; ++d) sum[d] = acc[d].result();
  } else {
    for (int d = 0; d < G; ++d) sum[d] = Interval(0.0);
    terms([&](int d, const Interval& x, const Interval& y, double w) { sum[d] += x * w * y; });
  }
  if (n.op == ExprOp::kDiv) {
    const Interval& b0 = v(n.b, 0);
    const Interval& ck = v(i, k);
    const Interval* ga = g(n.a, k);
    const Interval* gb0 = g(n.b, 0);
    for (int d = 0; d < G; ++d) gc[d] = (ga[d] - ck * gb0[d] - sum[d]) / b0;
  }
}

}  // namespace vnmpc::internal
