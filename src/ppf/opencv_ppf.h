// The OpenCV peer: cv::ppf_match_3d::PPF3DDetector (Drost et al. 2010, opencv_contrib surface_matching)
// followed by its ICP, used as the module's documentation shows, with our sampling (0.05 x diameter).
#ifndef DLPPF_SRC_PPF_OPENCV_PPF_H_
#define DLPPF_SRC_PPF_OPENCV_PPF_H_

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "src/ppf/estimator.h"

namespace dlppf {

struct OpencvPpfOptions {
  double relative_sampling_step = 0.05;   // PPF3DDetector(relativeSamplingStep, ...)
  double relative_distance_step = 0.05;
  double num_angles = 30;
  double relative_scene_sample_step = 1.0 / 5.0;  // match(scene, results, ...)
  double relative_scene_distance = 0.05;
  int icp_iterations = 100;               // cv::ppf_match_3d::ICP(100, 0.005, 2.5, 8) as in the sample
  int refine_top = 5;                     // poses refined by ICP
  double cluster_translation_rel = 0.1;   // setSearchParams: x diameter (Drost)
  double cluster_rotation_deg = 12.0;
  // The model cloud handed to trainModel: the mesh's uniform sampling voxel-averaged at this fraction of
  // relative_sampling_step x diameter. PPF3DDetector quantises it again (per axis of the box, so finer than
  // the step along a flat object's short axis), and its training time grows with the square of what is left.
  double model_voxel_rel = 0.5;
  std::string Check() const;
};

class OpencvPpfEstimator : public PoseEstimator {
 public:
  explicit OpencvPpfEstimator(std::string models_dir, OpencvPpfOptions options = {});
  ~OpencvPpfEstimator() override;
  std::string Name() const override { return "opencv-ppf"; }
  void Prepare(int obj_id) const override { DetectorFor(obj_id); }
  EstimateOutput Estimate(const PointCloud& scene_cam, int obj_id) const override;

 private:
  struct Detector;
  // The object's model, built on first use (thread-safe).
  Detector* DetectorFor(int obj_id) const;
  std::string models_dir_;
  OpencvPpfOptions options_;
  mutable std::mutex mutex_;
  mutable std::map<int, std::unique_ptr<Detector>> detectors_;
};

}  // namespace dlppf

#endif  // DLPPF_SRC_PPF_OPENCV_PPF_H_
