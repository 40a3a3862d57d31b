// The estimator factory: one place that knows every PoseEstimator implementation.
#include "src/core/error.h"
#include "src/ppf/estimator.h"
#include "src/ppf/opencv_ppf.h"
#include "src/ppf/pcl_ppf.h"

namespace dlppf {

std::vector<std::string> PoseEstimatorMethods() { return {"ppf", "ppf-scene", "opencv-ppf", "pcl-ppf"}; }

std::unique_ptr<PoseEstimator> MakePoseEstimator(const std::string& method, const std::string& models_dir) {
  if (method == "ppf") return std::make_unique<PpfEstimator>(models_dir);
  if (method == "ppf-scene") return std::make_unique<PpfEstimator>(models_dir, PpfModelOptions{}, WholeSceneMatchOptions(), "ppf-scene");
  if (method == "opencv-ppf") return std::make_unique<OpencvPpfEstimator>(models_dir);
  if (method == "pcl-ppf") return std::make_unique<PclPpfEstimator>(models_dir);
  std::string known;
  for (const std::string& m : PoseEstimatorMethods()) known += (known.empty() ? "" : ", ") + m;
  ThrowError("", "method", "unknown pose estimator '" + method + "', expected one of " + known);
}

}  // namespace dlppf
