#include "model/expression.h"

#include <bit>
#include <cmath>
#include <stdexcept>
#include <type_traits>

namespace vnmpc {

std::string to_string(ExprOp op) {
  switch (op) {
    case ExprOp::kConst:
      return "const";
    case ExprOp::kState:
      return "state";
    case ExprOp::kInput:
      return "input";
    case ExprOp::kParam:
      return "param";
    case ExprOp::kAdd:
      return "add";
    case ExprOp::kSub:
      return "sub";
    case ExprOp::kMul:
      return "mul";
    case ExprOp::kDiv:
      return "div";
    case ExprOp::kNeg:
      return "neg";
    case ExprOp::kSqr:
      return "sqr";
    case ExprOp::kSin:
      return "sin";
    case ExprOp::kCos:
      return "cos";
  }
  return "?";
}

ExprGraph::ExprGraph(int states, int inputs, int params)
    : states_(states), inputs_(inputs), params_(params) {
  if (states < 0 || inputs < 0 || params < 0) {
    throw std::invalid_argument("expected non-negative model dimensions");
  }
}

int ExprGraph::add(ExprNode node) {
  std::string key = to_string(node.op) + ":" + std::to_string(node.a) + ":" +
                    std::to_string(node.b) + ":" + std::to_string(node.index);
  if (node.op == ExprOp::kConst) {
    key += ":" + std::to_string(std::bit_cast<std::uint64_t>(node.value.lo())) + ":" +
           std::to_string(std::bit_cast<std::uint64_t>(node.value.hi()));
  }
  if (auto it = index_.find(key); it != index_.end()) return it->second;
  if (node.op != ExprOp::kConst && node.op != ExprOp::kState && node.op != ExprOp::kInput &&
      node.op != ExprOp::kParam) {
    node.time_constant = nodes_.at(node.a).time_constant &&
                         (node.b < 0 || node.op == ExprOp::kSin || node.op == ExprOp::kCos ||
                          nodes_.at(node.b).time_constant);
  }
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back(node);
  index_.emplace(std::move(key), id);
  return id;
}

std::vector<int> ExprGraph::state_nodes() const {
  std::vector<int> out(static_cast<std::size_t>(states_), -1);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (nodes_[i].op == ExprOp::kState)
      out[static_cast<std::size_t>(nodes_[i].index)] = static_cast<int>(i);
  }
  return out;
}

int ExprGraph::constant(const Interval& v) {
  ExprNode n;
  n.op = ExprOp::kConst;
  n.value = v;
  return add(n);
}

int ExprGraph::variable(ExprOp kind, int index) {
  const int limit = kind == ExprOp::kState ? states_ : kind == ExprOp::kInput ? inputs_ : params_;
  if (index < 0 || index >= limit) throw std::invalid_argument("variable index out of range");
  ExprNode n;
  n.op = kind;
  n.index = index;
  n.time_constant = kind != ExprOp::kState;
  return add(n);
}

int ExprGraph::unary(ExprOp op, int a) {
  if (op == ExprOp::kSin || op == ExprOp::kCos) {
    // Create the pair together so the partner always exists and precedes neither.
    const ExprOp other = op == ExprOp::kSin ? ExprOp::kCos : ExprOp::kSin;
    ExprNode self{op, a, -2, 0, {}, true};
    ExprNode partner{other, a, -2, 0, {}, true};
    const std::size_t before = nodes_.size();
    const int id = add(self);
    if (nodes_.size() == before) return id;  // pair already present
    const int pid = add(partner);
    nodes_[id].b = pid;
    nodes_[pid].b = id;
    return id;
  }
  ExprNode n{op, a, -1, 0, {}, true};
  return add(n);
}

int ExprGraph::binary(ExprOp op, int a, int b) {
  if (op == ExprOp::kMul && a == b) return unary(ExprOp::kSqr, a);           // x*x: tighter as sqr
  if ((op == ExprOp::kAdd || op == ExprOp::kMul) && b < a) std::swap(a, b);  // commutative key
  ExprNode n{op, a, b, 0, {}, true};
  return add(n);
}

