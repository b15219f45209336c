// Loads a parameter set (JSON from `vnmpc identify`, or the built-in 'paper' box's midpoints)
// and runs the validated NMPC against a simulated pendulum from hanging for one second.
//   closed_loop [PARAMS.json]
#include <cstdio>
#include <exception>

#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "nmpc/closed_loop.h"

int main(int argc, char** argv) try {
  using namespace vnmpc;
  const FurutaPendulum model;
  const ParameterSet params =
      argc > 1 ? load_parameter_set(argv[1], model) : paper_parameters().midpoint();
  NmpcProblem problem = make_nmpc_problem(
      model, params.values, FurutaPendulumDynamics::state_limits(),
      FurutaPendulumDynamics::input_limits(), FurutaPendulumDynamics::upright_reference());
  problem.state_weights = FurutaPendulumDynamics::swing_up_state_weights();
  problem.terminal_weights = lqr_terminal_weights(problem, {0.0});
  ValidatedNmpc controller(problem);
  GuaranteedObserver observer(model, params.values, {0, 2});
  ClosedLoopOptions loop;
  loop.t_end = 1.0;
  loop.y0_box = {Interval(0.0), Interval(0.0), Interval(0.0), Interval(0.0)};
  loop.y0 = {0.0, 0.0, 0.0, 0.0};
  const double count = 2 * 3.141592653589793 / 8192;  // 8192 counts per revolution
  loop.encoders.measured = {0, 2};
  loop.encoders.step = {count, count};
  std::vector<double> plant;  // the plant: the box's midpoint
  for (const auto& p : params.values) plant.push_back(p.mid());
  const ClosedLoopResult r = run_closed_loop(controller, observer, model_plant(model, plant), loop);
  const ClosedLoopSummary& s = r.summary;
  std::printf(
      "reached the upright band at %.3f s; %d of %d steps proved; median %.2f ms per step; "
      "%ld guarantee checks, %ld escapes (data: %s)\n",
      s.reached_reference_at, s.proved_steps, s.steps, s.median_step_seconds * 1e3, s.checks,
      s.prediction_escapes + s.plan_escapes + s.box_escapes, VNMPC_DATA_DIR);
  return s.reached_reference_at >= 0.0 && s.constraints_held ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "closed_loop: %s\n", e.what());
  return 2;
}
