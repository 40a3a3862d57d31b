#include "src/sim/render_scene.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <limits>

#include "src/core/error.h"

namespace dlppf {

struct RenderScene::Impl {
  struct Geometry {
    RTCScene blas = nullptr;
    bool is_sphere = false;
    double radius = 0.0;
    std::vector<Eigen::Vector3f> normals;             // per vertex (object frame)
    std::vector<std::array<uint8_t, 3>> colors;       // per vertex
    std::vector<Eigen::Vector3i> faces;
    Material material;
  };
  struct Instance {
    int geometry = -1;
    Pose T_world_obj = Pose::Identity();
    Pose T_obj_world = Pose::Identity();
    int label = -1;
    bool enabled = true;
    RTCScene solo = nullptr;  // top-level scene holding only this instance
  };

  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::vector<Geometry> geometries;
  std::vector<Instance> instances;
  bool dirty = true;
  bool high_quality = true;

  RTCGeometry MakeInstance(const Instance& inst) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(g, geometries[inst.geometry].blas);
    float xfm[12];
    const Eigen::Matrix3d R = inst.T_world_obj.linear();
    const Eigen::Vector3d t = inst.T_world_obj.translation();
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) xfm[c * 3 + r] = static_cast<float>(R(r, c));
    for (int r = 0; r < 3; ++r) xfm[9 + r] = static_cast<float>(t[r]);
    rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
    rtcCommitGeometry(g);
    return g;
  }

  void Rebuild() {
    if (top) rtcReleaseScene(top);
    top = rtcNewScene(device);
    rtcSetSceneBuildQuality(top, RTC_BUILD_QUALITY_LOW);
    for (size_t i = 0; i < instances.size(); ++i) {
      Instance& inst = instances[i];
      if (inst.solo) rtcReleaseScene(inst.solo);
      inst.solo = nullptr;
      if (!inst.enabled) continue;
      RTCGeometry g = MakeInstance(inst);
      rtcAttachGeometryByID(top, g, static_cast<unsigned>(i));
      rtcReleaseGeometry(g);
      // A separate instance geometry for the instance's own scene (a geometry belongs to one scene).
      RTCGeometry solo = MakeInstance(inst);
      inst.solo = rtcNewScene(device);
      rtcAttachGeometryByID(inst.solo, solo, static_cast<unsigned>(i));
      rtcReleaseGeometry(solo);
      rtcCommitScene(inst.solo);
    }
    rtcCommitScene(top);
    dirty = false;
  }
};

RenderScene::RenderScene(bool high_quality_bvh) : impl_(std::make_unique<Impl>()) {
  impl_->high_quality = high_quality_bvh;
  impl_->device = rtcNewDevice("threads=1");
  if (!impl_->device) ThrowError("", "Embree", "cannot create a device");
}

RenderScene::~RenderScene() {
  for (auto& inst : impl_->instances)
    if (inst.solo) rtcReleaseScene(inst.solo);
  if (impl_->top) rtcReleaseScene(impl_->top);
  for (auto& g : impl_->geometries) rtcReleaseScene(g.blas);
  rtcReleaseDevice(impl_->device);
}

int RenderScene::AddMesh(const TriangleMesh& mesh, const Material& material) {
  const std::string problem = mesh.Check();
  if (!problem.empty()) ThrowError("", "RenderScene::AddMesh", problem);
  if (mesh.faces.empty()) ThrowError("", "RenderScene::AddMesh", "mesh has no faces");
  Impl::Geometry geo;
  geo.material = material;
  geo.faces = mesh.faces;
  if (mesh.HasNormals()) {
    geo.normals = mesh.normals;
  } else {
    TriangleMesh copy = mesh;
    ComputeVertexNormals(&copy);
    geo.normals = copy.normals;
  }
  geo.colors = mesh.colors;
  geo.blas = rtcNewScene(impl_->device);
  RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), mesh.vertices.size()));
  unsigned* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                3 * sizeof(unsigned), mesh.faces.size()));
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = mesh.vertices[i][k];
  for (size_t i = 0; i < mesh.faces.size(); ++i)
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = static_cast<unsigned>(mesh.faces[i][k]);
  rtcCommitGeometry(g);
  rtcAttachGeometry(geo.blas, g);
  rtcReleaseGeometry(g);
  rtcSetSceneBuildQuality(geo.blas, impl_->high_quality ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM);
  rtcCommitScene(geo.blas);
  impl_->geometries.push_back(std::move(geo));
  return static_cast<int>(impl_->geometries.size()) - 1;
}

