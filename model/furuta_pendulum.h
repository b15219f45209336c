#pragma once
// The rotary (Furuta) inverted pendulum of Fnadi & Alexandre dit Sandretto (2021), SPEC §2.
// State y = (arm angle rad, arm speed rad/s, pendulum angle rad, pendulum speed rad/s), with
// y3 = 0 hanging down and y3 = pi upright; input tau = torque on the arm (N·m); parameters
// p = (mu1, mu2, mu3, mu4 kg·m², mug kg·m²/s², fv1, fv2 N·m·s/rad).

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "model/ode_model.h"

namespace vnmpc {

struct FurutaPendulumDynamics {
  /// [lo.hi, hi.lo]: the largest interval inside every value the two enclosures allow.
  static Interval inner(const Interval& lo, const Interval& hi) {
    return Interval(lo.hi(), hi.lo());
  }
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

  /// The equations, once: the mass matrix M(y3) (symmetric 2x2: m11, m12, m22) and the right-hand
  /// side R = (R1, R2) of M [ddy1; ddy3] = R, with ddy1 = dy2 and ddy3 = dy4.
  template <class T>
  static void mechanics(const T* y, const T* u, const T* p, T* m, T* r) {
    using std::cos;
    using std::sin;
    const T& mu1 = p[kMu1];
    const T s = sin(y[kPendulumAngle]);
    const T c = cos(y[kPendulumAngle]);
    const T gamma1 = u[0] - p[kFv1] * y[kArmSpeed];
    const T gamma2 = -(p[kFv2] * y[kPendulumSpeed]);
    m[0] = p[kMu2] + mu1 * (s * s);
    m[1] = p[kMu3] * c;
    m[2] = p[kMu4];
    // sin(2 y3) = 2 s c
    r[0] = p[kMu3] * s * (y[kPendulumSpeed] * y[kPendulumSpeed]) -
           T(2.0) * mu1 * s * c * y[kArmSpeed] * y[kPendulumSpeed] + gamma1;
    r[1] = mu1 * s * c * (y[kArmSpeed] * y[kArmSpeed]) + gamma2 - p[kMug] * s;
  }

  /// dy = f(y, u, p): M [dy2; dy4] = R by eliminating with the pivot m22 = mu4, which holds no
  /// state: a = m12 / m22, dy2 = (R1 - a R2) / (m11 - a m12), dy4 = (R2 - m12 dy2) / m22. In
  /// exact arithmetic this is Cramer's rule; in interval and affine arithmetic it names each
  /// parameter fewer times than Cramer's (m22 R1 - m12 R2) / Delta, so its enclosures over wide
  /// parameter boxes are tighter: B4's single integration reaches 0.068 s instead of 0.051 s.
  template <class T>
  static void rhs(const T* y, const T* u, const T* p, T* dy) {
    T m[3], r[2];
    mechanics(y, u, p, m, r);
    solve(y, m, r, dy);
  }
  /// dy from the mass matrix and right-hand side (the elimination above).
  template <class T>
  static void solve(const T* y, const T* m, const T* r, T* dy) {
    const T a = m[1] / m[2];
    dy[kArmAngle] = y[kArmSpeed];
    dy[kArmSpeed] = (r[0] - a * r[1]) / (m[0] - a * m[1]);
    dy[kPendulumAngle] = y[kPendulumSpeed];
    dy[kPendulumSpeed] = (r[1] - m[1] * dy[kArmSpeed]) / m[2];
  }

