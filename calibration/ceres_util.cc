#include "calibration/ceres_util.h"

#include <Eigen/Dense>
#include <cmath>
#include <map>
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

bool JointCovariance(ceres::Problem* problem, const std::vector<const double*>& blocks,
                     const ResidualClusters& clusters, Eigen::MatrixXd* covariance) {
  // The free blocks, in the problem's order, and each one's first column in J.
  std::vector<double*> all, free;
  problem->GetParameterBlocks(&all);
  std::map<const double*, int> column;
  int dof = 0;
  for (double* b : all) {
    if (problem->IsParameterBlockConstant(b)) continue;
    free.push_back(b);
    column[b] = dof;
    dof += problem->ParameterBlockTangentSize(b);
  }
  for (const double* b : blocks)
    if (!column.count(b)) return false;
  std::vector<ceres::ResidualBlockId> order;
  if (clusters.empty()) {
    problem->GetResidualBlocks(&order);
  } else {
    for (const auto& c : clusters) order.insert(order.end(), c.begin(), c.end());
  }
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = free;
  eo.residual_blocks = order;
  double cost = 0.0;
  std::vector<double> r;
  ceres::CRSMatrix crs;
  problem->Evaluate(eo, &cost, &r, nullptr, &crs);
  const int m = crs.num_rows;
  if (m <= dof || crs.num_cols != dof) return false;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, dof);
  for (int row = 0; row < m; ++row)
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) J(row, crs.cols[k]) = crs.values[k];
  // (J^T J)^-1 on unit-scaled columns, so that mm and rad mix; rank-deficient -> false.
  Eigen::VectorXd scale(dof);
  for (int c = 0; c < dof; ++c) scale(c) = J.col(c).norm() > 0 ? 1.0 / J.col(c).norm() : 0.0;
  const Eigen::MatrixXd Js = J * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Js.transpose() * Js);
  const Eigen::VectorXd ev = eig.eigenvalues();
  if (!(ev(0) > 1e-14 * ev(dof - 1))) return false;
  const Eigen::MatrixXd H_inv =
      scale.asDiagonal() * eig.eigenvectors() * ev.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose() *
      scale.asDiagonal();
  Eigen::MatrixXd full;
  const Eigen::Map<const Eigen::VectorXd> res(r.data(), m);
  if (clusters.empty()) {
    full = H_inv * (2.0 * cost / (m - dof));
  } else {
    // The jackknife over clusters, linearised (CR3): leaving cluster c out moves the solution by
    // (H - H_c)^-1 g_c, H_c = J_c^T J_c and g_c = J_c^T r_c; the covariance is (G-1)/G sum of their
    // outer products. Unlike CR1's sandwich it stays honest with few clusters (a dozen views for a
    // dozen parameters), where the sandwich is too small by the leverage each view has.
    const Eigen::MatrixXd H = J.transpose() * J;
    full = Eigen::MatrixXd::Zero(dof, dof);
    int row = 0, groups = 0;
    bool jackknife = true;
    for (const auto& c : clusters) {
      int rows = 0;
      for (ceres::ResidualBlockId id : c) rows += problem->GetCostFunctionForResidualBlock(id)->num_residuals();
      if (rows == 0) continue;
      const Eigen::MatrixXd Jc = J.middleRows(row, rows);
      const Eigen::VectorXd g = Jc.transpose() * res.segment(row, rows);
      const Eigen::MatrixXd H_without = H - Jc.transpose() * Jc;
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(scale.asDiagonal() * H_without * scale.asDiagonal());
      if (ldlt.info() != Eigen::Success || !ldlt.isPositive() ||
          ldlt.vectorD().minCoeff() < 1e-12 * ldlt.vectorD().maxCoeff()) {
        jackknife = false;  // one cluster alone pins a parameter: no jackknife without it
        break;
      }
      const Eigen::VectorXd step = scale.asDiagonal() * ldlt.solve(scale.asDiagonal() * g);
      full += step * step.transpose();
      row += rows;
      ++groups;
    }
    if (jackknife && groups >= 2) {
      full *= static_cast<double>(groups - 1) / groups;
    } else {
      full = H_inv * (2.0 * cost / (m - dof));  // the classical one, the best there is then
    }
  }
  int n = 0;
  for (const double* b : blocks) n += problem->ParameterBlockTangentSize(b);
  covariance->setZero(n, n);
  int oi = 0;
  for (const double* bi : blocks) {
    const int ni = problem->ParameterBlockTangentSize(bi);
    int oj = 0;
    for (const double* bj : blocks) {
      const int nj = problem->ParameterBlockTangentSize(bj);
      covariance->block(oi, oj, ni, nj) = full.block(column[bi], column[bj], ni, nj);
      oj += nj;
    }
    oi += ni;
  }
  return true;
}

Eigen::Matrix2d AxisTangentToTableAngles(const double* axis, const Pose& T_base_table) {
  Eigen::Matrix<double, 3, 2, Eigen::RowMajor> P;
  ceres::SphereManifold<3>().PlusJacobian(axis, P.data());
  const Eigen::Vector3d a = Eigen::Vector3d(axis[0], axis[1], axis[2]).normalized();
  Eigen::Matrix3d a_cross;
  a_cross << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  // A tangent step moves the axis by da = P delta; the turn that does it is omega = a x da.
  Eigen::Matrix<double, 2, 3> xy;
  xy.row(0) = T_base_table.linear().col(0).transpose();
  xy.row(1) = T_base_table.linear().col(1).transpose();
  return xy * a_cross * P;
}

Eigen::Matrix<double, 6, 6> PoseCovarianceFromTangent(const Eigen::MatrixXd& qt) {
  Eigen::Matrix<double, 6, 1> s;
  s << 2, 2, 2, 1, 1, 1;
  return s.asDiagonal() * qt.topLeftCorner<6, 6>() * s.asDiagonal();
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

void CheckConditioning(double condition, double limit, const std::string& what, const std::string& degeneracy) {
  if (std::isfinite(condition) && condition <= limit) return;
  std::ostringstream msg;
  msg << "degenerate measurements: " << degeneracy << " (Jacobian condition number " << condition << " > " << limit << ")";
  ThrowError("", what, msg.str());
}

}  // namespace calib_internal
}  // namespace dlppf
