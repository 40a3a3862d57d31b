#include "src/sim/sensors.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include "src/core/error.h"

namespace dlppf {

std::string StereoDepthModel::Check() const {
  const std::string k = intrinsics.Check();
  if (!k.empty()) return k;
  if (!(baseline_mm > 0)) return "baseline_mm must be positive";
  if (!(subpixel_sigma_px >= 0)) return "subpixel_sigma_px must be >= 0";
  if (!(disparity_step_px >= 0)) return "disparity_step_px must be >= 0";
  if (!(max_disparity_px > 0)) return "max_disparity_px must be positive";
  if (!(max_z_mm > MinZ())) return "max_z_mm must exceed min-Z";
  if (!(min_cos_incidence >= 0 && min_cos_incidence < 1)) return "min_cos_incidence must be in [0, 1)";
  if (!(edge_jump_ratio > 0)) return "edge_jump_ratio must be positive";
  if (!(edge_dropout_prob >= 0 && flying_pixel_prob >= 0 && edge_dropout_prob + flying_pixel_prob <= 1))
    return "edge_dropout_prob + flying_pixel_prob must be in [0, 1]";
  return "";
}

StereoDepthModel D435Depth(D435Mode mode) {
  StereoDepthModel m;
  const double f848 = 424.0 / std::tan(87.0 / 2.0 * M_PI / 180.0);  // 447 px at 480 rows
  int w = 848, h = 480;
  switch (mode) {
    case D435Mode::k848x480: w = 848; h = 480; break;
    case D435Mode::k640x480: w = 640; h = 480; break;
    case D435Mode::k424x240: w = 424; h = 240; break;
    case D435Mode::k320x240: w = 320; h = 240; break;
  }
  const double f = f848 * h / 480.0;
  m.name = "D435 " + std::to_string(w) + "x" + std::to_string(h);
  m.intrinsics = {w, h, f, f, (w - 1) / 2.0, (h - 1) / 2.0};
  m.baseline_mm = 50.0;
  m.subpixel_sigma_px = 0.08;
  m.max_disparity_px = 126.0;
  m.max_z_mm = 10000.0;
  return m;
}

PinholeIntrinsics RcVisardColor() {
  const double f = 640.0 / std::tan(30.5 * M_PI / 180.0);  // 1087 px
  return {1280, 960, f, f, 639.5, 479.5};
}

StereoDepthModel RcVisardDepth(RcVisardMode mode) {
  StereoDepthModel m;
  const double scale = mode == RcVisardMode::k640x480 ? 0.5 : 0.25;
  m.name = mode == RcVisardMode::k640x480 ? "rc_visard 65 640x480" : "rc_visard 65 320x240";
  m.intrinsics = RcVisardColor().Scaled(scale);
  m.baseline_mm = 65.0;
  m.subpixel_sigma_px = 0.25;   // d_eps, the manual's typical calibration + matching error
  m.disparity_step_px = 1.0 / 16.0;
  // Range 0.2 m to infinity (manual): the disparity search covers f B / 200 mm.
  m.max_disparity_px = m.intrinsics.fx * m.baseline_mm / 200.0;
  m.max_z_mm = 5000.0;
  m.min_cos_incidence = 0.2;
  return m;
}

namespace {
uint64_t Mix(uint64_t a, uint64_t b) {
  uint64_t z = a + 0x9E3779B97F4A7C15ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
}  // namespace

SensorDepth ApplyStereoModel(const RenderedFrame& ideal, const RenderScene& scene, const StereoDepthModel& m,
                             uint64_t seed, int threads) {
  const std::string problem = m.Check();
  if (!problem.empty()) ThrowError("", "StereoDepthModel " + m.name, problem);
  const PinholeIntrinsics& K = m.intrinsics;
  if (ideal.depth.width != K.width || ideal.depth.height != K.height) {
    ThrowError("", "ApplyStereoModel", "the ideal render must use the model's intrinsics");
  }
  const_cast<RenderScene&>(scene).Commit();
  SensorDepth out;
  out.depth = DepthImage(K.width, K.height);
  out.disparity = Image<float>(K.width, K.height);
  const double fB = K.fx * m.baseline_mm;
  const double min_z = m.MinZ();
  const Eigen::Matrix3d R = ideal.T_world_cam.linear();
  const Eigen::Vector3d o = ideal.T_world_cam.translation();
  const Eigen::Vector3d right_world = ideal.T_world_cam * Eigen::Vector3d(m.baseline_mm, 0, 0);
  const DepthImage& Z = ideal.depth;

  auto row = [&](int v) {
    std::mt19937_64 rng(Mix(seed, static_cast<uint64_t>(v)));
    std::normal_distribution<double> gauss(0.0, 1.0);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (int u = 0; u < K.width; ++u) {
      // Draw the pixel's random numbers first so every pixel consumes the same amount of the stream.
      const double g = gauss(rng), r_edge = uni(rng), r_mix = uni(rng);
      double z = Z.at(u, v);
      if (!(z > 0)) continue;
      if (z < min_z || z > m.max_z_mm) continue;
      if (ideal.cos_incidence.at(u, v) < m.min_cos_incidence) continue;
      // The second imager must see the point: inside its image (band on the left edge) and unoccluded.
      const double u_right = u - fB / z;
      if (u_right < -0.5) continue;
      if (m.occlusion_shadows) {
        const Eigen::Vector3d p = o + z * (R * Eigen::Vector3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0));
        const Eigen::Vector3d to_right = right_world - p;
        const double len = to_right.norm();
        const double eps = std::max(0.5, 1e-3 * z) / len;  // leave the surface the ray starts on
        if (scene.Occluded(p, to_right, eps, 1.0 - 1e-6)) continue;
      }
      // Depth discontinuity within one pixel: dropout or a flying pixel between the two surfaces.
      double z_far = 0.0;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int x = u + du[k], y = v + dv[k];
        if (!Z.Contains(x, y)) continue;
        const double zn = Z.at(x, y);
        const double other = zn > 0 ? zn : m.max_z_mm;  // a hole next to the surface is a jump too
        if (std::abs(other - z) > m.edge_jump_ratio * z && other > z_far) z_far = other;
      }
      if (z_far > 0) {
        if (r_edge < m.edge_dropout_prob) continue;
        if (r_edge < m.edge_dropout_prob + m.flying_pixel_prob && z_far < m.max_z_mm) {
          z += (0.15 + 0.7 * r_mix) * (z_far - z);
        }
      }
      double d = fB / z + m.subpixel_sigma_px * g;
      if (m.disparity_step_px > 0) d = std::round(d / m.disparity_step_px) * m.disparity_step_px;
      if (!(d > 0) || d > m.max_disparity_px) continue;
      const double z_meas = fB / d;
      if (z_meas > m.max_z_mm) continue;
      out.depth.at(u, v) = static_cast<float>(z_meas);
      out.disparity.at(u, v) = static_cast<float>(d);
    }
  };
  int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  n = std::max(1, std::min(n, K.height));
  std::vector<std::thread> pool;
  for (int k = 0; k < n; ++k) {
    pool.emplace_back([&, k]() {
      for (int v = k; v < K.height; v += n) row(v);
    });
  }
  for (auto& t : pool) t.join();
  return out;
}

}  // namespace dlppf
