// vnmpc bench: the peer benchmark problems B1-B4 of SPEC §8, timings and widths.

#include <algorithm>
#include <chrono>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "model/benchmark_problems.h"
#include "model/furuta_pendulum.h"
#include "model/refined_hull.h"
#include "reports/cli/bench_control.h"
#include "reports/cli/cli_common.h"
#include "reports/tables.h"

namespace vnmpc::cli {

namespace {

struct BenchOptions {
  bool json = false;
  std::vector<std::string> only;
  double min_seconds = 1.0;
  int max_runs = 21;
  ValidatedIntegratorOptions integrator;
  bool max_step_given = false;
  RefineOptions refine{0.05, 2000, 60.0};
  ControllerBenchOptions controller{1.0, bundled_data_dir(), 200};
};

// B4/r's largest step unless --max-step says otherwise: with 0.002 s instead of 0.1 s every
// piece of B4 completes after about 540 integrations (28 s here); with 0.1 s, 12,000
// integrations (400 s) reach only 0.145 s.
constexpr double kB4RefinedMaxStep = 0.002;

// The problems: SPEC §8's, then derived ones: B3/8 (the constant input cut into 8 pieces) and
// B1/r, B2/r, B4/r (branch and bound over the uncertainty box until the hull is tight,
// refined_hull.h).
enum class Variant { kSingle, kEightPieces, kRefined };

Variant variant_of(const std::string& name) {
  if (name.ends_with("/8")) return Variant::kEightPieces;
  if (name.ends_with("/r")) return Variant::kRefined;
  return Variant::kSingle;
}

std::vector<BenchmarkProblem> bench_problems() {
  std::vector<BenchmarkProblem> problems = benchmark_problems();
  for (const auto& p : benchmark_problems()) {
    BenchmarkProblem derived = p;
    if (p.name == "B3") {
      derived.name = "B3/8";
      derived.description = p.description + ", input cut into 8 pieces";
    } else if (p.name == "B1" || p.name == "B2" || p.name == "B4") {
      derived.name = p.name + "/r";
      derived.description = p.description + ", refined by branch and bound";
    } else {
      continue;
    }
    problems.push_back(derived);
  }
  return problems;
}

std::string names_of(const std::vector<BenchmarkProblem>& problems) {
  std::string names;
  for (const auto& p : problems) names += (names.empty() ? "" : " ") + p.name;
  return names;
}

// Peers' figures from shared/BENCHMARKS.md (seconds; widths of y1..y4 or y3; lower bounds).
struct Peer {
  std::string best;  // best peer and its figure, as text
  double best_seconds = 0.0;
  std::vector<double> lower_bound;  // lower bounds of the true widths y1..y4 at the end
};

std::map<std::string, Peer> peers() {
  return {
      {"B1", {"none finishes (CAPD gives up at 0.138 s)", 0.0, {}}},
      {"B1p", {"CAPD 0.30 s, w(y3,4s)=1.3e-11; kv 5.0 s, 5.2e-14", 0.30, {}}},
      {"B2", {"none finishes (CAPD gives up at 0.0107 s)", 0.0, {1.15, 122, 0.97, 110}}},
      {"B3",
       {"CAPD 29.6 ms, w=0.46,5.92,0.61,16.0; kv w(y3)=0.32", 0.0296, {0.39, 2.78, 0.20, 0.84}}},
      {"B3i", {"no peer runs it", 0.0, {0.39, 2.80, 0.20, 2.37}}},
      {"B4", {"none finishes (CAPD gives up at 0.05 s)", 0.0, {0.64, 5.05, 0.75, 8.03}}},
  };
}

int run_bench(const BenchOptions& o) {
  FurutaPendulum model;
  const auto peer = peers();
  std::vector<std::vector<std::string>> rows;
  const std::vector<BenchmarkProblem> problems = bench_problems();
  for (const auto& problem : problems) {
    if (!o.only.empty() && std::find(o.only.begin(), o.only.end(), problem.name) == o.only.end()) {
      continue;
    }
    status("bench: " + problem.name + " (" + problem.description + ") ...");
    std::vector<double> times;
    BenchmarkRun run;
    double total = 0.0;
    // The integrator (its workspace) is built once per problem, as the NMPC does; the times are
    // of the solves. The construction is reported on its own.
    const auto setup_start = std::chrono::steady_clock::now();
    ValidatedIntegratorOptions integrator_options = o.integrator;
    if (problem.name == "B4/r" && !o.max_step_given)
      integrator_options.max_step = kB4RefinedMaxStep;
    ValidatedIntegrator integrator(model, integrator_options);
    const double setup_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - setup_start).count();
    const Variant variant = variant_of(problem.name);
    RefinedRun refined;
    do {
      if (variant == Variant::kEightPieces) {
        PartitionOptions po;
        po.initial_pieces = 8;
        po.max_pieces = 8;
        // The partition already cuts the input: one Jacobian piece per part is cheaper.
        ValidatedIntegratorOptions split = integrator_options;
        split.jacobian_pieces = 1;
        run = run_partitioned(problem, model, split, po).hull;
      } else if (variant == Variant::kRefined) {
        refined = refine_hull(problem, integrator, o.refine);
        run = refined.hull;
      } else {
        run = run_benchmark(problem, integrator);
      }
      times.push_back(run.summary.seconds);
      total += run.summary.seconds;
      // A refinement is a search of seconds: it runs once.
    } while (variant != Variant::kRefined && total < o.min_seconds &&
             static_cast<int>(times.size()) < o.max_runs);
    std::sort(times.begin(), times.end());
    const double median = times[times.size() / 2];
    const bool completed = run.summary.ok();
    std::vector<double> w;
    for (const auto& b : run.end) w.push_back(b.width());
    if (o.json) {
      nlohmann::json j;
      j["problem"] = problem.name;
      j["seconds"] = median;
      j["setup_seconds"] = setup_seconds;
      j["runs"] = times.size();
      j["completed"] = completed;
      j["t_reached"] = run.summary.t_reached;
      j["steps"] = run.summary.steps;
      j["width"] = {{"y1", w[0]}, {"y2", w[1]}, {"y3", w[2]}, {"y4", w[3]}};
      if (!problem.report_times.empty()) {
        nlohmann::json at = nlohmann::json::object();
        for (std::size_t i = 0; i < run.at_report.size(); ++i) {
          std::ostringstream key;
          key << problem.report_times[i];
          at[key.str()] = run.at_report[i][2].width();
        }
        j["width_y3_at"] = at;
      }
      if (variant == Variant::kRefined) {
        const auto& sw = refined.sampled_end;
        j["pieces"] = refined.pieces;
        j["integrations"] = refined.integrations;
        j["point_simulations"] = refined.point_simulations;
        j["converged"] = refined.converged;
        if (refined.completed_seconds >= 0.0) {
          j["completed_seconds"] = refined.completed_seconds;
          j["completed_integrations"] = refined.completed_integrations;
        }
        j["sampled_width"] = {{"y1", sw[0].width()},
                              {"y2", sw[1].width()},
                              {"y3", sw[2].width()},
                              {"y4", sw[3].width()}};
      }
      if (!completed) j["message"] = run.summary.message;
      std::cout << j.dump() << '\n';
    }
    std::string widths;
    for (std::size_t i = 0; i < w.size(); ++i) widths += (i ? ", " : "") + reports::fmt(w[i], 3);
    std::string y3_at;
    for (std::size_t i = 0; i < run.at_report.size(); ++i) {
      y3_at += (i ? ", " : "") + reports::fmt(problem.report_times[i], 3) +
               "s:" + reports::fmt(run.at_report[i][2].width(), 2);
    }
    const Peer& p = peer.at(problem.name.substr(0, problem.name.find('/')));
    std::string ratio = "-";
    if (completed && p.best_seconds > 0.0)
      ratio = reports::fmt(p.best_seconds / median, 3) + "x faster";
    std::string vs_bound = "-";
    if (completed && !p.lower_bound.empty()) {
      vs_bound.clear();
      for (std::size_t i = 0; i < w.size(); ++i)
        vs_bound += (i ? ", " : "") + reports::fmt(w[i] / p.lower_bound[i], 3);
    }
    std::string done = completed ? "yes" : "no (" + run.summary.message + ")";
    if (completed && variant == Variant::kRefined && refined.completed_seconds >= 0.0) {
      done += " (every piece completed after " + reports::fmt(refined.completed_seconds, 3) +
              " s, " + std::to_string(refined.completed_integrations) + " integrations)";
    }
    rows.push_back({problem.name, done, reports::fmt(run.summary.t_reached, 4),
                    reports::fmt(median * 1e3, 4), std::to_string(run.summary.steps), widths,
                    y3_at.empty() ? "-" : y3_at, vs_bound, p.best, ratio});
  }
  // The controller rows (after the integrator's), when selected.
  std::vector<std::string> controller_names;
  for (const auto& name : controller_bench_names()) {
    if (o.only.empty() || std::find(o.only.begin(), o.only.end(), name) != o.only.end())
      controller_names.push_back(name);
  }
  std::vector<std::vector<std::string>> controller_rows;
  std::vector<nlohmann::json> controller_json;
  run_controller_bench(controller_names, o.controller, controller_rows, controller_json);
  if (o.json) {
    for (const auto& j : controller_json) std::cout << j.dump() << '\n';
  }
  if (!o.json && !controller_rows.empty()) {
    if (!rows.empty()) std::cout << '\n';
    std::cout << reports::markdown_table(
        {"controller", "what", "median ms / step", "max ms / step", "proved steps",
         "reached y3 band at (s), from 0 / from [149, 150] deg", "limits held",
         "periods over 16 ms"},
        controller_rows);
  }
  if (!o.json && !rows.empty()) {
    std::cout << reports::markdown_table(
        {"problem", "completed", "t reached (s)", "median ms", "steps", "end widths y1..y4",
         "w(y3) at", "width / lower bound", "best peer (BENCHMARKS.md)", "speed vs best peer"},
        rows);
  }
  return 0;
}

}  // namespace

