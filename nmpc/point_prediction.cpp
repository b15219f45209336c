#include "nmpc/point_prediction.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vnmpc {

PointPrediction predict_point(const OdeModel& model, const std::vector<double>& y0,
                              const std::vector<double>& p,
                              const std::vector<std::vector<double>>& inputs, double period,
                              int substeps, const PointCost& cost) {
  const int n = model.n_states();
  const int m = model.n_inputs();
  PointPrediction out;
  out.states.reserve(inputs.size());
  std::vector<double> y = y0, k1(n), k2(n), k3(n), k4(n), tmp(n);
  const double h = period / std::max(1, substeps);
  for (const auto& u : inputs) {
    for (int s = 0; s < substeps; ++s) {
      model.rhs(y.data(), u.data(), p.data(), k1.data());
      for (int i = 0; i < n; ++i) tmp[i] = y[i] + 0.5 * h * k1[i];
      model.rhs(tmp.data(), u.data(), p.data(), k2.data());
      for (int i = 0; i < n; ++i) tmp[i] = y[i] + 0.5 * h * k2[i];
      model.rhs(tmp.data(), u.data(), p.data(), k3.data());
      for (int i = 0; i < n; ++i) tmp[i] = y[i] + h * k3[i];
      model.rhs(tmp.data(), u.data(), p.data(), k4.data());
      for (int i = 0; i < n; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    double stage = 0.0;
    for (int i = 0; i < n; ++i) {
      const double e = y[i] - cost.reference[i];
      stage += cost.state_weights[i] * e * e;
      const double over = std::max({0.0, cost.state_lo[i] - y[i], y[i] - cost.state_hi[i]});
      out.violation += over * over;
    }
    for (int l = 0; l < m; ++l) stage += cost.input_weights[l] * u[l] * u[l];
    out.cost += period * stage;
    out.states.push_back(y);
  }
  if (!cost.terminal.empty() && !inputs.empty()) {
    double term = 0.0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        term += (y[i] - cost.reference[i]) * cost.terminal[i * n + j] * (y[j] - cost.reference[j]);
    out.cost += term;
  }
  if (!std::isfinite(out.cost)) out.cost = std::numeric_limits<double>::infinity();
  return out;
}

}  // namespace vnmpc
