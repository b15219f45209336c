// vnmpc control: the validated NMPC in closed loop on a simulated plant (SPEC §6, §7).

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "nmpc/closed_loop.h"
#include "reports/cli/cli_common.h"
#include "reports/control_report.h"
#include "reports/output_files.h"
#include "reports/tables.h"

namespace vnmpc::cli {

namespace {

struct ControlOptions {
  std::string params = "paper";
  std::string plant_params;
  long long plant_seed = -1;
  std::string plant = "model";
  std::string y0;
  double t_end = 0.3;
  std::string out;
  int np = 10;
  double tc = 0.016;
  double tol = 0.25;
  bool tol_given = false;
  double input_limit = 0.0;    // N*m; 0: the paper's 8.05
  double voltage_limit = 0.0;  // V; 0: none
  std::string motor = "0.042,0.042,8.4";
  std::string actuator = "torque";
  int threads = 1;
  std::string weights;
  std::string input_weight = "1";
  std::string terminal = "lqr";
  std::string guide = "baseline";
  std::string order = "lookahead";
  std::string applied = "midpoint";
  std::string fallback = "baseline";
  std::string refine_start = "algorithm1";
  bool sensitivity = false;
  int max_simulations = 200;
  double time_budget = -1.0;
  double guide_width = 0.0;
  double baseline_margin = 0.15;
  double encoder_cpr = 8192.0;
  bool png = true;
};

template <class F>
auto parse_enum(F parse, const std::string& text, const std::string& flag) {
  try {
    return parse(text);
  } catch (const std::invalid_argument& e) {
    throw UsageError(flag + ": " + e.what());
  }
}

int run_control(const ControlOptions& o) {
  // The parameter file's model: the pendulum's (SPEC §2) or with the arm's spring.
  const ParameterSet params = load_pendulum_parameter_set(o.params);
  const OdeModel& mech = *furuta_pendulum_model(params.model);
  const bool spring = params.model == FurutaPendulumSpringDynamics::kName;
  // The actuator: the torque (the SPEC's input) or the voltage through the DC motor, whose
  // back-EMF is then in the model.
  if (o.actuator != "torque" && o.actuator != "voltage")
    throw UsageError("--actuator: expected torque or voltage, got '" + o.actuator + "'");
  const bool volts_in = o.actuator == "voltage";
  std::vector<double> motor;
  if (volts_in || o.voltage_limit > 0.0) {
    motor = parse_numbers(o.motor, "--motor", 3, 3);
    if (!(motor[0] > 0.0 && motor[1] >= 0.0 && motor[2] > 0.0))
      throw UsageError("--motor: expected kt > 0, km >= 0 and rm > 0, got '" + o.motor + "'");
  }
  if (volts_in && o.input_limit > 0.0)
    throw UsageError("--input-limit is a torque: with --actuator voltage give --voltage-limit");
  std::unique_ptr<OdeModel> voltage_model;
  if (volts_in)
    voltage_model = furuta_pendulum_voltage_model(motor[0], motor[1], motor[2], spring, false);
  const OdeModel& model = volts_in ? *voltage_model : mech;
  const std::vector<Interval> y0_box = parse_box(o.y0, model.n_states(), "--y0");
  if (!(o.t_end > 0.0) || o.t_end > 3600.0)
    throw UsageError("--t-end: expected a time in (0, 3600] s");
  if (!o.plant_params.empty() && o.plant_seed >= 0)
    throw UsageError("give at most one of --plant-params and --plant-seed");
  if (o.plant != "model" && o.plant != "coulomb")
    throw UsageError("--plant: expected model or coulomb, got '" + o.plant + "'");

  // The plant: a point inside the model box (the midpoint unless given or drawn).
  std::vector<double> plant_p;
  std::mt19937_64 rng(o.plant_seed >= 0 ? static_cast<std::uint64_t>(o.plant_seed) : 1u);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  if (!o.plant_params.empty()) {
    const ParameterSet pp = load_parameter_set(o.plant_params, mech);
    for (const auto& x : pp.values) plant_p.push_back(x.mid());
  } else {
    for (const auto& x : params.values)
      plant_p.push_back(o.plant_seed >= 0 ? x.lo() + unit(rng) * (x.hi() - x.lo()) : x.mid());
  }
  std::vector<double> y0;
  for (const auto& x : y0_box)
    y0.push_back(o.plant_seed >= 0
                     ? std::clamp(x.lo() + unit(rng) * (x.hi() - x.lo()), x.lo(), x.hi())
                     : x.mid());

  // The input's limits: the paper's 8.05 N*m, a torque, or a voltage: commanded as such
  // (--actuator voltage), or as the torque it gives at every admissible arm speed.
  if (o.input_limit > 0.0 && o.voltage_limit > 0.0)
    throw UsageError("give at most one of --input-limit and --voltage-limit");
  std::vector<Interval> input_limits = FurutaPendulumDynamics::input_limits();
  std::string limit_text = "the paper's |tau| <= 8.05 N*m";
  const double volts = volts_in && !(o.voltage_limit > 0.0) ? 10.0 : o.voltage_limit;
  if (o.input_limit > 0.0) {
    input_limits = {Interval(-o.input_limit, o.input_limit)};
    limit_text = "|tau| <= " + reports::fmt(o.input_limit, 4) + " N*m";
  } else if (volts_in) {
    input_limits = {Interval(-volts, volts)};
    limit_text = "the voltage, |V| <= " + reports::fmt(volts, 4) + " V, through the motor (kt " +
                 reports::fmt(motor[0], 4) + ", km " + reports::fmt(motor[1], 4) + ", rm " +
                 reports::fmt(motor[2], 4) + ")";
  } else if (o.voltage_limit > 0.0) {
    input_limits =
        FurutaPendulumDynamics::motor_input_limits(o.voltage_limit, motor[0], motor[1], motor[2]);
    if (input_limits[0].is_empty())
      throw UsageError("--voltage-limit " + reports::fmt(o.voltage_limit, 4) +
                       ": the motor's back-EMF at the arm's speed limit (52.4 rad/s) takes all of "
                       "it; give more volts or a smaller km in --motor (or --actuator voltage)");
    limit_text = "|tau| <= " + reports::fmt(input_limits[0].hi(), 4) + " N*m (" +
                 reports::fmt(o.voltage_limit, 4) +
                 " V through the motor at every arm speed within 52.4 rad/s)";
  }
  if (!std::isfinite(input_limits[0].width()))
    throw UsageError(std::string(o.input_limit > 0.0 ? "--input-limit" : "--voltage-limit") +
                     ": expected a limit whose range (twice the limit) is a finite number");
  NmpcProblem problem =
      make_nmpc_problem(model, params.values, FurutaPendulumDynamics::state_limits(), input_limits,
                        FurutaPendulumDynamics::upright_reference());
  problem.horizon = o.np;
  problem.period = o.tc;
  // The bisection tolerance: given, or the paper's 0.25 N*m scaled with the input's range (its
  // width / 64, which is 0.25 for the paper's range).
  problem.tolerance = o.tol_given ? o.tol
                                  : (o.input_limit > 0.0 || o.voltage_limit > 0.0 || volts_in
                                         ? input_limits[0].width() / 64.0
                                         : o.tol);
  if (o.weights == "paper") {
    problem.state_weights.assign(4, 1000.0);
  } else {
    problem.state_weights = o.weights.empty() ? FurutaPendulumDynamics::swing_up_state_weights()
                                              : parse_numbers(o.weights, "--weights", 4, 4);
  }
  problem.input_weights = parse_numbers(o.input_weight, "--input-weight", 1, 1);
  if (const std::string why = problem.validate(); !why.empty()) throw UsageError(why);
  if (o.terminal == "lqr") {
    try {
      problem.terminal_weights = lqr_terminal_weights(problem, {0.0});
    } catch (const std::invalid_argument& e) {
      throw CannotDo(std::string("--terminal lqr: ") + e.what());
    }
  } else if (o.terminal != "none") {
    throw UsageError("--terminal: expected lqr or none, got '" + o.terminal + "'");
  }

  NmpcOptions nopt;
  nopt.guide = parse_enum(parse_guide, o.guide, "--guide");
  nopt.branch_order = parse_enum(parse_branch_order, o.order, "--order");
  nopt.applied_input = parse_enum(parse_applied_input, o.applied, "--applied");
  nopt.fallback = parse_enum(parse_fallback, o.fallback, "--fallback");
  nopt.refine_start = parse_enum(parse_refine_start, o.refine_start, "--refine-start");
  nopt.sensitivity_test = o.sensitivity;
  nopt.max_simulations = o.max_simulations;
  nopt.time_budget = o.time_budget < 0.0 ? NmpcOptions::real_time_budget(o.tc) : o.time_budget;
  nopt.guide_width = o.guide_width;
  nopt.baseline.limit_margin = o.baseline_margin;
  nopt.threads = o.threads;
  if (const std::string why = nopt.validate(); !why.empty()) throw UsageError(why);

  ValidatedNmpc controller(problem, nopt);
  GuaranteedObserver observer(model, params.values, {0, 2}, nopt.integrator);
  ClosedLoopOptions copt;
  copt.t_end = o.t_end;
  copt.y0_box = y0_box;
  copt.y0 = y0;
  const double step = 2.0 * M_PI / o.encoder_cpr;
  copt.encoders.measured = {0, 2};
  copt.encoders.step = {step, step};
  if (const std::string why = copt.validate(model.n_states()); !why.empty()) throw UsageError(why);

  Plant plant = model_plant(model, plant_p);
  if (o.plant == "coulomb") {
    // The rigid body plus smoothed Coulomb friction on both joints (filters/synthetic_plant.h's
    // values): a plant outside the model, which the observer should refute.
    plant.model = nullptr;
    plant.dynamics = [plant_p, spring, volts_in, motor](const double* y, const double* u,
                                                        double* dy) {
      double m[3], r[2];
      const double tau[1] = {volts_in ? motor[0] * (u[0] - motor[1] * y[1]) / motor[2] : u[0]};
      if (spring)
        FurutaPendulumSpringDynamics::mechanics(y, tau, plant_p.data(), m, r);
      else
        FurutaPendulumDynamics::mechanics(y, tau, plant_p.data(), m, r);
      r[0] -= 0.004 * std::tanh(y[1] / 0.01);
      r[1] -= 0.0001 * std::tanh(y[3] / 0.01);
      const double det = m[0] * m[2] - m[1] * m[1];
      dy[0] = y[1];
      dy[1] = (m[2] * r[0] - m[1] * r[1]) / det;
      dy[2] = y[3];
      dy[3] = (m[0] * r[1] - m[1] * r[0]) / det;
    };
  }

  status("control: " + std::to_string(static_cast<int>(std::ceil(o.t_end / o.tc - 1e-9))) +
         " steps of " + reports::fmt(o.tc * 1e3, 4) + " ms, horizon " + std::to_string(o.np) +
         ", model '" + o.params + "', plant " +
         (o.plant_params.empty()
              ? (o.plant_seed >= 0 ? "drawn by seed " + std::to_string(o.plant_seed)
                                   : std::string("at the box midpoint"))
              : o.plant_params) +
         ", input " + limit_text);
  const ClosedLoopResult result =
      run_closed_loop(controller, observer, plant, copt, [&](const ClosedLoopStep& s) {
        std::ostringstream line;
        line << "control: t = " << reports::fmt(s.t, 4)
             << " s  u = " << reports::fmt(s.applied[0], 4) << "  "
             << (s.proved ? "proved" : to_string(s.status)) << "  y3 = " << reports::fmt(s.y[2], 4)
             << "  " << reports::fmt((s.nmpc_seconds + s.observer_seconds) * 1e3, 3) << " ms";
        status(line.str());
      });

  reports::ControlRecord record{&model, &problem, &result, plant_p};
  reports::OutputSet out({o.params, o.plant_params});
  const std::filesystem::path dir(o.out);
  out.add(dir / "closed_loop.csv", reports::closed_loop_csv(record));
  out.add(dir / "inputs.csv", reports::inputs_csv(record));
  out.add(dir / "tubes.csv", reports::tubes_csv(record));
  out.add(dir / "summary.json", reports::control_summary_json(record).dump(2) + "\n");
  if (o.png) {
    for (auto& [name, png] : reports::control_figures(record, ""))
      out.add(dir / name, std::string(png.begin(), png.end()));
  }
  out.commit();
  const ClosedLoopSummary& s = result.summary;
  std::ostringstream msg;
  msg << "control: " << s.proved_steps << "/" << s.steps << " steps proved";
  if (s.tail_steps > 0) msg << " (and " << s.tail_steps << " covered by an earlier proof's tail)";
  msg << ", " << s.refuted_steps << " refuted; reference "
      << (s.reached_reference_at >= 0
              ? "reached at " + reports::fmt(s.reached_reference_at, 4) + " s"
              : std::string("not reached"))
      << "; limits " << (s.constraints_held ? "held" : "VIOLATED") << "; step median "
      << reports::fmt(s.median_step_seconds * 1e3, 3) << " ms, max "
      << reports::fmt(s.max_step_seconds * 1e3, 3) << " ms, " << s.periods_overrun << " over the "
      << reports::fmt(o.tc * 1e3, 3) << " ms period -> " << o.out;
  status(msg.str());
  if (s.prediction_escapes + s.plan_escapes + s.box_escapes > 0 && !s.model_refuted)
    throw CannotDo(
        "guarantee violated: the plant left a proved tube or box (a bug; please report)");
  return 0;
}

}  // namespace

Subcommand add_control(CLI::App& root) {
  auto o = std::make_shared<ControlOptions>();
  CLI::App* app = root.add_subcommand(
      "control", "Validated NMPC in closed loop on a simulated plant read through encoders");
  app->add_option("--params", o->params, "Model parameter box: JSON file or 'paper'")
      ->capture_default_str();
  app->add_option("--plant-params", o->plant_params,
                  "The plant's parameters (JSON; box midpoints are used)");
  app->add_option("--plant-seed", o->plant_seed,
                  "Draw the plant's parameters and initial state inside the boxes with this seed")
      ->check(non_negative_value());
  app->add_option("--plant", o->plant,
                  "Plant dynamics: model (the model's own) or coulomb (plus Coulomb friction)")
      ->capture_default_str();
  app->add_option("--y0", o->y0, "Initial box: 4 components, each v or lo:hi (rad, rad/s)")
      ->required();
  app->add_option("--t-end", o->t_end, "Simulated time (s)")->capture_default_str();
  app->add_option("--out", o->out, "Output folder")->required();
  app->add_option("--np", o->np, "Horizon (control steps)")
      ->capture_default_str()
      ->check(within(1, 200));
  app->add_option("--tc", o->tc, "Control period (s)")
      ->capture_default_str()
      ->check(positive_value());
  app->add_option_function<double>(
         "--tol",
         [o](double v) {
           o->tol = v;
           o->tol_given = true;
         },
         "Bisection tolerance on the input (N*m, or V with --actuator voltage; default 0.25, "
         "or with --input-limit, --voltage-limit or --actuator voltage the input's range / 64)")
      ->check(positive_value());
  app->add_option("--input-limit", o->input_limit,
                  "Torque limit |tau| <= this (N*m); default the paper's 8.05")
      ->check(positive_value());
  app->add_option("--voltage-limit", o->voltage_limit,
                  "Voltage limit |V| <= this (V) of the DC motor (--motor): with --actuator "
                  "voltage the input's limit (default 10), else the torque limit it gives at "
                  "every arm speed within the 52.4 rad/s limit (the QUBE at 10 V: 0.039 N*m)")
      ->check(positive_value());
  app->add_option("--actuator", o->actuator,
                  "The input: torque (N*m, the SPEC's) or voltage (V, through the DC motor of "
                  "--motor, its back-EMF in the model; limit --voltage-limit, default 10 V)")
      ->capture_default_str();
  app->add_option("--motor", o->motor,
                  "The motor's kt (N*m/A), km (V*s/rad) and rm (ohm) for --voltage-limit and "
                  "--actuator voltage")
      ->capture_default_str();
  app->add_option("--threads", o->threads, "Threads for the two halves of a bisection (1 or 2)")
      ->capture_default_str()
      ->check(within(1, 2));
  app->add_option("--weights", o->weights,
                  "State weights q1,q2,q3,q4, or 'paper' for diag(1000,1000,1000,1000) (default "
                  "0.1,0.01,1000,0.1: see docs/nmpc.md)");
  app->add_option("--input-weight", o->input_weight, "Input weight R")->capture_default_str();
  app->add_option("--terminal", o->terminal,
                  "Terminal cost: lqr (the linearised cost-to-go) or none")
      ->capture_default_str();
  app->add_option("--guide", o->guide, "First candidate per stage: baseline, previous or none")
      ->capture_default_str();
  app->add_option("--order", o->order, "Branch order in Algorithm 1: lookahead or stage-cost")
      ->capture_default_str();
  app->add_option("--applied", o->applied, "Input sent from [u1]: midpoint, lower or upper")
      ->capture_default_str();
  app->add_option("--fallback", o->fallback,
                  "Without a proof: baseline (the baseline's input, unproved) or tail (while the "
                  "last proof's horizon lasts, its interval for the period, which keeps that "
                  "proof's guarantee; then the baseline)")
      ->capture_default_str();
  app->add_option("--refine-start", o->refine_start,
                  "Algorithm 2 bisects from: algorithm1 ([u1] found) or full-range")
      ->capture_default_str();
  app->add_flag("--sensitivity", o->sensitivity,
                "Accept wide safe intervals whose input sensitivity has one sign (eq. 9-10)");
  app->add_option("--max-simulations", o->max_simulations,
                  "Search budget per step (one-period validated simulations)")
      ->capture_default_str()
      ->check(at_least(1));
  app->add_option("--time-budget", o->time_budget,
                  "Search budget per step (s; 0: none; the observer's update included; default 0.8 "
                  "Tc, so that a period's work fits it)")
      ->capture_default_str()
      ->check(non_negative_value());
  app->add_option("--guide-width", o->guide_width,
                  "Width of the guide's intervals (N*m; 0: points)")
      ->capture_default_str()
      ->check(non_negative_value());
  app->add_option("--baseline-margin", o->baseline_margin,
                  "Share of each state limit the baseline optimiser keeps free (back-off)")
      ->capture_default_str()
      ->check(accepting([](double x) { return x >= 0.0 && x < 1.0; }, "a number in [0, 1)"));
  app->add_option("--encoder-cpr", o->encoder_cpr, "Encoder counts per revolution (both joints)")
      ->capture_default_str()
      ->check(encoder_counts());
  app->add_flag("!--no-png", o->png, "Do not draw the figures");
  return {app, [o] { return run_control(*o); }};
}

}  // namespace vnmpc::cli
