#include "nmpc/nmpc_problem.h"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace vnmpc {

namespace {
std::string check_box(const std::vector<Interval>& box, std::size_t size, const char* what) {
  if (box.size() != size) {
    return std::string("expected ") + std::to_string(size) + " components in " + what + ", got " +
           std::to_string(box.size());
  }
  for (std::size_t i = 0; i < box.size(); ++i) {
    if (box[i].is_empty())
      return std::string("expected a non-empty ") + what + " component " + std::to_string(i);
  }
  return {};
}
}  // namespace

std::string NmpcProblem::validate() const {
  if (model == nullptr) return "expected a model";
  const auto n = static_cast<std::size_t>(model->n_states());
  const auto m = static_cast<std::size_t>(model->n_inputs());
  if (m == 0) return "expected a model with at least one input";
  if (auto why = check_box(params, static_cast<std::size_t>(model->n_params()), "params");
      !why.empty())
    return why;
  for (const auto& p : params) {
    if (!p.is_bounded()) return "expected bounded parameters";
  }
  if (auto why = check_box(state_limits, n, "state_limits"); !why.empty()) return why;
  if (auto why = check_box(input_limits, m, "input_limits"); !why.empty()) return why;
  for (const auto& u : input_limits) {
    if (!u.is_bounded()) return "expected bounded input limits";
  }
  if (auto why = check_box(reference, n, "reference"); !why.empty()) return why;
  for (const auto& r : reference) {
    if (!r.is_bounded()) return "expected a bounded reference";
  }
  if (state_weights.size() != n)
    return "expected " + std::to_string(n) + " state weights, got " +
           std::to_string(state_weights.size());
  if (input_weights.size() != m)
    return "expected " + std::to_string(m) + " input weights, got " +
           std::to_string(input_weights.size());
  for (double q : state_weights) {
    if (!(q >= 0.0) || !std::isfinite(q)) return "expected finite state weights >= 0";
  }
  for (double r : input_weights) {
    if (!(r >= 0.0) || !std::isfinite(r)) return "expected finite input weights >= 0";
  }
  if (!terminal_weights.empty()) {
    if (terminal_weights.size() != n * n)
      return "expected " + std::to_string(n * n) + " terminal weights (n x n), got " +
             std::to_string(terminal_weights.size());
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) {
        const double v = terminal_weights[i * n + j];
        if (!std::isfinite(v) || v != terminal_weights[j * n + i])
          return "expected finite, symmetric terminal weights";
      }
      if (terminal_weights[i * n + i] < 0.0)
        return "expected terminal weights with a >= 0 diagonal";
    }
  }
  if (horizon < 1 || horizon > 200)
    return "expected horizon in 1..200, got " + std::to_string(horizon);
  if (!(period > 0.0) || !std::isfinite(period)) return "expected a period > 0 s";
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) return "expected a tolerance > 0";
  return {};
}

std::vector<double> lqr_terminal_weights(const NmpcProblem& problem,
                                         const std::vector<double>& u_eq) {
  if (const std::string why = problem.validate(); !why.empty())
    throw std::invalid_argument("NmpcProblem: " + why);
  const OdeModel& model = *problem.model;
  const int n = model.n_states();
  const int m = model.n_inputs();
  if (static_cast<int>(u_eq.size()) != m)
    throw std::invalid_argument("expected " + std::to_string(m) + " equilibrium inputs");
  std::vector<double> y(n), u = u_eq, p, f0(n), f1(n), f2(n);
  for (int i = 0; i < n; ++i) y[i] = problem.reference[i].mid();
  for (const auto& x : problem.params) p.push_back(x.mid());
  // Central differences of f at (y, u).
  Eigen::MatrixXd ac(n, n), bc(n, m);
  for (int j = 0; j < n + m; ++j) {
    double& x = j < n ? y[j] : u[j - n];
    const double x0 = x, h = 1e-6 * std::max(1.0, std::fabs(x0));
    x = x0 + h;
    model.rhs(y.data(), u.data(), p.data(), f1.data());
    x = x0 - h;
    model.rhs(y.data(), u.data(), p.data(), f2.data());
    x = x0;
    for (int i = 0; i < n; ++i) {
      const double d = (f1[i] - f2[i]) / (2 * h);
      if (j < n)
        ac(i, j) = d;
      else
        bc(i, j - n) = d;
    }
  }
  // Zero-order hold: exp([[A, B], [0, 0]] Tc) = [[Ad, Bd], [0, I]].
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = ac * problem.period;
  aug.topRightCorner(n, m) = bc * problem.period;
  const Eigen::MatrixXd e = aug.exp();
  const Eigen::MatrixXd ad = e.topLeftCorner(n, n), bd = e.topRightCorner(n, m);
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(n, n), r = Eigen::MatrixXd::Zero(m, m);
  for (int i = 0; i < n; ++i) q(i, i) = problem.state_weights[i] * problem.period;
  for (int l = 0; l < m; ++l) r(l, l) = problem.input_weights[l] * problem.period;
  Eigen::MatrixXd pm = q;
  bool converged = false;
  for (int it = 0; it < 100000 && !converged; ++it) {
    const Eigen::MatrixXd s = r + bd.transpose() * pm * bd;
    const Eigen::MatrixXd k = s.ldlt().solve(bd.transpose() * pm * ad);
    Eigen::MatrixXd next = q + ad.transpose() * pm * (ad - bd * k);
    next = 0.5 * (next + next.transpose());
    if (!next.allFinite()) break;
    converged = (next - pm).norm() <= 1e-12 * next.norm();
    pm = next;
  }
  if (!converged)
    throw std::invalid_argument(
        "the linearised problem is not stabilisable from its reference "
        "(the Riccati iteration did not converge)");
  std::vector<double> out(static_cast<std::size_t>(n) * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) out[i * n + j] = 0.5 * (pm(i, j) + pm(j, i));
  return out;
}

NmpcProblem make_nmpc_problem(const OdeModel& model, std::vector<Interval> params,
                              std::vector<Interval> state_limits,
                              std::vector<Interval> input_limits, std::vector<Interval> reference) {
  NmpcProblem p;
  p.model = &model;
  p.params = std::move(params);
  p.state_limits = std::move(state_limits);
  p.input_limits = std::move(input_limits);
  p.reference = std::move(reference);
  p.state_weights.assign(static_cast<std::size_t>(model.n_states()), 1000.0);
  p.input_weights.assign(static_cast<std::size_t>(model.n_inputs()), 1.0);
  return p;
}

}  // namespace vnmpc
