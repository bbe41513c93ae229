#include "decant/raycast/scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "decant/base/error.h"

namespace decant::raycast {
namespace {

void OnEmbreeError(void*, RTCError code, const char* message) {
  // Embree reports misuse here; in Decant that is a bug, not bad input.
  std::fprintf(stderr, "decant: Embree error %d: %s\n", static_cast<int>(code),
               message ? message : "");
  std::abort();
}

RTCDevice Device() {
  static RTCDevice device = [] {
    // No "threads=N": with TBB, Embree caps the whole process's TBB at N (tbb::global_control),
    // and OpenCV's parallel_for_ runs on TBB here, so "threads=1" made every OpenCV parallel loop
    // in Decant serial (the renderer's two cameras, the recorder's four PNGs among them).
    RTCDevice d = rtcNewDevice(nullptr);
    DECANT_DEMAND(d != nullptr);
    rtcSetDeviceErrorFunction(d, OnEmbreeError, nullptr);
    return d;
  }();
  return device;
}

}  // namespace

struct Scene::Impl {
  RTCScene scene = nullptr;
  bool committed = false;
  std::vector<std::vector<Eigen::Vector3f>> normals;  // per mesh, per triangle

  Impl() : scene(rtcNewScene(Device())) {
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
  }
  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
  }

  void Fill(const RTCRayHit& rh, Hit* hit) const {
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
      *hit = Hit{};
      return;
    }
    hit->t = rh.ray.tfar;
    hit->mesh = static_cast<int>(rh.hit.geomID);
    hit->triangle = static_cast<int>(rh.hit.primID);
    hit->normal = normals[rh.hit.geomID][rh.hit.primID];
  }
};

Scene::Scene() : impl_(std::make_unique<Impl>()) {}
Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

int Scene::AddMesh(const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_SM) {
  RTCGeometry geom = rtcNewGeometry(Device(), RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d p = X_SM * mesh.vertices[i];
    vertices[3 * i + 0] = static_cast<float>(p.x());
    vertices[3 * i + 1] = static_cast<float>(p.y());
    vertices[3 * i + 2] = static_cast<float>(p.z());
  }
  auto* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), mesh.triangles.size()));
  std::vector<Eigen::Vector3f> normals(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k)
      indices[3 * f + k] = static_cast<unsigned>(t[k]);
    const Eigen::Vector3d n =
        (X_SM.linear() * (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                             .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]));
    normals[f] =
        n.norm() > 0.0 ? Eigen::Vector3f(n.normalized().cast<float>()) : Eigen::Vector3f::Zero();
  }
  rtcCommitGeometry(geom);
  const unsigned id = rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  DECANT_DEMAND(id == impl_->normals.size());
  impl_->normals.push_back(std::move(normals));
  impl_->committed = false;
  return static_cast<int>(id);
}

void Scene::Commit() {
  rtcCommitScene(impl_->scene);
  impl_->committed = true;
}

bool Scene::committed() const {
  return impl_->committed;
}
int Scene::mesh_count() const {
  return static_cast<int>(impl_->normals.size());
}

Hit Scene::Cast(const Ray& ray) const {
  DECANT_DEMAND(impl_->committed);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = ray.origin.x();
  rh.ray.org_y = ray.origin.y();
  rh.ray.org_z = ray.origin.z();
  rh.ray.dir_x = ray.direction.x();
  rh.ray.dir_y = ray.direction.y();
  rh.ray.dir_z = ray.direction.z();
  rh.ray.tnear = ray.t_near;
  rh.ray.tfar = ray.t_far;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  Hit hit;
  impl_->Fill(rh, &hit);
  return hit;
}

namespace {

// Casts count rays in packets of 16; ray(i, &origin, &direction, &t_near, &t_far) describes ray i.
template <typename RayAt>
void CastPackets(RTCScene scene, const std::vector<std::vector<Eigen::Vector3f>>& normals,
                 std::size_t count, RayAt&& ray_at, std::span<Hit> hits) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[16];
  for (std::size_t base = 0; base < count; base += 16) {
    const std::size_t n = std::min<std::size_t>(16, count - base);
    for (std::size_t k = 0; k < 16; ++k) {
      const bool on = k < n;
      valid[k] = on ? -1 : 0;
      Eigen::Vector3f origin, direction;
      float t_near = 0.0f, t_far = 0.0f;
      ray_at(base + (on ? k : 0), &origin, &direction, &t_near, &t_far);
      packet.ray.org_x[k] = origin.x();
      packet.ray.org_y[k] = origin.y();
      packet.ray.org_z[k] = origin.z();
      packet.ray.dir_x[k] = direction.x();
      packet.ray.dir_y[k] = direction.y();
      packet.ray.dir_z[k] = direction.z();
      packet.ray.tnear[k] = t_near;
      packet.ray.tfar[k] = t_far;
      packet.ray.time[k] = 0.0f;
      packet.ray.mask[k] = 0xFFFFFFFFu;
      packet.ray.id[k] = static_cast<unsigned>(k);
      packet.ray.flags[k] = 0;
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, scene, &context, &packet);
    for (std::size_t k = 0; k < n; ++k) {
      Hit& hit = hits[base + k];
      if (packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
        hit = Hit{};
        continue;
      }
      hit.t = packet.ray.tfar[k];
      hit.mesh = static_cast<int>(packet.hit.geomID[k]);
      hit.triangle = static_cast<int>(packet.hit.primID[k]);
      hit.normal = normals[hit.mesh][hit.triangle];
    }
  }
}

}  // namespace

void Scene::CastBatch(std::span<const Ray> rays, std::span<Hit> hits) const {
  DECANT_DEMAND(impl_->committed);
  DECANT_DEMAND(rays.size() == hits.size());
  CastPackets(
      impl_->scene, impl_->normals, rays.size(),
      [&](std::size_t i, Eigen::Vector3f* o, Eigen::Vector3f* d, float* t0, float* t1) {
        *o = rays[i].origin;
        *d = rays[i].direction;
        *t0 = rays[i].t_near;
        *t1 = rays[i].t_far;
      },
      hits);
}

void Scene::CastFan(const Eigen::Vector3f& origin, const Eigen::Matrix3f& R,
                    std::span<const Eigen::Vector3f> directions, std::span<Hit> hits) const {
  DECANT_DEMAND(impl_->committed);
  DECANT_DEMAND(directions.size() == hits.size());
  CastPackets(
      impl_->scene, impl_->normals, directions.size(),
      [&](std::size_t i, Eigen::Vector3f* o, Eigen::Vector3f* d, float* t0, float* t1) {
        *o = origin;
        *d = R * directions[i];
        *t0 = 0.0f;
        *t1 = std::numeric_limits<float>::infinity();
      },
      hits);
}

}  // namespace decant::raycast
