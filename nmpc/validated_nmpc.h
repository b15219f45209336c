#pragma once
// The validated NMPC of paper §3.2: at every control step, a sequence of input intervals
// [u_1] x ... x [u_Np] is proved safe over the horizon for every plant the model box allows
// (Algorithm 1, filtering and branching), then [u_1] is bisected on the interval cost of eq.
// (16) (Algorithm 2), and one point of [u_1] is sent.
//
// What "proved" means (NmpcStepSummary::proved): the validated integrator enclosed every
// solution, from every state in the given state box, for every parameter in the problem's box
// and every input sequence with its k-th value anywhere in [u_k], and every enclosure, for every
// t of the horizon, lies inside the state limits; every [u_k] lies inside the input limits. The
// applied input is a point of [u_1], so the plant's next Np periods stay inside the limits
// whatever it does within the model, provided the state box and the model are right (the
// observer checks both against the encoder readings). When no proof is found within the budget
// the step says so (kNoProof / kBudget) and applies the fallback's input, which this step did not
// prove. Fallback::kProvedTail sends, while the last proof's horizon lasts, a point of that
// proof's interval for the period: every input sent since that proof then lies in its intervals,
// so the plant stays inside the limits to the end of its horizon, as that proof showed
// (NmpcStepSummary::covered). A step whose search misses its deadline keeps the guarantee that
// way for up to Np - 1 periods, at the price of an open-loop plan (docs/nmpc.md measures it).
//
// Where the paper is ambiguous, the choices (each an option):
//  - the input sent: "min{lb, ub}" of [u_1] read literally is its lower bound; the default
//    sends the midpoint (AppliedInput), which keeps the sent value at the centre of the interval
//    whose cost was minimised;
//  - the order of the tests in Algorithm 1: a candidate interval is simulated over one period;
//    if its enclosure leaves the limits it is bisected (or dropped once narrower than tol); if
//    it ends inside the reference set, or is narrower than tol, or (sensitivity_test) its input
//    sensitivity has one sign in every state, it is accepted and the next step begins; otherwise
//    it is bisected. Bisection ("bisect-check") simulates both halves and tries the better first
//    (BranchOrder), keeping the other for backtracking; a stage with no candidate left backtracks.
//  - the first candidate of each stage (Guide): the previous step's sequence shifted by one (warm
//    start), or the baseline optimiser's sequence widened to tol, before the full input range.

#include <memory>
#include <string>
#include <vector>

#include "model/validated_integrator.h"
#include "nmpc/baseline_nmpc.h"
#include "nmpc/nmpc_problem.h"

namespace vnmpc {

/// Which point of the final [u_1] is sent.
enum class AppliedInput { kLowerBound, kMidpoint, kUpperBound };
std::string to_string(AppliedInput v);
/// Parses "lower", "midpoint", "upper"; throws std::invalid_argument otherwise.
AppliedInput parse_applied_input(const std::string& name);

/// How the two halves of a bisected candidate are ordered in Algorithm 1.
enum class BranchOrder {
  kStageCost,  ///< the upper bound of the stage's interval cost (the paper's criterion)
  kLookahead,  ///< the stage's cost midpoint plus a point prediction of the remaining steps from
               ///< the half's end (guide inputs): non-validated, it only orders the search
};
std::string to_string(BranchOrder v);
BranchOrder parse_branch_order(const std::string& name);

/// The first candidate interval of each stage of Algorithm 1.
enum class Guide {
  kNone,              ///< the full input range only
  kPreviousSequence,  ///< the previous step's sequence shifted by one (warm start)
  kBaseline,          ///< the baseline optimiser's sequence, each value widened to tol
};
std::string to_string(Guide v);
Guide parse_guide(const std::string& name);

/// What is sent when no proof is found.
enum class Fallback {
  kProvedTail,  ///< while the last proof's horizon lasts (and every input sent since lay in its
                ///< intervals), that proof's interval for this period, the baseline's input
                ///< clipped into it (its midpoint without a baseline plan); after it, the baseline
  kBaseline,    ///< the baseline NMPC's first input (point model, not validated)
};
std::string to_string(Fallback v);
Fallback parse_fallback(const std::string& name);

/// Where Algorithm 2 starts bisecting [u_1].
enum class RefineStart {
  kAlgorithm1,  ///< Algorithm 1's [u_1] (proved with the rest of the sequence)
  kFullRange,   ///< the whole input range (halves that are not proved are not kept)
};
std::string to_string(RefineStart v);
RefineStart parse_refine_start(const std::string& name);

struct NmpcOptions {
  AppliedInput applied_input = AppliedInput::kMidpoint;
  BranchOrder branch_order = BranchOrder::kLookahead;
  Guide guide = Guide::kBaseline;
  Fallback fallback = Fallback::kBaseline;
  RefineStart refine_start = RefineStart::kAlgorithm1;
  /// Width of the guide's candidate intervals (input units): the baseline's values are widened
  /// to this (0: points). Narrow continuations make thin tubes, so a proof is found more often;
  /// any safe continuation proves that the first input is safe.
  double guide_width = 0.0;
  /// Accept a safe candidate wider than tol when its input sensitivity (the variational equation
  /// of eq. (9), validated) has one sign in every state component or lies within
  /// +-sensitivity_epsilon (eq. (10)).
  bool sensitivity_test = false;
  double sensitivity_epsilon = 1e-3;
  /// Budget per control step: one-period validated simulations in all, and seconds (0: none).
  /// The seconds are a deadline for the whole period, measured from the start of step() and
  /// less what the caller says it spent before (the observer): a simulation, bisection or
  /// refinement predicted to end past it is not started, one still running at 0.95 of the
  /// period (or at the deadline, if later) is stopped and counts as not safe, and without a
  /// proof the fallback's input is the guide's plan, already solved. With a guide other than
  /// the baseline, the fallback's solve comes after the deadline.
  int max_simulations = 200;
  double time_budget = 0.0;
  /// The time budget a real-time loop uses (the CLI's and the bench's default): 0.8 of the
  /// period, which left every period within its length in the runs of docs/nmpc.md.
  static double real_time_budget(double period) { return 0.8 * period; }
  /// Threads evaluating the two halves of a bisection at once (1 or 2).
  int threads = 1;
  ValidatedIntegratorOptions integrator = default_integrator();
  BaselineOptions baseline;