void ExprGraph::set_output(int i, int id) {
  if (static_cast<int>(outputs_.size()) <= i) outputs_.resize(i + 1, -1);
  outputs_[i] = id;
}

namespace {
double sqr_of(double x) { return x * x; }
Interval sqr_of(const Interval& x) { return sqr(x); }
Tracer sqr_of(const Tracer& x) { return sqr(x); }

/// Every node's value in T (double, Interval or Tracer), operands before users.
template <class T>
void evaluate_nodes(const std::vector<ExprNode>& nodes, const T* y, const T* u, const T* p,
                    std::vector<T>& v) {
  using std::cos;
  using std::sin;
  v.resize(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const ExprNode& n = nodes[i];
    switch (n.op) {
      case ExprOp::kConst:
        if constexpr (std::is_same_v<T, double>) {
          v[i] = n.value.mid();  // double evaluation: no guarantee is claimed
        } else {
          v[i] = n.value;
        }
        break;
      case ExprOp::kState:
        v[i] = y[n.index];
        break;
      case ExprOp::kInput:
        v[i] = u[n.index];
        break;
      case ExprOp::kParam:
        v[i] = p[n.index];
        break;
      case ExprOp::kAdd:
        v[i] = v[n.a] + v[n.b];
        break;
      case ExprOp::kSub:
        v[i] = v[n.a] - v[n.b];
        break;
      case ExprOp::kMul:
        v[i] = v[n.a] * v[n.b];
        break;
      case ExprOp::kDiv:
        v[i] = v[n.a] / v[n.b];
        break;
      case ExprOp::kNeg:
        v[i] = -v[n.a];
        break;
      case ExprOp::kSqr:
        v[i] = sqr_of(v[n.a]);
        break;
      case ExprOp::kSin:
        v[i] = sin(v[n.a]);
        break;
      case ExprOp::kCos:
        v[i] = cos(v[n.a]);
        break;
    }
  }
}
}  // namespace

void ExprGraph::evaluate(const Interval* y, const Interval* u, const Interval* p,
                         std::vector<Interval>& v) const {
  evaluate_nodes(nodes_, y, u, p, v);
}

void ExprGraph::evaluate(const double* y, const double* u, const double* p,
                         std::vector<double>& v) const {
  evaluate_nodes(nodes_, y, u, p, v);
}

void ExprGraph::evaluate(const Tracer* y, const Tracer* u, const Tracer* p,
                         std::vector<Tracer>& v) const {
  evaluate_nodes(nodes_, y, u, p, v);
}

Tracer::Tracer(double v) : constant_(v) {}
Tracer::Tracer(const Interval& v) : constant_(v) {}

int Tracer::id(ExprGraph& g) const {
  if (graph_ == nullptr) return g.constant(constant_);
  if (graph_ != &g) throw std::invalid_argument("mixing expressions of two graphs");
  return id_;
}

Tracer Tracer::combine(ExprOp op, const Tracer& x, const Tracer& y) {
  ExprGraph* g = x.graph_ ? x.graph_ : y.graph_;
  if (g == nullptr) {  // both constants: fold
    switch (op) {
      case ExprOp::kAdd:
        return Tracer(x.constant_ + y.constant_);
      case ExprOp::kSub:
        return Tracer(x.constant_ - y.constant_);
      case ExprOp::kMul:
        return Tracer(x.constant_ * y.constant_);
      default:
        return Tracer(x.constant_ / y.constant_);
    }
  }
  return Tracer(g, g->binary(op, x.id(*g), y.id(*g)));
}

Tracer Tracer::apply(ExprOp op) const {
  if (graph_ == nullptr) {
    switch (op) {
      case ExprOp::kSin:
        return Tracer(sin(constant_));
      case ExprOp::kCos:
        return Tracer(cos(constant_));
      case ExprOp::kSqr:
        return Tracer(vnmpc::sqr(constant_));
      default:
        return Tracer(-constant_);
    }
  }
  return Tracer(graph_, graph_->unary(op, id_));
}

Tracer Tracer::operator-() const { return apply(ExprOp::kNeg); }

}  // namespace vnmpc
