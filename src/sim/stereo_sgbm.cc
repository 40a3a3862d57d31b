#include "src/sim/stereo_sgbm.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "src/core/error.h"
#include "src/sim/renderer.h"

namespace dlppf {

std::string SgbmStereoOptions::Check() const {
  if (!(dot_density > 0 && dot_density < 1)) return "dot_density must be in (0, 1)";
  if (!(dot_contrast > 0 && dot_contrast <= 1)) return "dot_contrast must be in (0, 1]";
  if (!(ir_noise_sigma >= 0)) return "ir_noise_sigma must be >= 0";
  if (block_size < 3 || block_size > 21 || block_size % 2 == 0) return "block_size must be odd in [3, 21]";
  if (uniqueness_ratio < 0 || uniqueness_ratio > 100) return "uniqueness_ratio must be in [0, 100]";
  return "";
}

SgbmStereoResult SimulateStereoSgbm(const RenderScene& scene, const StereoDepthModel& model, const Pose& T_world_cam,
                                    uint64_t seed, const SgbmStereoOptions& opt) {
  std::string problem = model.Check();
  if (problem.empty()) problem = opt.Check();
  if (!problem.empty()) ThrowError("", "SimulateStereoSgbm", problem);
  const PinholeIntrinsics& K = model.intrinsics;
  // The projector: a random-dot pattern at half the imager resolution (dots of about two pixels, so
  // that both imagers resolve them), seen from the left imager's centre and sampled bilinearly.
  const int pw = K.width / 2, ph = K.height / 2;
  const PinholeIntrinsics P = K.Scaled(0.5);
  std::vector<float> pattern(static_cast<size_t>(pw) * ph);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (float& p : pattern) p = uni(rng) < opt.dot_density ? 1.0f : 0.0f;
  auto sample = [&](double x, double y) {
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    if (x0 < 0 || y0 < 0 || x0 + 1 >= pw || y0 + 1 >= ph) return 0.0;
    const double fx = x - x0, fy = y - y0;
    auto at = [&](int xx, int yy) { return static_cast<double>(pattern[static_cast<size_t>(yy) * pw + xx]); };
    return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) + fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
  };
  const Pose T_world_right = T_world_cam * MakePose(Eigen::Matrix3d::Identity(), {model.baseline_mm, 0, 0});
  const Pose T_cam_world = T_world_cam.inverse();

  auto render_ir = [&](const Pose& T_world_eye, Image<uint8_t>* out) {
    RenderOptions o;
    o.render_rgb = false;
    const RenderedFrame f = Render(scene, K, T_world_eye, o);
    *out = Image<uint8_t>(K.width, K.height);
    std::normal_distribution<double> noise(0.0, opt.ir_noise_sigma);
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        double value = 0.0;
        const double z = f.depth.at(u, v);
        if (z > 0) {
          const Eigen::Vector3d p_world = T_world_eye * K.Backproject(u, v, z);
          const Eigen::Vector3d p_proj = T_cam_world * p_world;
          // Ambient IR (Lambert-like falloff with incidence) plus the projected dot if the projector sees it.
          value = 0.25 * f.cos_incidence.at(u, v);
          if (p_proj.z() > 0) {
            const Eigen::Vector2d q = P.Project(p_proj);
            const double dot = sample(q.x(), q.y());
            if (dot > 0) {
              const Eigen::Vector3d to_proj = T_world_cam.translation() - p_world;
              const double len = to_proj.norm();
              if (!scene.Occluded(p_world, to_proj, std::max(0.5, 1e-3 * len) / len, 1.0 - 1e-6)) {
                value += opt.dot_contrast * dot * f.cos_incidence.at(u, v);
              }
            }
          }
        }
        value = 255.0 * std::min(1.0, value) + noise(rng);
        out->at(u, v) = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
      }
    }
  };
  SgbmStereoResult r;
  render_ir(T_world_cam, &r.left_ir);
  render_ir(T_world_right, &r.right_ir);

  const int num_disp = static_cast<int>(std::ceil(model.max_disparity_px / 16.0)) * 16;
  const int w = opt.block_size;
  cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(0, num_disp, w, 8 * w * w, 32 * w * w, 1, 63,
                                                        opt.uniqueness_ratio, 100, 2, cv::StereoSGBM::MODE_SGBM);
  const cv::Mat left(K.height, K.width, CV_8U, r.left_ir.data.data());
  const cv::Mat right(K.height, K.width, CV_8U, r.right_ir.data.data());
  // cv::StereoSGBM leaves the first numDisparities columns unmatched; pad both images on the left so that
  // only the physically unseen band (f B / Z wide) stays empty, as on the real sensor.
  cv::Mat left_pad, right_pad, disp_pad;
  cv::copyMakeBorder(left, left_pad, 0, 0, num_disp, 0, cv::BORDER_CONSTANT, 0);
  cv::copyMakeBorder(right, right_pad, 0, 0, num_disp, 0, cv::BORDER_CONSTANT, 0);
  sgbm->compute(left_pad, right_pad, disp_pad);
  const cv::Mat disp16 = disp_pad.colRange(num_disp, num_disp + K.width);
  r.depth.depth = DepthImage(K.width, K.height);
  r.depth.disparity = Image<float>(K.width, K.height);
  const double fB = K.fx * model.baseline_mm;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const double d = disp16.at<int16_t>(v, u) / 16.0;
      if (!(d > 0)) continue;
      const double z = fB / d;
      if (z < model.MinZ() || z > model.max_z_mm) continue;
      r.depth.depth.at(u, v) = static_cast<float>(z);
      r.depth.disparity.at(u, v) = static_cast<float>(d);
    }
  }
  return r;
}

}  // namespace dlppf
