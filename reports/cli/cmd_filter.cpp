// vnmpc filter and vnmpc dsp: the filters of SPEC §1 on recordings and plain CSV columns.

#include <cmath>
#include <iostream>
#include <memory>
#include <numbers>
#include <sstream>

#include "filters/butterworth.h"
#include "filters/csv_table.h"
#include "filters/derivative_pipeline.h"
#include "filters/recording.h"
#include "filters/remez.h"
#include "reports/cli/cli_common.h"
#include "reports/output_files.h"
#include "reports/tables.h"

namespace vnmpc::cli {

namespace {

struct FilterOptions {
  std::string input;
  std::string out;
  std::string format = "spec";
  double encoder_cpr = 0.0;
  double kt = 0.0, km = -1.0, rm = 0.0;
  DerivativePipelineOptions pipeline;
};

std::string bound_cells(const Interval& x) {
  return reports::fmt(x.mid(), 17) + "," + format_bound(x.lo(), false) + "," +
         format_bound(x.hi(), true);
}

int run_filter(const FilterOptions& o) {
  Recording rec = load_recording(o.input, o.format);
  if (o.encoder_cpr > 0.0) rec.meta.encoder_cpr_y1 = rec.meta.encoder_cpr_y3 = o.encoder_cpr;
  if (o.kt > 0.0) rec.meta.kt = o.kt;
  if (o.km >= 0.0) rec.meta.km = o.km;
  if (o.rm > 0.0) rec.meta.rm = o.rm;
  if (const std::string why = o.pipeline.validate(); !why.empty()) throw UsageError(why);
  const DerivativeEstimate e = estimate_derivatives(rec, o.pipeline);
  require_band_check(rec, e);
  std::ostringstream csv;
  csv << "t";
  for (const char* j : {"y1", "y3"}) {
    for (const char* k : {"q", "dq", "ddq"})
      csv << ',' << j << '_' << k << ',' << j << '_' << k << "_lo," << j << '_' << k << "_hi";
  }
  // bounds_held: 1 where the input does not refute the speed and acceleration bounds
  // (InputCheck), 0 where it does (those bounds are not guaranteed there).
  csv << ",tau,tau_lo,tau_hi,bounds_held\n";
  for (std::size_t k = 0; k < e.t.size(); ++k) {
    csv << reports::fmt(e.t[k], 17);
    for (const JointEstimate* j : {&e.y1, &e.y3}) {
      csv << ',' << bound_cells(j->q[k]) << ',' << bound_cells(j->dq[k]) << ','
          << bound_cells(j->ddq[k]);
    }
    // The input as torque, through the actuator model on the interval arm speed.
    const Interval tau = actuator_torque(rec.meta, e.input[k], e.y1.dq[k]);
    csv << ',' << bound_cells(tau) << ',' << (e.input_check.acceleration_ok(k) ? 1 : 0) << '\n';
  }
  reports::OutputSet out({o.input});
  out.add(o.out, csv.str());
  out.commit();
  status("filter: " + std::to_string(e.t.size()) + " samples in " + std::to_string(e.segments) +
         " uniform segment(s) at " + reports::fmt(e.fs, 4) + " Hz, cut-off " +
         reports::fmt(e.cutoff_hz, 3) + " Hz, " + std::to_string(e.dropped) +
         " dropped near segment ends; quantisation gains " + reports::fmt(e.gain_q, 3) + ", " +
         reports::fmt(e.gain_dq, 3) + " /s, " + reports::fmt(e.gain_ddq, 3) + " /s^2");
  return 0;
}

struct LowpassOptions {
  int order = 8;
  double cutoff = 0.0, fs = 0.0;
  std::string in, out;
};

int run_lowpass(const LowpassOptions& o) {
  const Sos sos = butterworth_lowpass(o.order, o.cutoff, o.fs);
  const CsvTable table = read_csv(o.in);
  std::vector<std::vector<double>> columns(table.columns.size());
  for (const auto& row : table.rows) {
    for (std::size_t c = 0; c < row.size(); ++c) columns[c].push_back(row[c]);
  }
  for (auto& col : columns) {
    if (static_cast<int>(col.size()) <= sosfiltfilt_padlen(sos)) {
      throw UsageError(o.in + ": expected more than " + std::to_string(sosfiltfilt_padlen(sos)) +
                       " rows for zero-phase filtering, got " + std::to_string(col.size()));
    }
    col = sosfiltfilt(sos, col);
  }
  std::ostringstream csv;
  for (std::size_t c = 0; c < table.columns.size(); ++c) csv << (c ? "," : "") << table.columns[c];
  csv << '\n';
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c)
      csv << (c ? "," : "") << reports::fmt(columns[c][r], 17);
    csv << '\n';
  }
  reports::OutputSet out({o.in});
  out.add(o.out, csv.str());
  out.commit();
  return 0;
}

