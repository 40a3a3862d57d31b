// The sweep's calibrated GT: each object's placement on the disc from its eye-in-hand views (the paper's
// GT chain), cached beside the journal.
#include <atomic>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include "eval/sweep_rig.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/mesh.h"
#include "src/core/pose_json.h"

namespace dlppf {

namespace fs = std::filesystem;
using Json = nlohmann::json;

std::map<int, SweepGt> CalibrateSweepGt(const SweepConfig& config, const SweepOptions& options, const RigCalibration& cal) {
  const std::string gt_dir = (fs::path(options.out_dir) / "gt").string();
  MakeDirectories(gt_dir);
  std::map<int, SweepGt> gt;
  std::vector<int> missing;
  // A cached calibration is kept only for the same config, the same rig calibration it was computed
  // through (a calibration folder is a path: its contents may have been recalibrated) and the same true
  // placement (the rig's code, its seeds, may have placed the object elsewhere since).
  SweepRig probe(config, cal, {}, {});
  const Json cal_used = {{"T_flange_cam_hand", PoseToJson(cal.T_flange_cam_hand)},
                         {"T_base_table", PoseToJson(cal.T_base_table)},
                         {"encoder_offset_rad", cal.encoder_offset_rad}};
  for (int obj : config.objects) {
    const std::string path = (fs::path(gt_dir) / ("obj_" + std::to_string(obj) + ".json")).string();
    if (FileExists(path)) {
      try {
        const Json j = Json::parse(ReadFileToString(path));
        const Pose cached_true = PoseFromJson(j.at("T_table_obj_true"), path, "T_table_obj_true");
        const Pose now_true = probe.TruePlacement(obj);
        if (j.at("config_hash").get<std::string>() == config.hash && j.value("calibration", Json()) == cal_used &&
            (cached_true.matrix() - now_true.matrix()).cwiseAbs().maxCoeff() < 1e-6) {
          gt[obj] = {PoseFromJson(j.at("T_table_obj_calibrated"), path, "T_table_obj_calibrated"), cached_true,
                     j.at("rms_mm").get<double>()};
          continue;
        }
      } catch (const std::exception&) {
      }
    }
    missing.push_back(obj);
  }
  std::mutex mu;
  std::exception_ptr failure;
  std::atomic<size_t> next_obj{0};
  auto gt_worker = [&]() {
    try {
      SweepRig rig(config, cal, {}, {});
      for (size_t n = next_obj++; n < missing.size(); n = next_obj++) {
        const int obj = missing[n];
        const std::vector<PlacementView> views = rig.PlacementViews(obj);
        const PointCloud model = SampleSurfaceUniform(rig.world().Model(obj).mesh, 20000, ProtocolSeed(config.seed, RigStream::kModelSample, obj));
        const Pose nominal = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0.5 * rig.world().object_set().Lookup(obj).size_mm.z()});
        const PlacementResult pl =
            CalibratePlacement(views, model, nominal, cal.T_flange_cam_hand, cal.T_base_table, cal.encoder_offset_rad);
        const SweepGt g{pl.T_table_obj, rig.placed()[0].T_placement, pl.stats.rms};
        const Json j = {{"config_hash", config.hash},
                        {"calibration", cal_used},
                        {"T_table_obj_calibrated", PoseToJson(g.T_table_obj_calibrated)},
                        {"T_table_obj_true", PoseToJson(g.T_table_obj_true)},
                        {"rms_mm", g.rms_mm},
                        {"views", views.size()}};
        WriteFileAtomic((fs::path(gt_dir) / ("obj_" + std::to_string(obj) + ".json")).string(), j.dump(1) + "\n");
        std::lock_guard<std::mutex> lock(mu);
        gt[obj] = g;
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!failure) failure = std::current_exception();
    }
  };
  std::vector<std::thread> gpool;
  for (int t = 0; t < std::min<int>(options.threads, static_cast<int>(missing.size())); ++t) gpool.emplace_back(gt_worker);
  for (std::thread& t : gpool) t.join();
  if (failure) std::rethrow_exception(failure);
  return gt;
}

}  // namespace dlppf
