#include "nmpc/baseline_nmpc.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <nlopt.hpp>

namespace vnmpc {

std::string BaselineOptions::validate() const {
  if (substeps < 1 || substeps > 1000) return "expected substeps in 1..1000";
  if (max_evaluations < 1) return "expected max_evaluations >= 1";
  if (!(penalty >= 0.0)) return "expected penalty >= 0";
  if (switch_stride < 0) return "expected switch_stride >= 0";
  if (polished_starts < 1) return "expected polished_starts >= 1";
  if (!(limit_margin >= 0.0 && limit_margin < 1.0)) return "expected limit_margin in [0, 1)";
  return {};
}

PointCost point_cost(const NmpcProblem& problem) {
  PointCost c;
  c.state_weights = problem.state_weights;
  c.input_weights = problem.input_weights;
  for (const auto& r : problem.reference) c.reference.push_back(r.mid());
  for (const auto& x : problem.state_limits) {
    c.state_lo.push_back(x.lo());
    c.state_hi.push_back(x.hi());
  }
  c.terminal = problem.terminal_weights;
  return c;
}

BaselineNmpc::BaselineNmpc(const NmpcProblem& problem, BaselineOptions options)
    : problem_(problem), options_(options), cost_(point_cost(problem)) {
  for (std::size_t i = 0; i < cost_.state_lo.size(); ++i) {
    const double back = options.limit_margin * 0.5 * (cost_.state_hi[i] - cost_.state_lo[i]);
    cost_.state_lo[i] += back;
    cost_.state_hi[i] -= back;
  }
  if (const std::string why = problem_.validate(); !why.empty())
    throw std::invalid_argument("NmpcProblem: " + why);
  if (const std::string why = options_.validate(); !why.empty())
    throw std::invalid_argument("BaselineOptions: " + why);
  for (const auto& p : problem_.params) p_.push_back(p.mid());
}

namespace {
struct Objective {
  const OdeModel* model;
  const std::vector<double>* y;
  const std::vector<double>* p;
  const PointCost* cost;
  double period, penalty;
  int substeps, horizon, m;
  int evaluations = 0;
  std::vector<std::vector<double>> inputs;

  double value(const double* x) {
    for (int k = 0; k < horizon; ++k)
      for (int l = 0; l < m; ++l) inputs[k][l] = x[k * m + l];
    ++evaluations;
    const PointPrediction pr = predict_point(*model, *y, *p, inputs, period, substeps, *cost);
    const double v = pr.cost + penalty * pr.violation;
    return std::isfinite(v) ? v : std::numeric_limits<double>::max() / 4;
  }
};

double nlopt_objective(unsigned dim, const double* x, double* grad, void* data) {
  auto& o = *static_cast<Objective*>(data);
  const double f = o.value(x);
  if (grad) {
    std::vector<double> xs(x, x + dim);
    for (unsigned j = 0; j < dim; ++j) {
      const double h = 1e-6 * std::max(1.0, std::fabs(xs[j]));
      xs[j] += h;
      grad[j] = (o.value(xs.data()) - f) / h;
      xs[j] = x[j];
    }
  }
  return f;
}
}  // namespace

BaselineResult BaselineNmpc::solve(const std::vector<double>& y,
                                   const std::vector<std::vector<double>>& warm) const {
  const auto start = std::chrono::steady_clock::now();
  const int np = problem_.horizon;
  const int m = problem_.n_inputs();
  const unsigned dim = static_cast<unsigned>(np * m);
  std::vector<double> lo(dim), hi(dim);
  for (int k = 0; k < np; ++k) {
    for (int l = 0; l < m; ++l) {
      lo[k * m + l] = problem_.input_limits[l].lo();
      hi[k * m + l] = problem_.input_limits[l].hi();
    }
  }
  std::vector<std::vector<double>> starts;
  if (static_cast<int>(warm.size()) == np) {
    std::vector<double> x;
    for (const auto& u : warm)
      for (int l = 0; l < m; ++l) x.push_back(u[l]);
    starts.push_back(x);
  }
  starts.push_back(std::vector<double>(dim, 0.0));
  for (int side = 0; side < 2; ++side) {
    std::vector<double> x(dim);
    for (unsigned j = 0; j < dim; ++j) x[j] = side ? hi[j] : lo[j];
    starts.push_back(x);
    if (options_.switch_stride > 0) {
      for (int sw = options_.switch_stride; sw < np; sw += options_.switch_stride) {
        std::vector<double> z(dim);
        for (int k = 0; k < np; ++k)
          for (int l = 0; l < m; ++l)
            z[k * m + l] = (k < sw) == (side == 1) ? hi[k * m + l] : lo[k * m + l];
        starts.push_back(z);
      }
    }
  }
  Objective obj{problem_.model,
                &y,
                &p_,
                &cost_,
                problem_.period,
                options_.penalty,
                options_.substeps,
                np,
                m,
                0,
                {}};
  obj.inputs.assign(np, std::vector<double>(m, 0.0));
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_x = starts.front();
  // Every start is first scored; the best few are polished by SLSQP.
  std::vector<std::pair<double, int>> scored;
  for (std::size_t s = 0; s < starts.size(); ++s)
    scored.emplace_back(obj.value(starts[s].data()), static_cast<int>(s));
  std::sort(scored.begin(), scored.end());
  const int polish = std::min<int>(options_.polished_starts, static_cast<int>(scored.size()));
  for (int s = 0; s < polish; ++s) {
    std::vector<double> x = starts[scored[s].second];
    nlopt::opt opt(nlopt::LD_SLSQP, dim);
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(nlopt_objective, &obj);
    opt.set_maxeval(options_.max_evaluations / static_cast<int>(dim + 1));
    opt.set_ftol_rel(1e-6);
    double f = scored[s].first;
    try {
      opt.optimize(x, f);
    } catch (const std::exception&) {
      f = obj.value(x.data());  // roundoff-limited or similar: keep the iterate
    }
    if (f < best) {
      best = f;
      best_x = x;
    }
  }
  BaselineResult r;
  r.inputs.assign(np, std::vector<double>(m));
  for (int k = 0; k < np; ++k)
    for (int l = 0; l < m; ++l)
      r.inputs[k][l] = std::clamp(best_x[k * m + l], lo[k * m + l], hi[k * m + l]);
  r.prediction =
      predict_point(*problem_.model, y, p_, r.inputs, problem_.period, options_.substeps, cost_);
  r.evaluations = obj.evaluations;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace vnmpc
