#pragma once
// The pendulum's equations of motion integrated against a tent kernel: interval-linear rows in
// the parameters whose coefficients come from the encoder angles themselves, not from the
// filters' second derivatives.
//
// Each joint's equation is d/dt p_i = Q_i, with the momenta (model/furuta_pendulum.h)
//     p1 = (mu2 + mu1 s^2) dq1 + mu3 c dq2,        p2 = mu3 c dq1 + mu4 dq2,
//     Q1 = tau - fv1 dq1 (+ w1),                   Q2 = mu1 s c dq1^2 - mu3 s dq1 dq2
//                                                       - mug s - fv2 dq2 (+ w2),
// s = sin q2, c = cos q2. A tent K on [t_a, t_b], K(t_a) = K(t_b) = 0, K(t_m) = 1, slopes 1/tL
// and -1/tR, gives by parts  int K Q = int K p' = (1/tR) int_m^b p - (1/tL) int_a^m p, and the
// integrals of the momenta are angle differences (int dq1 = [q1], int c dq2 = [sin q2]) or
// Stieltjes integrals of a function of q2 against q1 (int s^2 dq1, int c dq1). So
//   arm:      mu2 D2[q1] + mu1 S[s^2] + mu3 D2[sin q2] + fv1 F[q1] - int K tau  in  eps1 int K
//   pendulum: mu4 D2[q2] + mu3 (S[c] + int K s dq1 dq2) - mu1 int K s c dq1^2 + mug int K s
//             + fv2 F[q2]                                                   in  eps2 int K
// with D2[x] = (x_b - x_m) / tR - (x_m - x_a) / tL, F[x] = (1/tR) int_m^b x - (1/tL) int_a^m x,
// S[f] = (1/tR) int_m^b f(q2) dq1 - (1/tL) int_a^m f(q2) dq1; each row is divided by int K, so
// the model-error allowance eps_i (N·m, a bounded disturbance torque) is the one of the IDM
// rows. One count of quantisation enters D2 as 4 counts / tau, where the IDM rows carry the
// differentiator's gain on ddq: on ideal-plant recordings at 500 Hz-2 kHz these rows are what
// brings the box below the paper's widths (docs/identification.md).
//
// Soundness. Every angle is the reading's interval (the true angle at the sample time lies in
// it); the terms that need a speed (the two products in Q2) take the filters' bounds. Integrals
// between samples use the trapezoid (and its Stieltjes analogue, written so that each reading
// enters once) plus the rule's error, h^3/12 max|g''| per period. That error needs bounds of
// the speeds, accelerations and jerks between samples: `margin` times the largest bound the
// filters give for dq and ddq at the window's samples (a motion far below the sampling rate
// does not peak between samples), and 2 pi cutoff times `margin` times the recording's largest ddq
// bound for the jerk (Bernstein's inequality for a motion band-limited below the cut-off). Both are
// the filters' own band assumption, no new one; the error terms are about 1e-3 of the coefficients
// on the bundled data.
//
// Held-input windows. Where the recorded input refutes the filters' bounds (InputCheck: a voltage
// held per sample above the band), the band assumption is wrong, and the rows are built without
// it (IntegralRowOptions::held_rows): the arm's coefficients are readings (D2, and the Stieltjes
// sum's readings), its input integral is exact for an input held on each period, and the rule's
// errors take |ddq_j| <= A_j between samples and the speeds the readings' chords allow
// (a motion smooth within each period, its acceleration jumping at the samples). The pendulum's
// row's speed products, whose trapezoid error would need jerks, are enclosed over each period
// instead: the speeds within the chords' bounds, the angle within A h^2 / 8 of its chord.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "filters/derivative_pipeline.h"
#include "filters/recording.h"
#include "identify/idm_data.h"
#include "identify/sivia.h"

