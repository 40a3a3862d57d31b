#include "calibration/ceres_util.h"

#include <Eigen/Dense>
#include <cmath>
#include <sstream>

#include "src/core/error.h"

namespace dlppf {
namespace calib_internal {

PoseBlock::PoseBlock(const Pose& T) {
  const Eigen::Quaterniond q_e(T.linear());
  q[0] = q_e.w();
  q[1] = q_e.x();
  q[2] = q_e.y();
  q[3] = q_e.z();
  for (int k = 0; k < 3; ++k) t[k] = T.translation()[k];
}

Pose PoseBlock::ToPose() const {
  const Eigen::Quaterniond q_e(q[0], q[1], q[2], q[3]);
  return MakePose(q_e.normalized().toRotationMatrix(), Eigen::Vector3d(t[0], t[1], t[2]));
}

void PoseBlock::AddTo(ceres::Problem* problem) {
  problem->AddParameterBlock(q, 4, new ceres::QuaternionManifold);
  problem->AddParameterBlock(t, 3);
}

std::string Solve(ceres::Problem* problem, int max_iterations) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = max_iterations;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  return summary.BriefReport();
}

bool TangentCovariance(ceres::Problem* problem, const std::vector<const double*>& blocks,
                       std::vector<Eigen::MatrixXd>* covariances) {
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  options.null_space_rank = -1;
  ceres::Covariance covariance(options);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (const double* b : blocks) pairs.push_back({b, b});
  if (!covariance.Compute(pairs, problem)) return false;
  double cost = 0.0;
  problem->Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
  int dof = 0;
  for (const double* b : blocks) dof += problem->ParameterBlockTangentSize(b);
  int all_dof = 0;
  std::vector<double*> all;
  problem->GetParameterBlocks(&all);
  for (double* b : all)
    if (!problem->IsParameterBlockConstant(b)) all_dof += problem->ParameterBlockTangentSize(b);
  const int m = problem->NumResiduals();
  const double sigma2 = m > all_dof ? 2.0 * cost / (m - all_dof) : 1.0;
  (void)dof;
  covariances->clear();
  for (const double* b : blocks) {
    const int n = problem->ParameterBlockTangentSize(b);
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(n, n);
    covariance.GetCovarianceBlockInTangentSpace(b, b, c.data());
    covariances->push_back(sigma2 * Eigen::MatrixXd(c));
  }
  return true;
}

double JacobianCondition(ceres::Problem* problem) {
  ceres::CRSMatrix crs;
  problem->Evaluate(ceres::Problem::EvaluateOptions(), nullptr, nullptr, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];
  for (int c = 0; c < J.cols(); ++c) {
    const double n = J.col(c).norm();
    if (n > 0) J.col(c) /= n;
  }
  if (J.cols() == 0) return 0.0;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  const Eigen::VectorXd s = svd.singularValues();
  return s(s.size() - 1) > 0 ? s(0) / s(s.size() - 1) : std::numeric_limits<double>::infinity();
}

double ResidualRms(ceres::Problem* problem) {
  std::vector<double> residuals;
  ceres::Problem::EvaluateOptions eo;
  eo.apply_loss_function = false;
  problem->Evaluate(eo, nullptr, &residuals, nullptr, nullptr);
  double s = 0;
  for (double r : residuals) s += r * r;
  return residuals.empty() ? 0.0 : std::sqrt(s / residuals.size());
}

Eigen::Vector3d RotationSigmaDeg(const Eigen::MatrixXd& c) {
  return (2.0 * c.diagonal().head<3>().cwiseMax(0.0).cwiseSqrt()) * 180.0 / M_PI;
}

Eigen::Vector3d TranslationSigma(const Eigen::MatrixXd& c) { return c.diagonal().head<3>().cwiseMax(0.0).cwiseSqrt(); }

void CheckConditioning(double condition, double limit, const std::string& what, const std::string& degeneracy) {
  if (std::isfinite(condition) && condition <= limit) return;
  std::ostringstream msg;
  msg << "degenerate measurements: " << degeneracy << " (Jacobian condition number " << condition << " > " << limit << ")";
  ThrowError("", what, msg.str());
}

}  // namespace calib_internal
}  // namespace dlppf
