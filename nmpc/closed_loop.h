#pragma once
// The receding-horizon loop on a simulated plant (SPEC §6): at each control instant the
// validated NMPC computes an input from the observer's state box; the plant (point parameters,
// integrated accurately, not validated: it plays the real system) runs one period under that
// input; its encoders are read (quantised); the observer predicts and corrects. The controller
// never sees the plant's state, only the readings.
//
// Because the truth is known here, the loop also checks the guarantees at every step: the
// plant's trajectory inside the tube predicted for the applied input (at `checks_per_period`
// times per period and at its end), its state inside the observer's box, and inside the NMPC's
// proved tube over the first period. Any escape is a bug (or a plant outside the model).

#include <functional>
#include <string>
#include <vector>

#include "model/observer.h"
#include "nmpc/validated_nmpc.h"

namespace vnmpc {

/// The plant's dynamics dy = f(y, u) (its own parameters built in).
using PlantDynamics = std::function<void(const double* y, const double* u, double* dy)>;

/// The simulated plant. A plant given by `dynamics` is integrated by Boost.Odeint's dopri5 at
/// ClosedLoopOptions::plant_tolerance (its error controlled, not bounded: about 1e-10 over a
/// second). A plant given as a model with point parameters (`model`, `params`) is integrated
/// by the validated integrator and its state is the midpoint of that thin enclosure: its error
/// is below the enclosure's width (about 1e-13 per period), so even a tube from a point state of
/// a point model can be checked against it.
struct Plant {
  PlantDynamics dynamics;
  const OdeModel* model = nullptr;
  std::vector<double> params;
};

/// The plant as a model with point parameters.
Plant model_plant(const OdeModel& model, std::vector<double> params);

struct EncoderModel {
  /// Indices of the measured states and the size of one count of each (state units).
  std::vector<int> measured;
  std::vector<double> step;
  /// The plant's counters floor: reading = floor(y / step) step. The observer takes the true
  /// value within one full count either side of the reading (the sound default when the
  /// convention is unknown), or within [reading, reading + step] when `floor_known`.
  bool floor_known = false;
  /// The reading of y, and the interval the observer gives it.
  std::vector<double> read(const std::vector<double>& y) const;
  std::vector<Interval> intervals(const std::vector<double>& readings) const;
};

struct ClosedLoopOptions {
  double t_end = 0.3;
  /// The initial box the controller is told (n) and the plant's true initial state inside it.
  std::vector<Interval> y0_box;
  std::vector<double> y0;
  EncoderModel encoders;
  /// Times inside each period at which the guarantees are checked (besides its end).
  int checks_per_period = 4;
  /// Plant integration tolerance (Boost.Odeint dopri5).
  double plant_tolerance = 1e-12;
  /// The guarantee checks allow the plant this much error of its own (state units): a dopri5
  /// plant's error is controlled to plant_tolerance, not bounded, and a tube from a point state
  /// with point parameters can be thinner than that error. For a model plant (see Plant) the
  /// slack is its enclosure's half-width instead.
  double check_slack = 1e-8;
  /// The baseline (guide, fallback) starts from the observer box's midpoint while every
  /// component of the box is narrower than this share of its state limit's width and the box is
  /// proved; otherwise from a point estimate (the point model predicted over the period, its
  /// measured states set to the readings and their rates corrected by the innovation over the
  /// period), clamped into the box when the box is proved. Not part of any proof.
  double trust_width = 0.02;
  /// After the observer is refuted or fails, the controller goes on (unproved) from an assumed
  /// box: the readings, and the point estimate +- half this share of each state limit's width.
  double recovery_band = 0.02;
  /// Keep the NMPC's proved tube over the whole horizon for every step (memory: about 4 kB a
  /// step); otherwise only its first period is kept.
  bool keep_horizon_tubes = false;
  std::string validate(int n) const;
};

struct ClosedLoopStep {
  double t = 0.0;
  std::vector<double> y;         ///< the plant's true state at t
  std::vector<double> readings;  ///< the encoder readings at t
  std::vector<Interval> box;     ///< the observer's box at t (what the controller saw)
  ObserverStatus observer = ObserverStatus::kOk;  ///< how that box was obtained
  NmpcStatus status = NmpcStatus::kNoProof;
  /// The NMPC proved its sequence, and the box it started from is proved (observer ok, model
  /// not refuted at this step or earlier).
  bool proved = false;
  /// The period is covered by a proof (NmpcStepSummary::covered): this step's, or an earlier
  /// one's whose tail the fallback sent; and this step's box is proved (so was the proof's). The
  /// plant then stays inside the state limits over the period, and to `covered_until` if the
  /// steps after it are covered by the same proof.
  bool covered = false;
  double covered_until = 0.0;
  std::vector<double> applied;                ///< on [t, t + Tc)
  std::vector<std::vector<Interval>> inputs;  ///< the proved sequence (empty if none)
  Interval cost = Interval::empty();
  /// The covering proof's tube from t (first period, or to its horizon's end: keep_horizon_tubes)
  Tube planned;
  Tube predicted;  ///< the observer's prediction over [t, t + Tc] for the applied input
  int simulations = 0, backtracks = 0;
  /// The period's work: the observer's update that gave `box` (0 at the first step), then the
  /// NMPC step, whose time budget is what the update left of the period.
  double nmpc_seconds = 0.0, observer_seconds = 0.0;
  bool used_point_estimate = false;  ///< the baseline started from the point estimate
  bool box_proved = false;           ///< `box` is proved to contain the plant's state
  /// The prediction for the applied input was validated and agrees with the next readings.
  bool prediction_ok = false;
  /// The plant's states at the check times inside the period (its end last): (t, y).
  std::vector<std::pair<double, std::vector<double>>> samples;
  /// Each sample's error allowance (the plant's own error), and that of `y`.
  std::vector<double> sample_slack;
  double y_slack = 0.0;
};

struct ClosedLoopSummary {
  /// Earliest step start from which the plant's banded reference components (those whose
  /// reference is an interval of positive width) stay inside the band to the end, or -1.
  double reached_reference_at = -1.0;
  bool constraints_held = true;  ///< the plant's state at every check inside the state limits
  int steps = 0, proved_steps = 0, fallback_steps = 0, refuted_steps = 0;
  /// Unproved steps an earlier proof still covered (its tail sent), and steps no proof covered.
  int tail_steps = 0, uncovered_steps = 0;
  bool model_refuted = false;
  double median_step_seconds = 0.0, max_step_seconds = 0.0;  ///< NMPC + observer per step
  int periods_overrun = 0;  ///< steps whose NMPC + observer time exceeded the control period
  /// Guarantee checks and escapes: trajectory vs the prediction for the applied input, vs the
  /// covering proof's tube over the period, and the state vs the observer's box (only steps whose
  /// box is proved count).
  long checks = 0, prediction_escapes = 0, plan_escapes = 0, box_escapes = 0;
};

struct ClosedLoopResult {
  std::vector<ClosedLoopStep> steps;
  ClosedLoopSummary summary;
};

struct GuaranteeCheck {
  long checks = 0, prediction_escapes = 0, plan_escapes = 0, box_escapes = 0;
  long escapes() const { return prediction_escapes + plan_escapes + box_escapes; }
};

/// Checks the recorded steps against the plant's recorded states: every proved box contains
/// the state at its time; every sample of a period whose start box is proved lies in the
/// prediction for the applied input (if validated) and, for a covered step, in the covering
/// proof's tube; each sample's recorded allowance (or `slack` where none is recorded) covers the
/// plant's own integration error. run_closed_loop() fills the
/// summary's counts with it.
GuaranteeCheck check_guarantees(const std::vector<ClosedLoopStep>& steps, double slack);

/// Runs the loop. `progress` (may be empty) gets each finished step. Throws
/// std::invalid_argument if options.validate(n) is not empty.
ClosedLoopResult run_closed_loop(ValidatedNmpc& controller, GuaranteedObserver& observer,
                                 const Plant& plant, const ClosedLoopOptions& options,
                                 const std::function<void(const ClosedLoopStep&)>& progress = {});

}  // namespace vnmpc
