#include "model/ode_model.h"

namespace vnmpc {

int OdeModel::param_index(const std::string& name) const {
  const auto& p = params();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace vnmpc
