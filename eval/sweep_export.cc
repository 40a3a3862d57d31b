// The sweep's top views as a BOP split (`dlppf sweep --export-top`): what an outside detector (the
// paper's Mask R-CNN) runs on, with the very seeds of the sweep's samples.
#include <filesystem>

#include "datasets/bop.h"
#include "datasets/bop_dataset.h"
#include "datasets/bop_images.h"
#include "datasets/objects/catalogue.h"
#include "datasets/objects/object_set.h"
#include "eval/sweep_rig.h"
#include "src/core/error.h"

namespace dlppf {

namespace fs = std::filesystem;

size_t ExportSweepTopViews(const SweepConfig& config, bool quick, const std::string& out_dir) {
  if (const std::string e = config.Check(); !e.empty()) ThrowError(config.path, "", e);
  const RigLayout layout;
  const RigCalibration cal = LoadSweepCalibration(config, layout);
  const int P = config.MaxRepeats(quick), P_full = config.MaxRepeats(false);
  const fs::path work = out_dir + ".partial";
  std::error_code ec;
  fs::remove_all(work, ec);
  MakeDirectories(work.string());
  ObjectSet::Get(config.object_set).Export(work.string(), CatalogueOptions(), config.objects);
  const BopPaths paths(work.string());
  SweepRig rig(config, cal, {}, {});
  size_t n = 0;
  PinholeIntrinsics K;
  for (int obj : config.objects) {
    SceneCameras cams;
    SceneGt gt;
    SceneGtInfo gt_info;
    for (int step = 0; step < config.steps; ++step)
      for (int rep = 0; rep < P; ++rep) {
        const SampleKey k{obj, step, rep};
        bool any = false;
        for (const SweepConfiguration& c : config.configurations)
          any |= (!quick || c.in_quick) && c.locate != SweepLocate::kNone && Applies(c, k, quick);
        if (!any) continue;
        const int im_id = step * P_full + rep;
        std::vector<GtInstance> g;
        std::vector<GtInfo> info;
        const RgbdFrame top = rig.CaptureTop(k, nullptr, &g, &info);
        WriteRgb(paths.RgbPath("test_top", obj, im_id), top.rgb);
        SceneCamera sc;
        sc.cam_K = top.K.K();
        sc.depth_scale = 1.0;
        const Pose T_cam_base = layout.T_base_cam_top.inverse();
        sc.cam_R_w2c = T_cam_base.linear();
        sc.cam_t_w2c = T_cam_base.translation();
        cams[im_id] = sc;
        gt[im_id] = g;
        gt_info[im_id] = info;
        K = top.K;
        ++n;
      }
    if (cams.empty()) continue;
    WriteSceneCameras(paths.SceneCameraJson("test_top", obj), cams);
    WriteSceneGt(paths.SceneGtJson("test_top", obj), gt);
    WriteSceneGtInfo(paths.SceneGtInfoJson("test_top", obj), gt_info);
  }
  Require(n > 0, config.path, "configurations", "no configuration locates the target: no top views to export");
  CameraInfo ci;
  ci.intrinsics = K;
  ci.depth_scale = 1.0;
  WriteCameraInfo(paths.SplitCameraJson("test_top"), ci);
  const fs::path old = out_dir + ".old";
  fs::remove_all(old, ec);
  if (fs::exists(out_dir)) fs::rename(out_dir, old);
  fs::rename(work, out_dir);
  fs::remove_all(old, ec);
  return n;
}

}  // namespace dlppf