namespace vnmpc {

struct IntegralRowOptions {
  /// Kernel lengths t_b - t_a (s); empty: no rows. Windows start every `stride` x length.
  std::vector<double> windows{0.2, 0.3, 0.4, 0.6, 0.8, 1.2};
  double stride = 0.25;
  /// Between samples |dq| and |ddq| stay below margin x the largest filtered bound.
  double margin = 1.5;
  /// The automatic allowance (integral_rows_allowance) is this times the centres' one.
  double allowance_margin = 3.0;
  /// Windows holding samples whose bounds the recorded input refutes (InputCheck: a voltage held
  /// per sample above the filters' band) give rows built without the filters: their angles are
  /// readings, the arm's input integral is exact for a held input, and the rule errors need only
  /// |dq_j| and |ddq_j| between samples. Those come from an acceleration bound of the held-input
  /// motion, |ddq_j(t)| <= A_j at every t (a motion whose acceleration jumps at the samples, not
  /// a band-limited one), and the readings' chords: on a period of length h,
  /// |dq_j(t)| <= |q_j(t_i+1) - q_j(t_i)| / h + A_j h / 2. The pendulum's speed products are
  /// enclosed over each period with these bounds (their trapezoid would need jerks).
  bool held_rows = true;
  /// A_j (rad/s^2, arm and pendulum); 0: automatic, `held_margin` times the largest second
  /// difference the readings allow (their intervals, quantisation included). An assumption like
  /// the filters' band, not a proof: the readings cannot see an acceleration that alternates at
  /// the sampling rate. On scipy simulations driven by a held white-noise voltage the automatic
  /// bound is 3.2-3.6x the true largest acceleration at 100 Hz, 57-69x at 500 Hz (quantisation);
  /// a given one the readings refute is caught by refute_held_acceleration
  /// (docs/identification.md).
  std::array<double, 2> held_acceleration{0.0, 0.0};
  double held_margin = 2.0;
  std::string validate() const;
};

/// What append_pendulum_integral_rows built on held-input windows.
struct HeldRowsReport {
  int rows = 0;                              ///< rows (arm and pendulum) on refuted windows
  std::array<double, 2> acceleration{0, 0};  ///< the largest A_j used (rad/s^2)
};

/// The integrated rows of one filtered recording (equation 0: arm, 1: pendulum), appended to
/// `data` with `integrated = true` (least squares skips them). `allowance` (may be empty: none)
/// holds per kernel length of `options.windows` the arm's and the pendulum's allowance (N·m):
/// each row is widened by it on top of the LP's eps of its equation; the held-input windows'
/// rows take `held_allowance` instead if given (IntegralRowOptions::held_rows). Returns the number
/// appended; `held` (may be null) accumulates what the held-input windows gave. For the model with
/// the arm's spring (`data` from pendulum_idm_data(true)) the arm's rows have the coefficient
/// `int K q1` of ks (the trapezoid on the readings, plus its error term), the pendulum's 0.
/// `data` empty: furuta-pendulum's parameters.
using IntegralAllowance = std::vector<std::array<double, 2>>;
int append_pendulum_integral_rows(const Recording& rec, const DerivativeEstimate& est,
                                  const IntegralRowOptions& options, IdmData& data,
                                  const IntegralAllowance& allowance = {},
                                  const IntegralAllowance& held_allowance = {},
                                  HeldRowsReport* held = nullptr);

/// Where the readings refute an acceleration bound of the held-input rows: a sample whose second
/// difference's interval (the readings' intervals, widened for the time stamps' uncertainty)
/// lies wholly beyond +-A_j. That difference is a weighted mean of ddq_j over the two periods
/// around the sample, so |ddq_j| <= A_j cannot hold there. The first such sample, if any
/// (`sample`: its index in the recording).
struct HeldAccelerationMiss {
  std::size_t sample = 0;
  int joint = 0;          ///< 0: arm (y1), 1: pendulum (y3)
  double at_least = 0.0;  ///< the mean |ddq_j| the readings prove there (rad/s^2)
};
std::optional<HeldAccelerationMiss> refute_held_acceleration(const Recording& rec,
                                                             const DerivativeEstimate& est,
                                                             const std::array<double, 2>& bound);

/// The automatic model-error allowance of the integrated rows, per kernel length (N·m, arm and
/// pendulum): the smallest allowance for which some parameter of `prior` satisfies the rows
/// built on the filtered angles' midpoints (and the speed bounds' midpoints, thin), times
/// `allowance_margin`. The rows' own intervals cannot see an unmodelled torque that a parameter
/// bias explains as well (on the rich synthetic plant they need a tenth of what the truth
/// needs); rows on smoothed angles can, without the readings' quantisation noise (on the ideal
/// plant they need almost nothing). Per length, because an unmodelled torque that changes sign
/// (Coulomb friction, an input lag) averages out over long kernels: one allowance for all would
/// be the short kernels'. A heuristic like every automatic allowance: measured, not proved (on
/// 12 rich-plant recordings it is at least 0.46 of what the truth needs, per length; hence the
/// margin of 3; docs/identification.md). `centres` (may be null) receives the allowances before
/// the margin. With `held`, the same for the held-input windows' rows alone
/// (IntegralRowOptions::held_rows): they get an allowance of their own,
/// so a recording whose unmodelled torque is larger (the QUBE's white-noise files need 11.4 mN m
/// where its falls need 2.6) does not loosen the others' rows; without, the rows of the windows
/// whose bounds stand. The prior's size says which model (7: furuta-pendulum, 8: with the arm's
/// spring).
IntegralAllowance integral_rows_allowance(const std::vector<const Recording*>& recordings,
                                          const std::vector<const DerivativeEstimate*>& ests,
                                          const IntegralRowOptions& options, const ParamBox& prior,
                                          IntegralAllowance* centres = nullptr, bool held = false);

}  // namespace vnmpc
