// dlppf render: a quick look at a model.
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "datasets/bop_images.h"
#include "src/core/error.h"
#include "src/core/ply.h"
#include "src/sim/render_scene.h"
#include "src/sim/renderer.h"
#include "tools/dlppf/args.h"
#include "tools/dlppf/commands.h"

namespace dlppf {
namespace {

constexpr const char* kHelp =
    "usage: dlppf render --model PLY --out PNG [--pose \"R11 ... R33 t1 t2 t3\"] [--distance MM]\n"
    "                    [--size WxH] [--focal PX] [--depth-out PNG]\n\n"
    "Renders a mesh (Lambertian RGB, Embree ray casting) for a quick look. Without --pose the model is\n"
    "seen from a three-quarter view above at --distance (default 2.5 x its diameter). --pose gives\n"
    "T_cam_obj as BOP does: R row-major (9 numbers), then t in mm.\n\n"
    "  --size WxH       image size (default 640x480)\n"
    "  --focal PX       focal length (default 600)\n"
    "  --depth-out PNG  also write the depth as a 16-bit PNG in 0.1 mm\n";

}  // namespace

int RunRender(const std::vector<std::string>& argv) {
  int code = 0;
  if (HelpRequested(argv, kHelp, &code)) return code;
  const Args a(argv, {"model", "out", "pose", "distance", "size", "focal", "depth-out"}, {});
  const std::string model_path = a.RequiredString("model");
  const std::string out = a.RequiredString("out");
  const TriangleMesh mesh = ReadPly(model_path);
  if (mesh.faces.empty()) ThrowError(model_path, "element face", "the model has no faces to render");
  PinholeIntrinsics K{640, 480, 600.0, 600.0, 319.5, 239.5};
  if (a.Has("size")) {
    int w = 0, h = 0;
    char x = 0;
    std::istringstream ss(a.String("size", ""));
    if (!(ss >> w >> x >> h) || x != 'x' || w < 8 || h < 8 || w > 8192 || h > 8192) {
      ThrowError("", "--size", "expected WxH between 8 and 8192, got '" + a.String("size", "") + "'");
    }
    K.width = w;
    K.height = h;
    K.cx = (w - 1) / 2.0;
    K.cy = (h - 1) / 2.0;
  }
  K.fx = K.fy = a.Double("focal", 600.0);
  if (!(K.fx > 0)) ThrowError("", "--focal", "expected a positive focal length");
  const Aabb box = ComputeAabb(mesh.vertices);
  Pose T_cam_obj;
  if (a.Has("pose")) {
    std::istringstream ss(a.String("pose", ""));
    std::vector<double> v;
    for (double d; ss >> d;) v.push_back(d);
    if (v.size() != 12 || !ss.eof()) ThrowError("", "--pose", "expected 12 numbers: R row-major, then t (mm)");
    Eigen::Matrix3d R;
    R << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
    if (!IsRotation(R, 1e-3)) ThrowError("", "--pose", "R is not a rotation matrix");
    T_cam_obj = MakePose(ProjectToRotation(R), {v[9], v[10], v[11]});
  } else {
    const double dist = a.Double("distance", 2.5 * box.Size().norm());
    if (!(dist > 0)) ThrowError("", "--distance", "expected a positive distance");
    const Eigen::Vector3d c = box.Center();
    const Eigen::Vector3d eye = c + dist * Eigen::Vector3d(0.6, -0.55, 0.58).normalized();
    T_cam_obj = LookAt(eye, c, Eigen::Vector3d::UnitZ()).inverse();
  }
  RenderScene scene;
  scene.AddInstance(scene.AddMesh(mesh), T_cam_obj, 0);
  RenderOptions o;
  o.light.position_world = {300, -600, -200};
  const RenderedFrame f = Render(scene, K, Pose::Identity(), o);
  WriteRgb(out, f.rgb);
  if (a.Has("depth-out")) WriteDepthPng(a.String("depth-out", ""), f.depth, 0.1);
  std::printf("wrote %s (%dx%d)\n", out.c_str(), K.width, K.height);
  return 0;
}

}  // namespace dlppf
