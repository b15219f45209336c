#pragma once
// Expression graphs of model equations, recorded once by running the templated dynamics on a
// tracing scalar. The graph is what the validated integrator differentiates in Taylor mode and
// what the identification contractors propagate forward and backward: the equations are
// written once, in the model, and never typed again.

#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "model/interval.h"

namespace vnmpc {

enum class ExprOp : std::uint8_t {
  kConst,  ///< an interval constant
  kState,  ///< state variable `index`
  kInput,  ///< input `index`
  kParam,  ///< parameter `index`
  kAdd,
  kSub,
  kMul,
  kDiv,
  kNeg,
  kSqr,
  kSin,  ///< sin(a); `b` is the matching kCos node (they share a Taylor recurrence)
  kCos,  ///< cos(a); `b` is the matching kSin node
};

std::string to_string(ExprOp op);

struct ExprNode {
  ExprOp op = ExprOp::kConst;
  int a = -1;                 ///< first operand (node id)
  int b = -1;                 ///< second operand, or the sin/cos partner
  int index = 0;              ///< variable index for kState/kInput/kParam
  Interval value;             ///< the constant for kConst
  bool time_constant = true;  ///< depends on no state (constant along a trajectory)
};

/// A directed acyclic graph in topological order (operands before users), with common
/// subexpressions shared.
class Tracer;

class ExprGraph {
 public:
  ExprGraph(int states, int inputs, int params);

  int constant(const Interval& v);
  int variable(ExprOp kind, int index);
  int unary(ExprOp op, int a);
  int binary(ExprOp op, int a, int b);

  /// Marks node `id` as output number `i` (outputs().size() grows as needed).
  void set_output(int i, int id);

  const std::vector<ExprNode>& nodes() const { return nodes_; }
  const std::vector<int>& outputs() const { return outputs_; }
  int states() const { return states_; }
  int inputs() const { return inputs_; }
  int params() const { return params_; }
  /// The node of each state variable (-1 for a state no node reads).
  std::vector<int> state_nodes() const;

  /// Interval evaluation of all nodes (natural extension); `values` is resized to nodes().size().
  void evaluate(const Interval* y, const Interval* u, const Interval* p,
                std::vector<Interval>& values) const;
  /// The same in double precision (constants at their midpoints; no guarantee).
  void evaluate(const double* y, const double* u, const double* p,
                std::vector<double>& values) const;
  /// The same on tracers: every node recorded again in the tracers' graph (how a graph is
  /// rewritten, as sensitivity_model() does).
  void evaluate(const Tracer* y, const Tracer* u, const Tracer* p,
                std::vector<Tracer>& values) const;

 private:
  int add(ExprNode node);
  int states_, inputs_, params_;
  std::vector<ExprNode> nodes_;
  std::vector<int> outputs_;
  std::unordered_map<std::string, int> index_;  // structural key -> node id
};

/// The tracing scalar: arithmetic on it records nodes in an ExprGraph.
class Tracer {
 public:
  Tracer() = default;
  Tracer(double v);           // NOLINT: constants in model code
  Tracer(const Interval& v);  // NOLINT
  Tracer(ExprGraph* g, int id) : graph_(g), id_(id) {}

  int id(ExprGraph& g) const;  ///< node id in g (materialises a pending constant)
  ExprGraph* graph() const { return graph_; }

  friend Tracer operator+(const Tracer& x, const Tracer& y) { return combine(ExprOp::kAdd, x, y); }
  friend Tracer operator-(const Tracer& x, const Tracer& y) { return combine(ExprOp::kSub, x, y); }
  friend Tracer operator*(const Tracer& x, const Tracer& y) { return combine(ExprOp::kMul, x, y); }
  friend Tracer operator/(const Tracer& x, const Tracer& y) { return combine(ExprOp::kDiv, x, y); }
  Tracer operator-() const;
  Tracer& operator+=(const Tracer& y) { return *this = *this + y; }
  Tracer& operator-=(const Tracer& y) { return *this = *this - y; }
  Tracer& operator*=(const Tracer& y) { return *this = *this * y; }
  Tracer& operator/=(const Tracer& y) { return *this = *this / y; }

  friend Tracer sin(const Tracer& x) { return x.apply(ExprOp::kSin); }
  friend Tracer cos(const Tracer& x) { return x.apply(ExprOp::kCos); }
  friend Tracer sqr(const Tracer& x) { return x.apply(ExprOp::kSqr); }

 private:
  static Tracer combine(ExprOp op, const Tracer& x, const Tracer& y);
  Tracer apply(ExprOp op) const;
  ExprGraph* graph_ = nullptr;  // null for a constant not yet placed in a graph
  int id_ = -1;
  Interval constant_;
};

}  // namespace vnmpc
