#pragma once
// The peer benchmark problems of SPEC §8 (B1, B1p, B2, B3, B3i, B4) on the paper's pendulum,
// as data, so that `vnmpc bench` and the soundness tests run exactly the same problems.

#include <string>
#include <vector>

#include "model/interval.h"
#include "model/ode_model.h"
#include "model/validated_integrator.h"

namespace vnmpc {

struct BenchmarkProblem {
  std::string name;
  std::string description;
  std::vector<Interval> y0;
  std::vector<Interval> params;
  /// The input box of each control segment; segment j covers [j*dt, (j+1)*dt).
  std::vector<std::vector<Interval>> inputs;
  double dt = 0.0;
  double t_end = 0.0;
  /// Times at which the width of y3 is reported (segment boundaries are added there).
  std::vector<double> report_times;
};

/// B1, B1p, B2, B3, B3i, B4 for `model` (which must be furuta-pendulum).
std::vector<BenchmarkProblem> benchmark_problems();

struct BenchmarkRun {
  ValidatedIntegratorSummary summary;
  Tube tube;
  std::vector<Interval> end;                     ///< enclosure at t_reached
  std::vector<std::vector<Interval>> at_report;  ///< enclosure at each report time reached
};

/// Runs a problem: one advance() per input segment, split at the report times.
BenchmarkRun run_benchmark(const BenchmarkProblem& problem, const OdeModel& model,
                           const ValidatedIntegratorOptions& options, bool keep_tube = false);

/// The same with an integrator built beforehand (its workspace is allocated once, as in the
/// NMPC loop): summary.seconds then times the solve alone.
BenchmarkRun run_benchmark(const BenchmarkProblem& problem, ValidatedIntegrator& integrator,
                           bool keep_tube = false);

/// acc = the componentwise hull of acc and x (acc = x if acc is empty).
void hull_into(std::vector<Interval>& acc, const std::vector<Interval>& x);

struct PartitionOptions {
  /// At most this many pieces are integrated in all (failed ones included).
  int max_pieces = 4096;
  /// Start by cutting the widest constant uncertainty into this many pieces.
  int initial_pieces = 1;
  /// Give up after this many seconds.
  double max_seconds = 60.0;
};

struct PartitionedRun {
  BenchmarkRun hull;  ///< the hull of the pieces (summary.ok() iff every piece completed)
  int pieces = 0;     ///< pieces that completed
  int failed = 0;     ///< pieces that failed and were bisected
};

/// Sound set partitioning: runs the problem; if a piece fails, bisects its relatively widest
/// constant uncertainty (a parameter, the initial state, or the input when it is one segment)
/// and runs both halves. The hull of the completed pieces encloses every solution; if some
/// piece still fails within the limits, the result says so and covers only up to its t_reached.
PartitionedRun run_partitioned(const BenchmarkProblem& problem, const OdeModel& model,
                               const ValidatedIntegratorOptions& options,
                               const PartitionOptions& partition = {});

}  // namespace vnmpc
