// Pose-error functions of the BOP benchmark and of the paper, one per error, formula in the comment
// (bop_toolkit's pose_error.py is the reference; ../shared/reference/bop-format-metrics-calibration-sensors.md
// section 2). Poses are T_cam_obj (model -> camera), mm and rad in, errors in the unit each one states.
#ifndef DLPPF_EVAL_METRICS_H_
#define DLPPF_EVAL_METRICS_H_

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <vector>

#include "src/core/camera.h"
#include "src/core/image.h"
#include "src/core/pose.h"

namespace dlppf {

// re = arccos((tr(R_est inv(R_gt)) - 1) / 2), in degrees (argument clamped to [-1, 1]), exactly as
// bop_toolkit's pose_error.re (the inverse, not the transpose: they differ on non-orthonormal GT).
double RotationErrorDeg(const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_gt);

// te = || t_gt - t_est ||, mm.
double TranslationErrorMm(const Eigen::Vector3d& t_est, const Eigen::Vector3d& t_gt);

// n cm n degree correctness (Shotton et al., CVPR 2013; the paper's 5cm5deg and 3cm3deg):
// te < 10 * cm (mm) and re < deg, both strictly.
bool CmDegCorrect(const Pose& T_est, const Pose& T_gt, double cm, double deg);

// The error components in the object frame: R_gt^T (t_est - t_gt) (mm) and the rotation vector of
// R_gt^T R_est (deg), for error distributions (the paper's Fig. 20).
Eigen::Vector3d TranslationErrorPerAxisMm(const Pose& T_est, const Pose& T_gt);
Eigen::Vector3d RotationErrorPerAxisDeg(const Pose& T_est, const Pose& T_gt);

// ADD (Hinterstoisser et al., ACCV 2012): mean_p || (R_est p + t_est) - (R_gt p + t_gt) ||, mm.
double Add(const Pose& T_est, const Pose& T_gt, const std::vector<Eigen::Vector3d>& pts);

// A model's points with a kd-tree in the model frame, for ADD-S (built once per model).
class ModelPoints {
 public:
  explicit ModelPoints(std::vector<Eigen::Vector3d> pts);
  ~ModelPoints();
  const std::vector<Eigen::Vector3d>& pts() const { return pts_; }
  // Index of the model point nearest to q (model frame), exact in double precision.
  size_t Nearest(const Eigen::Vector3d& q) const;

 private:
  struct Tree;
  std::vector<Eigen::Vector3d> pts_;
  std::unique_ptr<Tree> tree_;
};

// ADD-S / ADI (Hinterstoisser 2012): mean over p of min_q || (R_gt p + t_gt) - (R_est q + t_est) ||, mm
// (bop_toolkit's adi: nearest estimated point of each GT point). The nearest q is searched in the model
// frame: min_q || q - R_est^T (R_gt p + t_gt - t_est) ||.
double Adds(const Pose& T_est, const Pose& T_gt, const ModelPoints& model);

// ADD for objects without symmetry annotation, ADD-S for those with one (Hinterstoisser 2012).
double AddOrAdds(const Pose& T_est, const Pose& T_gt, const ModelPoints& model, bool symmetric);

// MSSD (BOP19): min over S in S_M of max_p || (R_est p + t_est) - (R_gt S_R p + R_gt S_t + t_gt) ||, mm.
double Mssd(const Pose& T_est, const Pose& T_gt, const std::vector<Eigen::Vector3d>& pts,
            const std::vector<Pose>& symmetries);

// MSPD (BOP19): min over S of max_p || proj(K, T_est p) - proj(K, T_gt S p) ||, px.
double Mspd(const Pose& T_est, const Pose& T_gt, const PinholeIntrinsics& K, const std::vector<Eigen::Vector3d>& pts,
            const std::vector<Pose>& symmetries);

// Renders the depth (mm) of one model at T_cam_obj with intrinsics K (0 where the model is absent).
using ModelDepthRenderer = std::function<DepthImage(const Pose& T_cam_obj, const PinholeIntrinsics& K)>;

// VSD (Hodan et al., ECCVW 2016; BOP19 variant with the step cost): with distance images of the test
// depth and of the model rendered at both poses, visib_gt / visib_est by the bop19 rule (visib_est also
// where visib_gt and the estimate has depth), one error per tau:
//   e = (sum over visib_gt & visib_est of [|d_gt - d_est| >= tau] + |visib_gt xor-union| ) / |visib_gt | visib_est|
// (1 if the union is empty). `taus_mm` are absolute (BOP19: 0.05 .. 0.5 x diameter).
std::vector<double> Vsd(const Pose& T_est, const Pose& T_gt, const DepthImage& depth_test, const PinholeIntrinsics& K,
                        double delta_mm, const std::vector<double>& taus_mm, const ModelDepthRenderer& render);

// The parts of VSD that depend only on the test image and the GT pose, computed once per GT instance
// and shared by all estimates of it; then VSD from an estimate's rendered depth.
struct VsdGt {
  DepthImage dist_test;
  DepthImage dist_gt;
  MaskImage visib_gt;
};
VsdGt PrepareVsdGt(const Pose& T_gt, const DepthImage& depth_test, const PinholeIntrinsics& K, double delta_mm,
                   const ModelDepthRenderer& render);
std::vector<double> VsdFromEstimate(const VsdGt& gt, const DepthImage& depth_est, const PinholeIntrinsics& K,
                                    double delta_mm, const std::vector<double>& taus_mm);

}  // namespace dlppf

#endif  // DLPPF_EVAL_METRICS_H_
