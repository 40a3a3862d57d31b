// Results files made from the ground truth, for checking an evaluation end to end (the GT scores
// recall 1 on every metric; GT perturbed by known amounts scores exactly what the thresholds predict).
#ifndef DLPPF_EVAL_GT_RESULTS_H_
#define DLPPF_EVAL_GT_RESULTS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "datasets/results.h"

namespace dlppf {

struct GtResultsOptions {
  std::string targets_file;      // as EvalOptions::targets_file
  double min_visib_fract = 0.1;  // GT instances less visible are skipped
  double translation_mm = 0.0;   // each pose moved by exactly this distance along a random direction ...
  double rotation_deg = 0.0;     // ... and turned by exactly this angle about a random axis (object frame)
  uint64_t seed = 1;
  std::string Check() const;
};

// One estimate per target instance: its GT pose (T_cam_obj), perturbed as asked; score 1, time -1.
std::vector<PoseEstimate> GtAsResults(const std::string& dataset_dir, const std::string& split,
                                      const GtResultsOptions& options = {});

}  // namespace dlppf

#endif  // DLPPF_EVAL_GT_RESULTS_H_