int RenderScene::AddSphere(double radius, const Material& material) {
  if (!(radius > 0)) ThrowError("", "RenderScene::AddSphere", "radius must be positive");
  Impl::Geometry geo;
  geo.material = material;
  geo.is_sphere = true;
  geo.radius = radius;
  geo.blas = rtcNewScene(impl_->device);
  RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
  float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                          4 * sizeof(float), 1));
  vb[0] = vb[1] = vb[2] = 0.0f;
  vb[3] = static_cast<float>(radius);
  rtcCommitGeometry(g);
  rtcAttachGeometry(geo.blas, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(geo.blas);
  impl_->geometries.push_back(std::move(geo));
  return static_cast<int>(impl_->geometries.size()) - 1;
}

int RenderScene::AddInstance(int handle, const Pose& T_world_obj, int label) {
  if (handle < 0 || handle >= static_cast<int>(impl_->geometries.size())) {
    ThrowError("", "RenderScene::AddInstance", "unknown geometry handle");
  }
  Impl::Instance inst;
  inst.geometry = handle;
  inst.T_world_obj = T_world_obj;
  inst.T_obj_world = T_world_obj.inverse();
  inst.label = label;
  impl_->instances.push_back(inst);
  impl_->dirty = true;
  return static_cast<int>(impl_->instances.size()) - 1;
}

void RenderScene::SetInstancePose(int i, const Pose& T_world_obj) {
  impl_->instances.at(i).T_world_obj = T_world_obj;
  impl_->instances.at(i).T_obj_world = T_world_obj.inverse();
  impl_->dirty = true;
}

void RenderScene::SetInstanceEnabled(int i, bool enabled) {
  impl_->instances.at(i).enabled = enabled;
  impl_->dirty = true;
}

const Pose& RenderScene::InstancePose(int i) const { return impl_->instances.at(i).T_world_obj; }
int RenderScene::InstanceLabel(int i) const { return impl_->instances.at(i).label; }
int RenderScene::num_instances() const { return static_cast<int>(impl_->instances.size()); }

void RenderScene::Commit() {
  if (impl_->dirty) impl_->Rebuild();
}

namespace {
void InitRay(RTCRay* ray, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_near, double t_far) {
  ray->org_x = static_cast<float>(o.x());
  ray->org_y = static_cast<float>(o.y());
  ray->org_z = static_cast<float>(o.z());
  ray->dir_x = static_cast<float>(d.x());
  ray->dir_y = static_cast<float>(d.y());
  ray->dir_z = static_cast<float>(d.z());
  ray->tnear = static_cast<float>(t_near);
  ray->tfar = std::isfinite(t_far) ? static_cast<float>(t_far) : std::numeric_limits<float>::infinity();
  ray->mask = 0xFFFFFFFFu;
  ray->flags = 0;
  ray->time = 0.0f;
  ray->id = 0;
}
}  // namespace

namespace {
// Surface attributes of a hit (normal, colour) from Embree's hit record.
RayHit Shade(const RenderScene::Impl& impl, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, float tfar,
             unsigned inst_id, unsigned prim_id, float u_bary, float v_bary, const Eigen::Vector3d& Ng);
}  // namespace

void RenderScene::IntersectPacket(const Eigen::Vector3d* origins, const Eigen::Vector3d* dirs, int count, RayHit* hits,
                                  int only_instance, bool geometry_only) const {
  if (impl_->dirty) const_cast<RenderScene*>(this)->Commit();
  for (int i = 0; i < count; ++i) hits[i] = RayHit{};
  RTCScene scene = impl_->top;
  if (only_instance >= 0) {
    if (only_instance >= num_instances()) return;
    scene = impl_->instances[only_instance].solo;
    if (!scene) return;
  }
  alignas(64) int valid[kPacket];
  alignas(64) RTCRayHit16 rh;
  for (int i = 0; i < kPacket; ++i) {
    valid[i] = i < count ? -1 : 0;
    const Eigen::Vector3d& o = origins[i < count ? i : 0];
    const Eigen::Vector3d& d = dirs[i < count ? i : 0];
    rh.ray.org_x[i] = static_cast<float>(o.x());
    rh.ray.org_y[i] = static_cast<float>(o.y());
    rh.ray.org_z[i] = static_cast<float>(o.z());
    rh.ray.dir_x[i] = static_cast<float>(d.x());
    rh.ray.dir_y[i] = static_cast<float>(d.y());
    rh.ray.dir_z[i] = static_cast<float>(d.z());
    rh.ray.tnear[i] = 0.0f;
    rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
    rh.ray.mask[i] = 0xFFFFFFFFu;
    rh.ray.flags[i] = 0;
    rh.ray.time[i] = 0.0f;
    rh.ray.id[i] = i;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(valid, scene, &ctx, &rh);
  for (int i = 0; i < count; ++i) {
    if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
    if (geometry_only) {
      hits[i].hit = true;
      hits[i].t = rh.ray.tfar[i];
      hits[i].instance = static_cast<int>(rh.hit.instID[0][i]);
      hits[i].label = impl_->instances[hits[i].instance].label;
      continue;
    }
    hits[i] = Shade(*impl_, origins[i], dirs[i], rh.ray.tfar[i], rh.hit.instID[0][i], rh.hit.primID[i], rh.hit.u[i],
                    rh.hit.v[i], Eigen::Vector3d(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]));
  }
}

