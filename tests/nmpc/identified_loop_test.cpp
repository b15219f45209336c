// The whole pipeline on synthetic data: a recording of an ideal plant, the guaranteed box
// identified from it (IDM rows and the integrated equations of motion, identify/), and the
// validated NMPC with that box controlling the plant that made the recording.

#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "filters/derivative_pipeline.h"
#include "filters/synthetic_plant.h"
#include "identify/idm_data.h"
#include "identify/integral_rows.h"
#include "identify/polytope_hull.h"
#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"
#include "nmpc/closed_loop.h"

namespace vnmpc {
namespace {

TEST(IdentifiedLoop, TheBoxIdentifiedFromARecordingControlsItsPlantWithProofs) {
  PlantOptions po;
  po.seed = 2;
  po.ideal = true;
  po.fs_hz = 1000.0;
  const SyntheticRecording rec = generate_recording("identification", po);
  const DerivativeEstimate est = estimate_derivatives(rec.recording);
  IdmData data;
  append_pendulum_idm(rec.recording, est, data);
  const ParamBox prior = default_identification_prior();
  const IntegralRowOptions io;
  const IntegralAllowance allowance = integral_rows_allowance({&rec.recording}, {&est}, io, prior);
  append_pendulum_integral_rows(rec.recording, est, io, data, allowance);
  const ParamBox box = PolytopeHull(data, {0.0, 0.0}).hull(prior);
  for (std::size_t j = 0; j < box.size(); ++j) {
    ASSERT_FALSE(box[j].is_empty());
    ASSERT_TRUE(box[j].contains(rec.truth.params[j])) << j;
  }

  const FurutaPendulum model;
  NmpcProblem problem = make_nmpc_problem(model, box, FurutaPendulumDynamics::state_limits(),
                                          FurutaPendulumDynamics::input_limits(),
                                          FurutaPendulumDynamics::upright_reference());
  problem.state_weights = FurutaPendulumDynamics::swing_up_state_weights();
  problem.terminal_weights = lqr_terminal_weights(problem, {0.0});
  const NmpcOptions o;
  ValidatedNmpc controller(problem, o);
  GuaranteedObserver observer(model, box, {0, 2}, o.integrator);
  ClosedLoopOptions c;
  c.t_end = 1.0;
  c.y0_box = {Interval(0.0), Interval(0.0), Interval(0.0), Interval(0.0)};
  c.y0 = {0.0, 0.0, 0.0, 0.0};
  const double step = 2 * M_PI / 8192;
  c.encoders.measured = {0, 2};
  c.encoders.step = {step, step};
  const ClosedLoopResult r =
      run_closed_loop(controller, observer, model_plant(model, rec.truth.params), c);
  const ClosedLoopSummary& s = r.summary;
  std::cout << "[figure] box identified from 1 kHz ideal seed 2, its true plant from hanging: "
            << s.proved_steps << " of " << s.steps << " steps proved, band reached at "
            << s.reached_reference_at << " s, median step " << s.median_step_seconds * 1e3
            << " ms\n";
  EXPECT_GE(s.reached_reference_at, 0.0);
  EXPECT_LE(s.reached_reference_at, 0.3);
  EXPECT_TRUE(s.constraints_held);
  EXPECT_FALSE(s.model_refuted);
  EXPECT_EQ(s.prediction_escapes + s.plan_escapes + s.box_escapes, 0);
  // The search is budgeted in simulations, not seconds (NmpcOptions' default), so the count of
  // proved steps does not depend on the machine: 48 of 63 when measured.
  EXPECT_GE(s.proved_steps, s.steps / 2);
}

}  // namespace
}  // namespace vnmpc
