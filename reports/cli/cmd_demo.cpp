// vnmpc demo: the whole pipeline on the bundled data, as far as it is built.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "filters/derivative_pipeline.h"
#include "filters/recording.h"
#include "identify/idm_data.h"
#include "identify/lsmi.h"
#include "identify/sivia.h"
#include "model/benchmark_problems.h"
#include "model/furuta_pendulum.h"
#include "model/interval.h"
#include "model/parameter_set.h"
#include "model/point_integrator.h"
#include "reports/cli/cli_common.h"
#include "reports/output_files.h"
#include "reports/plot.h"
#include "reports/tables.h"

namespace vnmpc::cli {

namespace {

struct DemoOptions {
  std::string out = "vnmpc-demo";
  std::string data = std::string(VNMPC_SOURCE_DIR) + "/data";
};

struct StageResult {
  std::string name;
  bool built = false;
  std::string markdown;  // the report section
};

std::string to_bytes(const std::vector<unsigned char>& v) {
  return std::string(v.begin(), v.end());
}

StageResult interval_stage() {
  StageResult r{"interval arithmetic", true, {}};
  std::ostringstream md;
  const Interval tenth = Interval::decimal("0.1");
  const Interval sum = tenth + tenth + tenth;
  md << "Rigorous outward rounding (round-to-nearest plus outward ulp steps, MPFI-checked).\n\n"
     << "- 0.1 as an interval: `" << to_string(tenth) << "`\n"
     << "- 0.1 + 0.1 + 0.1 = `" << to_string(sum)
     << "` (contains 0.3: " << (sum.contains(0.3) ? "yes" : "no") << ")\n"
     << "- pi = `" << to_string(pi()) << "`, sin(pi) = `" << to_string(sin(pi())) << "`\n";
  r.markdown = md.str();
  return r;
}

// A validated tube of the paper's pendulum (box midpoints, free swing from -100 deg, 4 s) and
// the constant-input problem B3 cut into 8 pieces.
StageResult simulation_stage(reports::OutputSet& out, const std::filesystem::path& dir) {
  StageResult r{"validated simulation", true, {}};
  FurutaPendulum model;
  std::ostringstream md;
  std::vector<std::vector<std::string>> rows;
  for (const auto& p : benchmark_problems()) {
    if (p.name != "B1p" && p.name != "B3" && p.name != "B3i") continue;
    for (const bool split_input : {false, true}) {
      if (split_input && p.name != "B3") continue;
      BenchmarkRun run;
      std::string label = p.name;
      if (split_input) {
        PartitionOptions po;
        po.initial_pieces = 8;
        po.max_pieces = 8;
        ValidatedIntegratorOptions split;
        split.jacobian_pieces = 1;  // the partition already cuts the input
        run = run_partitioned(p, model, split, po).hull;
        label = "B3 (input cut into 8 pieces)";
      } else {
        run = run_benchmark(p, model, {}, true);
        if (p.name == "B1p") out.add(dir / "tube_b1p.csv", reports::tube_csv(model, run.tube));
      }
      std::string widths;
      for (std::size_t i = 0; i < run.end.size(); ++i)
        widths += (i ? ", " : "") + reports::fmt(run.end[i].width(), 3);
      rows.push_back({label, p.description,
                      run.summary.ok() ? "proved" : "not proved: " + run.summary.message,
                      reports::fmt(run.summary.seconds * 1e3, 3), widths});
    }
  }
  {
    // The plain B3 tube (one piece), with trajectories sampled in the input box.
    for (const auto& p : benchmark_problems()) {
      if (p.name != "B3") continue;
      const BenchmarkRun run = run_benchmark(p, model, {}, true);
      reports::Figure fig;
      fig.title = "B3: tube of y3 (tau in [0, 0.25] N m) and 21 sampled trajectories";
      fig.x_label = "t (s)";
      fig.y_label = "y3 (rad)";
      reports::Band band{"validated tube (" + to_string(run.summary.status) +
                             " at t = " + reports::fmt(run.summary.t_reached, 3) + " s)",
                         {},
                         {},
                         {},
                         {255, 127, 14}};
      for (const auto& st : run.tube.steps) {
        for (double t : {st.t_lo, st.t_hi}) {
          band.x.push_back(t);
          band.lo.push_back(std::max(st.all[2].lo(), -1.0));
          band.hi.push_back(std::min(st.all[2].hi(), 1.0));
        }
      }
      fig.bands.push_back(band);
      std::vector<double> params, times;
      for (const auto& v : p.params) params.push_back(v.mid());
      for (int i = 0; i <= 160; ++i) times.push_back(std::min(run.summary.t_reached, 1e-3 * i));
      for (int k = 0; k <= 20; ++k) {
        const double tau = 0.25 * k / 20.0;
        const auto ys = simulate_point(model, {0, 0, 0, 0}, params,
                                       PiecewiseConstantInput{0.0, {{tau}}}, times);
        reports::Series s{k == 0 ? "sampled trajectories" : "", times, {}, {31, 119, 180}, 1};
        for (const auto& y : ys) s.y.push_back(y[2]);
        fig.series.push_back(s);
      }
      out.add(dir / "tube_b3.png", to_bytes(reports::render_png(fig)));
    }
  }
  md << "Every solution for every initial state, parameter and input in the boxes lies in the tube "
        "(rows marked proved).\n\n"
     << reports::markdown_table({"problem", "set-up", "status", "ms", "widths at the end (y1..y4)"},
                                rows)
     << "\nThe B1p tube is in `tube_b1p.csv` (one row per step, the box for all t in the step).\n"
     << "\n![B3 tube](tube_b3.png)\n";
  r.markdown = md.str();
  return r;
}

double median_width(const std::vector<Interval>& v) {
  std::vector<double> w;
  for (const auto& x : v) w.push_back(x.width());
  std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
  return w.empty() ? 0.0 : w[w.size() / 2];
}

// The filter chain on the bundled identification recording (and on one real QUBE recording when
// shared/data is beside the checkout).
StageResult filter_stage(const std::string& data_dir, reports::OutputSet& out,
                         const std::filesystem::path& dir) {
  StageResult r{"filters (Butterworth, Parks-McClellan)", true, {}};
  std::vector<std::vector<std::string>> rows;
  std::vector<std::pair<std::string, Recording>> recs;
  recs.emplace_back("data/identification.csv (synthetic, 500 Hz)",
                    read_recording(data_dir + "/identification.csv"));
  const std::string qube = data_dir + "/../../shared/data/qube-servo2/train/fall1Velocity.csv";
  if (std::filesystem::exists(qube))
    recs.emplace_back("QUBE-Servo 2 fall1 (real, 100 Hz)", import_qube_servo2(qube));
  for (const auto& [label, rec] : recs) {
    const DerivativeEstimate e = estimate_derivatives(rec);
    rows.push_back({label, std::to_string(e.t.size()), std::to_string(e.dropped),
                    reports::fmt(median_width(e.y3.q), 3), reports::fmt(median_width(e.y3.dq), 3),
                    reports::fmt(median_width(e.y3.ddq), 3),
                    reports::fmt(e.gain_q, 3) + ", " + reports::fmt(e.gain_dq, 3) + ", " +
                        reports::fmt(e.gain_ddq, 3)});
  }
  // Figure: the pendulum speed with its bounds over two seconds of the bundled recording.
  {
    const DerivativeEstimate e = estimate_derivatives(recs.front().second);
    reports::Figure fig;
    fig.title = "data/identification.csv: pendulum speed dy3 with its bounds";
    fig.x_label = "t (s)";
    fig.y_label = "dy3 (rad/s)";
    reports::Band band{"bound (quantisation + allowance)", {}, {}, {}, {255, 127, 14}};
    reports::Series mid{"estimate", {}, {}, {31, 119, 180}, 1};
    for (std::size_t k = 0; k < e.t.size(); ++k) {
      if (e.t[k] < 2.0 || e.t[k] > 4.0) continue;
      band.x.push_back(e.t[k]);
      band.lo.push_back(e.y3.dq[k].lo());
      band.hi.push_back(e.y3.dq[k].hi());
      mid.x.push_back(e.t[k]);
      mid.y.push_back(e.y3.dq[k].mid());
    }
    fig.bands.push_back(band);
    fig.series.push_back(mid);
    out.add(dir / "filter_dy3.png", to_bytes(reports::render_png(fig)));
  }
  std::ostringstream md;
  md << "8th-order Butterworth (zero phase, equal to scipy's sosfiltfilt to 2e-14), then a 31-tap "
        "Parks-McClellan differentiator applied twice; each value carries its quantisation bound "
        "(propagated through the filters) plus the declared approximation allowance.\n\n"
     << reports::markdown_table(
            {"recording", "samples kept", "dropped at ends", "median w(y3)", "median w(dy3)",
             "median w(ddy3)", "quantisation gains q, dq, ddq"},
            rows);
  md << "\n![dy3 with bounds](filter_dy3.png)\n";
  r.markdown = md.str();
  return r;
}

// SIVIA and LSMI on the bundled identification recording, compared with its truth file.
StageResult identification_stage(const std::string& data_dir, reports::OutputSet& out,
                                 const std::filesystem::path& dir) {
  StageResult r{"identification (SIVIA, LSMI)", true, {}};
  FurutaPendulum model;
  const Recording rec = read_recording(data_dir + "/identification.csv");
  IdmData data;
  append_pendulum_idm(rec, estimate_derivatives(rec), data);
  const LsmiResult lsmi = lsmi_pendulum(data);
  ParamBox prior;
  for (const auto& b : paper_parameters().values) prior.push_back(Interval(0.0, 10.0 * b.hi()));
  SiviaOptions so;
  so.max_seconds = 2.0;  // the hull is exact after the first box; the rest refines the paving
  so.eps = {0.002, 0.0005};
  SiviaSummary summary;
  const Paving paving = sivia(data, prior, so, summary);
  const ParamBox hull = paving.hull();
  const ParameterSet truth = load_parameter_set(data_dir + "/identification.truth.json", model);
  const ParameterSet paper = paper_parameters();
  std::vector<std::vector<std::string>> rows;
  for (std::size_t j = 0; j < data.param_names.size(); ++j) {
    rows.push_back({data.param_names[j], hull.empty() ? "empty" : to_string(hull[j], 4),
                    hull.empty() ? "-" : (hull[j].contains(truth.values[j].mid()) ? "yes" : "NO"),
                    reports::fmt(lsmi.p[j], 5),
                    reports::fmt(100 * (lsmi.p[j] / truth.values[j].mid() - 1), 3) + " %",
                    reports::fmt(truth.values[j].mid(), 5), to_string(paper.values[j], 4)});
  }
  std::ostringstream md;
  md << "Inverse dynamic model on the filtered intervals of `data/identification.csv` ("
     << data.rows.size()
     << " rows), prior [0, 10 x paper upper bounds], model-error allowance 0.002 / 0.0005 N*m. "
        "SIVIA: "
     << to_string(summary.status) << " after " << summary.boxes_processed << " boxes in "
     << reports::fmt(summary.seconds, 3) << " s.\n\n"
     << reports::markdown_table(
            {"p", "SIVIA hull", "truth inside", "LSMI", "LSMI error", "truth", "paper"}, rows)
     << "\nEvery box is contracted to the exact hull of its feasible polytope (certified linear "
        "programs), so the SIVIA hull is the exact one; it is wide because the pendulum equation "
        "has no input: it fixes only the ratios of mu3, mu4, mug and fv2 (see README).\n";
  {
    // Projection of the paving on (mu2, fv1), with the LSMI estimate and the truth.
    reports::Figure fig;
    fig.title = "SIVIA paving projected on mu2 x fv1";
    fig.x_label = "mu2 (kg m^2)";
    fig.y_label = "fv1 (N m s/rad)";
    reports::Boxes inside{"inside", {}, {44, 160, 44}, true};
    reports::Boxes boundary{"boundary", {}, {255, 187, 120}, true};
    for (const auto& b : paving.inside)
      inside.boxes.push_back({b[1].lo(), b[1].hi(), b[5].lo(), b[5].hi()});
    for (const auto& b : paving.boundary)
      boundary.boxes.push_back({b[1].lo(), b[1].hi(), b[5].lo(), b[5].hi()});
    fig.boxes = {boundary, inside};
    auto cross = [](const std::string& label, double x, double y, double dx, double dy,
                    reports::Color c) {
      return reports::Series{label, {x - dx, x + dx, x, x, x}, {y, y, y, y - dy, y + dy}, c, 2};
    };
    const double dx = 0.02 * (hull.empty() ? 1e-3 : hull[1].width()),
                 dy = 0.02 * (hull.empty() ? 0.1 : hull[5].width());
    fig.series.push_back(cross("LSMI", lsmi.p[1], lsmi.p[5], dx, dy, {31, 119, 180}));
    fig.series.push_back(
        cross("truth", truth.values[1].mid(), truth.values[5].mid(), dx, dy, {214, 39, 40}));
    out.add(dir / "paving_mu2_fv1.png", to_bytes(reports::render_png(fig)));
    md << "\n![paving projection](paving_mu2_fv1.png)\n";
  }
  r.markdown = md.str();
  out.add(dir / "table1_identification.md", md.str());
  return r;
}

std::vector<StageResult> not_built_stages() {
  return {
      {"coverage (Table 2)", false, {}},
      {"validated NMPC", false, {}},
  };
}

int run_demo(const DemoOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<StageResult> stages;
  reports::OutputSet out;
  const std::filesystem::path dir(options.out);
  status("demo: interval arithmetic ...");
  stages.push_back(interval_stage());
  status("demo: filters on the bundled recording ...");
  stages.push_back(filter_stage(options.data, out, dir));
  status("demo: identification (LSMI, exact polytope hull, SIVIA limited to 2 s) ...");
  stages.push_back(identification_stage(options.data, out, dir));
  status("demo: validated simulation (B1p tube, B3 split in 8) ...");
  stages.push_back(simulation_stage(out, dir));
  for (auto& s : not_built_stages()) {
    status("demo: " + s.name + ": not built yet, skipped");
    stages.push_back(std::move(s));
  }

  std::ostringstream md;
  md << "# vnmpc demo report\n\n| stage | status |\n|---|---|\n";
  for (const auto& s : stages)
    md << "| " << s.name << " | " << (s.built ? "ran" : "not built yet") << " |\n";
  for (const auto& s : stages) {
    if (s.built) md << "\n## " << s.name << "\n\n" << s.markdown;
  }
  out.add(dir / "report.md", md.str());
  out.commit();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  status("demo: wrote " + (dir / "report.md").string() + " in " + std::to_string(seconds) + " s");
  return 0;
}

}  // namespace

Subcommand add_demo(CLI::App& root) {
  auto options = std::make_shared<DemoOptions>();
  CLI::App* app = root.add_subcommand("demo", "Run the whole pipeline on the bundled data");
  app->add_option("--out", options->out, "Output folder for report.md and its figures")
      ->capture_default_str();
  app->add_option("--data", options->data, "Folder of the bundled recordings")
      ->capture_default_str();
  return {app, [options] { return run_demo(*options); }};
}

}  // namespace vnmpc::cli
