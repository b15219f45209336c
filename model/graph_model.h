#pragma once
// Models given by an expression graph alone, and the variational (sensitivity) model of any
// model: derived automatically from its graph, so no equation is typed twice.

#include <memory>
#include <string>
#include <vector>

#include "model/expression.h"
#include "model/ode_model.h"

namespace vnmpc {

/// An OdeModel whose right-hand side is an expression graph (evaluated node by node in double
/// or interval arithmetic; the interval evaluation is the graph's natural extension).
class GraphModel final : public OdeModel {
 public:
  GraphModel(std::string name, std::vector<Variable> states, std::vector<Variable> inputs,
             std::vector<Variable> params, ExprGraph graph);

  std::string name() const override { return name_; }
  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& inputs() const override { return inputs_; }
  const std::vector<Variable>& params() const override { return params_; }
  void rhs(const double* y, const double* u, const double* p, double* dy) const override;
  void rhs(const Interval* y, const Interval* u, const Interval* p, Interval* dy) const override;
  const ExprGraph& graph() const override { return graph_; }

 private:
  std::string name_;
  std::vector<Variable> states_, inputs_, params_;
  ExprGraph graph_;
};

/// The model extended by its input sensitivities (the variational equation of paper eq. (9)):
/// states (y, x_1, ..., x_m) with x_l = dy/du_l (n each), and
///     dy/dt = f(y, u, p),   dx_l/dt = (df/dy) x_l + df/du_l.
/// Integrated from x_l = 0 at the start of a control step with u constant on the step, x_l(t)
/// is the derivative of the state at t with respect to that step's input. The derivatives are
/// taken symbolically on `base`'s graph (forward mode), so the model is written once.
std::unique_ptr<GraphModel> sensitivity_model(const OdeModel& base);

}  // namespace vnmpc
