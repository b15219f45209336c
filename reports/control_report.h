#pragma once
// The files of a closed-loop run (`vnmpc control`, the demo's NMPC scenarios): closed_loop.csv,
// inputs.csv, tubes.csv, summary.json, and the Figs. 4-5 analogs (angle and speed tubes with the
// reference band and the true trajectory, the input intervals and the applied input).

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "nmpc/closed_loop.h"

namespace vnmpc::reports {

struct ControlRecord {
  const OdeModel* model = nullptr;
  const NmpcProblem* problem = nullptr;
  const ClosedLoopResult* result = nullptr;
  std::vector<double> plant_params;
};

/// One row per control step: t, the plant's true state, the input applied on [t, t + Tc),
/// proved (0/1), the observer's box at t (bounds outward), then status, observer, timings, the
/// simulations, and covered (0/1: a proof, this step's or an earlier one's tail, covers the
/// period) with the time up to which it keeps the plant inside the limits (covered_until).
std::string closed_loop_csv(const ControlRecord& r);
/// step,t,k,<input>_lo,<input>_hi: the proved input intervals of each step (k = 1..Np).
std::string inputs_csv(const ControlRecord& r);
/// step,t_lo,t_hi,<state>_lo,<state>_hi,...: the tube predicted at each step for the input it
/// applied (the observer's validated prediction over the period; bounds outward).
std::string tubes_csv(const ControlRecord& r);
/// summary.json (SPEC §7 fields and more).
nlohmann::json control_summary_json(const ControlRecord& r);
/// PNG files (name, bytes): `prefix` + control_angle.png, control_speed.png, control_input.png;
/// `caption` heads each figure.
std::vector<std::pair<std::string, std::vector<unsigned char>>> control_figures(
    const ControlRecord& r, const std::string& prefix, const std::string& caption = "");

}  // namespace vnmpc::reports
