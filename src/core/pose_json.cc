#include "src/core/pose_json.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "src/core/error.h"

namespace dlppf {

nlohmann::json PoseToJson(const Pose& T) { return nlohmann::json(PoseToRowMajor(T)); }

Pose PoseFromJson(const nlohmann::json& j, const std::string& file, const std::string& field) {
  if (!j.is_array() || j.size() != 16) ThrowError(file, field, "expected 16 numbers (a 4x4 matrix, row-major)");
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      const nlohmann::json& v = j[4 * r + c];
      if (!v.is_number() || !std::isfinite(v.get<double>())) ThrowError(file, field, "expected 16 finite numbers");
      M(r, c) = v.get<double>();
    }
  }
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-4 || R.determinant() <= 0 || (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    ThrowError(file, field, "not a rigid transform (rotation part not orthonormal, or last row not 0 0 0 1)");
  return MakePose(off > 1e-12 ? ProjectToRotation(R) : R, M.topRightCorner<3, 1>());
}

}  // namespace dlppf
