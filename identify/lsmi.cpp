#include "identify/lsmi.h"

#include <ceres/ceres.h>

#include <Eigen/QR>
#include <cmath>

#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"

namespace vnmpc {

namespace {

// One IDM equation of one sample, on the model's own templated inverse dynamics (N parameters).
template <class Dynamics, int N>
struct IdmCost {
  std::vector<double> center;  // y1 y2 y3 y4 ddy1 ddy3 tau
  int equation;
  std::vector<double> scale;
  template <class T>
  bool operator()(const T* x, T* residual) const {
    T p[N], y[6], u[1], e[2];
    for (int j = 0; j < N; ++j) p[j] = x[j] * scale[j];
    for (int i = 0; i < 6; ++i) y[i] = T(center[i]);
    u[0] = T(center[6]);
    Dynamics::inverse_dynamics(y, y + 4, u, p, e);
    residual[0] = e[equation];
    return true;
  }
};

template <class Dynamics, int N>
void add_rows(const IdmData& data, const std::vector<double>& scale, double* x,
              ceres::Problem& problem) {
  for (const IdmRow& row : data.rows) {
    if (row.integrated) continue;
    auto* cost = new ceres::AutoDiffCostFunction<IdmCost<Dynamics, N>, 1, N>(
        new IdmCost<Dynamics, N>{row.center, row.equation, scale});
    problem.AddResidualBlock(cost, nullptr, x);  // the problem owns the cost
  }
}

// The scale of the arm spring's ks (N m/rad) in the fit's unknowns.
constexpr double kSpringScale = 1e-3;

}  // namespace

LsmiResult lsmi_pendulum(const IdmData& data, const LsmiOptions& options) {
  const bool spring = has_arm_spring(data);
  const int np = spring ? 8 : 7;
  std::vector<double> scale = options.scale;
  if (scale.empty()) {
    for (const auto& v : paper_parameters().values) scale.push_back(v.mid());
  }
  if (spring && static_cast<int>(scale.size()) < np) scale.push_back(kSpringScale);
  std::vector<double> x(static_cast<std::size_t>(np), 1.0);
  ceres::Problem problem;
  if (spring)
    add_rows<FurutaPendulumSpringDynamics, 8>(data, scale, x.data(), problem);
  else
    add_rows<FurutaPendulumDynamics, 7>(data, scale, x.data(), problem);
  ceres::Solver::Options so;
  so.max_num_iterations = options.max_iterations;
  so.linear_solver_type = ceres::DENSE_QR;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  LsmiResult r;
  r.converged = summary.IsSolutionUsable();
  r.report = summary.BriefReport();
  r.residuals = problem.NumResidualBlocks();
  for (int j = 0; j < np; ++j) r.p.push_back(x[j] * scale[j]);
  const double rss = 2.0 * summary.final_cost;
  const int dof = std::max(1, r.residuals - np);
  r.rms_residual = std::sqrt(rss / r.residuals);
  ceres::Covariance::Options co;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks{{x.data(), x.data()}};
  r.std.assign(static_cast<std::size_t>(np), std::nan(""));
  if (r.residuals > 0) {
    ceres::CRSMatrix crs;
    problem.Evaluate(ceres::Problem::EvaluateOptions(), nullptr, nullptr, nullptr, &crs);
    Eigen::MatrixXd jacobian = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int i = 0; i < crs.num_rows; ++i) {
      for (int k = crs.rows[i]; k < crs.rows[i + 1]; ++k) jacobian(i, crs.cols[k]) = crs.values[k];
    }
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(jacobian);
    qr.setThreshold(1e-10);
    r.rank = static_cast<int>(qr.rank());
  }
  r.parameters = np;
  if (r.rank == np && covariance.Compute(blocks, &problem)) {
    std::vector<double> cov(static_cast<std::size_t>(np * np));
    covariance.GetCovarianceBlock(x.data(), x.data(), cov.data());
    for (int j = 0; j < np; ++j) r.std[j] = std::sqrt(cov[j * np + j] * rss / dof) * scale[j];
  }
  return r;
}

}  // namespace vnmpc
