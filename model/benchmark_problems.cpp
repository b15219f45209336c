#include "model/benchmark_problems.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "model/parameter_set.h"

namespace vnmpc {

namespace {
Interval degrees(double lo, double hi) {
  const Interval rad = pi() / Interval(180.0);
  return hull(Interval(lo) * rad, Interval(hi) * rad);
}
}  // namespace

std::vector<BenchmarkProblem> benchmark_problems() {
  const std::vector<Interval> boxes = paper_parameters().values;
  const std::vector<Interval> mid = paper_parameters().midpoint().values;
  const Interval zero(0.0);
  const std::vector<Interval> rest{zero, zero, zero, zero};
  const std::vector<Interval> hanging100{zero, zero, degrees(-100, -100), zero};
  const double tc = 0.016;
  std::vector<BenchmarkProblem> p;
  p.push_back({"B1",
               "y0 = [0,0,-100deg,0], tau = 0, Table 1 boxes, 4 s",
               hanging100,
               boxes,
               {{zero}},
               4.0,
               4.0,
               {0.25, 0.5, 1.0, 2.0, 4.0}});
  p.push_back({"B1p",
               "y0 = [0,0,-100deg,0], tau = 0, box midpoints, 4 s",
               hanging100,
               mid,
               {{zero}},
               4.0,
               4.0,
               {0.25, 0.5, 1.0, 2.0, 4.0}});
  p.push_back({"B2",
               "y0 = 0, tau in [-8.05, 8.05], boxes, 16 ms",
               rest,
               boxes,
               {{hull(Interval::decimal("-8.05"), Interval::decimal("8.05"))}},
               tc,
               tc,
               {}});
  p.push_back({"B3",
               "y0 = 0, tau in [0, 0.25] constant over 0.16 s, midpoints",
               rest,
               mid,
               {{Interval(0.0, 0.25)}},
               10 * tc,
               10 * tc,
               {}});
  p.push_back({"B3i",
               "y0 = 0, tau in [0, 0.25] per 16 ms step, midpoints, 10 steps",
               rest,
               mid,
               std::vector<std::vector<Interval>>(10, {Interval(0.0, 0.25)}),
               tc,
               10 * tc,
               {}});
  p.push_back({"B4",
               "y0 = [0,0,[149,150]deg,0], tau in [-0.125, 0.125] per step, boxes, 10 steps",
               {zero, zero, degrees(149, 150), zero},
               boxes,
               std::vector<std::vector<Interval>>(10, {Interval(-0.125, 0.125)}),
               tc,
               10 * tc,
               {}});
  return p;
}

BenchmarkRun run_benchmark(const BenchmarkProblem& problem, const OdeModel& model,
                           const ValidatedIntegratorOptions& options, bool keep_tube) {
  const auto start = std::chrono::steady_clock::now();
  ValidatedIntegrator integrator(model, options);
  BenchmarkRun run = run_benchmark(problem, integrator, keep_tube);
  run.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

BenchmarkRun run_benchmark(const BenchmarkProblem& problem, ValidatedIntegrator& integrator,
                           bool keep_tube) {
  const auto start = std::chrono::steady_clock::now();
  BenchmarkRun run;
  SetState state = integrator.initial(problem.y0, problem.params);
  Tube* tube = keep_tube ? &run.tube : nullptr;
  std::size_t next_report = 0;
  for (std::size_t j = 0; j < problem.inputs.size() && state.t < problem.t_end; ++j) {
    const double seg_end = std::min(problem.t_end, static_cast<double>(j + 1) * problem.dt);
    // Split the segment at report times (same input symbol: one advance per segment piece
    // would make a new symbol, so report times must fall on segment ends or the input is a
    // point).
    while (true) {
      double stop = seg_end;
      const bool point_input = std::all_of(problem.inputs[j].begin(), problem.inputs[j].end(),
                                           [](const Interval& u) { return u.is_point(); });
      if (point_input && next_report < problem.report_times.size() &&
          problem.report_times[next_report] < seg_end) {
        stop = problem.report_times[next_report];
      }
      const ValidatedIntegratorSummary s =
          integrator.advance(state, problem.params, problem.inputs[j], stop, tube);
      run.summary.steps += s.steps;
      run.summary.rejected_steps += s.rejected_steps;
      run.summary.mean_value_steps += s.mean_value_steps;
      run.summary.t_reached = s.t_reached;
      if (!s.ok()) {
        run.summary.status = s.status;
        run.summary.message = s.message;
        break;
      }
      while (next_report < problem.report_times.size() &&
             problem.report_times[next_report] <= state.t) {
        if (problem.report_times[next_report] == state.t) run.at_report.push_back(state.box);
        ++next_report;
      }
      if (stop >= seg_end) break;
    }
    if (!run.summary.ok()) break;
  }
  run.end = state.box;
  run.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

namespace {

// The candidate dimensions of a problem: 0..n-1 initial state, then parameters, then the input
// (only when there is a single segment, so that the input is one constant).
struct Dim {
  int kind;  // 0 state, 1 param, 2 input
  int index;
};

double relative_width(const Interval& x, double scale) {
  return x.width() / std::max(scale, 1e-300);
}

Dim widest(const BenchmarkProblem& p) {
  Dim best{-1, -1};
  double score = 0.0;
  auto consider = [&](int kind, int index, const Interval& x, double scale) {
    if (x.is_point()) return;
    const double r = relative_width(x, scale);
    if (r > score) {
      score = r;
      best = {kind, index};
    }
  };
  for (std::size_t i = 0; i < p.y0.size(); ++i)
    consider(0, static_cast<int>(i), p.y0[i], std::max(1.0, p.y0[i].mag()));
  for (std::size_t i = 0; i < p.params.size(); ++i)
    consider(1, static_cast<int>(i), p.params[i], std::fabs(p.params[i].mid()));
  if (p.inputs.size() == 1) {
    for (std::size_t i = 0; i < p.inputs[0].size(); ++i)
      consider(2, static_cast<int>(i), p.inputs[0][i], std::max(1.0, p.inputs[0][i].mag()));
  }
  return best;
}

Interval& component(BenchmarkProblem& p, Dim d) {
  if (d.kind == 0) return p.y0[d.index];
  if (d.kind == 1) return p.params[d.index];
  return p.inputs[0][d.index];
}

}  // namespace

void hull_into(std::vector<Interval>& acc, const std::vector<Interval>& x) {
  if (acc.empty()) {
    acc = x;
    return;
  }
  for (std::size_t i = 0; i < acc.size(); ++i) acc[i] = hull(acc[i], x[i]);
}

PartitionedRun run_partitioned(const BenchmarkProblem& problem, const OdeModel& model,
                               const ValidatedIntegratorOptions& options,
                               const PartitionOptions& partition) {
  const auto start = std::chrono::steady_clock::now();
  ValidatedIntegrator integrator(model, options);  // one workspace for all pieces
  PartitionedRun out;
  std::vector<BenchmarkProblem> todo;
  // Initial uniform cut of the widest dimension.
  {
    const Dim d = widest(problem);
    const int n = std::max(1, partition.initial_pieces);
    if (d.kind < 0 || n == 1) {
      todo.push_back(problem);
    } else {
      BenchmarkProblem base = problem;
      const Interval x = component(base, d);
      for (int k = 0; k < n; ++k) {
        BenchmarkProblem piece = problem;
        const double lo = k == 0 ? x.lo() : x.lo() + (x.hi() - x.lo()) * k / n;
        const double hi = k == n - 1 ? x.hi() : x.lo() + (x.hi() - x.lo()) * (k + 1) / n;
        component(piece, d) = Interval(lo, std::max(lo, hi));
        todo.push_back(std::move(piece));
      }
    }
  }
  int attempts = 0;
  bool gave_up = false;
  double min_reached = problem.t_end;
  while (!todo.empty()) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (attempts >= partition.max_pieces || elapsed > partition.max_seconds) {
      gave_up = true;
      break;
    }
    BenchmarkProblem piece = std::move(todo.back());
    todo.pop_back();
    ++attempts;
    BenchmarkRun run = run_benchmark(piece, integrator);
    out.hull.summary.steps += run.summary.steps;
    out.hull.summary.rejected_steps += run.summary.rejected_steps;
    out.hull.summary.mean_value_steps += run.summary.mean_value_steps;
    if (run.summary.ok()) {
      ++out.pieces;
      hull_into(out.hull.end, run.end);
      if (out.hull.at_report.size() < run.at_report.size())
        out.hull.at_report.resize(run.at_report.size());
      for (std::size_t i = 0; i < run.at_report.size(); ++i)
        hull_into(out.hull.at_report[i], run.at_report[i]);
      continue;
    }
    ++out.failed;
    const Dim d = widest(piece);
    if (d.kind < 0) {
      gave_up = true;
      min_reached = std::min(min_reached, run.summary.t_reached);
      out.hull.summary.message = run.summary.message;
      break;
    }
    const auto [left, right] = component(piece, d).bisect();
    BenchmarkProblem a = piece, b = piece;
    component(a, d) = left;
    component(b, d) = right;
    todo.push_back(std::move(b));
    todo.push_back(std::move(a));
  }
  if (gave_up) {
    out.hull.summary.status = IntegrationStatus::kStepSizeUnderflow;
    if (out.hull.summary.message.empty()) {
      out.hull.summary.message =
          "partition limits reached with " + std::to_string(todo.size() + 1) + " pieces unproved";
    }
    out.hull.summary.t_reached = std::min(min_reached, problem.t_end);
  } else {
    out.hull.summary.t_reached = problem.t_end;
  }
  out.hull.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace vnmpc
