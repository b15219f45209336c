#pragma once
// Validated integration of an uncertain ODE model: tubes that enclose every solution.
//
// Method: Taylor series of order K by automatic differentiation on the model's expression graph;
// a high-order a-priori enclosure with per-component inflation; the flow over the set either in
// affine arithmetic (the Taylor coefficients as affine forms in the symbols below,
// internal/affine_taylor.h: the default on wide sets) or in the mean-value (C^1 Lohner) form with
// an interval Jacobian over sub-boxes (point-like sets, and steps where a denominator's affine
// range may contain zero); the wrapping effect is controlled by a QR-rotated error box and the
// parameters and inputs are kept as symbols of their own: the set at time t is
//
//     { yhat + A d + B r  :  d in D, r in R }  intersected with a box,
//
// where d are the centred deviations of the uncertain parameters and of each control step's
// input (never wrapped), A their point sensitivity matrix, B an orthogonal-ish basis and R the
// wrapped remainder box. Rounding is rigorous throughout (vnmpc::Interval).
//
// Guarantee: for every initial state in the initial box, every parameter in the parameter box
// and every input sequence with each control step's value in that step's input box, the
// solution lies in the tube's step box for every t of the step, and in the step's end box at
// its end time. When a step cannot be validated the integrator stops with a status, the time
// reached and the tube so far; it never returns an unproved box.

#include <array>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "model/interval.h"
#include "model/ode_model.h"

namespace vnmpc {

struct ValidatedIntegratorOptions {
  /// Taylor order K (2..40).
  int order = 15;
  /// Wide steps take the least order in [min_order, order] at which the centre trajectory's
  /// Taylor coefficients allow the longest step the interval and max_step allow (the step-size
  /// rule below, at that order, with a margin), so that steps the input grid keeps short (a
  /// recording's 2 ms sample periods) do not pay for terms of order 15: the affine pass costs
  /// about K^2 / 2 products of forms per product node. A step whose remainder is too wide at a
  /// reduced order is redone at `order`. 0, or >= order: always `order` (the default). Output
  /// error and coverage use 6 (OutputErrorOptions::default_integrator): the same boxes and tubes
  /// in half the time or less. Where steps are free to grow it gains nothing (docs/simulation.md,
  /// item 6): B2's end width in y2 730 -> 909, B3 0.81 -> 1.14 ms, the closed-loop test's
  /// 10,017 steps 9704 -> 9633 proved.
  int min_order = 0;
  /// Taylor order for point-like steps (the set, the parameter box and the input box all
  /// narrower than jacobian_split_width, relative for parameters): there rounding, not
  /// overestimation, makes the width, and the longer steps of a higher order round less.
  int thin_order = 20;
  /// The flow over the set in affine arithmetic (the Taylor coefficients as affine forms in the
  /// parameter, input and remainder symbols: internal/affine_taylor.h) instead of the
  /// mean-value form with an interval Jacobian over the set.
  bool affine = true;
  /// A step whose affine flow has a component with more than this share of nonlinear error
  /// (error radius / total radius) is redone in the mean-value form; 1 = never (measured best
  /// on the benchmarks; 0.2 trades B3i's widths for B3's y1 and y3). A step whose affine pass
  /// finds a denominator that may vanish always falls back.
  double affine_max_error_share = 1.0;
  /// A state whose affine form is wider than this many times its box starts the step from the
  /// box instead (losing its correlations, keeping its width).
  double affine_box_reset = 1.5;
  /// Order of the Jacobian part of the mean-value form (<= order). The Taylor terms above it
  /// are enclosed directly over the set: they are tiny, and their gradients cost the most.
  int jacobian_order = 6;
  /// Refinements of the a-priori enclosure by the Taylor polynomial plus remainder (each costs a
  /// Taylor pass and tightens the remainder).
  int refine_passes = 0;
  /// The Taylor coefficients and Jacobian over the set are the hull of their enclosures over
  /// this many sub-boxes (the widest state components that f depends on are cut in halves);
  /// 1 = the whole box at once. More pieces cost passes and reduce the dependency effect.
  int jacobian_pieces = 16;
  /// Only state components wider than this are cut (point-like sets pay nothing).
  double jacobian_split_width = 1e-6;
  /// Order q of the a-priori enclosure (1 = Picard-Lindelof; higher allows longer steps).
  int apriori_order = 4;
  /// Local error target per step, absolute (state units).
  double abs_tol = 1e-14;
  /// Local error target per step, relative to the current width of each state component.
  double rel_tol = 1e-3;
  /// Smallest step (s) before the integrator gives up.
  double min_step = 1e-9;
  /// Largest step (s).
  double max_step = 0.1;
  /// At most this many steps per call to advance().
  int max_steps = 200000;
  /// At most this many input symbols (one per control step with an uncertain input) are kept;
  /// beyond, one is folded into the remainder box (see fold_smallest).
  int max_input_symbols = 16;
  /// Before each wide step, the remainder B r becomes n symbols of their own (B r = B m +
  /// B (r - m) exactly, r then the point m = mid r), carried linearly from then on instead of
  /// being wrapped into the QR basis step after step; `remainder_symbol_steps` steps' worth (n
  /// each) are kept, the others folded back into r (see fold_smallest). 0: off. Each kept
  /// step adds n symbols to the affine pass (B3i with 1: 1.04 -> 1.2 ms, w(y4) 11.0 -> 4.96).
  int remainder_symbol_steps = 1;
  /// When there are more input or remainder symbols than kept (max_input_symbols,
  /// remainder_symbol_steps), fold the one with the least share of the set's width (sum over
  /// states of |sensitivity| x radius / the state's radius, as in zonotope order reduction)
  /// instead of the oldest. Old symbols are often the large ones (the flow has stretched them), and
  /// boxing a large one into r is the wrapping effect: scenario (a) under the LSMI point, one tube
  /// from the first filtered sample, reaches 3.27 s (the recording's end) instead of 2.10 s. Same
  /// widths and times on B1-B4 (they fold rarely).
  bool fold_smallest = true;
  /// Product symbols (second order in the uncertain parameters): on wide steps every pair of
  /// uncertain parameters, and every uncertain parameter with every input and remainder symbol,
  /// gets a symbol e_st = e_s e_t of its own, on which the affine pass carries the bilinear terms
  /// of products (see internal::SymbolPair) instead of bounding them afresh at every operation.
  /// A product symbol is folded into r with its input or remainder factor. No effect with point
  /// parameters.
  bool product_symbols = true;
  /// A box wider than this in any component counts as blown up.
  double blow_up_width = 1e8;
  /// advance() with varying inputs (its `variation`) splits its interval into pieces of at most
  /// this length (s), each with input symbols of its own (each piece's mean input): the end
  /// widening grows with the square of the length, so n pieces cut its sum by n, for n times
  /// the input symbols. 0: one piece.
  double variation_interval = 0.0;

