#pragma once
// A guaranteed state observer (causal, forward only, SPEC §6): the state box at a control
// instant is the validated prediction from the previous box under the applied input, corrected
// by the new readings of the measured states (each an interval that contains the true value:
// the reading plus the sensor's error bound).
//
// The correction uses the prediction's affine form, y = c + A s + B r with s and r in boxes
// (model/validated_integrator.h): every reading is a linear constraint on (s, r), which is
// contracted by forward-backward propagation, and every component, measured or not, is then
// re-evaluated on the contracted (s, r), and also as y_i = c_i + sum_j lambda_j (reading_j -
// c_j) + (the part of row i the measured rows do not explain) with lambda a least-squares fit,
// and intersected with its box. So an angle reading also narrows the speeds it is correlated
// with. Sound: the true state is c + A s* + B r* for some (s*, r*) in the boxes, which satisfies
// every reading. The contracted set is carried to the next step (see integrator_options()), so
// the correlations, and what the readings say of the parameters, accumulate; each step also
// predicts afresh from the box, and the box is the intersection of the two corrected sets' (the
// narrower set is the one carried on), since a carried set can degrade where a fresh one does not.
//
// An empty intersection means no plant of the model box, started in the previous box and
// driven by the applied input, could have produced the readings: the model (or a sensor bound)
// is refuted by the data. The update says so (kRefuted) and returns the readings' box for the
// measured components and the prediction for the others: a box that is no longer proved.

#include <string>
#include <utility>
#include <vector>

#include "model/validated_integrator.h"

namespace vnmpc {

enum class ObserverStatus {
  kOk,                 ///< the box is proved to contain the true state
  kRefuted,            ///< the readings contradict the prediction: the model is refuted
  kIntegratorFailure,  ///< the prediction could not be validated over the period
};
std::string to_string(ObserverStatus status);

struct ObserverUpdate {
  ObserverStatus status = ObserverStatus::kOk;
  std::vector<Interval> box;        ///< the state box at the new instant
  std::vector<Interval> predicted;  ///< the prediction before the readings
  Tube tube;                        ///< the prediction's tube over the period
  /// Pieces the prediction took: 1, or more when the set was too wide for one and was split
  /// (GuaranteedObserver::set_max_pieces); then box, predicted and tube are the pieces' hulls.
  int pieces = 1;
  double seconds = 0.0;
};

class GuaranteedObserver {
 public:
  /// `measured`: the indices of the states read by a sensor. Throws std::invalid_argument on bad
  /// sizes or indices.
  GuaranteedObserver(const OdeModel& model, std::vector<Interval> params, std::vector<int> measured,
                     ValidatedIntegratorOptions options = {});

  /// The first box: the prior box intersected with the first readings (one per measured state).
  ObserverUpdate initialise(const std::vector<Interval>& prior,
                            const std::vector<Interval>& readings) const;

  /// Predicts from `box` at t0 under `input` (one value in the box, constant on [t0, t1], or
  /// varying within `variation` as ValidatedIntegrator::advance allows) and corrects with the
  /// readings at t1.
  ObserverUpdate update(const std::vector<Interval>& box, const std::vector<Interval>& input,
                        double t0, double t1, const std::vector<Interval>& readings,
                        const std::vector<double>* variation = nullptr);

  const std::vector<int>& measured() const { return measured_; }
  /// A period whose prediction cannot be validated from the whole box is predicted again from
  /// pieces of the box at t0, each bisected along its widest component while its prediction
  /// fails, up to `n` pieces (default 1: never split). The update is then the hull of the
  /// pieces that agree with the readings (none: refuted), and the next update starts from its box.
  void set_max_pieces(int n) { max_pieces_ = n < 1 ? 1 : n; }
  /// Whether a step that carries the last corrected set also predicts afresh from the box and
  /// intersects the two (default true; false: the carried set alone, as before 2026-12-24).
  void set_predict_afresh(bool on) { afresh_ = on; }
  /// Whether each update also bounds the speeds by their angles' differences over the period
  /// (bound_rates_by_differences; default true).
  void set_rate_differences(bool on) { rates_enabled_ = on; }
  int max_pieces() const { return max_pieces_; }

  /// The observer's integrator settings: `o` without product symbols. The corrected set, with
  /// its contracted symbols, is carried to the next step; that is sound for symbols that stand
  /// for fixed quantities (parameters, inputs, frozen remainders), not for a product symbol
  /// e_s e_t whose factors were contracted (its normalisation would change under it). And at the
  /// full Taylor order (min_order 0), as the controller: reduced orders in both proved 9633 of
  /// the closed-loop test's 10,017 steps instead of 9704, in 170 s instead of 137 s.
  static ValidatedIntegratorOptions integrator_options(ValidatedIntegratorOptions o);

 private:
  const OdeModel& model_;
  std::vector<Interval> params_;
  std::vector<int> measured_;
  std::vector<std::pair<int, int>> rates_;  // measured_rates(model_, measured_)
  ValidatedIntegrator integrator_;
  SetState state_;
  std::vector<Interval> last_box_;  // the box the last update returned (state_'s, or narrower)
  bool have_state_ = false;
  int max_pieces_ = 1;
  bool afresh_ = true;
  bool rates_enabled_ = true;
  bool split_update(const std::vector<Interval>& box, const std::vector<Interval>& input, double t0,
                    double t1, const std::vector<Interval>& readings,
                    const std::vector<double>* variation, ObserverUpdate& out);
};

/// The measured states whose rate is a state of its own in the model's graph (dy_i = y_j, as an
/// angle and its speed): the pairs (i, j), in the order of `measured`.
std::vector<std::pair<int, int>> measured_rates(const OdeModel& model,
                                                const std::vector<int>& measured);

/// The second correction (exposed for tests): for each pair (i, j) of `rates`, the rate at t1 from
/// the difference of the measured state over the period, y_j(t1) = (y_i(t1) - y_i(t0) +
/// int_{t0}^{t1} (s - t0) dy_j(s) ds) / (t1 - t0), with dy_j bounded by the model on each step
/// box of `tube` (a validated tube of the period, from t0 to t1) under `input` (a varying input
/// still lies in it at every time). `before` holds y_i(t0), `box` y_i(t1); box[j] is intersected
/// with the result. Exact for any trajectory in the tube, so it holds whenever the prediction does;
/// it bounds a speed by two readings a period apart when the prediction has lost it (a wide
/// parameter box). Returns false if an intersection is empty; a tube that does not cover [t0, t1]
/// changes nothing.
bool bound_rates_by_differences(const OdeModel& model, const std::vector<Interval>& params,
                                const std::vector<std::pair<int, int>>& rates,
                                const std::vector<Interval>& before,
                                const std::vector<Interval>& input, double t0, double t1,
                                const Tube& tube, std::vector<Interval>& box);

/// The contraction step alone (exposed for tests): intersects `state` (a set at one time) with
/// readings[j] on component measured[j] through its affine form: its symbols, remainder and box
/// are contracted in place. Returns false if the intersection is empty.
bool correct_with_readings(SetState& state, const std::vector<int>& measured,
                           const std::vector<Interval>& readings);

}  // namespace vnmpc