struct DifferentiatorOptions {
  int numtaps = 31;
  double fs = 0.0, pass = 0.0, stop = 0.0;
};

int run_differentiator(const DifferentiatorOptions& o) {
  if (!(o.fs > 0) || !(o.pass > 0) || !(o.stop > o.pass) || !(o.stop <= o.fs / 2)) {
    throw UsageError("expected 0 < --pass < --stop <= --fs/2");
  }
  const RemezResult r =
      remez(o.numtaps, {0.0, o.pass, o.stop, o.fs / 2}, {2 * std::numbers::pi * o.fs, 0.0}, {},
            RemezType::kDifferentiator, o.fs);
  for (double h : r.taps) std::cout << reports::fmt(h, 17) << '\n';
  status("differentiator: " + std::to_string(o.numtaps) + " taps, weighted equiripple error " +
         reports::fmt(r.max_weighted_error, 4) + " (relative pass-band error " +
         reports::fmt(r.max_weighted_error / (2 * std::numbers::pi * o.fs), 3) + "), " +
         (r.converged ? "converged" : "NOT converged") + " in " + std::to_string(r.iterations) +
         " iterations");
  return 0;
}

}  // namespace

Subcommand add_filter(CLI::App& root) {
  auto o = std::make_shared<FilterOptions>();
  CLI::App* app =
      root.add_subcommand("filter", "q, dq, ddq with bounds for both joints of a recording");
  app->add_option("recording", o->input, "Recording CSV (SPEC §7) or a --format file")->required();
  app->add_option("--out", o->out, "Output FILT.csv")->required();
  app->add_option("--format", o->format, "spec | qube-servo2")->capture_default_str();
  app->add_option("--encoder-cpr", o->encoder_cpr,
                  "Encoder counts per revolution (overrides the sidecar)")
      ->check(encoder_counts());
  app->add_option("--kt", o->kt,
                  "Motor torque constant (N*m/A), voltage actuator (overrides the sidecar)")
      ->check(positive_value());
  app->add_option("--km", o->km, "Motor back-EMF constant (V*s/rad)")->check(non_negative_value());
  app->add_option("--rm", o->rm, "Motor resistance (Ohm)")->check(positive_value());
  app->add_option("--order", o->pipeline.butter_order, "Butterworth order")
      ->capture_default_str()
      ->check(within(1, 20));
  app->add_option("--cutoff", o->pipeline.cutoff_hz,
                  "Butterworth cut-off (Hz); default automatic: min(fs/5, 15), raised while the "
                  "readings refute it")
      ->check(non_negative_value());
  app->add_option("--numtaps", o->pipeline.numtaps, "Differentiator taps (odd)")
      ->capture_default_str()
      ->check(accepting(
          [](double x) { return x == 0.0 || (x >= 5.0 && x <= 999.0 && std::fmod(x, 2.0) == 1.0); },
          "0 (automatic) or an odd number in [5, 999]"));
  app->add_option("--pass", o->pipeline.pass_hz,
                  "Differentiator pass-band edge (Hz); default the cut-off")
      ->check(non_negative_value());
  app->add_option("--stop", o->pipeline.stop_hz, "Differentiator stop-band edge (Hz)")
      ->check(non_negative_value());
  return {app, [o] { return run_filter(*o); }};
}

Subcommand add_dsp(CLI::App& root) {
  auto lp = std::make_shared<LowpassOptions>();
  auto df = std::make_shared<DifferentiatorOptions>();
  CLI::App* app = root.add_subcommand("dsp", "Filter design and application on plain CSV columns");
  app->require_subcommand(1);
  CLI::App* l = app->add_subcommand("lowpass", "Zero-phase Butterworth on every column of a CSV");
  l->add_option("--order", lp->order, "Order")->capture_default_str();
  l->add_option("--cutoff", lp->cutoff, "Cut-off (Hz)")->required();
  l->add_option("--fs", lp->fs, "Sampling rate (Hz)")->required();
  l->add_option("--in", lp->in, "Input CSV (header kept)")->required();
  l->add_option("--out", lp->out, "Output CSV")->required();
  CLI::App* d =
      app->add_subcommand("differentiator", "Parks-McClellan differentiator taps, one per line");
  d->add_option("--numtaps", df->numtaps, "Taps")->capture_default_str();
  d->add_option("--fs", df->fs, "Sampling rate (Hz)")->required();
  d->add_option("--pass", df->pass, "Pass-band edge (Hz)")->required();
  d->add_option("--stop", df->stop, "Stop-band edge (Hz)")->required();
  return {app, [lp, df, l] { return l->parsed() ? run_lowpass(*lp) : run_differentiator(*df); }};
}

}  // namespace vnmpc::cli
