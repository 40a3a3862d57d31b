#include "src/sim/sensors.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <thread>
#include <utility>
#include <vector>

#include "src/core/depth_filter.h"
#include "src/core/error.h"
#include "src/core/seed.h"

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
  if (decimation < 1 || decimation > 8) return "decimation must be in [1, 8] (librealsense's filter magnitude)";
  return "";
}

PinholeIntrinsics StereoDepthModel::OutputIntrinsics() const { return DecimatedIntrinsics(intrinsics, decimation); }

PinholeIntrinsics StereoDepthModel::RegisteredRgb(int rgb_scale) const {
  return intrinsics.Scaled(static_cast<double>(rgb_scale) / decimation);
}

StereoDepthModel D435Depth(D435Mode mode) {
  StereoDepthModel m;
  const double f848 = 424.0 / std::tan(87.0 / 2.0 * M_PI / 180.0);  // 447 px at 480 rows
  int w = 848, h = 480;
  switch (mode) {
    case D435Mode::k848x480: w = 848; h = 480; break;
    case D435Mode::k640x480: w = 640; h = 480; break;
    case D435Mode::k424x240: w = 424; h = 240; break;
    // Not a mode of the sensor: 640x480 measured, then librealsense's decimation filter at its default
    // magnitude 2 (on by default in the RealSense Viewer and the ROS wrapper).
    case D435Mode::k320x240: w = 640; h = 480; m.decimation = 2; break;
  }
  const double f = f848 * h / 480.0;
  m.name = "D435 " + std::to_string(w) + "x" + std::to_string(h) +
           (m.decimation > 1 ? " decimated x" + std::to_string(m.decimation) : std::string());
  m.intrinsics = {w, h, f, f, (w - 1) / 2.0, (h - 1) / 2.0};
  m.baseline_mm = 50.0;
  m.subpixel_sigma_px = 0.08;
  m.max_disparity_px = 126.0;
  m.max_z_mm = 10000.0;
  return m;
}

namespace {
constexpr std::pair<const char*, D435Mode> kD435ModeNames[] = {{"848x480", D435Mode::k848x480},
                                                               {"640x480", D435Mode::k640x480},
                                                               {"424x240", D435Mode::k424x240},
                                                               {"320x240", D435Mode::k320x240}};
}  // namespace

bool D435ModeFromName(const std::string& name, D435Mode* mode) {
  for (const auto& [n, m] : kD435ModeNames) {
    if (name == n) {
      *mode = m;
      return true;
    }
  }
  return false;
}