  /// The paper's safety limits (§4.2): |y1| <= 2 pi, |y2| <= 52.4 rad/s, |y3| <= 2 pi,
  /// |y4| <= 100 rad/s, rounded inward (a box proved inside them is inside the real limits).
  static std::vector<Interval> state_limits() {
    const Interval two_pi = Interval(2.0) * pi();
    return {inner(-two_pi, two_pi), inner(-Interval::decimal("52.4"), Interval::decimal("52.4")),
            inner(-two_pi, two_pi), inner(Interval(-100.0), Interval(100.0))};
  }
  /// The paper's torque limits, |tau| <= 8.05 N·m, rounded inward.
  static std::vector<Interval> input_limits() {
    return {inner(-Interval::decimal("8.05"), Interval::decimal("8.05"))};
  }
  /// The torque a DC motor (tau = kt (V - km y2) / rm) delivers at every arm speed within the
  /// state limits (|y2| <= 52.4 rad/s) with |V| <= v_max: |tau| <= kt (v_max - km 52.4) / rm,
  /// rounded inward, so every torque of the box is reachable by a voltage within the limit
  /// whatever the arm's admissible speed. For the QUBE-Servo 2 (kt = km = 0.042, rm = 8.4 ohm) at
  /// 10 V: 0.0390 N*m. Empty when the back-EMF at the speed limit uses up v_max.
  static std::vector<Interval> motor_input_limits(double v_max, double kt, double km, double rm) {
    const Interval speed = Interval::decimal("52.4");
    const Interval tau = Interval(kt) * (Interval(v_max) - Interval(km) * speed) / Interval(rm);
    if (!(tau.lo() > 0.0)) return {Interval::empty()};
    return {Interval(-tau.lo(), tau.lo())};
  }
  /// The paper's reference: upright, y3 in [pi - 0.1, pi + 0.1] (rounded inward), arm and speeds
  /// at 0.
  static std::vector<Interval> upright_reference() {
    const Interval tenth = Interval::decimal("0.1");
    return {Interval(0.0), Interval(0.0), inner(pi() - tenth, pi() + tenth), Interval(0.0)};
  }

  /// State weights that swing the pendulum up and hold it with a 0.16 s horizon and the LQR
  /// terminal cost (nmpc/nmpc_problem.h: lqr_terminal_weights): diag(0.1, 0.01, 1000, 0.1). The
  /// paper's diag(1000, 1000, 1000, 1000) weighs the speeds as much as the angles, and over 0.16 s
  /// staying down then costs less than swinging up (measured: the pendulum never leaves the
  /// bottom, with or without the terminal cost); see docs/nmpc.md.
  static std::vector<double> swing_up_state_weights() { return {0.1, 0.01, 1000.0, 0.1}; }

  /// The energy, divided by mug (model/storage_function.h: FurutaEnergy).
  static const StorageFunction& storage();