  /// Empty if the options are usable, else what is wrong.
  std::string validate() const;
};

enum class IntegrationStatus {
  kCompleted,          ///< reached the end time
  kStepSizeUnderflow,  ///< no a-priori enclosure could be validated above min_step
  kBlowUp,             ///< the enclosure became unbounded or wider than blow_up_width
  kMaxSteps,           ///< max_steps reached
  kLeftRegion,         ///< a step's box left the region given to advance() (keep_inside)
  kDeadline,           ///< the caller's wall-clock deadline passed (set_deadline)
};
std::string to_string(IntegrationStatus status);

/// One step of a tube: every solution is in `all` for all t in [t_lo, t_hi], and in `end` at
/// t_hi. Times are the doubles given (a decimal time like 0.016 means its nearest double).
struct TubeStep {
  double t_lo = 0.0;
  double t_hi = 0.0;
  std::vector<Interval> all;
  std::vector<Interval> end;
};

struct Tube {
  std::vector<TubeStep> steps;
  /// The hull of all step boxes that intersect time t (empty vector if t is not covered).
  std::vector<Interval> at(double t) const;
};

struct ValidatedIntegratorSummary {
  IntegrationStatus status = IntegrationStatus::kCompleted;
  double t_reached = 0.0;
  int steps = 0;
  int rejected_steps = 0;
  int mean_value_steps = 0;     ///< wide steps done in the mean-value form (see Options::affine)
  int reduced_order_steps = 0;  ///< wide steps taken below Options::order (Options::min_order)
  double seconds = 0.0;
  std::string message;
  bool ok() const { return status == IntegrationStatus::kCompleted; }
  std::string brief_report() const;
};

/// The enclosure of the solution set at one time, in the integrator's representation;
/// restartable: advance() continues from it (the NMPC keeps one per branch).
struct SetState {
  double t = 0.0;
  std::vector<double> center;     ///< yhat (n)
  std::vector<double> a;          ///< n x s, row-major: sensitivities to the symbols
  std::vector<Interval> symbols;  ///< s centred deviation boxes
  /// Parameter index of each symbol, -1 - l for input l, kRemainderSymbol for a former part of
  /// the remainder (Options::remainder_symbol_steps), kProductSymbol for the product of two
  /// symbols (Options::product_symbols).
  std::vector<int> symbol_param;
  static constexpr int kRemainderSymbol = -(1 << 30);
  static constexpr int kProductSymbol = -(1 << 30) + 1;
  /// Initial-state symbols (initial(..., state_symbols = true)): symbol i of this kind is the
  /// deviation y0_i - mid(y0_i) of initial state component i; never folded, so a tube's
  /// dependence on its initial state stays explicit (output-error identification needs it).
  static constexpr int kInitialSymbol = -(1 << 30) + 2;
  /// The initial-state component of each kInitialSymbol symbol (-1 for other symbols).
  std::vector<int> symbol_state;
  /// A name of each symbol that stays the same while the symbol lives (indices shift as older
  /// symbols are folded), and for a product symbol the names of its two factors (-1 otherwise).
  std::vector<int> symbol_id;
  std::vector<std::array<int, 2>> symbol_factors;
  int next_symbol_id = 0;
  int products_upto = 0;        ///< symbols named below this have their product symbols
  std::vector<double> b;        ///< n x n basis
  std::vector<Interval> b_inv;  ///< n x n enclosure of b^-1
  std::vector<Interval> r;      ///< n remainder box
  std::vector<Interval> box;    ///< n: the enclosure (intersection of the forms)
  int input_symbols = 0;
};

class ValidatedIntegrator {
 public:
  /// Throws std::invalid_argument if options.validate() is not empty.
  ValidatedIntegrator(const OdeModel& model, ValidatedIntegratorOptions options = {});
  ~ValidatedIntegrator();
  ValidatedIntegrator(const ValidatedIntegrator&) = delete;
  ValidatedIntegrator& operator=(const ValidatedIntegrator&) = delete;