Subcommand add_bench(CLI::App& root) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* app =
      root.add_subcommand("bench", "Peer benchmark problems B1-B4 (SPEC §8): timings and widths");
  app->add_flag("--json", o->json, "One JSON object per problem and line instead of the table");
  std::string known = names_of(bench_problems());
  for (const auto& c : controller_bench_names()) known += " " + c;
  app->add_option("--only", o->only, "Run only these problems (" + known + ")");
  app->add_option("--control-seconds", o->controller.t_end,
                  "C/...: simulated time of each closed loop (s)")
      ->capture_default_str();
  app->add_option("--data", o->controller.data_dir,
                  "C/point/...: folder with identification.csv for the LSMI point model")
      ->capture_default_str();
  app->add_option("--min-seconds", o->min_seconds,
                  "Repeat each problem until this much time, for the median")
      ->capture_default_str();
  app->add_option("--refine-integrations", o->refine.max_integrations,
                  "B1/r, B2/r, B4/r: at most this many validated integrations")
      ->capture_default_str();
  app->add_option("--refine-seconds", o->refine.max_seconds,
                  "B1/r, B2/r, B4/r: stop refining after this many seconds (B4/r runs with "
                  "--max-step 0.002 unless given)")
      ->capture_default_str();
  app->add_option(
         "--refine-tolerance", o->refine.tolerance,
         "B1/r, B2/r, B4/r: done when every hull bound is within this share of the sampled "
         "width beyond the sampled hull")
      ->capture_default_str();
  add_integrator_options(*app, o->integrator);
  app->add_option("--jacobian-order", o->integrator.jacobian_order, "Order of the Jacobian part")
      ->capture_default_str();
  return {
      app, [o, app] {
        if (const std::string why = o->integrator.validate(); !why.empty()) throw UsageError(why);
        o->max_step_given = app->count("--max-step") > 0;
        if (o->refine.max_integrations < 2 || !(o->refine.max_seconds > 0.0) ||
            !(o->refine.tolerance >= 0.0)) {
          throw UsageError(
              "expected --refine-integrations >= 2, --refine-seconds > 0, --refine-tolerance >= 0");
        }
        const auto all = bench_problems();
        const auto controllers = controller_bench_names();
        std::string known = names_of(all);
        for (const auto& c : controllers) known += " " + c;
        for (const auto& name : o->only) {
          if (std::none_of(all.begin(), all.end(), [&](const auto& p) { return p.name == name; }) &&
              std::find(controllers.begin(), controllers.end(), name) == controllers.end()) {
            throw UsageError("--only: unknown problem '" + name + "' (" + known + ")");
          }
        }
        return run_bench(*o);
      }};
}

}  // namespace vnmpc::cli
