// Built by tests/install/run.sh against an install tree: the duck of the catalogue (dlppf::objects),
// its PPF model (dlppf::ppf), and the pose of a moved copy of its surface recovered within 1 mm / 1 deg.
#include <cmath>
#include <cstdio>

#include "datasets/objects/catalogue.h"
#include "src/core/mesh.h"
#include "src/ppf/ppf.h"

int main() {
  const dlppf::ObjectModel duck = dlppf::BuildCatalogueObject(3, 3.0);
  const dlppf::PpfModel model = dlppf::BuildPpfModel(duck.mesh);
  const dlppf::Pose T_cam_obj = dlppf::MakePose(
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(), {20, -10, 400});
  const dlppf::PointCloud scene =
      dlppf::TransformPointCloud(dlppf::SampleSurfaceUniform(duck.mesh, 20000, 7), T_cam_obj);
  const dlppf::PpfResult r = dlppf::MatchPpf(model, scene);
  if (r.poses.empty()) return 1;
  const dlppf::Pose& est = r.poses[0].T_cam_obj;
  const double t_mm = (est.translation() - T_cam_obj.translation()).norm();
  const double r_deg = dlppf::RotationAngleBetween(est.linear(), T_cam_obj.linear()) * 180 / M_PI;
  std::printf("duck: %.3f mm, %.3f deg\n", t_mm, r_deg);
  return t_mm < 1.0 && r_deg < 1.0 ? 0 : 2;
}
