#pragma once
// Coverage rates (paper Table 2, SPEC §5): does the identified model explain recordings it was
// not fitted on? A validated tube of the model (every parameter in the box, the recorded input
// as an interval per sample period plus the model-error torques) is run from the measured
// initial state box, and each measured angle's interval is checked against the tube's box at
// its sample time:
//   N_t = samples whose time the tube reached, N_q = those whose reading interval meets the
//   tube's box of the measured component; coverage = N_q / N_t (100 % for a sound tube of a
//   model that generated the data).
// Paper mode: one tube over the whole recording; where it cannot be validated, the parameter and
// initial-state box is bisected and the pieces' tubes are joined (a sample is covered if some
// piece covers it; the joint tube reaches as far as its shortest piece, so the pieces that stop
// first are cut next, along the component with the largest share of their width; the halves run
// in parallel). Horizon mode: a tube of length H restarted from the measured state box every H
// seconds, or every restart_every seconds (the premise of the NMPC), each cut into pieces the
// same way where it stops short.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "identify/output_error.h"
#include "identify/polytope_hull.h"
#include "model/validated_integrator.h"

namespace vnmpc {

/// Where a coverage() run has got (CoverageOptions::progress).
struct CoverageProgress {
  std::size_t series = 0;  ///< the series being run (an index into OeProblem::series)
  /// Paper mode: the pieces so far, and the time the pieces' joint tube has reached (its
  /// shortest piece's) of the series' end time.
  int pieces = 0;
  double t_reached = 0.0, t_end = 0.0;
  /// Horizon mode: the restarts finished, of all of the series' restarts.
  int restarts_done = 0, restarts = 0;
  double seconds = 0.0;  ///< since this series started
};

/// A paper-mode paving as far as it has got (CoverageOptions::checkpoint and resume): the box
/// that was cut (the parameters, then the initial state), the window of samples, and the pieces.
/// Each piece is its box, the last sample its tube reached, that tube's box of the counted
/// component at each sample of the window (index 0 = `first`; empty beyond `reached`), and each
/// component's share of the piece's width where its tube stopped (what the next cut follows).
/// That is all a paving needs to go on exactly as if it had not stopped.
struct PavingPiece {
  std::vector<Interval> box;
  int reached = 0;
  std::vector<Interval> tube;
  std::vector<double> share;
  /// Horizon mode: the optimal bases of the programs that contracted this piece to its part of
  /// the identified set, which start its halves' programs (PolytopeHull::hull's warm start; not
  /// in checkpoints, which paper mode alone writes).
  std::shared_ptr<const PolytopeHull::Bases> bases;
};
struct PavingState {
  std::vector<Interval> whole;
  int first = 0, last = 0;
  std::vector<PavingPiece> pieces;
};

struct CoverageOptions {
  /// 0: paper mode (one tube); otherwise the restart period and length (s).
  double horizon = 0.0;
  /// The component whose coverage is counted (an index into OeProblem::measured).
  int counted = 1;
  /// Paper mode: at most this many pieces, and no more cuts after this many seconds (the halves
  /// of the last round still run: the union must cover the whole box).
  int max_pieces = 32;
  double max_seconds = 60.0;
  /// Horizon mode: each restart's tube is cut into at most this many pieces where it stops
  /// short (1: one tube per restart). The bundled recording's IA box on scenario (a): 341, 365,
  /// 418, 494, 592 of 1272 samples reached with 1, 2, 4, 8, 16 pieces, in 0.96-41 s.
  int horizon_pieces = 4;
  /// Horizon mode: restart every this many seconds (0: every horizon). Shorter than the horizon,
  /// the tubes overlap (every control period: the controller's premise, step by step), and each
  /// sample counts once per tube that should reach it (CoverageResult::samples counts those pairs).
  double restart_every = 0.0;
  /// Paper mode: cut a piece along the component (parameter or initial state) with the largest
  /// share of its set's width where its tube stopped (sum over states of |sensitivity| x radius
  /// / the state's radius), instead of the relatively widest. The paper's box released at rest
  /// in scenario (a), 32 pieces: to 0.298 s instead of 0.224 s.
  bool cut_by_share = true;
  /// Horizon mode: start the restarts from a guaranteed observer's boxes (model/observer.h),
  /// run along each series from its first state box, instead of each sample's own state box.
  /// For a series whose state boxes are only known at the start (a recording released at rest,
  /// pendulum_oe_problem_from_start), or whose filtered speed bounds its input refutes: the
  /// observer's boxes hold whenever the model with the parameter box explains the readings (the
  /// premise the tubes test anyway). It stops where it cannot validate a period or the readings
  /// refute it (CoverageResult::observed_to); later samples start no restart.
  bool observer = false;
  /// The identified set the parameter box is the hull of (identify/polytope_hull.h: the rows of
  /// the equations of motion that can cut the box; null: the whole box). Each half of a cut
  /// parameter box is contracted to the certified hull of its part of the set, and a half proved
  /// to hold none of it is dropped: the tubes then cover every parameter of the set, not of its
  /// hull box. The set is thin along directions no axis-aligned box follows (mu4 against mug), so
  /// the pieces come out several times narrower than the cut alone makes them.
  const PolytopeHull* parameter_set = nullptr;
  /// Paper mode: past the sample where the pieces' joint tube stops, bound the counted component
  /// by the model's storage function (model/storage_function.h: for the Furuta pendulum its
  /// energy, whose level set holds the pendulum's angle for all time), as long as the level set
  /// bounds it, counted apart from N_t and N_q (CoverageResult::bounded_*). No integration: as
  /// wide as the level set (released at rest, the release angle either side of hanging), so it
  /// shows the model cannot leave it, not that it tracks the readings. Ignored for models without
  /// one (the QUBE's voltage model).
  bool storage_bound = true;
  ValidatedIntegratorOptions integrator = default_integrator();
  /// If set, called after each round of cuts (paper mode) and each finished restart (horizon
  /// mode): one call at a time, but possibly from a worker thread. For progress lines; a long
  /// paper-mode run (hundreds of pieces) takes hours.
  std::function<void(const CoverageProgress&)> progress;
  /// Paper mode (validate() refuses it with a horizon): if set, called with the paving after
  /// each round of cuts (`done` false) and once when it ends (`done` true), from the calling
  /// thread. For a checkpoint file that a later run resumes (an hour's paving need not start
  /// again to go further).
  std::function<void(const PavingState&, bool done)> checkpoint;
  /// Paper mode, a problem of one series: go on with this paving (from a checkpoint) instead of
  /// starting from the whole box; its limits are this run's (max_pieces, max_seconds from now).
  /// It must be a paving of this run's box and window, or coverage() throws
  /// std::invalid_argument: its pieces cover that box, so the joint tube is sound only for it.
  const PavingState* resume = nullptr;
  /// The output-error integrator with 64 steps' worth of remainder symbols and 64 input symbols
  /// (one per sample period, the recorded input's uncertainty), the initial state as symbols of
  /// its own (always, here), and the least significant symbol folded first: a box of 1 % of the
  /// paper's widths spans all 4 s of each bundled scenario released at rest (one piece, 27-29
  /// s), where 16 input symbols stopped (a) and (c) at 2.9 s and folding the oldest at 1.5 s.
  static ValidatedIntegratorOptions default_integrator();
  std::string validate() const;
};

struct CoverageResult {
  std::string source;
  long n_t = 0, n_q = 0;
  double coverage_percent = 0.0;
  /// How far the tube got (paper mode; the series' end in horizon mode), and its start.
  double t_start = 0.0, t_reached = 0.0, t_end = 0.0;
  int pieces = 0;  ///< pieces (paper mode; horizon mode: the most of any restart)
  /// Paper mode, Options::storage_bound: the samples past t_reached that the storage function's
  /// level set bounded, those of them it covered (neither in n_t and n_q, which stay the tube's),
  /// the last one's time (t_reached where none), and the widest of those boxes of the counted
  /// component.
  long bounded_t = 0, bounded_q = 0;
  double bounded_to = 0.0, bounded_width = 0.0;
  int restarts = 0;         ///< horizon tubes (horizon mode)
  int failed_restarts = 0;  ///< horizon tubes cut short (their samples past the cut not counted)
  /// Paper mode: each piece's parameter box. Together they hold every parameter of the box, or
  /// with Options::parameter_set every parameter of the set.
  std::vector<std::vector<Interval>> piece_params;
  /// Options::observer: the time up to which the observer's boxes are proved, and why it stopped
  /// (empty: at the series' end).
  double observed_to = 0.0;
  std::string observer_stop;
  /// Samples after the start (N_t / samples: the share the tubes reached); in horizon mode, the
  /// (restart, sample) pairs of the restarts' windows (the samples after the start when the
  /// restarts do not overlap).
  long samples = 0;
  double horizon = 0.0;
  double seconds = 0.0;
  /// Per sample: time, reading interval of the counted component, and the tube's enclosure of
  /// it (empty where the tube did not reach; the hull of the overlapping restarts' boxes; past
  /// t_reached, the level set's box where Options::storage_bound gave one), for plots.
  std::vector<double> t;
  std::vector<Interval> reading, tube;
};

/// Coverage of every series of `problem` with the parameter box `params`.
std::vector<CoverageResult> coverage(const OeProblem& problem, const std::vector<Interval>& params,
                                     const CoverageOptions& options);

}  // namespace vnmpc