  /// The integrator settings used by default: the library defaults with a larger smallest step
  /// (1e-6 s), so that a branch that cannot be validated is dropped fast.
  static ValidatedIntegratorOptions default_integrator();
  std::string validate() const;
};

enum class NmpcStatus {
  kProved,   ///< a safe sequence was proved (see the header)
  kNoProof,  ///< the search ended without a proof; the fallback input was sent
  kBudget,   ///< the budget ran out first; the fallback input was sent
};
std::string to_string(NmpcStatus v);

struct NmpcTimings {
  double total = 0.0;       ///< the whole step (s)
  double algorithm1 = 0.0;  ///< filtering and branching
  double algorithm2 = 0.0;  ///< bisection of [u_1] on the cost
  double fallback = 0.0;    ///< the baseline solve, when one ran
};

struct NmpcStepSummary {
  NmpcStatus status = NmpcStatus::kNoProof;
  bool proved = false;
  /// The proved sequence (horizon x m intervals); empty when not proved.
  std::vector<std::vector<Interval>> inputs;
  /// The input sent (m), inside the input limits; inside inputs[0] when proved.
  std::vector<double> applied;
  /// The interval cost of eq. (16) of the proved sequence (empty when not proved).
  Interval cost = Interval::empty();
  /// The tube of the proved sequence over the horizon (every step box inside the limits); for a
  /// step covered by an earlier proof (below), that proof's tube from t on.
  Tube tube;
  /// The input sent lies in the intervals of a proof whose horizon has not ended: this step's
  /// (proved), or, with Fallback::kProvedTail, the last proof's, every input sent since lying in
  /// its intervals too (assuming the caller sent `applied` at every step, one period apart).
  /// Then the plant stays inside the state limits over this period, and up to `covered_until` if
  /// the steps after it send that proof's intervals too (the tail fallback does while it can),
  /// given that the state box of the proof's step held the plant's state and the model holds
  /// the plant. Otherwise covered_until is t: no proof covers what follows.
  bool covered = false;
  double covered_until = 0.0;  ///< the covering proof's step time plus Np Tc

  int simulations = 0;  ///< one-period validated simulations
  int backtracks = 0;   ///< stages abandoned for an earlier stage's next candidate
  int refinements = 0;  ///< Algorithm 2 bisections kept
  NmpcTimings seconds;
  std::string message;
  std::string brief_report() const;
};

class ValidatedNmpc {
 public:
  /// Throws std::invalid_argument if problem.validate() or options.validate() is not empty.
  ValidatedNmpc(NmpcProblem problem, NmpcOptions options = {});
  ~ValidatedNmpc();
  ValidatedNmpc(const ValidatedNmpc&) = delete;
  ValidatedNmpc& operator=(const ValidatedNmpc&) = delete;

  /// One control step from the state box (n, bounded) at time t. `estimate` (n, may be null):
  /// the point the baseline (guide and fallback) starts from; the box's midpoint otherwise. It
  /// plays no part in the proof. `spent`: seconds of the control period already used (the
  /// observer's update), taken off the time budget.
  NmpcStepSummary step(const std::vector<Interval>& state_box, double t = 0.0,
                       const std::vector<double>* estimate = nullptr, double spent = 0.0);
  /// Forgets the warm start.
  void reset();

  const NmpcProblem& problem() const { return problem_; }
  const NmpcOptions& options() const { return options_; }

 private:
  struct Impl;
  NmpcProblem problem_;
  NmpcOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vnmpc
