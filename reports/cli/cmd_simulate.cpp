// vnmpc simulate: a validated tube of the uncertain model (SPEC §7).

#include <algorithm>
#include <memory>
#include <sstream>

#include "filters/csv_table.h"
#include "filters/recording.h"
#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "model/validated_integrator.h"
#include "reports/cli/cli_common.h"
#include "reports/output_files.h"
#include "reports/plot.h"
#include "reports/tables.h"

namespace vnmpc::cli {

namespace {

struct SimulateOptions {
  std::string params = "paper";
  std::string y0;
  std::string tau;
  std::string input;
  double input_uncertainty = 0.0;
  double t_end = 0.0;
  double control_step = 0.0;
  std::vector<double> times;
  std::string out;
  std::string png;
  bool state_symbols = true;
  bool input_varies = false;
  ValidatedIntegratorOptions integrator = [] {
    ValidatedIntegratorOptions i;
    i.variation_interval = 0.002;  // only used with --input-varies
    return i;
  }();
};

int run_simulate(const SimulateOptions& o) {
  // The parameter file's model: the pendulum's (SPEC §2) or with the arm's spring.
  const ParameterSet params = load_pendulum_parameter_set(o.params);
  const OdeModel& model = *furuta_pendulum_model(params.model);
  const std::vector<Interval> y0 = parse_box(o.y0, model.n_states(), "--y0");
  if (!(o.t_end > 0.0)) throw UsageError("--t-end: expected a positive end time in seconds");
  if (o.tau.empty() == o.input.empty()) throw UsageError("give exactly one of --tau and --input");
  if (const std::string why = o.integrator.validate(); !why.empty()) throw UsageError(why);

  // The input as segments [t_j, t_{j+1}) with one unknown value each in its box.
  std::vector<double> seg_end;
  std::vector<std::vector<Interval>> seg_input;
  if (!o.tau.empty()) {
    const std::vector<Interval> u = parse_box(o.tau, model.n_inputs(), "--tau");
    if (o.control_step > 0.0) {
      for (int j = 1; static_cast<double>(j - 1) * o.control_step < o.t_end; ++j) {
        seg_end.push_back(std::min(o.t_end, static_cast<double>(j) * o.control_step));
        seg_input.push_back(u);
      }
    } else {
      seg_end.push_back(o.t_end);
      seg_input.push_back(u);
    }
  } else {
    const CsvTable rec = read_csv(o.input, true, kRecordingMaxAbs);
    const int ct = rec.require("t");
    const int cu = rec.require(model.inputs()[0].name);
    for (std::size_t i = 0; i < rec.rows.size(); ++i) {
      const double t = rec.rows[i][ct];
      if (i > 0 && !(t > rec.rows[i - 1][ct])) {
        throw CsvError(rec.source + ":" + std::to_string(rec.lines[i]) + ":1: time not increasing");
      }
      if (i == 0 && t != 0.0) {
        throw CsvError(rec.source + ":" + std::to_string(rec.lines[i]) +
                       ":1: expected the input to start at t = 0");
      }
      const double next = i + 1 < rec.rows.size() ? rec.rows[i + 1][ct] : o.t_end;
      if (t >= o.t_end) break;
      const double v = rec.rows[i][cu];
      seg_end.push_back(std::min(next, o.t_end));
      seg_input.push_back({Interval(v - o.input_uncertainty, v + o.input_uncertainty)});
    }
  }

  // Requested times split the segments, so that the enclosure at each is a step's end box.
  std::vector<double> times = o.times;
  std::sort(times.begin(), times.end());
  for (double t : times) {
    if (!(t > 0.0) || !(t <= o.t_end))
      throw UsageError("--times: expected times in (0, --t-end], got " + reports::fmt(t, 6));
  }
  for (double t : times) {
    for (std::size_t j = 0; j < seg_end.size(); ++j) {
      const double begin = j == 0 ? 0.0 : seg_end[j - 1];
      if (t > begin && t < seg_end[j]) {
        seg_end.insert(seg_end.begin() + static_cast<long>(j), t);
        seg_input.insert(seg_input.begin() + static_cast<long>(j), seg_input[j]);
        break;
      }
    }
  }
  // (A split segment keeps one unknown input value only if the input is not per control step;
  // with --control-step each step already has its own, and a split inside a step would give
  // the two parts independent values: a superset, still sound.)
  ValidatedIntegrator integrator(model, o.integrator);
  SetState state = integrator.initial(y0, params.values, 0.0, o.state_symbols);
  Tube tube;
  ValidatedIntegratorSummary total;
  status("simulate: " + std::to_string(seg_end.size()) +
         " input segment(s) to t = " + reports::fmt(o.t_end, 6) + " s");
  for (std::size_t j = 0; j < seg_end.size(); ++j) {
    // --input-varies: the input is any function within the segment's box, not one value.
    std::vector<double> variation;
    for (const Interval& u : seg_input[j])
      variation.push_back((Interval(u.hi()) - Interval(u.lo())).hi());
    const ValidatedIntegratorSummary s =
        integrator.advance(state, params.values, seg_input[j], seg_end[j], &tube, nullptr,
                           o.input_varies ? &variation : nullptr);
    total.steps += s.steps;
    total.seconds += s.seconds;
    if (!s.ok()) {
      total = s;
      break;
    }
  }
  // Rows for the requested times: the enclosure at t (t_lo = t_hi = t).
  for (double t : times) {
    for (const auto& st : tube.steps) {
      if (st.t_hi == t) {
        tube.steps.push_back({t, t, st.end, st.end});
        break;
      }
    }
  }
  reports::OutputSet out({o.input, o.params});
  out.add(o.out, reports::tube_csv(model, tube));
  if (!o.png.empty()) {
    // The tube of each angle (the box for every t of each step) as a filled band.
    reports::Figure fig;
    fig.title = "validated tube of '" + o.params + "' to t = " + reports::fmt(state.t, 4) + " s" +
                (total.ok() ? "" : " (stopped: " + to_string(total.status) + ")");
    fig.x_label = "t (s)";
    fig.y_label = "angle (rad)";
    const reports::Color colors[] = {{214, 39, 40}, {31, 119, 180}};
    for (int c = 0; c < 2; ++c) {
      const int i = c == 0 ? 0 : 2;
      reports::Boxes b{"y" + std::to_string(i + 1) + " tube", {}, colors[c], true};
      for (const auto& st : tube.steps) {
        if (st.t_lo == st.t_hi || !st.all[i].is_bounded()) continue;
        b.boxes.push_back({st.t_lo, st.t_hi, st.all[i].lo(), st.all[i].hi()});
      }
      fig.boxes.push_back(b);
    }
    const auto png = reports::render_png(fig);
    out.add(o.png, std::string(png.begin(), png.end()));
  }
  out.commit();
  std::ostringstream msg;
  msg << "simulate: " << tube.steps.size() << " steps, t reached " << state.t << " s; end widths";
  for (const auto& b : state.box) msg << ' ' << reports::fmt(b.width(), 3);
  status(msg.str());
  if (!total.ok()) {
    throw CannotDo("validation failed: " + total.brief_report() +
                   "; the tube so far (sound) is in " + o.out);
  }
  return 0;
}

}  // namespace

Subcommand add_simulate(CLI::App& root) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* app = root.add_subcommand("simulate", "Validated tube of the uncertain pendulum model");
  app->add_option("--params", o->params, "Parameter set: JSON file or 'paper'")
      ->capture_default_str();
  app->add_option("--y0", o->y0, "Initial box: 4 components, each v or lo:hi (rad, rad/s)")
      ->required();
  app->add_option("--tau", o->tau, "Input torque box (N*m): v or lo:hi");
  app->add_option("--input", o->input, "Recorded piecewise-constant input: CSV with columns t,tau");
  app->add_option("--input-uncertainty", o->input_uncertainty,
                  "Half-width added to recorded inputs (N*m)")
      ->capture_default_str()
      ->check(within(0, kRecordingMaxAbs));
  app->add_option("--control-step", o->control_step,
                  "With --tau: the input takes its own unknown value in the box on each step of "
                  "this length (s)")
      ->check(positive_value());
  app->add_option("--t-end", o->t_end, "End time (s)")->required();
  app->add_option("--times", o->times,
                  "Also write the enclosure at these times (rows with t_lo = t_hi = t)")
      ->delimiter(',');
  app->add_option("--out", o->out, "Output TUBE.csv")->required();
  app->add_option("--png", o->png, "Also draw the angles' tube as a PNG");
  app->add_option_function<std::string>(
         "--state-symbols", [o](const std::string& v) { o->state_symbols = v == "on"; },
         "The initial box's deviations as symbols of their own (never wrapped): long tubes of "
         "small boxes (with --remainder-symbols 16..64, a 1 % box swings 4 s)")
      ->check(CLI::IsMember({"on", "off"}))
      ->default_str("on");
  app->add_flag("--input-varies", o->input_varies,
                "The input may vary within its box at any time (a disturbance: any function), "
                "instead of one unknown value per segment or control step");
  add_integrator_options(*app, o->integrator);
  app->add_option("--variation-interval", o->integrator.variation_interval,
                  "With --input-varies: bound the variation's effect over pieces of at most this "
                  "length (s), each with a value of its own (the bound grows with the length "
                  "squared)")
      ->capture_default_str()
      ->check(non_negative_value());
  return {app, [o] { return run_simulate(*o); }};
}

}  // namespace vnmpc::cli
