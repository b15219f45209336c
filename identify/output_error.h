#pragma once
// Output-error set inversion on the measured angles (SPEC §4): a parameter vector is consistent
// when, for every window of the recording, the model started somewhere in the window's initial
// state box and driven by the recorded input (an interval per sample period, model error
// included as input intervals) passes through every measured angle's quantisation interval at
// the sample times.
//
// Method. On a parameter box P, each window's validated tube is computed with the parameters
// and the initial state as symbols of their own (model/validated_integrator.h); at each sample
// time t_i the measured component j lies in
//     c_ij + G_ij (p - mid P) + H_ij (y0 - mid Y0) + E_ij,
// G and H the tube's point sensitivities, E an interval holding everything else (the inputs,
// the linearisation remainder, rounding). The reading then gives two linear inequalities in
// (p, y0). The window's initial state is eliminated by combinations lambda with lambda^T H = 0
// (the least-squares projector I - H (H^T H)^-1 H^T; the rounding residual lambda^T H is kept
// as an interval times Y0), so every window adds rows in p alone, and all windows (and, for
// --method both, the inverse-dynamics rows) meet in one certified linear program
// (identify/polytope_hull.h) that contracts P. The tubes are then recomputed on the contracted
// box (a narrower box linearises better) until it stops shrinking; the windows grow as it
// narrows. Sound: every row holds for every consistent (p, y0) whatever the linearisation point,
// so no consistent parameter is ever removed.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "filters/derivative_pipeline.h"
#include "filters/recording.h"
#include "identify/idm_data.h"
#include "identify/sivia.h"
#include "model/ode_model.h"
#include "model/validated_integrator.h"

namespace vnmpc {

/// One contiguous run of samples of a recording, ready for output error.
struct OeSeries {
  std::string source;
  std::vector<double> t;                        ///< sample times (s), increasing
  std::vector<std::vector<Interval>> readings;  ///< per sample: an interval per measured state
  std::vector<std::vector<Interval>> inputs;    ///< per sample: the input box on [t_i, t_i+1)
  /// Per input: how far it may vary within a sample period (ValidatedIntegrator::advance's
  /// `variation`): the model-error torques are not held; empty: every input held.
  std::vector<double> variation;
  const std::vector<double>* variation_or_null() const {
    return variation.empty() ? nullptr : &variation;
  }
  std::vector<std::vector<Interval>> states;  ///< per sample: a box holding the whole state
  /// Per sample: 0 where the state box may not start a tube (the input refutes the filters'
  /// speed bounds there, InputCheck); empty: every sample may.
  std::vector<unsigned char> startable;
  bool can_start(std::size_t i) const { return startable.empty() || startable[i] != 0; }
};

struct OeProblem {
  const OdeModel* model = nullptr;        ///< its parameters are the ones identified
  std::shared_ptr<const OdeModel> owned;  ///< the model, when the problem made it
  std::vector<int> measured;              ///< the measured states
  std::vector<OeSeries> series;
};

/// The pendulum's output-error problem for filtered recordings: angles y1, y3 measured within
/// their encoder intervals (widened by the time-stamp uncertainty times the speed bound); the
/// torque of each sample period held (zero-order hold) with the recording's input uncertainty
/// plus the arm's model error `model_error[0]`, and a disturbance torque w2 in
/// +-model_error[1] on the pendulum (FurutaPendulumDisturbed), held per sample period like the
/// torque, or with `varying` free to vary within the period as they please (OeSeries::variation:
/// twice the allowances; the tubes then hold any disturbance within the bounds, at a cost that
/// grows with the period squared: docs/simulation.md); window starts from the filters'
/// bounds on q and dq. For a voltage actuator (all recordings the same motor constants) the
/// model is the pendulum driven through its DC motor, tau = kt (V - km y2) / Rm, with the
/// voltage as input (the arm's model error enters as a voltage of model_error[0] Rm / kt).
/// With `arm_spring`, the model is furuta-pendulum+spring's (8 parameters, ks last).
/// Throws std::invalid_argument for recordings that mix actuators or motor constants.
OeProblem pendulum_oe_problem(const std::vector<const Recording*>& recordings,
                              const std::vector<const DerivativeEstimate*>& estimates,
                              const std::vector<double>& model_error, bool varying = false,
                              bool arm_spring = false);

/// The same for recordings read from their first sample, with the given initial state box (n)
/// for every recording (e.g. released at rest): no filtering is needed, and no sample is
/// dropped. The box is intersected with the first readings.
OeProblem pendulum_oe_problem_from_start(const std::vector<const Recording*>& recordings,
                                         const std::vector<Interval>& y0,
                                         const std::vector<double>& model_error,
                                         bool varying = false, bool arm_spring = false);

struct OutputErrorOptions {
  /// Window lengths (s), tried in this order: the next one once a pass stops shrinking the box.
  std::vector<double> windows{0.05, 0.1, 0.2, 0.3};
  /// At most this many tube-and-contract passes, and this many seconds.
  int max_passes = 20;
  double max_seconds = 60.0;
  /// A pass that narrows no parameter by this share moves to the next window length (or ends).
  double min_shrink = 0.01;
  /// At most this many windows per pass, spread evenly over the data (0: all).
  int max_windows = 0;
  /// Boxes kept or waiting at once (SIVIA's bisections of boxes whose tubes fail).
  int max_boxes = 64;
  ValidatedIntegratorOptions integrator = default_integrator();
  static ValidatedIntegratorOptions default_integrator();
  std::string validate() const;
};

enum class OeStatus { kConverged, kPassLimit, kTimeLimit, kInconsistent, kNoWindow };
std::string to_string(OeStatus status);

struct OePass {
  double window = 0.0;  ///< window length (s)
  int windows = 0;      ///< windows integrated
  int failed = 0;       ///< windows whose tube stopped before their end (their rows so far used)
  int rows = 0;         ///< rows in p after eliminating the initial states
  ParamBox box;         ///< the box after the pass
  double seconds = 0.0;
};

struct OutputErrorSummary {
  OeStatus status = OeStatus::kConverged;
  std::vector<OePass> passes;
  int boxes = 0;  ///< boxes processed (SIVIA)
  int kept = 0;   ///< boxes in the answer
  double seconds = 0.0;
  std::string message;
};

/// Contracts `prior` (the model's parameters, bounded) by output error; with `idm` (may be null)
/// its rows (eps per equation `idm_eps`) join every linear program. `progress` (may be empty)
/// gets each finished pass. An empty first component means no parameter of `prior` is
/// consistent (kInconsistent).
ParamBox output_error_hull(const OeProblem& problem, const ParamBox& prior, const IdmData* idm,
                           const std::vector<double>& idm_eps, const OutputErrorOptions& options,
                           OutputErrorSummary& summary,
                           const std::function<void(const OePass&)>& progress = {});

/// The smallest model-error allowance of IDM equation `equation` (N·m) for which some parameter
/// of `prior` is consistent with every row, the other equations' allowances held at `others`;
/// found by bisection on the certified emptiness test (to 1 % or 1e-6 N·m).
double minimal_model_error(const IdmData& data, const ParamBox& prior, int equation,
                           const std::vector<double>& others);

}  // namespace vnmpc
