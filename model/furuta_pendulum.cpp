#include "model/furuta_pendulum.h"

#include <type_traits>

namespace vnmpc {

const OdeModel* furuta_pendulum_model(const std::string& name) {
  static const FurutaPendulum pendulum;
  static const FurutaPendulumSpring spring;
  if (name == pendulum.name()) return &pendulum;
  if (name == spring.name()) return &spring;
  return nullptr;
}

namespace {

// The pendulum driven through a DC motor, with its rhs compiled for doubles and intervals (the
// baseline optimiser and the point integrators call the double one in their inner loops) and
// its graph traced from the same template.
class VoltageDrivenPendulum final : public OdeModel {
 public:
  VoltageDrivenPendulum(double kt, double km, double rm, bool spring, bool disturbed)
      : kt_(kt),
        km_(km),
        rm_(rm),
        spring_(spring),
        disturbed_(disturbed),
        states_(FurutaPendulumDynamics::states()),
        params_(spring ? FurutaPendulumSpringDynamics::params() : FurutaPendulumDynamics::params()),
        graph_(4, disturbed ? 2 : 1, static_cast<int>(params_.size())) {
    inputs_.push_back({"voltage", "V"});
    if (disturbed_) inputs_.push_back({"w2", "N*m"});
    std::vector<Tracer> y, u, p, dy(4);
    for (int i = 0; i < 4; ++i) y.emplace_back(&graph_, graph_.variable(ExprOp::kState, i));
    for (int i = 0; i < n_inputs(); ++i)
      u.emplace_back(&graph_, graph_.variable(ExprOp::kInput, i));
    for (int i = 0; i < n_params(); ++i)
      p.emplace_back(&graph_, graph_.variable(ExprOp::kParam, i));
    eval(y.data(), u.data(), p.data(), dy.data());
    for (int i = 0; i < 4; ++i) graph_.set_output(i, dy[static_cast<std::size_t>(i)].id(graph_));
  }

  std::string name() const override {
    return spring_ ? "furuta-pendulum+spring+voltage" : "furuta-pendulum+voltage";
  }
  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& inputs() const override { return inputs_; }
  const std::vector<Variable>& params() const override { return params_; }
  void rhs(const double* y, const double* u, const double* p, double* dy) const override {
    eval(y, u, p, dy);
  }
  void rhs(const Interval* y, const Interval* u, const Interval* p, Interval* dy) const override {
    eval(y, u, p, dy);
  }
  const ExprGraph& graph() const override { return graph_; }

 private:
  // A motor constant as T: itself in doubles, an enclosure of the double otherwise.
  template <class T>
  static T constant(double v) {
    if constexpr (std::is_same_v<T, double>)
      return v;
    else
      return T(Interval(v));
  }
  template <class T>
  void eval(const T* y, const T* u, const T* p, T* dy) const {
    const T tau[1] = {constant<T>(kt_) * (u[0] - constant<T>(km_) * y[1]) / constant<T>(rm_)};
    T m[3], r[2];
    if (spring_)
      FurutaPendulumSpringDynamics::mechanics(y, tau, p, m, r);
    else
      FurutaPendulumDynamics::mechanics(y, tau, p, m, r);
    if (disturbed_) r[1] = r[1] + u[1];
    FurutaPendulumDynamics::solve(y, m, r, dy);
  }

  double kt_, km_, rm_;
  bool spring_, disturbed_;
  std::vector<Variable> states_, inputs_, params_;
  ExprGraph graph_;
};

}  // namespace

std::unique_ptr<OdeModel> furuta_pendulum_voltage_model(double kt, double km, double rm,
                                                        bool spring, bool disturbed) {
  return std::make_unique<VoltageDrivenPendulum>(kt, km, rm, spring, disturbed);
}

}  // namespace vnmpc
