#pragma once
// The inverse dynamic model (IDM) as interval-linear constraints on the parameters.
//
// For a model whose IDM residual e(y, ddq, u; p) is linear in p (the pendulum's e = M ddq - R,
// model/furuta_pendulum.h), each sample k and equation i give
//     e_ki(p) = sum_j A_kij p_j + B_ki,
// where A_kij = de/dp_j and B_ki = e(p = 0) are enclosed over the sample's measurement box
// (the filters' intervals of q, dq, ddq and of the input) by automatic differentiation on the
// expression graph of the model's own inverse_dynamics<T> (no second copy of the equations).
// Every p consistent with some point of the measurement box satisfies
//     sum_j A_kij p_j + B_ki  in  [-eps_i, eps_i]
// with eps_i the declared model-error allowance: the relaxation keeps the set sound.

#include <string>
#include <vector>

#include "filters/derivative_pipeline.h"
#include "filters/recording.h"
#include "model/interval.h"

namespace vnmpc {

struct IdmRow {
  std::vector<Interval> a;         ///< coefficients of p over the measurement box (k parameters)
  Interval b;                      ///< the part free of p
  std::vector<Interval> a_center;  ///< coefficients at the centre of the measurement box (thin)
  Interval b_center;
  /// The measurement box centre (y1, y2, y3, y4, ddy1, ddy3, tau), for least squares.
  std::vector<double> center;
  int equation = 0;    ///< 0: arm joint, 1: pendulum joint
  int sample = 0;      ///< index in the filtered data
  std::string source;  ///< recording, for messages
  double t = 0.0;
  /// An integrated row (identify/integral_rows.h): no measurement-box centre, so least squares
  /// skips it.
  bool integrated = false;
};

struct IdmData {
  std::vector<std::string> param_names;
  std::vector<IdmRow> rows;
};

/// The measured torque of each filtered sample as an interval: direct for a torque actuator;
/// through the motor model on the interval arm speed for voltage (tau = kt (V - km dy1) / Rm) and
/// through the paper's eq. (3) for motor speed.
std::vector<Interval> measured_torque(const Recording& rec, const DerivativeEstimate& est);

/// An empty IdmData for the pendulum's parameters (SPEC §2), or with `arm_spring` those of
/// furuta-pendulum+spring (ks last): the rows appended to it then have a coefficient per
/// parameter of that model.
IdmData pendulum_idm_data(bool arm_spring);
/// Whether `data` is for the pendulum with the arm's spring (its parameters are that model's).
bool has_arm_spring(const IdmData& data);

/// IDM rows of the Furuta pendulum for one filtered recording (the model whose parameters
/// `data.param_names` lists; empty: furuta-pendulum's): none at the samples whose speed
/// or acceleration bounds the input refutes (InputCheck), unless `every_sample` (least squares,
/// which takes the centres and no bound).
void append_pendulum_idm(const Recording& rec, const DerivativeEstimate& est, IdmData& data,
                         bool every_sample = false);

}  // namespace vnmpc
