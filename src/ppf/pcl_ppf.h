// The PCL peer: pcl::PPFEstimation + pcl::PPFHashMapSearch + pcl::PPFRegistration (Drost et al. 2010 in
// PCL 1.13), used as PCL's documentation and examples show, with our sampling: model and scene
// voxel-grid downsampled at 0.05 x diameter, 12-degree angle step, every 5th scene point a reference
// point, clustering at 0.1 x diameter and 12 degrees. PCL's PPF has no refinement step.
#ifndef DLPPF_SRC_PPF_PCL_PPF_H_
#define DLPPF_SRC_PPF_PCL_PPF_H_

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "src/ppf/estimator.h"

namespace dlppf {

struct PclPpfOptions {
  double sampling_rel = 0.05;          // VoxelGrid leaf and PPFHashMapSearch distance step, x diameter
  double angle_step_deg = 12.0;        // PPFHashMapSearch angle discretisation
  int scene_reference_sampling = 5;    // PPFRegistration::setSceneReferencePointSamplingRate
  double cluster_translation_rel = 0.1;
  double cluster_rotation_deg = 12.0;
  std::string Check() const;
};

class PclPpfEstimator : public PoseEstimator {
 public:
  explicit PclPpfEstimator(std::string models_dir, PclPpfOptions options = {});
  ~PclPpfEstimator() override;
  std::string Name() const override { return "pcl-ppf"; }
  void Prepare(int obj_id) const override { ModelFor(obj_id); }
  EstimateOutput Estimate(const PointCloud& scene_cam, int obj_id) const override;

 private:
  struct Model;
  // The object's model, built on first use (thread-safe).
  Model* ModelFor(int obj_id) const;
  std::string models_dir_;
  PclPpfOptions options_;
  mutable std::mutex mutex_;
  mutable std::map<int, std::unique_ptr<Model>> models_;
};

}  // namespace dlppf

#endif  // DLPPF_SRC_PPF_PCL_PPF_H_
