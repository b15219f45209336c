#include "model/ode_model.h"

#include "model/furuta_pendulum.h"

namespace vnmpc {

int OdeModel::param_index(const std::string& name) const {
  const auto& p = params();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::unique_ptr<OdeModel> make_model(const std::string& name) {
  if (name == FurutaPendulumDynamics::kName) return std::make_unique<FurutaPendulum>();
  return nullptr;
}

std::vector<std::string> model_names() { return {FurutaPendulumDynamics::kName}; }

}  // namespace vnmpc
