#include "model/furuta_pendulum.h"

#include "model/graph_model.h"

namespace vnmpc {

const OdeModel* furuta_pendulum_model(const std::string& name) {
  static const FurutaPendulum pendulum;
  static const FurutaPendulumSpring spring;
  if (name == pendulum.name()) return &pendulum;
  if (name == spring.name()) return &spring;
  return nullptr;
}

std::unique_ptr<OdeModel> furuta_pendulum_voltage_model(double kt, double km, double rm,
                                                        bool spring, bool disturbed) {
  const std::vector<Variable> params =
      spring ? FurutaPendulumSpringDynamics::params() : FurutaPendulumDynamics::params();
  const int np = static_cast<int>(params.size());
  const int m_in = disturbed ? 2 : 1;
  ExprGraph g(4, m_in, np);
  std::vector<Tracer> y, u, p, dy(4);
  for (int i = 0; i < 4; ++i) y.emplace_back(&g, g.variable(ExprOp::kState, i));
  for (int i = 0; i < m_in; ++i) u.emplace_back(&g, g.variable(ExprOp::kInput, i));
  for (int i = 0; i < np; ++i) p.emplace_back(&g, g.variable(ExprOp::kParam, i));
  const Tracer tau[1] = {Tracer(Interval(kt)) * (u[0] - Tracer(Interval(km)) * y[1]) /
                         Tracer(Interval(rm))};
  Tracer m[3], r[2];
  if (spring)
    FurutaPendulumSpringDynamics::mechanics(y.data(), tau, p.data(), m, r);
  else
    FurutaPendulumDynamics::mechanics(y.data(), tau, p.data(), m, r);
  if (disturbed) r[1] = r[1] + u[1];
  FurutaPendulumDynamics::solve(y.data(), m, r, dy.data());
  for (int i = 0; i < 4; ++i) g.set_output(i, dy[i].id(g));
  std::vector<Variable> inputs{{"voltage", "V"}};
  if (disturbed) inputs.push_back({"w2", "N*m"});
  return std::make_unique<GraphModel>(
      spring ? "furuta-pendulum+spring+voltage" : "furuta-pendulum+voltage",
      FurutaPendulumDynamics::states(), std::move(inputs), params, std::move(g));
}

}  // namespace vnmpc
