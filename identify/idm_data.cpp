#include "identify/idm_data.h"

#include "model/expression.h"
#include "model/furuta_pendulum.h"
#include "model/internal/taylor_evaluator.h"

namespace vnmpc {

std::vector<Interval> measured_torque(const Recording& rec, const DerivativeEstimate& est) {
  std::vector<Interval> tau(est.t.size());
  for (std::size_t k = 0; k < est.t.size(); ++k) {
    // Recorded inputs are zero-order-hold commands: the value recorded at t_i holds on
    // [t_i, t_i+1). At t_i the applied input is the value before or after the switch, so the
    // interval is their hull (plus the declared uncertainty); its centre, their mean, is the
    // half-sample shift of the hold, which matches the zero-phase filtered states.
    const int i = est.index[k];
    const double now = rec.input[i], before = i > 0 ? rec.input[i - 1] : rec.input[i];
    const Interval u = hull(Interval(now), Interval(before)) +
                       Interval(-rec.meta.input_uncertainty, rec.meta.input_uncertainty);
    tau[k] = actuator_torque(rec.meta, u, est.y1.dq[k]);
  }
  return tau;
}

namespace {

// The IDM traced once into a graph: "states" = (y1, y2, y3, y4, ddy1, ddy3), input tau; the
// parameters of Dynamics (the pendulum's, or with the arm's spring).
template <class Dynamics>
struct PendulumIdmGraph {
  int params = static_cast<int>(Dynamics::params().size());
  ExprGraph graph{6, 1, params};
  PendulumIdmGraph() {
    std::vector<Tracer> y, u, p;
    for (int i = 0; i < 6; ++i) y.emplace_back(&graph, graph.variable(ExprOp::kState, i));
    u.emplace_back(&graph, graph.variable(ExprOp::kInput, 0));
    for (int i = 0; i < params; ++i) p.emplace_back(&graph, graph.variable(ExprOp::kParam, i));
    Tracer e[2];
    Dynamics::inverse_dynamics(y.data(), y.data() + 4, u.data(), p.data(), e);
    // Outputs 0..5 must exist for the evaluator (unused "derivatives"); e goes in outputs 0, 1.
    for (int i = 0; i < 6; ++i) graph.set_output(i, i < 2 ? e[i].id(graph) : y[i].id(graph));
  }
};

}  // namespace

IdmData pendulum_idm_data(bool arm_spring) {
  IdmData data;
  for (const auto& v :
       arm_spring ? FurutaPendulumSpringDynamics::params() : FurutaPendulumDynamics::params())
    data.param_names.push_back(v.name);
  return data;
}

bool has_arm_spring(const IdmData& data) {
  return data.param_names.size() == FurutaPendulumSpringDynamics::params().size();
}

void append_pendulum_idm(const Recording& rec, const DerivativeEstimate& est, IdmData& data,
                         bool every_sample) {
  static const PendulumIdmGraph<FurutaPendulumDynamics> plain;  // immutable after construction
  static const PendulumIdmGraph<FurutaPendulumSpringDynamics> spring;
  if (data.param_names.empty()) data.param_names = pendulum_idm_data(false).param_names;
  const ExprGraph& graph = has_arm_spring(data) ? spring.graph : plain.graph;
  const int np = static_cast<int>(data.param_names.size());
  const std::vector<Interval> tau = measured_torque(rec, est);
  // The residuals are the graph's outputs 0 and 1, so the evaluator's first Taylor coefficient of
  // "states" 0 and 1 is e itself, and its gradient along the parameter seeds is de/dp.
  internal::TaylorEvaluator ev(graph, 1, np);
  internal::TaylorEvaluator::Seeds seeds{{-1, -1, -1, -1, -1, -1}, {-1}, {}};
  for (int j = 0; j < np; ++j) seeds.param.push_back(j);
  const std::vector<Interval> zero(static_cast<std::size_t>(np), Interval(0.0));
  for (std::size_t k = 0; k < est.t.size(); ++k) {
    if (!every_sample && !est.input_check.acceleration_ok(k)) continue;
    const Interval y[6] = {est.y1.q[k],  est.y1.dq[k],  est.y3.q[k],
                           est.y3.dq[k], est.y1.ddq[k], est.y3.ddq[k]};
    Interval ym[6];
    for (int i = 0; i < 6; ++i) ym[i] = Interval(y[i].mid());
    const Interval u[1] = {tau[k]};
    const Interval um[1] = {Interval(tau[k].mid())};  // the mean of the two held values
    IdmRow rows[2];
    // Over the measurement box (p = 0: the residual is linear in p, so the gradient does not
    // depend on p and e(0) is the p-free part).
    ev.run(y, u, zero.data(), 1, np, &seeds);
    for (int i = 0; i < 2; ++i) {
      rows[i].b = ev.coef(i, 1);
      rows[i].a.assign(ev.grad(i, 1), ev.grad(i, 1) + np);
    }
    // At the centre of the box (point coefficients, for the inside test and least squares).
    ev.run(ym, um, zero.data(), 1, np, &seeds);
    for (int i = 0; i < 2; ++i) {
      rows[i].b_center = ev.coef(i, 1);
      rows[i].a_center.assign(ev.grad(i, 1), ev.grad(i, 1) + np);
      for (int c = 0; c < 6; ++c) rows[i].center.push_back(ym[c].lo());
      rows[i].center.push_back(um[0].lo());
      rows[i].equation = i;
      rows[i].sample = static_cast<int>(k);
      rows[i].source = rec.source;
      rows[i].t = est.t[k];
      data.rows.push_back(std::move(rows[i]));
    }
  }
}

}  // namespace vnmpc