const char* D435ModeName(D435Mode mode) {
  for (const auto& [n, m] : kD435ModeNames)
    if (m == mode) return n;
  return "?";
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
// A small, fast and fully specified random stream (xoshiro256+, Blackman and Vigna 2018) with uniform
// and Box-Muller normal variates: the sensor model draws one normal per pixel, and its output must not
// depend on a standard library's distribution implementation.
class PixelRng {
 public:
  explicit PixelRng(uint64_t seed) {
    for (uint64_t& w : s_) w = seed = SplitMix64At(seed, 0x5EED);
  }
  double Uniform() {  // [0, 1)
    const uint64_t r = s_[0] + s_[3];
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = (s_[3] << 45) | (s_[3] >> 19);
    return static_cast<double>(r >> 11) * 0x1.0p-53;
  }
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - Uniform(), u2 = Uniform();
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 2.0 * M_PI * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};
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

  // Pass 1 per row: everything but the shadow test; pass 2: shadow rays towards the second imager in
  // packets, then noise and quantisation.
  auto row = [&](int v) {
    PixelRng rng(SplitMix64At(seed, static_cast<uint64_t>(v)));
    std::vector<int> candidates;
    std::vector<double> z_candidate, noise;
    candidates.reserve(K.width);
    for (int u = 0; u < K.width; ++u) {
      double z = Z.at(u, v);
      if (!(z > 0)) continue;
      if (z < min_z || z > m.max_z_mm) continue;
      if (ideal.cos_incidence.at(u, v) < m.min_cos_incidence) continue;
      // The second imager must see the point: inside its image (the band on the left edge) ...
      const double u_right = u - fB / z;
      if (u_right < -0.5) continue;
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
      double z_meas = z;
      if (z_far > 0) {
        const double r_edge = rng.Uniform(), r_mix = rng.Uniform();
        if (r_edge < m.edge_dropout_prob) continue;
        if (r_edge < m.edge_dropout_prob + m.flying_pixel_prob && z_far < m.max_z_mm) {
          z_meas += (0.15 + 0.7 * r_mix) * (z_far - z);
        }
      }
      candidates.push_back(u);
      z_candidate.push_back(z_meas);
      noise.push_back(rng.Normal());
    }
    // ... and unoccluded: the segment from the surface point to the second imager's centre is free.
    std::vector<char> visible(candidates.size(), 1);
    if (m.occlusion_shadows && !m.occlusion_ray_cast) {
      // Right-to-left sweep keeping the smallest second-image column of the pixels to the right.
      std::vector<double> min_right(K.width + 1, std::numeric_limits<double>::infinity());
      for (int u = K.width - 1; u >= 0; --u) {
        const double z = Z.at(u, v);
        const double x_r = z > 0 ? u - fB / z : std::numeric_limits<double>::infinity();
        min_right[u] = std::min(min_right[u + 1], x_r);
      }
      for (size_t i = 0; i < candidates.size(); ++i) {
        const int u = candidates[i];
        visible[i] = min_right[u + 1] > u - fB / Z.at(u, v) + 1e-6;
      }
    }
    if (m.occlusion_shadows && m.occlusion_ray_cast) {
      constexpr int P = RenderScene::kPacket;
      Eigen::Vector3d origins[P], dirs[P];
      double t0[P], t1[P];
      bool occ[P];
      for (size_t i0 = 0; i0 < candidates.size(); i0 += P) {
        const int n = static_cast<int>(std::min<size_t>(P, candidates.size() - i0));
        for (int k = 0; k < n; ++k) {
          const int u = candidates[i0 + k];
          const double z = Z.at(u, v);
          origins[k] = o + z * (R * Eigen::Vector3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0));
          dirs[k] = right_world - origins[k];
          const double len = dirs[k].norm();
          t0[k] = std::max(0.5, 1e-3 * z) / len;  // leave the surface the ray starts on
          t1[k] = 1.0 - 1e-6;
        }
        scene.OccludedPacket(origins, dirs, t0, t1, n, occ);
        for (int k = 0; k < n; ++k) visible[i0 + k] = !occ[k];
      }
    }
    for (size_t i = 0; i < candidates.size(); ++i) {
      if (!visible[i]) continue;
      const int u = candidates[i];
      double d = fB / z_candidate[i] + m.subpixel_sigma_px * noise[i];
      if (m.disparity_step_px > 0) d = std::round(d / m.disparity_step_px) * m.disparity_step_px;
      if (!(d > 0) || d > m.max_disparity_px) continue;
      const double z_out = fB / d;
      if (z_out > m.max_z_mm) continue;
      out.depth.at(u, v) = static_cast<float>(z_out);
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

namespace {

// A square of half-width `half` in the plane z (normal +z; the renderer turns normals to the viewer).
TriangleMesh SquareMesh(float half, float z) {
  TriangleMesh m;
  m.vertices = {{-half, -half, z}, {half, -half, z}, {half, half, z}, {-half, half, z}};
  m.normals.assign(4, Eigen::Vector3f(0, 0, 1));
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

}  // namespace

PlaneNoise MeasurePlaneNoise(const StereoDepthModel& model, double z_mm, int frames, uint64_t seed) {
  if (frames < 1) ThrowError("", "MeasurePlaneNoise", "frames must be >= 1");
  RenderScene scene(/*high_quality_bvh=*/false);
  // 10 z wide: fills the view.
  scene.AddInstance(scene.AddMesh(SquareMesh(static_cast<float>(10.0 * z_mm), 0.0f)),
                    MakePose(Eigen::Matrix3d::Identity(), {0, 0, z_mm}), 0);
  RenderOptions geometry;
  geometry.render_rgb = false;
  const RenderedFrame ideal = Render(scene, model.intrinsics, Pose::Identity(), geometry);
  PlaneNoise r;
  r.z_mm = z_mm;
  r.law_mm = model.DepthRms(z_mm);
  double s[2] = {0, 0}, s2[2] = {0, 0};
  size_t n[2] = {0, 0};
  auto add = [&](int k, const DepthImage& d) {
    for (float v : d.data) {
      if (!(v > 0)) continue;
      const double e = v - z_mm;
      s[k] += e;
      s2[k] += e * e;
      ++n[k];
    }
  };
  for (int i = 0; i < frames; ++i) {
    const SensorDepth m = ApplyStereoModel(ideal, scene, model, seed + static_cast<uint64_t>(i));
    add(0, m.depth);
    add(1, DecimateDepth(m.depth, model.decimation));
  }
  auto stdev = [&](int k) { return n[k] ? std::sqrt(std::max(0.0, s2[k] / n[k] - (s[k] / n[k]) * (s[k] / n[k]))) : 0.0; };
  r.measured_mm = stdev(0);
  r.output_mm = stdev(1);
  r.output_bias_mm = n[1] ? s[1] / n[1] : 0.0;
  r.measured_pixels = n[0];
  r.output_pixels = n[1];
  return r;
}

NormalsView RenderNormalsView(const StereoDepthModel& model, const TriangleMesh& object, double distance_mm,
                              uint64_t seed) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity()), hi = -lo;
  for (const Eigen::Vector3f& v : object.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  if (object.vertices.empty()) ThrowError("", "RenderNormalsView", "the object mesh is empty");
  RenderScene scene(/*high_quality_bvh=*/false);
  scene.AddInstance(scene.AddMesh(SquareMesh(3000.0f, lo.z())), Pose::Identity(), 0);
  scene.AddInstance(scene.AddMesh(object), Pose::Identity(), 1);
  scene.Commit();
  const double tilt = 30.0 * M_PI / 180.0;
  const Eigen::Vector3d top(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), hi.z());
  const Pose T_obj_cam = LookAt(top + distance_mm * Eigen::Vector3d(0, -std::sin(tilt), std::cos(tilt)), top, {1, 0, 0});
  RenderOptions geometry;
  geometry.render_rgb = false;
  const RenderedFrame ideal = Render(scene, model.intrinsics, T_obj_cam, geometry);
  const SensorDepth measured = ApplyStereoModel(ideal, scene, model, seed);
  NormalsView v;
  v.K = model.OutputIntrinsics();
  v.cloud = DepthToPointCloud(DecimateDepth(measured.depth, model.decimation), v.K, /*organized=*/true);
  RenderOptions truth = geometry;
  truth.render_normals = true;
  const RenderedFrame t = Render(scene, v.K, T_obj_cam, truth);
  v.truth = t.normal_cam;
  v.label = t.label;
  return v;
}

NormalsError MedianNormalError(const NormalsView& view, const std::vector<Eigen::Vector3f>& normals) {
  if (normals.size() != view.cloud.points.size()) ThrowError("", "MedianNormalError", "one normal per cloud point is needed");
  std::vector<double> err[2];
  size_t measured = 0, with_normal = 0;
  for (int y = 0; y < view.K.height; ++y) {
    for (int x = 0; x < view.K.width; ++x) {
      const size_t i = static_cast<size_t>(y) * view.K.width + x;
      const int label = view.label.at(x, y);
      if (!view.cloud.points[i].allFinite() || label < 0 || label > 1) continue;
      ++measured;
      if (!normals[i].allFinite()) continue;
      ++with_normal;
      const Eigen::Vector3d t(view.truth.at(x, y, 0), view.truth.at(x, y, 1), view.truth.at(x, y, 2));
      const double c = std::abs(t.normalized().dot(normals[i].cast<double>().normalized()));
      err[label].push_back(std::acos(std::min(1.0, c)) * 180.0 / M_PI);
    }
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  NormalsError e;
  e.table_deg = median(err[0]);
  e.object_deg = median(err[1]);
  e.with_normal = measured ? static_cast<double>(with_normal) / measured : 0.0;
  return e;
}

}  // namespace dlppf