void RenderScene::OccludedPacket(const Eigen::Vector3d* origins, const Eigen::Vector3d* dirs, const double* t_near,
                            const double* t_far, int count, bool* occluded) const {
  if (impl_->dirty) const_cast<RenderScene*>(this)->Commit();
  alignas(64) int valid[kPacket];
  alignas(64) RTCRay16 ray;
  for (int i = 0; i < kPacket; ++i) {
    valid[i] = i < count ? -1 : 0;
    const int k = i < count ? i : 0;
    ray.org_x[i] = static_cast<float>(origins[k].x());
    ray.org_y[i] = static_cast<float>(origins[k].y());
    ray.org_z[i] = static_cast<float>(origins[k].z());
    ray.dir_x[i] = static_cast<float>(dirs[k].x());
    ray.dir_y[i] = static_cast<float>(dirs[k].y());
    ray.dir_z[i] = static_cast<float>(dirs[k].z());
    ray.tnear[i] = static_cast<float>(t_near[k]);
    ray.tfar[i] = static_cast<float>(t_far[k]);
    ray.mask[i] = 0xFFFFFFFFu;
    ray.flags[i] = 0;
    ray.time[i] = 0.0f;
    ray.id[i] = i;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcOccluded16(valid, impl_->top, &ctx, &ray);
  for (int i = 0; i < count; ++i) occluded[i] = ray.tfar[i] < 0.0f;
}

namespace {
RayHit Shade(const RenderScene::Impl& impl, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, float tfar,
             unsigned inst_id, unsigned prim_id, float u_bary, float v_bary, const Eigen::Vector3d& Ng) {
  RayHit out;
  const int i = static_cast<int>(inst_id);
  const RenderScene::Impl::Instance& inst = impl.instances[i];
  const RenderScene::Impl::Geometry& geo = impl.geometries[inst.geometry];
  out.hit = true;
  out.t = tfar;
  out.instance = i;
  out.label = inst.label;
  // The hit in the object frame, needed only by spheres (normal) and procedural textures.
  const bool need_p_obj = geo.is_sphere || geo.material.kind == Material::Kind::kChecker;
  const Eigen::Vector3d p_obj = need_p_obj ? Eigen::Vector3d(inst.T_obj_world * (origin + out.t * dir))
                                           : Eigen::Vector3d::Zero();
  Eigen::Vector3d n_obj;
  Eigen::Vector3d color = geo.material.color;
  if (geo.is_sphere) {
    n_obj = p_obj.normalized();
  } else {
    const Eigen::Vector3i& f = geo.faces[prim_id];
    const double u = u_bary, v = v_bary, w = 1.0 - u - v;
    n_obj = (w * geo.normals[f[0]].cast<double>() + u * geo.normals[f[1]].cast<double>() +
             v * geo.normals[f[2]].cast<double>());
    if (n_obj.norm() < 1e-12) n_obj = Ng;
    n_obj.normalize();
    if (geo.material.kind == Material::Kind::kVertexColor && !geo.colors.empty()) {
      color = Eigen::Vector3d::Zero();
      const double wts[3] = {w, u, v};
      for (int k = 0; k < 3; ++k) {
        const auto& c = geo.colors[f[k]];
        color += wts[k] * Eigen::Vector3d(c[0], c[1], c[2]) / 255.0;
      }
    }
  }
  if (geo.material.kind == Material::Kind::kChecker) {
    const double s = geo.material.checker_mm;
    const long cx = static_cast<long>(std::floor(p_obj.x() / s)), cy = static_cast<long>(std::floor(p_obj.y() / s));
    color = ((cx + cy) & 1) ? geo.material.color2 : geo.material.color;
  }
  out.color = (color * geo.material.albedo_scale).cwiseMin(1.0);
  out.normal_world = inst.T_world_obj.linear() * n_obj;
  if (out.normal_world.dot(dir) > 0) out.normal_world = -out.normal_world;
  return out;
}
}  // namespace

bool RenderScene::Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_near,
                           double t_far) const {
  if (impl_->dirty) const_cast<RenderScene*>(this)->Commit();
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray;
  InitRay(&ray, origin, dir, t_near, t_far);
  rtcOccluded1(impl_->top, &ctx, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar to -inf on a hit
}

}  // namespace dlppf
