// Renderer exactness (analytic plane and sphere), labels, amodal renders and RGB shading.
#include "src/sim/renderer.h"

#include <gtest/gtest.h>

#include "tests/sim/test_meshes.h"

#include <cmath>

#include "src/sim/render_scene.h"

namespace dlppf {
namespace {

using testing_util::Quad;

const PinholeIntrinsics kK{160, 120, 150.0, 150.0, 79.5, 59.5};

TEST(RendererTest, TiltedPlaneMatchesAnalyticDepth) {
  RenderScene scene;
  const int quad = scene.AddMesh(Quad(5000));
  // Plane through (0, 0, 800) with normal tilted 30 degrees about x, in the camera frame (= world).
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitX()).toRotationMatrix();
  scene.AddInstance(quad, MakePose(R, {0, 0, 800}), 7);
  const RenderedFrame f = Render(scene, kK, Pose::Identity());
  const Eigen::Vector3d n = R.col(2);
  double max_err = 0;
  for (int v = 0; v < kK.height; ++v) {
    for (int u = 0; u < kK.width; ++u) {
      const Eigen::Vector3d ray((u - kK.cx) / kK.fx, (v - kK.cy) / kK.fy, 1.0);
      const double z = n.dot(Eigen::Vector3d(0, 0, 800)) / n.dot(ray);  // Z of the ray-plane hit
      ASSERT_GT(f.depth.at(u, v), 0.0f);
      max_err = std::max(max_err, std::abs(f.depth.at(u, v) - z));
      EXPECT_EQ(f.label.at(u, v), 7);
    }
  }
  EXPECT_LT(max_err, 1e-3);
}

TEST(RendererTest, SphereMatchesAnalyticDepth) {
  RenderScene scene;
  const int s = scene.AddSphere(60.0, Material{});
  const Eigen::Vector3d c(10, -5, 500);
  scene.AddInstance(s, MakePose(Eigen::Matrix3d::Identity(), c), 1);
  const RenderedFrame f = Render(scene, kK, Pose::Identity());
  double max_err = 0;
  int hits = 0, expected_hits = 0;
  for (int v = 0; v < kK.height; ++v) {
    for (int u = 0; u < kK.width; ++u) {
      const Eigen::Vector3d ray((u - kK.cx) / kK.fx, (v - kK.cy) / kK.fy, 1.0);
      // |t ray - c| = r  ->  a t^2 - 2 b t + (|c|^2 - r^2) = 0
      const double a = ray.squaredNorm(), b = ray.dot(c), disc = b * b - a * (c.squaredNorm() - 3600.0);
      if (disc < 1e-3 * a) continue;  // skip pixels grazing the silhouette
      ++expected_hits;
      const double t = (b - std::sqrt(disc)) / a;
      if (f.depth.at(u, v) > 0) {
        ++hits;
        max_err = std::max(max_err, std::abs(f.depth.at(u, v) - t));
        EXPECT_NEAR(f.cos_incidence.at(u, v), std::abs((t * ray - c).normalized().dot(ray.normalized())), 1e-3);
      }
    }
  }
  EXPECT_EQ(hits, expected_hits);
  EXPECT_LT(max_err, 1e-3);
}

TEST(RendererTest, AmodalRenderIgnoresOccluders) {
  RenderScene scene;
  const int s = scene.AddSphere(40.0, Material{});
  const int back = scene.AddInstance(s, MakePose(Eigen::Matrix3d::Identity(), {0, 0, 600}), 0);
  scene.AddInstance(s, MakePose(Eigen::Matrix3d::Identity(), {0, 0, 400}), 1);  // in front
  const RenderedFrame f = Render(scene, kK, Pose::Identity());
  EXPECT_EQ(f.label.at(80, 60), 1);
  EXPECT_NEAR(f.depth.at(80, 60), 360.0, 0.2);  // pixel centre 0.5 px off the axis
  const DepthImage amodal = RenderInstanceDepth(scene, back, kK, Pose::Identity());
  EXPECT_NEAR(amodal.at(80, 60), 560.0, 0.2);
  // A window limits the cast pixels.
  const DepthImage win = RenderInstanceDepth(scene, back, kK, Pose::Identity(), {0, 0, 75, 120});
  EXPECT_EQ(win.at(80, 60), 0.0f);
  EXPECT_GT(win.at(72, 60), 0.0f);
  const auto w = ProjectedWindow({-40, -40, -40}, {40, 40, 40}, scene.InstancePose(back), kK);
  EXPECT_LE(w[0], 80 - 10);
  EXPECT_GE(w[2], 80 + 10);
}

TEST(RendererTest, LambertShadingAndVertexColours) {
  RenderScene scene;
  TriangleMesh q = Quad(1000);
  q.colors.assign(4, {200, 100, 50});
  scene.AddInstance(scene.AddMesh(q), MakePose(Eigen::Matrix3d::Identity(), {0, 0, 1000}), 0);
  RenderOptions o;
  o.light.position_world = {0, 0, 0};  // at the camera: n . l = 1 at the centre
  o.light.ambient = 0.2;
  o.light.diffuse = 0.8;
  const RenderedFrame f = Render(scene, kK, Pose::Identity(), o);
  EXPECT_NEAR(f.rgb.at(80, 60, 0), 200, 1);
  EXPECT_NEAR(f.rgb.at(80, 60, 1), 100, 1);
  EXPECT_NEAR(f.rgb.at(80, 60, 2), 50, 1);
  EXPECT_LT(f.rgb.at(0, 0, 0), f.rgb.at(80, 60, 0));  // farther from the light axis: darker
  // Moving an instance changes the render after the implicit re-commit.
  scene.SetInstancePose(0, MakePose(Eigen::Matrix3d::Identity(), {0, 0, 500}));
  EXPECT_NEAR(Render(scene, kK, Pose::Identity(), o).depth.at(80, 60), 500.0, 1e-3);
  scene.SetInstanceEnabled(0, false);
  EXPECT_EQ(Render(scene, kK, Pose::Identity(), o).depth.at(80, 60), 0.0f);
}

}  // namespace
}  // namespace dlppf