  /// The set state for initial box y0 at time t0, with the parameter box `params` (its
  /// uncertain components become symbols; they must stay the same in later advance() calls).
  /// With `state_symbols`, each component of y0 wider than options.jacobian_split_width becomes a
  /// symbol of its own (SetState::kInitialSymbol) instead of part of the remainder box.
  SetState initial(const std::vector<Interval>& y0, const std::vector<Interval>& params,
                   double t0 = 0.0, bool state_symbols = false) const;

  /// Advances `state` over [state.t, t_end] with the input in the box `input` (one value, unknown,
  /// constant over the interval, independent of earlier intervals). Appends steps to `tube` if
  /// not null. On failure `state` holds the last validated set.
  /// `keep_inside` (n, may be null): stop with kLeftRegion as soon as a step's box for all t of
  /// the step is not inside this region (that step is still appended to `tube`, and `state` is
  /// its end set: sound, only not inside). A controller uses it to drop an unsafe branch early.
  ///
  /// `variation` (m, may be null): inputs that need not be constant over the interval. Then the
  /// guarantee holds for every measurable input u(t) with u(t) in `input` for all t and
  /// |u(t) - u(s)| <= variation[l] for all t, s of the interval (0: held, as above); a model
  /// error is such an input (a disturbance torque is not held per sample period). The tube is
  /// computed for the constant input equal to u's mean over the interval (it lies in `input`);
  /// the difference e = x - z between the true solution x and that one solves
  /// e' = J1(t) e + B(z(t)) (u(t) - mean u), J1 a secant Jacobian of f in the states and B = df/du,
  /// so with |Psi| <= exp(M T) (M the nonnegative majorant of J over the tube's hull widened by
  /// the bound itself, checked by a continuation argument) every step box widens by
  /// T exp(M T) |B| variation and the end set, where the mean cancels the first-order term, by
  /// T^2 / 4 exp(M T) |B' f - J B| variation (B' f = d/dt B along the flow, from the second
  /// Taylor coefficient's input gradient; only if f is affine in the inputs, else the first
  /// bound). Not with keep_inside.
  ValidatedIntegratorSummary advance(SetState& state, const std::vector<Interval>& params,
                                     const std::vector<Interval>& input, double t_end,
                                     Tube* tube = nullptr,
                                     const std::vector<Interval>* keep_inside = nullptr,
                                     const std::vector<double>* variation = nullptr);

  /// Piecewise-constant input: inputs[j] holds on [t0 + j*dt, t0 + (j+1)*dt), up to t_end.
  ValidatedIntegratorSummary integrate(const std::vector<Interval>& y0,
                                       const std::vector<Interval>& params,
                                       const std::vector<std::vector<Interval>>& inputs, double dt,
                                       double t_end, Tube* tube = nullptr);

  const ValidatedIntegratorOptions& options() const { return options_; }
  const OdeModel& model() const { return model_; }

  /// A wall-clock time after which advance() stops before its next step (kDeadline, not ok;
  /// the tube up to there stays valid); none by default. The validated NMPC sets its step's.
  void set_deadline(std::optional<std::chrono::steady_clock::time_point> deadline) {
    deadline_ = deadline;
  }

 private:
  struct Workspace;
  const OdeModel& model_;
  ValidatedIntegratorOptions options_;
  std::unique_ptr<Workspace> ws_;
  std::vector<bool> used_state_;
  bool affine_in_inputs_ = false;  // f is affine in the inputs (every input enters linearly)
  std::optional<std::chrono::steady_clock::time_point> deadline_;
};

}  // namespace vnmpc
