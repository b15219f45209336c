#include "model/furuta_pendulum.h"

namespace vnmpc {

const OdeModel* furuta_pendulum_model(const std::string& name) {
  static const FurutaPendulum pendulum;
  static const FurutaPendulumSpring spring;
  if (name == pendulum.name()) return &pendulum;
  if (name == spring.name()) return &spring;
  return nullptr;
}

}  // namespace vnmpc
