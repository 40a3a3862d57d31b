// BOP result files: 6D pose estimates (BOP19 CSV) and 2D detections / segmentations (BOP22 COCO JSON
// with uncompressed column-major RLE), as bop_toolkit's inout reads and writes them.
#ifndef DLPPF_DATASETS_RESULTS_H_
#define DLPPF_DATASETS_RESULTS_H_

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "src/core/image.h"
#include "src/core/pose.h"

namespace dlppf {

// One line of a BOP19 results CSV: `scene_id,im_id,obj_id,score,R,t,time` with R row-major (9 values,
// space separated), t in mm and time in seconds for the whole image (-1 if unknown).
struct PoseEstimate {
  int scene_id = 0;
  int im_id = 0;
  int obj_id = 0;
  double score = 0.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // R_cam_obj
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // t_cam_obj, mm
  double time = -1.0;

  Pose T_cam_obj() const { return MakePose(R, t); }
};

// Reads and validates a results CSV: 7 fields per line, 9 finite R values forming a rotation
// (R^T R = I within 1e-3, det > 0), 3 finite t values, and the same time (within 1 ms) for all
// estimates of an image (inout.check_consistent_timings). A header line (first line naming scene_id)
// gives the columns' order by name. Errors name the file and line.
std::vector<PoseEstimate> ReadBopResults(const std::string& path);
std::vector<PoseEstimate> ParseBopResults(const std::string& text, const std::string& name);
std::string SerializeBopResults(const std::vector<PoseEstimate>& results);
void WriteBopResults(const std::string& path, const std::vector<PoseEstimate>& results);

// A result file's name as bop_toolkit's inout.parse_result_filename splits it (eval_bop19_pose.py takes
// the dataset and split from it): "{method}_{dataset}-{split}[-{split_type}][_{optional_id}].{ext}".
struct BopResultName {
  std::string method, dataset, split, split_type, ext;
  // The split's folder in the dataset (dataset_params.get_split_params: split, then "_" split_type).
  std::string SplitFolder() const { return split_type.empty() ? split : split + "_" + split_type; }
};
// False, with the reason, where bop_toolkit could not take the dataset and split from the name.
bool ParseBopResultName(const std::string& path, BopResultName* name, std::string* why);

// `dlppf results check`: a results file against BOP's rules (inout.check_bop_results: it loads, is not
// empty, and every image's estimates share one time), its name, and, given a dataset, its split and
// targets. Format errors throw (file, line, what); the rest is reported.
struct ResultsCheckOptions {
  std::string dataset_dir;   // optional
  std::string split;         // default: the name's split folder
  std::string targets_file;  // default: the split's targets file (BopPaths::FindTestTargets)
};
struct ResultsCheck {
  size_t estimates = 0, images = 0, objects = 0;
  size_t images_without_time = 0;  // time -1: BOP reports no run time then
  bool name_parses = false;
  BopResultName name;
  std::string name_problem;
  // With a dataset: the split checked, its targets (instances), those with at least one estimate, and
  // the estimates of no target (bop_toolkit's evaluation ignores them).
  std::string split;
  size_t target_instances = 0, targets_estimated = 0, estimates_of_no_target = 0;
};
ResultsCheck CheckBopResults(const std::string& path, const ResultsCheckOptions& options = {});

// COCO uncompressed RLE: run lengths over the mask flattened in column-major order, starting with a
// run of zeros (0 if the first pixel is set), size = [height, width] (pycoco_utils.binary_mask_to_rle).
struct Rle {
  int height = 0;
  int width = 0;
  std::vector<uint32_t> counts;
};
Rle MaskToRle(const MaskImage& mask);
// Throws dlppf::Error if the counts do not sum to height * width.
MaskImage RleToMask(const Rle& rle);
// Area (number of set pixels) without decoding.
int64_t RleArea(const Rle& rle);

struct Detection2D {
  int scene_id = 0;
  int image_id = 0;
  int category_id = 0;                 // = obj_id
  double score = 0.0;
  std::array<double, 4> bbox{0, 0, 0, 0};  // amodal [x, y, w, h], px
  std::optional<Rle> segmentation;         // modal (visible) mask
  double time = -1.0;                      // seconds per image
};

// Reads and validates a detections JSON (.json; checks of inout.check_coco_results: integer ids, float
// score, a 4-element bbox with w, h >= 0, segmentation with counts and size consistent, consistent
// times per image).
std::vector<Detection2D> ReadDetections(const std::string& path);
std::vector<Detection2D> ParseDetections(const std::string& text, const std::string& name);
std::string SerializeDetections(const std::vector<Detection2D>& detections);
void WriteDetections(const std::string& path, const std::vector<Detection2D>& detections);

}  // namespace dlppf

#endif  // DLPPF_DATASETS_RESULTS_H_
