#pragma once
// Storage functions: where a model's trajectories can be at any time, bounded with no
// integration. A storage function S(y, p) obeys, along every trajectory of the model with a
// parameter in the box P and inputs in their boxes,
//     dS/dt <= rate(s)   wherever S <= s   (rate nondecreasing in s),
// and its sublevel sets {S <= s} bound some of the states. Then S(y(t)) <= s(t), where s(t)
// solves the comparison equation ds/dt = rate(s) from the largest S over the initial box, and the
// level set of s(t) holds the state at time t: an enclosure that never stops, as wide as the
// level set. For a mechanical model it is the energy: the Furuta pendulum's
// E = 1/2 dq^T M(y3) dq + mug (1 - cos y3) changes at the input power minus the friction losses,
// dE/dt = (tau + w1) y2 + w2 y4 - fv1 y2^2 - fv2 y4^2 (SPEC §2's equations are the Lagrange
// equations of that energy), so released at rest it bounds the pendulum's angle by its release
// angle for as long as the input does little work (docs/coverage.md, *Past the integrator*).

#include <memory>
#include <vector>

#include "model/interval.h"

namespace vnmpc {

class StorageFunction {
 public:
  virtual ~StorageFunction() = default;
  /// Whether the function applies on the parameter box (for the energy: a positive definite mass
  /// matrix, positive gravity, non-negative friction everywhere in it). The other members are
  /// only meaningful on boxes where it does.
  virtual bool applies(const Interval* p) const = 0;
  /// An enclosure of S over the state box y and the parameter box p.
  virtual Interval value(const Interval* y, const Interval* p) const = 0;
  /// An upper bound (rounded up) of dS/dt at every state with S <= s, for every parameter in p
  /// and every input value in the boxes u (one per model input).
  virtual double rate_bound(double s, const Interval* p, const Interval* u) const = 0;
  /// A box holding every state with S <= s that a trajectory started in the box `start` can reach
  /// while S stays <= s (components the level set does not bound are entire).
  virtual std::vector<Interval> level_box(double s, const Interval* p,
                                          const Interval* start) const = 0;
  /// Other storage functions of the same model that may bound trajectories under these inputs
  /// (per sample period, one box per input) more tightly; each is valid on its own, so their
  /// level boxes may be intersected. Default: none.
  virtual std::vector<std::unique_ptr<StorageFunction>> variants(
      const Interval* p, const std::vector<std::vector<Interval>>& inputs) const;
};

/// The energy of the Furuta pendulum (model/furuta_pendulum.h), divided by mug so that its level
/// sets bound the pendulum's angle without the parameter: S = T / mug + 1 - cos y3.
/// `pendulum_input`: the index of a disturbance torque input on the pendulum joint (w2 of
/// FurutaPendulumDisturbed), or -1; input 0 is the torque on the arm.
///
/// With `frame_speed` v, the energy seen from a frame turning with the arm at speed v: T is
/// 1/2 (dq - v e1)^T M (dq - v e1) = T - v p1 + v^2 M11 / 2, where p1 = (M dq)_1 is the arm's
/// momentum. The arm angle does not appear in the Lagrangian, so dp1/dt = tau + w1 - fv1 y2, and
/// dS/dt = [(y2 - v)(tau + w1 - fv1 y2) + (w2 + v^2 mu1 sin(2 y3) / 2) y4 - fv2 y4^2] / mug:
/// under a steady torque near fv1 v, the arm's power nearly cancels (v = 0 is the energy). Its
/// level sets bound y3 the same way (the kinetic term is >= 0).
class FurutaEnergy final : public StorageFunction {
 public:
  explicit FurutaEnergy(int pendulum_input, double frame_speed = 0.0)
      : pendulum_input_(pendulum_input), v_(frame_speed) {}
  bool applies(const Interval* p) const override;
  Interval value(const Interval* y, const Interval* p) const override;
  double rate_bound(double s, const Interval* p, const Interval* u) const override;
  std::vector<Interval> level_box(double s, const Interval* p,
                                  const Interval* start) const override;
  /// Under a mean torque u on the arm (the periods' input centres), frames turning at u / fv1
  /// for five values of fv1 across its interval (none when u or fv1's lower bound is 0).
  std::vector<std::unique_ptr<StorageFunction>> variants(
      const Interval* p, const std::vector<std::vector<Interval>>& inputs) const override;
  double frame_speed() const { return v_; }

 private:
  int pendulum_input_;
  double v_;
};

/// Per sample time t[i] (increasing), an upper bound of S(y(t[i])) along every trajectory with S
/// <= s0 at t[0] and every input within inputs[i] at all times of period [t[i], t[i+1]) (held
/// or not): the comparison equation stepped with outward rounding. +inf from the first period
/// where no bound is proved.
std::vector<double> storage_bounds(const StorageFunction& f, const Interval* p, double s0,
                                   const std::vector<double>& t,
                                   const std::vector<std::vector<Interval>>& inputs);

}  // namespace vnmpc
