#pragma once
// The model layer: an ODE dy/dt = f(y, u, p) with n states, m inputs and k parameters, each
// named and with a unit. The dynamics are written once, as a template on the scalar type
// (double, Interval, ceres::Jet, Tracer), in a "dynamics" struct:
//
//   struct MyDynamics {
//     static constexpr const char* kName = "my-model";
//     static std::vector<Variable> states();   // names and units, in order
//     static std::vector<Variable> inputs();
//     static std::vector<Variable> params();
//     template <class T>
//     static void rhs(const T* y, const T* u, const T* p, T* dy);  // dy = f(y, u, p)
//   };
//
// ModelOf<MyDynamics> turns it into an OdeModel, which the integrator, the identification and
// the controller use without knowing which model it is.

#include <memory>
#include <string>
#include <vector>

#include "model/expression.h"
#include "model/interval.h"

namespace vnmpc {

class StorageFunction;  // model/storage_function.h

struct Variable {
  std::string name;
  std::string unit;
};

class OdeModel {
 public:
  virtual ~OdeModel() = default;

  virtual std::string name() const = 0;
  virtual const std::vector<Variable>& states() const = 0;
  virtual const std::vector<Variable>& inputs() const = 0;
  virtual const std::vector<Variable>& params() const = 0;
  int n_states() const { return static_cast<int>(states().size()); }
  int n_inputs() const { return static_cast<int>(inputs().size()); }
  int n_params() const { return static_cast<int>(params().size()); }

  /// dy = f(y, u, p) in double precision (non-validated; for point simulation).
  virtual void rhs(const double* y, const double* u, const double* p, double* dy) const = 0;
  /// An enclosure of f over boxes (natural interval extension).
  virtual void rhs(const Interval* y, const Interval* u, const Interval* p, Interval* dy) const = 0;

  /// The expression graph of f, recorded once.
  virtual const ExprGraph& graph() const = 0;

  /// A storage function of the model (model/storage_function.h: an energy whose level sets bound
  /// the states for all time), or null. ModelOf<D> has one when D declares `storage()`.
  virtual const StorageFunction* storage() const { return nullptr; }

  /// Index of the parameter called `name`, or -1.
  int param_index(const std::string& name) const;
};

template <class Dynamics>
class ModelOf final : public OdeModel {
 public:
  ModelOf()
      : states_(Dynamics::states()),
        inputs_(Dynamics::inputs()),
        params_(Dynamics::params()),
        graph_(trace()) {}

  std::string name() const override { return Dynamics::kName; }
  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& inputs() const override { return inputs_; }
  const std::vector<Variable>& params() const override { return params_; }
  void rhs(const double* y, const double* u, const double* p, double* dy) const override {
    Dynamics::rhs(y, u, p, dy);
  }
  void rhs(const Interval* y, const Interval* u, const Interval* p, Interval* dy) const override {
    Dynamics::rhs(y, u, p, dy);
  }
  const ExprGraph& graph() const override { return graph_; }
  const StorageFunction* storage() const override {
    if constexpr (requires { Dynamics::storage(); })
      return &Dynamics::storage();
    else
      return nullptr;
  }

 private:
  ExprGraph trace() const {
    const int n = static_cast<int>(states_.size());
    const int m = static_cast<int>(inputs_.size());
    const int k = static_cast<int>(params_.size());
    ExprGraph g(n, m, k);
    std::vector<Tracer> y, u, p, dy(n);
    for (int i = 0; i < n; ++i) y.emplace_back(&g, g.variable(ExprOp::kState, i));
    for (int i = 0; i < m; ++i) u.emplace_back(&g, g.variable(ExprOp::kInput, i));
    for (int i = 0; i < k; ++i) p.emplace_back(&g, g.variable(ExprOp::kParam, i));
    Dynamics::rhs(y.data(), u.data(), p.data(), dy.data());
    for (int i = 0; i < n; ++i) g.set_output(i, dy[i].id(g));
    return g;
  }

  std::vector<Variable> states_, inputs_, params_;
  ExprGraph graph_;
};

}  // namespace vnmpc
