// vnmpc demo: the whole pipeline on the bundled data, as far as it is built.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "filters/derivative_pipeline.h"
#include "filters/recording.h"
#include "identify/coverage.h"
#include "identify/idm_data.h"
#include "identify/lsmi.h"
#include "identify/output_error.h"
#include "identify/sivia.h"
#include "model/benchmark_problems.h"
#include "model/furuta_pendulum.h"
#include "model/interval.h"
#include "model/parameter_set.h"
#include "model/point_integrator.h"
#include "nmpc/closed_loop.h"
#include "reports/cli/cli_common.h"
#include "reports/control_report.h"
#include "reports/coverage_report.h"
#include "reports/identification.h"
#include "reports/output_files.h"
#include "reports/plot.h"
#include "reports/tables.h"

namespace vnmpc::cli {

namespace {

// The QUBE's prior on its arm spring (N*m/rad): [0, this].
constexpr double kQubeArmSpringLimit = 0.02;
// The QUBE controller's voltage limit (V); the recordings reach 4 V, vnmpc control takes any.
constexpr double kQubeVoltageLimit = 10.0;

struct DemoOptions {
  std::string out = "vnmpc-demo";
  std::string data = "bundled";
  std::string data_dir;
  bool quick = false;
};

/// What the demo runs on: training and validation recordings, and the truth where known.
struct DemoData {
  bool qube = false;
  bool quick = false;  ///< smaller budgets (a smoke test, e.g. under the sanitizers)
  std::string description;
  std::vector<Recording> train, validation;
  std::vector<std::string> validation_names;
  std::vector<double> truth;
};

/// Progress: on a terminal one line per stage that updates in place (a bar of the stages done
/// and the latest message); otherwise plain lines.
struct Progress {
  std::function<void(const std::string&)> line;
};

struct StageResult {
  std::string name;
  bool built = false;
  std::string markdown;  // the report section
};

std::string to_bytes(const std::vector<unsigned char>& v) {
  return std::string(v.begin(), v.end());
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
      // The best peer's figure (shared/BENCHMARKS.md, measured on this kind of machine).
      const std::string peer =
          p.name == "B1p"  ? "CAPD 0.30 s, w(y3, 4 s) = 1.3e-11; kv 5.0 s, 5.2e-14"
          : p.name == "B3" ? "CAPD 29.6 ms, w = 0.46, 5.92, 0.61, 16.0; kv 1.38 s, w(y3) = 0.32; "
                             "lower bounds 0.39, 2.78, 0.20, 0.84"
                           : "no peer runs it; lower bounds 0.39, 2.80, 0.20, 2.37";
      rows.push_back({label, p.description,
                      run.summary.ok() ? "proved" : "not proved: " + run.summary.message,
                      reports::fmt(run.summary.seconds * 1e3, 3), widths, peer});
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
     << reports::markdown_table(
            {"problem", "set-up", "status", "ms", "widths at the end (y1..y4)", "best peer"}, rows)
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
StageResult filter_stage(const DemoData& d, reports::OutputSet& out,
                         const std::filesystem::path& dir) {
  StageResult r{"filters (Butterworth, Parks-McClellan)", true, {}};
  std::vector<std::vector<std::string>> rows;
  std::vector<std::pair<std::string, Recording>> recs;
  recs.emplace_back(d.train.front().source, d.train.front());
  recs.emplace_back(d.validation.front().source, d.validation.front());
  for (const auto& [label, rec] : recs) {
    const DerivativeEstimate e = estimate_derivatives(rec);
    rows.push_back({label,
                    reports::fmt(e.fs, 4) + " Hz, cut-off " + reports::fmt(e.cutoff_hz, 3) +
                        " Hz, " + std::to_string(e.differentiator.size()) + " taps",
                    std::to_string(e.t.size()), std::to_string(e.dropped),
                    reports::fmt(median_width(e.y3.q), 3), reports::fmt(median_width(e.y3.dq), 3),
                    reports::fmt(median_width(e.y3.ddq), 3),
                    reports::fmt(e.gain_q, 3) + ", " + reports::fmt(e.gain_dq, 3) + ", " +
                        reports::fmt(e.gain_ddq, 3)});
  }
  // Figure: the pendulum speed with its bounds over two seconds of the bundled recording.
  {
    const DerivativeEstimate e = estimate_derivatives(recs.front().second);
    const double t_mid = e.t.empty() ? 0.0 : e.t[e.t.size() / 2];
    reports::Figure fig;
    fig.title = recs.front().first + ": pendulum speed dy3 with its bounds";
    fig.x_label = "t (s)";
    fig.y_label = "dy3 (rad/s)";
    reports::Band band{"bound (quantisation + allowance)", {}, {}, {}, {255, 127, 14}};
    reports::Series mid{"estimate", {}, {}, {31, 119, 180}, 1};
    for (std::size_t k = 0; k < e.t.size(); ++k) {
      if (e.t[k] < t_mid - 1.0 || e.t[k] > t_mid + 1.0) continue;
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
  // The input's check over every recording of the demo.
  std::size_t samples = 0, refuted = 0;
  int files_refuted = 0;
  for (const auto* set : {&d.train, &d.validation}) {
    for (const Recording& rec : *set) {
      const DerivativeEstimate e = estimate_derivatives(rec);
      const std::size_t here = e.input_check.unheld();
      samples += e.t.size();
      refuted += here;
      files_refuted += here > 0 ? 1 : 0;
    }
  }
  std::ostringstream md;
  md << "8th-order Butterworth (zero phase, equal to scipy's sosfiltfilt to 2e-14), then a "
        "Parks-McClellan differentiator (its length from the sampling rate: the gain on a 1-3 Hz "
        "motion within 1e-4 of 1 from 100 Hz to 2 kHz) applied twice; each value carries its "
        "quantisation bound (propagated through the filters) plus the declared approximation "
        "allowance, which assumes no motion above half the cut-off; every recording is checked "
        "against its own readings, which refute a bound that misses them (the cut-off then "
        "rises), and against its recorded input, which refutes the speed and acceleration bounds "
        "where it has content above the band (a voltage held per sample): no guaranteed row or "
        "tube starts at those samples. Here the input refutes "
     << refuted << " of " << samples << " samples, in " << files_refuted << " of "
     << d.train.size() + d.validation.size() << " recordings.\n\n"
     << reports::markdown_table(
            {"recording", "rate, cut-off, differentiator", "samples kept", "dropped at ends",
             "median w(y3)", "median w(dy3)", "median w(ddy3)", "quantisation gains q, dq, ddq"},
            rows);
  md << "\n![dy3 with bounds](filter_dy3.png)\n";
  r.markdown = md.str();
  return r;
}

// Identification on the bundled recording (LSMI, IDM + SIVIA, output error), Table 1 beside the
// paper's, checked against the recording's truth file.
StageResult identification_stage(const DemoData& d, reports::OutputSet& out,
                                 const std::filesystem::path& dir,
                                 reports::IdentificationResult& id, const Progress& progress) {
  StageResult r{"identification (Table 1)", true, {}};
  std::vector<DerivativeEstimate> ests;
  for (const auto& rec : d.train) {
    ests.push_back(estimate_derivatives(rec));
    require_band_check(rec, ests.back());
  }
  ParamBox prior = default_identification_prior();
  // The QUBE's arm has a spring (a cable's pull: docs/identification.md), so its model is
  // furuta-pendulum+spring, ks in [0, 20] mN m/rad (10x what least squares finds).
  if (d.qube) prior.push_back(Interval(0.0, kQubeArmSpringLimit));
  reports::IdentificationSettings settings;
  // Budgets in work, not seconds, so that two runs give the same tables.
  settings.sivia.max_seconds = 1e9;
  settings.sivia.max_boxes = d.quick ? 400 : 4000;
  settings.oe.max_seconds = 1e9;
  settings.oe.max_passes = d.quick ? 2 : d.qube ? 8 : 16;
  id = reports::identify_pendulum(d.train, ests, prior, settings, progress.line);
  for (const auto& [name, png] : id.figures)
    out.add(dir / name, std::string(png.begin(), png.end()));
  out.add(dir / "sivia.json", reports::sivia_text(id, id.sivia_json));
  out.add(dir / "lsmi.json", id.lsmi_json.dump(2) + "\n");
  out.add(dir / "table1.csv", id.table1_csv);
  std::ostringstream md;
  // Table 1 without its own heading (the report gives it one).
  std::string table = id.table1_md;
  table = table.substr(table.find('\n') + 1);
  md << "**Table 1.** Identified inertial and frictional parameters: our enclosure (the inverse "
        "dynamic model's rows with the equations of motion integrated against tent kernels on "
        "the encoder angles, intersected with output error on the angles), guaranteed for the "
        "model under the model-error allowance stated below the table (an automatic allowance "
        "is estimated from the data: an assumption, not a proof); the LSMI point; and the "
        "paper's Table 1 box. Width ratios against the exact polytope hull of those rows and "
        "against the paper.\n"
     << table;
  if (!d.truth.empty()) {
    std::vector<std::vector<std::string>> rows;
    bool all = true;
    for (std::size_t j = 0; j < d.truth.size(); ++j) {
      const bool in = !id.hull.empty() && id.hull[j].contains(d.truth[j]);
      all &= in;
      rows.push_back({id.data.param_names[j], reports::fmt(d.truth[j], 6), in ? "yes" : "NO",
                      reports::fmt(100 * (id.lsmi.p[j] / d.truth[j] - 1), 3) + " %"});
    }
    md << "\nAgainst the truth of the synthetic recording (`identification.truth.json`, never "
          "read by identification): every true parameter inside the enclosure: "
       << (all ? "yes" : "NO") << ".\n\n"
       << reports::markdown_table({"p", "truth", "inside", "LSMI error"}, rows);
  }
  md << "\n![paving mu4 x mug](paving_mu4_mug.png)\n";
  r.markdown = md.str();
  return r;
}

// Table 2 and Fig. 3: coverage of the validation recordings by the tubes of the identified box,
// of the LSMI point and of the paper's box.
StageResult coverage_stage(const DemoData& d, const reports::IdentificationResult& id,
                           reports::OutputSet& out, const std::filesystem::path& dir,
                           const Progress& progress) {
  StageResult r{"coverage (Table 2, Fig. 3)", true, {}};
  const bool spring = has_arm_spring(id.data);
  struct Set {
    std::string name;
    std::vector<Interval> p;
    std::vector<double> error;
    const PolytopeHull* constraints = nullptr;  // the identified set within the box
    /// For recordings whose filtered bounds the input refutes (empty: `error`).
    std::vector<double> error_held;
  };
  // The identified set: the box's parameters that satisfy the rows that can cut it. Pieces of the
  // box are contracted to it (CoverageOptions::parameter_set).
  const IdmData id_rows = constraint_data(id.constraints, id.data.param_names);
  const PolytopeHull id_set(id_rows, {0.0, 0.0});
  std::vector<Set> sets;
  if (!id.hull.empty())
    sets.push_back({"IA (ours)", id.hull, id.tube_error, id.constraints.empty() ? nullptr : &id_set,
                    id.tube_error_held});
  std::vector<Interval> lsmi;
  for (double v : id.lsmi.p) lsmi.push_back(Interval(v));
  sets.push_back({"LSMI", lsmi, {0.0, 0.0}, nullptr, {}});
  if (!d.qube && !d.quick)
    sets.push_back({"paper's box", paper_parameters().values, {0.0, 0.0}, nullptr, {}});
  // The real plant is not the point model: the point with the box's disturbance torques.
  if (d.qube && !id.hull.empty() && id.tube_error.size() == 2)
    sets.push_back(
        {"LSMI + the box's allowance", lsmi, id.tube_error, nullptr, id.tube_error_held});
  CoverageOptions paper_mode;
  paper_mode.max_pieces = d.quick ? 1 : 4;
  paper_mode.max_seconds = 1e9;
  CoverageOptions horizon_mode;
  horizon_mode.horizon = 0.16;
  horizon_mode.horizon_pieces = paper_mode.max_pieces;
  const double paper_ia[] = {46, 61, 38, 25}, paper_lsmi[] = {41, 34, 20, 21};
  std::vector<std::vector<std::string>> rows;
  std::ostringstream csv;
  csv << "recording,parameters,mode,n_t,samples,n_q,coverage_percent,tube_span_s,pieces,"
         "energy_n_t,energy_n_q,energy_to_s\n";
  for (std::size_t k = 0; k < d.validation.size(); ++k) {
    const Recording& rec = d.validation[k];
    const DerivativeEstimate est = estimate_derivatives(rec);
    require_band_check(rec, est);
    const bool refuted = est.input_check.unheld() > 0;
    std::vector<reports::CoverageRow> one;  // paper mode per set, for the figure
    for (const Set& set : sets) {
      progress.line("demo: coverage of " + d.validation_names[k] + " by the " + set.name +
                    " tubes");
      // The disturbance torques the set was identified under for recordings like this one.
      const std::vector<double>& error =
          refuted && !set.error_held.empty() ? set.error_held : set.error;
      auto row_of = [&](const std::vector<CoverageResult>& res, double horizon) {
        reports::CoverageRow row;
        row.source = rec.source;
        row.horizon = horizon;
        for (const auto& c : res) row.add(c);
        return row;
      };
      reports::CoverageRow paper_row;
      if (!d.qube) {
        // Released at rest: angles from the first readings, speeds 0 (the paper's scenarios).
        const std::vector<Interval> y0{Interval(-10.0, 10.0), Interval(0.0), Interval(-10.0, 10.0),
                                       Interval(0.0)};
        const OeProblem p0 = pendulum_oe_problem_from_start({&rec}, y0, error, false, spring);
        CoverageOptions one_tube = paper_mode;
        one_tube.parameter_set = set.constraints;
        paper_row = row_of(coverage(p0, set.p, one_tube), 0.0);
      }
      // Where the recorded input refutes the filters' speed bounds (the QUBE's white-noise
      // files), the restarts start from the guaranteed observer, run from rest at the first
      // sample (the recordings start at rest, ../shared/data/qube-servo2/README.md).
      const reports::CoverageRow h_row = [&] {
        CoverageOptions restarts = horizon_mode;
        restarts.parameter_set = set.constraints;
        if (!refuted) {
          const OeProblem ph = pendulum_oe_problem({&rec}, {&est}, error, false, spring);
          return row_of(coverage(ph, set.p, restarts), 0.16);
        }
        const std::vector<Interval> at_rest{Interval(-10.0, 10.0), Interval(-0.01, 0.01),
                                            Interval(-10.0, 10.0), Interval(-0.01, 0.01)};
        const OeProblem ph = pendulum_oe_problem_from_start({&rec}, at_rest, error, false, spring);
        CoverageOptions observed = restarts;
        observed.observer = true;
        return row_of(coverage(ph, set.p, observed), 0.16);
      }();
      const std::string paper_pct = d.qube                    ? "-"
                                    : set.name == "IA (ours)" ? reports::fmt(paper_ia[k], 3) + " %"
                                    : set.name == "LSMI" ? reports::fmt(paper_lsmi[k], 3) + " %"
                                                         : "-";
      auto pct = [](const reports::CoverageRow& row) {
        return row.n_t ? reports::fmt(row.coverage_percent, 4) + " % of " + std::to_string(row.n_t)
                       : std::string("- (no sample reached)");
      };
      rows.push_back({d.validation_names[k], set.name, paper_pct,
                      d.qube ? "-" : reports::coverage_text(paper_row),
                      d.qube ? "-"
                             : reports::fmt(paper_row.t_reached - paper_row.t_start, 3) + " of " +
                                   reports::fmt(paper_row.t_end - paper_row.t_start, 3) + " s",
                      pct(h_row) + " (" + std::to_string(h_row.n_t) + " of " +
                          std::to_string(h_row.samples) + " reached)"});
      for (const reports::CoverageRow* row :
           std::vector<const reports::CoverageRow*>{&paper_row, &h_row}) {
        if (row->series.empty()) continue;
        csv << d.validation_names[k] << ',' << set.name << ','
            << (row->horizon > 0 ? "horizon" : "one-tube") << ',' << row->n_t << ',' << row->samples
            << ',' << row->n_q << ',' << reports::fmt(row->coverage_percent, 6) << ','
            << reports::fmt(row->t_reached - row->t_start, 6) << ',' << row->pieces << ','
            << row->bounded_t << ',' << row->bounded_q << ','
            << reports::fmt(row->bounded_t > 0 ? row->bounded_to - row->t_start : 0.0, 6) << '\n';
      }
      one.push_back(d.qube ? h_row : paper_row);
    }
    const std::string fig = "fig3_" + std::to_string(k + 1) + ".png";
    const reports::CoverageRow empty;
    // Beside the IA set: the LSMI point, or on the QUBE the point with the box's allowance (the
    // bare point is refuted within 0.16 s on its white-noise files).
    const std::size_t second = d.qube && sets.size() > 2 ? 2 : 1;
    const bool two = sets.size() > second;
    const auto png = reports::coverage_figure(
        one.front(), two ? one[second] : empty,
        // (On the QUBE the legend names the sets: the title would not fit them.)
        d.qube ? "Fig. 3 " + d.validation_names[k] + ": measured y3 and the 0.16 s restarts' tubes"
               : "Fig. 3 " + d.validation_names[k] + ": measured y3, " + sets.front().name +
                     " and " + (two ? sets[second].name : std::string("")) + " tubes",
        sets.front().name + " tube", two ? sets[second].name + " tube" : "");
    out.add(dir / fig, std::string(png.begin(), png.end()));
  }
  out.add(dir / "table2.csv", csv.str());
  std::ostringstream md;
  md << "**Table 2.** Degree of coverage between the model and the recordings: N_q / N_t, N_t the "
        "samples the tube reached, N_q those whose reading interval meets the tube's y3 box. "
     << (d.qube ? ""
                : "One tube: from the first sample, released at rest, over the recording (4 s; "
                  "pieces of the boxes, at most " +
                      std::to_string(paper_mode.max_pieces) + "). ")
     << "Horizon: a 0.16 s tube restarted from the measured state box every 0.16 s (the premise "
        "of the controller; pieces of the parameter and state boxes where it stops short, at "
        "most "
     << horizon_mode.horizon_pieces
     << "); where the recorded input refutes the filters' speed bounds, from the boxes of a "
        "guaranteed observer run from rest at the first sample. The IA pieces are pieces of the "
        "identified set, not of its box: each cut's halves are contracted to their part of it "
        "by the rows of the equations of motion that can cut the box (sivia.json's "
        "constraints). A sound tube of a model that made the data covers 100 %; the tubes of a "
        "box stop where they cannot be validated (the tube span). Past that, the one tube "
        "continues as the level set of the model's energy (no integration: the energy the "
        "start and the input can give bounds y3 for all time), counted apart: it is as wide as "
        "the swing, so it shows the model cannot leave it, not that it tracks the readings. "
        "Horizon samples past a restart's cut are not counted.\n\n"
     << reports::markdown_table(
            {"recording", "parameters", "paper", "one tube", "tube span", "horizon 0.16 s"}, rows);
  for (std::size_t k = 0; k < d.validation.size(); ++k)
    md << "\n![Fig. 3 " << d.validation_names[k] << "](fig3_" << k + 1 << ".png)\n";
  r.markdown = md.str();
  return r;
}

// Figs. 4-5: the validated NMPC in closed loop, from hanging and from [149, 150] deg.
StageResult control_stage(const DemoData& d, const reports::IdentificationResult& id,
                          reports::OutputSet& out, const std::filesystem::path& dir,
                          const Progress& progress, std::vector<std::string>& summary_rows) {
  StageResult r{"validated NMPC (Figs. 4-5)", true, {}};
  // The LSMI point of the identified model. On the QUBE (identified with the arm's spring) the
  // controller commands the voltage, its DC motor in the model (back-EMF included), within 10 V:
  // under the paper's 8.05 N m the spring model's point got 3 of 63 steps proved, its swing a
  // kick of 0.3 N m on an arm of 2.8e-4 kg m^2 (docs/nmpc.md).
  const LsmiResult& lsmi = id.lsmi;
  const bool spring = lsmi.p.size() == 8;
  std::unique_ptr<OdeModel> voltage_model;
  std::vector<Interval> input_limits = FurutaPendulumDynamics::input_limits();
  double volts = 0.0;
  if (d.qube && !d.train.empty()) {
    const RecordingMeta& meta = d.train.front().meta;
    volts = kQubeVoltageLimit;
    voltage_model = furuta_pendulum_voltage_model(meta.kt, meta.km, meta.rm, spring, false);
    input_limits = {Interval(-volts, volts)};
  }
  const OdeModel& model = voltage_model != nullptr
                              ? *voltage_model
                              : *furuta_pendulum_model(spring ? FurutaPendulumSpringDynamics::kName
                                                              : FurutaPendulumDynamics::kName);
  std::vector<Interval> point;
  std::vector<double> plant;
  for (double v : lsmi.p) {
    point.push_back(Interval(v));
    plant.push_back(v);
  }
  NmpcProblem problem =
      make_nmpc_problem(model, point, FurutaPendulumDynamics::state_limits(), input_limits,
                        FurutaPendulumDynamics::upright_reference());
  if (volts > 0.0) problem.tolerance = input_limits[0].width() / 64.0;  // as 0.25 N m of 16.1
  problem.state_weights = FurutaPendulumDynamics::swing_up_state_weights();
  problem.terminal_weights = lqr_terminal_weights(problem, {0.0});
  const Interval deg = pi() / Interval(180.0);
  struct Scenario {
    std::string name, file, figure;
    std::vector<Interval> y0;
  };
  const std::vector<Scenario> scenarios{
      {"from y3 = 0 (Fig. 4)",
       "nmpc_from_0",
       "Fig. 4",
       {Interval(0.0), Interval(0.0), Interval(0.0), Interval(0.0)}},
      {"from y3 in [149, 150] deg (Fig. 5)",
       "nmpc_from_150",
       "Fig. 5",
       {Interval(0.0), Interval(0.0), hull(Interval(149.0) * deg, Interval(150.0) * deg),
        Interval(0.0)}}};
  std::vector<std::vector<std::string>> rows;
  std::ostringstream md;
  const double t_end = volts > 0.0 ? 3.0 : 1.0;
  // The plant's encoders: the QUBE's own (2048 counts), else the SPEC's 8192.
  const double cpr_y1 = d.qube && !d.train.empty() ? d.train.front().meta.encoder_cpr_y1 : 8192.0;
  const double cpr_y3 = d.qube && !d.train.empty() ? d.train.front().meta.encoder_cpr_y3 : 8192.0;
  md << "The controller's model is the LSMI point of the identification above"
     << (spring ? " (with the arm's spring)" : "")
     << " (the identified box "
        "is too wide for a proof within 0.16 s: see docs/nmpc.md), the plant that same model read "
        "through encoders of "
     << reports::fmt(cpr_y1, 6)
     << (cpr_y1 == cpr_y3 ? std::string() : " and " + reports::fmt(cpr_y3, 6))
     << " counts per revolution; Q = diag(0.1, 0.01, 1000, 0.1), R = 1, the LQR terminal "
        "cost, "
        "Np = 10, Tc = 16 ms, tol = "
     << reports::fmt(problem.tolerance, 3) << (volts > 0.0 ? " V, " : " N m, ")
     << (volts > 0.0 ? "the paper's state limits and the voltage as the input, |V| <= " +
                           reports::fmt(volts, 3) +
                           " V, through the QUBE's motor in the model (tau = kt (V - km y2) / Rm)"
                     : std::string("the paper's limits"))
     << ", " << reports::fmt(t_end, 3)
     << " s. Every step is searched within a "
        "budget of 200 one-period validated simulations (not seconds, so that two runs agree).\n\n";
  for (const Scenario& sc : scenarios) {
    progress.line("demo: closed loop " + sc.name);
    NmpcOptions nopt;
    ValidatedNmpc controller(problem, nopt);
    GuaranteedObserver observer(model, point, {0, 2}, nopt.integrator);
    ClosedLoopOptions c;
    c.t_end = t_end;
    c.y0_box = sc.y0;
    for (const auto& x : sc.y0) c.y0.push_back(x.mid());
    c.encoders.measured = {0, 2};
    c.encoders.step = {2 * M_PI / cpr_y1, 2 * M_PI / cpr_y3};
    const ClosedLoopResult res =
        run_closed_loop(controller, observer, model_plant(model, plant), c);
    reports::ControlRecord rec{&model, &problem, &res, plant};
    for (auto& [name, png] : reports::control_figures(rec, sc.file + "_", sc.figure))
      out.add(dir / name, std::string(png.begin(), png.end()));
    out.add(dir / (sc.file + "_closed_loop.csv"), reports::closed_loop_csv(rec));
    out.add(dir / (sc.file + "_summary.json"), reports::control_summary_json(rec).dump(2) + "\n");
    const ClosedLoopSummary& s = res.summary;
    rows.push_back({sc.name,
                    s.reached_reference_at >= 0 ? reports::fmt(s.reached_reference_at, 3) + " s"
                                                : "not reached",
                    s.constraints_held ? "yes" : "NO",
                    std::to_string(s.proved_steps) + " of " + std::to_string(s.steps),
                    std::to_string(s.checks) + " checks, " +
                        std::to_string(s.prediction_escapes + s.plan_escapes + s.box_escapes) +
                        " escapes"});
    // The baseline (NLopt on the point model) from the plant's true states, for comparison.
    BaselineNmpc baseline(problem);
    std::vector<double> bt;
    std::vector<std::vector<double>> warm;
    for (const auto& st : res.steps) {
      const BaselineResult b = baseline.solve(st.y, warm);
      warm.assign(b.inputs.begin() + 1, b.inputs.end());
      warm.push_back(warm.back());
      bt.push_back(b.seconds);
    }
    std::sort(bt.begin(), bt.end());
    summary_rows.push_back(sc.name + ": median " + reports::fmt(s.median_step_seconds * 1e3, 3) +
                           " ms, max " + reports::fmt(s.max_step_seconds * 1e3, 3) +
                           " ms per step (the unvalidated baseline's solve alone: median " +
                           reports::fmt(bt[bt.size() / 2] * 1e3, 3) + " ms)");
    md << "**" << sc.figure << ".** Validated NMPC " << sc.name
       << ": (a) pendulum angle tubes with the reference band, (b) speed tubes, (c) the proved "
          "input "
          "intervals [u1] and the applied input.\n\n"
       << "![" << sc.figure << "a](" << sc.file << "_control_angle.png)\n"
       << "![" << sc.figure << "b](" << sc.file << "_control_speed.png)\n"
       << "![" << sc.figure << "c](" << sc.file << "_control_input.png)\n\n";
  }
  std::ostringstream head;
  head << reports::markdown_table(
              {"scenario", "y3 in [pi - 0.1, pi + 0.1] from (paper: about 0.18 s)", "limits held",
               "steps proved", "guarantee checks against the plant"},
              rows)
       << '\n';
  r.markdown = md.str() + head.str();
  return r;
}
DemoData load_data(const DemoOptions& o) {
  DemoData d;
  if (o.data == "bundled") {
    const std::string dir = o.data_dir.empty() ? bundled_data_dir() : o.data_dir;
    d.description = "the bundled synthetic recordings (" + dir + ")";
    d.train.push_back(read_recording(dir + "/identification.csv"));
    for (const char* s : {"a", "b", "c", "d"}) {
      d.validation.push_back(read_recording(dir + "/scenario_" + s + ".csv"));
      d.validation_names.push_back(std::string("(") + s + ")");
    }
    FurutaPendulum model;
    for (const auto& x : load_parameter_set(dir + "/identification.truth.json", model).values)
      d.truth.push_back(x.mid());
    return d;
  }
  if (o.data != "qube-servo2")
    throw UsageError("--data: expected bundled or qube-servo2, got '" + o.data + "'");
  if (o.data_dir.empty())
    throw UsageError(
        "--data qube-servo2 needs --data-dir (the folder with train/ and validation/)");
  d.qube = true;
  d.description = "the Quanser QUBE-Servo 2 recordings in " + o.data_dir;
  for (const std::string part : {"train", "validation"}) {
    const std::filesystem::path folder = std::filesystem::path(o.data_dir) / part;
    if (!std::filesystem::is_directory(folder))
      throw UsageError(folder.string() + ": expected a folder of QUBE-Servo 2 recordings");
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(folder))
      if (e.path().extension() == ".csv") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      (part == "train" ? d.train : d.validation).push_back(import_qube_servo2(f.string()));
      if (part == "validation") d.validation_names.push_back(f.stem().string());
    }
  }
  if (d.train.empty() || d.validation.empty())
    throw UsageError(o.data_dir + ": expected recordings in train/ and validation/");
  return d;
}

int run_demo(const DemoOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  DemoData d = load_data(options);
  d.quick = options.quick;
  const std::filesystem::path dir(options.out);
  std::vector<std::filesystem::path> inputs;
  for (const auto* set : {&d.train, &d.validation})
    for (const auto& rec : *set) inputs.push_back(rec.source);
  reports::OutputSet out(inputs);
  const bool tty = isatty(2) != 0;
  const int total = 5;
  int stage = 0;
  std::string stage_name;
  auto show = [&](const std::string& msg) {
    if (!tty) {
      status(msg);
      return;
    }
    std::string bar(static_cast<std::size_t>(total), '.');
    for (int i = 0; i < stage && i < total; ++i) bar[static_cast<std::size_t>(i)] = '#';
    std::string text = "[" + bar + "] " + stage_name + ": " + msg;
    if (text.size() > 110) text = text.substr(0, 107) + "...";
    status_inline(text);
  };
  const Progress progress{show};
  std::vector<StageResult> stages;
  std::vector<std::pair<std::string, double>> times;
  auto run_stage = [&](const std::string& name, auto&& body) {
    stage_name = name;
    show("...");
    const auto t0 = std::chrono::steady_clock::now();
    stages.push_back(body());
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    times.emplace_back(name, sec);
    ++stage;
    show("done in " + reports::fmt(sec, 3) + " s");
    if (tty) status_inline_end();
  };
  reports::IdentificationResult id;
  std::vector<std::string> control_times;
  run_stage("filters", [&] { return filter_stage(d, out, dir); });
  run_stage("identification", [&] { return identification_stage(d, out, dir, id, progress); });
  run_stage("coverage", [&] { return coverage_stage(d, id, out, dir, progress); });
  run_stage("validated NMPC",
            [&] { return control_stage(d, id, out, dir, progress, control_times); });
  run_stage("validated simulation vs peers", [&] { return simulation_stage(out, dir); });

  std::ostringstream md;
  md << "# vnmpc demo report\n\n"
     << "vnmpc " << VNMPC_VERSION << ", on " << d.description
     << ". Reproduces and extends Fnadi & Alexandre dit Sandretto, *Experimental Validation of a "
        "Guaranteed Nonlinear Model Predictive Control*, Algorithms 14(8):248, 2021.\n\n"
     << (d.quick ? "**Quick run (`--quick`): smaller budgets than the real report.**\n\n" : "")
     << "Settings: identification with `--method both --model-error auto` (margin 1.5), SIVIA "
        "limited to 4000 boxes, output error to "
     << (d.qube ? 8 : 16)
     << " passes; coverage tubes with at most 4 parameter pieces; the validated NMPC with Np = "
        "10, Tc = 16 ms, tol = "
     << (d.qube ? "1/64 of the input's range" : "0.25 N m")
     << ", a budget of 200 simulations per step. Every budget is "
        "counted in work, not seconds: two runs give the same tables.\n\n"
     << "| stage | seconds |\n|---|---|\n";
  for (const auto& [name, sec] : times)
    md << "| " << name << " | " << reports::fmt(sec, 3) << " |\n";
  md << "\nTime per control step (NMPC and observer, this machine; the period is 16 ms): ";
  for (std::size_t i = 0; i < control_times.size(); ++i) md << (i ? "; " : "") << control_times[i];
  md << ".\n";
  if (d.qube)
    md << "\nThe QUBE-Servo 2 differs from the paper's pendulum: its input is the motor voltage "
          "(the model drives the arm through tau = kt (V - km dy1) / Rm, kt = km = 0.042, Rm = "
          "8.4), its encoders have 2048 counts per revolution and its angles are recorded rounded "
          "to 1e-6 rad, its signs are y1 = -theta and y3 = pi - alpha (found from the data), it "
          "samples at 100 Hz, and its parameters are about a tenth of the paper's (a smaller "
          "pendulum): the ratios to the paper's Table 1 compare sizes, not accuracies. Its arm "
          "has a spring (a cable's pull, which least squares and the automatic allowances show), "
          "so it is identified as furuta-pendulum+spring, ks the 8th parameter in [0, "
       << reports::fmt(kQubeArmSpringLimit, 3)
       << "] N m/rad: the torque -ks y1 on the arm. Control runs in simulation on that model's "
          "least-squares point, commanding the motor's voltage within "
       << reports::fmt(kQubeVoltageLimit, 3) << " V.\n";
  for (const auto& s : stages) md << "\n## " << s.name << "\n\n" << s.markdown;
  out.add(dir / "report.md", md.str());
  out.commit();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  status("demo: wrote " + (dir / "report.md").string() + " in " + reports::fmt(seconds, 3) + " s");
  return 0;
}

}  // namespace

Subcommand add_demo(CLI::App& root) {
  auto options = std::make_shared<DemoOptions>();
  CLI::App* app = root.add_subcommand("demo", "Run the whole pipeline on the bundled data");
  app->add_option("--out", options->out, "Output folder for report.md and its figures")
      ->capture_default_str();
  app->add_option("--data", options->data,
                  "bundled (the synthetic recordings in data/) or qube-servo2 (real recordings, "
                  "with --data-dir)")
      ->capture_default_str();
  app->add_flag("--quick", options->quick,
                "Smaller budgets (SIVIA 400 boxes, 2 output-error passes, one coverage piece): a "
                "smoke test");
  app->add_option("--data-dir", options->data_dir,
                  "Folder of the recordings: data/ for bundled (default: found beside the "
                  "program), the folder with train/ and validation/ for qube-servo2");
  return {app, [options] { return run_demo(*options); }};
}

}  // namespace vnmpc::cli
