#pragma once
// The controller rows of `vnmpc bench`: the validated NMPC in closed loop (median and max time
// per control step, proved share, settling) for a point model and for the paper's box, on 1 and
// 2 threads, beside the point-model baseline.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace vnmpc::cli {

struct ControllerBenchOptions {
  double t_end = 1.0;    ///< each closed loop (s)
  std::string data_dir;  ///< where data/identification.csv is, for the LSMI point model
  int max_simulations = 200;
};

/// The row names: C/point/1, C/point/2, C/paper/1, C/paper/2, C/baseline.
std::vector<std::string> controller_bench_names();

/// Runs the named rows; appends Markdown rows (problem, ...) and, if `json`, JSON objects.
void run_controller_bench(const std::vector<std::string>& names, const ControllerBenchOptions& o,
                          std::vector<std::vector<std::string>>& rows,
                          std::vector<nlohmann::json>& json);

}  // namespace vnmpc::cli