  /// The inverse dynamic model (SPEC §2): e = M [ddy1; ddy3] - R, zero on every true trajectory;
  /// linear in p. `y` = (y1, y2, y3, y4), `dd` = (ddy1, ddy3).
  template <class T>
  static void inverse_dynamics(const T* y, const T* dd, const T* u, const T* p, T* e) {
    T m[3], r[2];
    mechanics(y, u, p, m, r);
    residual(m, r, dd, e);
  }
  /// e = M dd - R from the mass matrix and right-hand side.
  template <class T>
  static void residual(const T* m, const T* r, const T* dd, T* e) {
    e[0] = m[0] * dd[0] + m[1] * dd[1] - r[0];
    e[1] = m[1] * dd[0] + m[2] * dd[1] - r[1];
  }
};

using FurutaPendulum = ModelOf<FurutaPendulumDynamics>;

/// The pendulum with a second input: an unknown disturbance torque w2 on the pendulum joint
/// (N·m), added to R2. Output-error identification carries the model error of each joint as an
/// input interval: on the arm as a widening of tau, on the pendulum as w2.
struct FurutaPendulumDisturbedDynamics {
  static constexpr const char* kName = "furuta-pendulum+w2";
  static std::vector<Variable> states() { return FurutaPendulumDynamics::states(); }
  static std::vector<Variable> inputs() { return {{"tau", "N*m"}, {"w2", "N*m"}}; }
  static std::vector<Variable> params() { return FurutaPendulumDynamics::params(); }
  template <class T>
  static void rhs(const T* y, const T* u, const T* p, T* dy) {
    T m[3], r[2];
    FurutaPendulumDynamics::mechanics(y, u, p, m, r);
    r[1] = r[1] + u[1];
    FurutaPendulumDynamics::solve(y, m, r, dy);
  }
  /// The energy with w2's power on the pendulum joint.
  static const StorageFunction& storage();
};

using FurutaPendulumDisturbed = ModelOf<FurutaPendulumDisturbedDynamics>;

/// The pendulum with a spring on the arm (a cable's pull, as the QUBE-Servo 2's residuals show:
/// docs/identification.md): an 8th parameter ks (N·m/rad) and the torque -ks y1 on the arm,
/// added to R1. The arm's zero is the spring's rest position. No energy (storage()) is declared:
/// the spring's potential is not in FurutaEnergy, so no level set bounds this model's tubes.
struct FurutaPendulumSpringDynamics {
  static constexpr const char* kName = "furuta-pendulum+spring";
  enum Param { kKs = FurutaPendulumDynamics::kFv2 + 1 };
  static std::vector<Variable> states() { return FurutaPendulumDynamics::states(); }
  static std::vector<Variable> inputs() { return FurutaPendulumDynamics::inputs(); }
  static std::vector<Variable> params() {
    std::vector<Variable> v = FurutaPendulumDynamics::params();
    v.push_back({"ks", "N*m/rad"});
    return v;
  }
  template <class T>
  static void mechanics(const T* y, const T* u, const T* p, T* m, T* r) {
    FurutaPendulumDynamics::mechanics(y, u, p, m, r);
    r[0] = r[0] - p[kKs] * y[FurutaPendulumDynamics::kArmAngle];
  }
  template <class T>
  static void rhs(const T* y, const T* u, const T* p, T* dy) {
    T m[3], r[2];
    mechanics(y, u, p, m, r);
    FurutaPendulumDynamics::solve(y, m, r, dy);
  }
  /// e = M [ddy1; ddy3] - R, with the spring in R1 (linear in p, ks included).
  template <class T>
  static void inverse_dynamics(const T* y, const T* dd, const T* u, const T* p, T* e) {
    T m[3], r[2];
    mechanics(y, u, p, m, r);
    FurutaPendulumDynamics::residual(m, r, dd, e);
  }
};

using FurutaPendulumSpring = ModelOf<FurutaPendulumSpringDynamics>;

/// The spring model with the pendulum's disturbance input w2 (as FurutaPendulumDisturbed).
struct FurutaPendulumSpringDisturbedDynamics {
  static constexpr const char* kName = "furuta-pendulum+spring+w2";
  static std::vector<Variable> states() { return FurutaPendulumDynamics::states(); }
  static std::vector<Variable> inputs() { return FurutaPendulumDisturbedDynamics::inputs(); }
  static std::vector<Variable> params() { return FurutaPendulumSpringDynamics::params(); }
  template <class T>
  static void rhs(const T* y, const T* u, const T* p, T* dy) {
    T m[3], r[2];
    FurutaPendulumSpringDynamics::mechanics(y, u, p, m, r);
    r[1] = r[1] + u[1];
    FurutaPendulumDynamics::solve(y, m, r, dy);
  }
};

using FurutaPendulumSpringDisturbed = ModelOf<FurutaPendulumSpringDisturbedDynamics>;

/// The pendulum model a parameter file names: "furuta-pendulum" (SPEC §2, 7 parameters) or
/// "furuta-pendulum+spring" (8); null for any other name.
const OdeModel* furuta_pendulum_model(const std::string& name);

/// The pendulum driven through a DC motor: the voltage V is the first input and the arm's torque
/// is tau = kt (V - km y2) / rm (the back-EMF exact, in the model); with `disturbed`, a second
/// input w2 (N*m) on the pendulum's joint, as FurutaPendulumDisturbed's. The mechanics are the
/// pendulum's own (with `spring`, furuta-pendulum+spring's), traced into a graph. Named
/// "furuta-pendulum[+spring]+voltage".
std::unique_ptr<OdeModel> furuta_pendulum_voltage_model(double kt, double km, double rm,
                                                        bool spring, bool disturbed);

}  // namespace vnmpc
