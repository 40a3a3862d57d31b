// The one pose <-> JSON codec of dlppf's own files (rig.json, the calibration measurement and result
// files, the sweep journal, the simulated truth): a pose is its 4x4 matrix's 16 numbers, row-major
// (PoseToRowMajor). BOP's files keep their own cam_R_m2c / cam_t_m2c layout (datasets/).
#ifndef DLPPF_SRC_CORE_POSE_JSON_H_
#define DLPPF_SRC_CORE_POSE_JSON_H_

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "src/core/pose.h"

namespace dlppf {

// The 16 numbers of T, row-major.
nlohmann::json PoseToJson(const Pose& T);

// The pose of 16 finite numbers, row-major. Anything else is a dlppf::Error naming `file` and `field`:
// not an array of 16 finite numbers, a rotation block that is not a rotation within 1e-4 (R^T R - I, and
// det R > 0), a last row other than 0 0 0 1 within 1e-9. A rotation written with fewer digits (orthonormal
// within 1e-4 but not 1e-12) is projected onto SO(3); one orthonormal within 1e-12 is kept as written, so a
// file's own round trip is exact (the sweep's resume depends on it).
Pose PoseFromJson(const nlohmann::json& j, const std::string& file, const std::string& field);

}  // namespace dlppf

#endif  // DLPPF_SRC_CORE_POSE_JSON_H_
