#include "model/graph_model.h"

#include <optional>
#include <stdexcept>

namespace vnmpc {

GraphModel::GraphModel(std::string name, std::vector<Variable> states, std::vector<Variable> inputs,
                       std::vector<Variable> params, ExprGraph graph)
    : name_(std::move(name)),
      states_(std::move(states)),
      inputs_(std::move(inputs)),
      params_(std::move(params)),
      graph_(std::move(graph)) {
  if (graph_.states() != static_cast<int>(states_.size()) ||
      graph_.inputs() != static_cast<int>(inputs_.size()) ||
      graph_.params() != static_cast<int>(params_.size()) ||
      graph_.outputs().size() != states_.size()) {
    throw std::invalid_argument(
        "expected a graph with the model's dimensions and one output per "
        "state");
  }
  for (int id : graph_.outputs()) {
    if (id < 0) throw std::invalid_argument("expected every state's derivative in the graph");
  }
}

void GraphModel::rhs(const double* y, const double* u, const double* p, double* dy) const {
  // One buffer per thread: the baseline optimiser and the point integrators call this in their
  // inner loops, where an allocation per call cost more than the evaluation.
  thread_local std::vector<double> v;
  graph_.evaluate(y, u, p, v);
  const auto& out = graph_.outputs();
  for (std::size_t i = 0; i < out.size(); ++i) dy[i] = v[out[i]];
}

void GraphModel::rhs(const Interval* y, const Interval* u, const Interval* p, Interval* dy) const {
  thread_local std::vector<Interval> v;
  graph_.evaluate(y, u, p, v);
  const auto& out = graph_.outputs();
  for (std::size_t i = 0; i < out.size(); ++i) dy[i] = v[out[i]];
}

std::unique_ptr<GraphModel> sensitivity_model(const OdeModel& base) {
  const int n = base.n_states();
  const int m = base.n_inputs();
  const int k = base.n_params();
  const ExprGraph& src = base.graph();
  ExprGraph g(n * (1 + m), m, k);
  const auto& nodes = src.nodes();
  auto var = [&g](ExprOp kind, int index) { return Tracer(&g, g.variable(kind, index)); };
  // The value of every source node in the new graph (the variables it reads, recorded again),
  // and for each input direction its derivative (nullopt: identically zero, so no node is made
  // for it).
  std::vector<Tracer> y(static_cast<std::size_t>(n)), u(static_cast<std::size_t>(m)),
      p(static_cast<std::size_t>(k));
  for (const ExprNode& nd : nodes) {
    if (nd.op == ExprOp::kState) y[nd.index] = var(ExprOp::kState, nd.index);
    if (nd.op == ExprOp::kInput) u[nd.index] = var(ExprOp::kInput, nd.index);
    if (nd.op == ExprOp::kParam) p[nd.index] = var(ExprOp::kParam, nd.index);
  }
  std::vector<Tracer> value;
  src.evaluate(y.data(), u.data(), p.data(), value);
  std::vector<std::vector<std::optional<Tracer>>> deriv(
      static_cast<std::size_t>(m), std::vector<std::optional<Tracer>>(nodes.size()));
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const ExprNode& nd = nodes[i];
    for (int l = 0; l < m; ++l) {
      auto& d = deriv[l];
      const auto& da = nd.a >= 0 ? d[nd.a] : std::nullopt;
      const bool binary = nd.op == ExprOp::kAdd || nd.op == ExprOp::kSub || nd.op == ExprOp::kMul ||
                          nd.op == ExprOp::kDiv;
      const std::optional<Tracer> db = binary ? d[nd.b] : std::nullopt;
      std::optional<Tracer> out;
      switch (nd.op) {
        case ExprOp::kConst:
        case ExprOp::kParam:
          break;
        case ExprOp::kState:
          out = var(ExprOp::kState, n + l * n + nd.index);
          break;
        case ExprOp::kInput:
          if (nd.index == l) out = Tracer(1.0);
          break;
        case ExprOp::kAdd:
          if (da && db)
            out = *da + *db;
          else if (da)
            out = *da;
          else if (db)
            out = *db;
          break;
        case ExprOp::kSub:
          if (da && db)
            out = *da - *db;
          else if (da)
            out = *da;
          else if (db)
            out = -*db;
          break;
        case ExprOp::kMul:
          if (da && db)
            out = *da * value[nd.b] + value[nd.a] * *db;
          else if (da)
            out = *da * value[nd.b];
          else if (db)
            out = value[nd.a] * *db;
          break;
        case ExprOp::kDiv:  // (a / b)' = (a' - (a / b) b') / b
          if (da && db)
            out = (*da - value[i] * *db) / value[nd.b];
          else if (da)
            out = *da / value[nd.b];
          else if (db)
            out = -(value[i] * *db) / value[nd.b];
          break;
        case ExprOp::kNeg:
          if (da) out = -*da;
          break;
        case ExprOp::kSqr:
          if (da) out = Tracer(2.0) * value[nd.a] * *da;
          break;
        case ExprOp::kSin:
          if (da) out = cos(value[nd.a]) * *da;
          break;
        case ExprOp::kCos:
          if (da) out = -(sin(value[nd.a]) * *da);
          break;
      }
      d[i] = out;
    }
  }
  const auto& outputs = src.outputs();
  for (int i = 0; i < n; ++i) g.set_output(i, value[outputs[i]].id(g));
  for (int l = 0; l < m; ++l) {
    for (int i = 0; i < n; ++i) {
      const auto& d = deriv[l][outputs[i]];
      g.set_output(n + l * n + i, d ? d->id(g) : g.constant(Interval(0.0)));
    }
  }
  std::vector<Variable> states = base.states();
  for (int l = 0; l < m; ++l) {
    for (int i = 0; i < n; ++i) {
      const Variable& y = base.states()[i];
      const Variable& u = base.inputs()[l];
      states.push_back({"d" + y.name + "/d" + u.name, y.unit + "/(" + u.unit + ")"});
    }
  }
  return std::make_unique<GraphModel>(base.name() + "+sensitivity", std::move(states),
                                      base.inputs(), base.params(), std::move(g));
}

}  // namespace vnmpc
