// A scene for ray casting: meshes (and analytic spheres) placed by instances, on Embree 3
// (Wald et al., "Embree: A Kernel Framework for Efficient CPU Ray Tracing", SIGGRAPH 2014).
//
// Geometry is stored once per mesh (a bottom-level BVH) and placed any number of times by instances
// whose poses can change between frames (the turntable turns, objects are shuffled) without rebuilding
// the meshes' BVHs. Each instance carries an integer label (the BOP gt index, or -1 for the set:
// table, turntable, clutter) that the renderer writes into its instance image.
#ifndef DLPPF_SRC_SIM_RENDER_SCENE_H_
#define DLPPF_SRC_SIM_RENDER_SCENE_H_

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "src/core/mesh.h"
#include "src/core/pose.h"

namespace dlppf {

// Surface appearance for the Lambertian shading of the RGB renderer.
struct Material {
  enum class Kind { kVertexColor, kUniform, kChecker };
  Kind kind = Kind::kVertexColor;
  Eigen::Vector3d color = Eigen::Vector3d(0.7, 0.7, 0.7);    // uniform colour / first checker colour, [0, 1]
  Eigen::Vector3d color2 = Eigen::Vector3d(0.5, 0.5, 0.5);   // second checker colour
  double checker_mm = 40.0;                                  // checker square size in the object frame
  double albedo_scale = 1.0;                                 // multiplies the colour (randomised lighting)
};

// One ray-surface intersection.
struct RayHit {
  bool hit = false;
  double t = 0.0;                     // ray parameter: distance in units of |direction|
  int instance = -1;                  // index returned by AddInstance
  int label = -1;                     // the instance's label
  Eigen::Vector3d normal_world = Eigen::Vector3d::Zero();  // unit shading normal, facing the ray origin
  Eigen::Vector3d color = Eigen::Vector3d::Zero();         // surface colour at the hit, [0, 1]
};

class RenderScene {
 public:
  // `high_quality_bvh`: spend more time building each mesh's BVH for faster ray casting later (the
  // simulator renders every mesh many times); false suits scenes that are rendered only a few times.
  explicit RenderScene(bool high_quality_bvh = true);
  ~RenderScene();
  RenderScene(const RenderScene&) = delete;
  RenderScene& operator=(const RenderScene&) = delete;

  // Registers a mesh (model frame, mm) and returns its handle. The mesh is copied into Embree's buffers.
  int AddMesh(const TriangleMesh& mesh, const Material& material = {});
  // An analytic sphere (Embree sphere primitive) centred at the origin of its own frame.
  int AddSphere(double radius, const Material& material);
  // Places geometry `handle` at T_world_obj with a label; returns the instance index.
  int AddInstance(int handle, const Pose& T_world_obj, int label);
  void SetInstancePose(int instance, const Pose& T_world_obj);
  void SetInstanceEnabled(int instance, bool enabled);
  const Pose& InstancePose(int instance) const;
  int InstanceLabel(int instance) const;
  int num_instances() const;

  // Rebuilds the top-level BVH after instances were added, moved or toggled. Called lazily by the
  // query functions too, but not thread-safe: commit before casting rays from several threads.
  void Commit();

  // True if anything lies on the segment origin + t * direction, t in (t_near, t_far).
  bool Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_near, double t_far) const;

  // Closest hits of up to kPacket rays origins[i] + t directions[i], t > 0, traced together as one
  // packet (Embree's rtcIntersect16 / rtcOccluded16; emulated on CPUs without AVX-512), several times
  // faster than single rays for the coherent rays of a camera. Rays i >= count are ignored.
  static constexpr int kPacket = 16;
  // `only_instance` >= 0 restricts the query to that instance (amodal renders); `geometry_only` fills
  // only hit, t, instance and label (no normal or colour: depth renders). Thread-safe after Commit().
  void IntersectPacket(const Eigen::Vector3d* origins, const Eigen::Vector3d* directions, int count, RayHit* hits,
                       int only_instance = -1, bool geometry_only = false) const;
  // occluded[i] for the segments origins[i] + t directions[i], t in (t_near[i], t_far[i]).
  void OccludedPacket(const Eigen::Vector3d* origins, const Eigen::Vector3d* directions, const double* t_near,
                      const double* t_far, int count, bool* occluded) const;

  struct Impl;  // Embree state, defined in render_scene.cc

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace dlppf

#endif  // DLPPF_SRC_SIM_RENDER_SCENE_H_
