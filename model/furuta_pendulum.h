#pragma once
// The rotary (Furuta) inverted pendulum of Fnadi & Alexandre dit Sandretto (2021), SPEC §2.
// State y = (arm angle rad, arm speed rad/s, pendulum angle rad, pendulum speed rad/s), with
// y3 = 0 hanging down and y3 = pi upright; input tau = torque on the arm (N·m); parameters
// p = (mu1, mu2, mu3, mu4 kg·m², mug kg·m²/s², fv1, fv2 N·m·s/rad).

#include <cmath>
#include <vector>

#include "model/ode_model.h"

namespace vnmpc {

struct FurutaPendulumDynamics {
  static constexpr const char* kName = "furuta-pendulum";
  enum State { kArmAngle, kArmSpeed, kPendulumAngle, kPendulumSpeed };
  enum Param { kMu1, kMu2, kMu3, kMu4, kMug, kFv1, kFv2 };

  static std::vector<Variable> states() {
    return {{"y1", "rad"}, {"y2", "rad/s"}, {"y3", "rad"}, {"y4", "rad/s"}};
  }
  static std::vector<Variable> inputs() { return {{"tau", "N*m"}}; }
  static std::vector<Variable> params() {
    return {{"mu1", "kg*m^2"},     {"mu2", "kg*m^2"},    {"mu3", "kg*m^2"},   {"mu4", "kg*m^2"},
            {"mug", "kg*m^2/s^2"}, {"fv1", "N*m*s/rad"}, {"fv2", "N*m*s/rad"}};
  }

  /// M(y3) [dy2; dy4] = [R1; R2], solved by Cramer's rule with the one determinant Delta.
  template <class T>
  static void rhs(const T* y, const T* u, const T* p, T* dy) {
    using std::cos;
    using std::sin;
    const T& mu1 = p[kMu1];
    const T& mu2 = p[kMu2];
    const T& mu3 = p[kMu3];
    const T& mu4 = p[kMu4];
    const T s = sin(y[kPendulumAngle]);
    const T c = cos(y[kPendulumAngle]);
    const T gamma1 = u[0] - p[kFv1] * y[kArmSpeed];
    const T gamma2 = -(p[kFv2] * y[kPendulumSpeed]);
    const T m11 = mu2 + mu1 * (s * s);
    const T m12 = mu3 * c;
    const T delta = mu4 * m11 - m12 * m12;
    // sin(2 y3) = 2 s c
    const T r1 = mu3 * s * (y[kPendulumSpeed] * y[kPendulumSpeed]) -
                 T(2.0) * mu1 * s * c * y[kArmSpeed] * y[kPendulumSpeed] + gamma1;
    const T r2 = mu1 * s * c * (y[kArmSpeed] * y[kArmSpeed]) + gamma2 - p[kMug] * s;
    dy[kArmAngle] = y[kArmSpeed];
    dy[kArmSpeed] = (mu4 * r1 - m12 * r2) / delta;
    dy[kPendulumAngle] = y[kPendulumSpeed];
    dy[kPendulumSpeed] = (m11 * r2 - m12 * r1) / delta;
  }
};

using FurutaPendulum = ModelOf<FurutaPendulumDynamics>;

}  // namespace vnmpc
