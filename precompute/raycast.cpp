#include "precompute/raycast.hpp"

#include <embree3/rtcore.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <mutex>
#include <new>
#include <stdexcept>

namespace teamgrasp::precompute {

namespace {

RTCDevice shared_device() {
  // One device for the process; Embree devices are thread-safe.
  static RTCDevice device = [] {
    // Default threading: a device limited to one thread would cap every TBB
    // loop of the process at one thread. Scenes are committed in a one-thread
    // arena instead, so that their BVH (and every query result) is the same
    // at any thread count.
    RTCDevice d = rtcNewDevice("set_affinity=0");
    if (!d) {
      // Out of memory (as under a small ulimit -v) is said as such (exit 2).
      if (rtcGetDeviceError(nullptr) == RTC_ERROR_OUT_OF_MEMORY) throw std::bad_alloc();
      throw std::runtime_error("Embree: cannot create a device");
    }
    return d;
  }();
  return device;
}

}  // namespace

struct TriangleScene::Impl {
  RTCScene scene = nullptr;
};

TriangleScene::TriangleScene(std::vector<formats::TriangleMesh> meshes, std::vector<int> groups)
    : meshes_(std::move(meshes)), groups_(std::move(groups)), impl_(std::make_unique<Impl>()) {
  if (groups_.size() != meshes_.size()) throw std::invalid_argument("TriangleScene: one group per mesh");
  RTCDevice dev = shared_device();
  impl_->scene = rtcNewScene(dev);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  normals_.resize(meshes_.size());
  for (std::size_t g = 0; g < meshes_.size(); ++g) {
    const auto& m = meshes_[g];
    RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), m.vertices.size()));
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
      for (int k = 0; k < 3; ++k) vb[3 * i + k] = static_cast<float>(m.vertices[i][k]);
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), m.triangles.size()));
    normals_[g].resize(m.triangles.size());
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) ib[3 * t + k] = m.triangles[t][k];
      const auto& a = m.vertices[m.triangles[t][0]];
      const auto& b = m.vertices[m.triangles[t][1]];
      const auto& c = m.vertices[m.triangles[t][2]];
      Eigen::Vector3d n = (b - a).cross(c - a);
      const double len = n.norm();
      normals_[g][t] = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(impl_->scene, geom, static_cast<unsigned>(g));
    rtcReleaseGeometry(geom);
  }
  tbb::task_arena arena(1);
  arena.execute([&] { rtcCommitScene(impl_->scene); });
}

TriangleScene::~TriangleScene() {
  if (impl_ && impl_->scene) rtcReleaseScene(impl_->scene);
}

RayHit TriangleScene::intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tnear,
                                double tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(o.x());
  rh.ray.org_y = static_cast<float>(o.y());
  rh.ray.org_z = static_cast<float>(o.z());
  rh.ray.dir_x = static_cast<float>(d.x());
  rh.ray.dir_y = static_cast<float>(d.y());
  rh.ray.dir_z = static_cast<float>(d.z());
  rh.ray.tnear = static_cast<float>(tnear);
  rh.ray.tfar = static_cast<float>(std::min(tfar, 1e30));
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  RayHit out;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  out.hit = true;
  out.t = rh.ray.tfar;
  out.geometry = static_cast<int>(rh.hit.geomID);
  out.group = groups_[rh.hit.geomID];
  out.normal = normals_[rh.hit.geomID][rh.hit.primID];
  return out;
}

std::vector<int> TriangleScene::parity(const Eigen::Vector3d& p) const {
  // A fixed, slightly skewed direction avoids running along edges of boxes.
  const Eigen::Vector3d dir = Eigen::Vector3d(0.5773, 0.5774, 0.5775).normalized();
  std::vector<int> crossings(meshes_.size(), 0);
  double t = 0;
  for (int guard = 0; guard < 4096; ++guard) {
    const RayHit h = intersect(p, dir, t, 1e30);
    if (!h.hit) break;
    crossings[h.geometry] ^= 1;
    t = h.t + 1e-7;
  }
  return crossings;
}

bool TriangleScene::inside(const Eigen::Vector3d& p, int skip_mesh) const {
  const auto c = parity(p);
  for (std::size_t g = 0; g < c.size(); ++g)
    if (c[g] && static_cast<int>(g) != skip_mesh) return true;
  return false;
}

namespace {
struct OverlapQuery {
  const TriangleScene* scene;
  const Obb* box;
  int skip_group, only_group;
  bool found = false;
};

bool overlap_callback(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<OverlapQuery*>(args->userPtr);
  if (q->found) return false;
  const int g = static_cast<int>(args->geomID);
  const int grp = q->scene->group(g);
  if (grp == q->skip_group) return false;
  if (q->only_group >= 0 && grp != q->only_group) return false;
  const auto& m = q->scene->mesh(g);
  const auto& tri = m.triangles[args->primID];
  if (obb_triangle_overlap(*q->box, m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]])) {
    q->found = true;
    args->query->radius = 0.0f;  // prune the rest of the traversal
    return true;
  }
  return false;
}
}  // namespace

bool TriangleScene::overlaps(const Obb& box, int skip_group, int only_group) const {
  OverlapQuery q{this, &box, skip_group, only_group};
  RTCPointQuery pq;
  pq.x = static_cast<float>(box.c.x());
  pq.y = static_cast<float>(box.c.y());
  pq.z = static_cast<float>(box.c.z());
  pq.time = 0;
  pq.radius = static_cast<float>(box.radius() * (1 + 1e-5) + 1e-5);
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(impl_->scene, &pq, &ctx, overlap_callback, &q);
  if (q.found) return true;
  // A box wholly inside a closed mesh touches no triangle: test its centre.
  const std::vector<int> crossings = parity(box.c);
  for (std::size_t g = 0; g < crossings.size(); ++g) {
    if (!crossings[g]) continue;
    if (groups_[g] == skip_group) continue;
    if (only_group >= 0 && groups_[g] != only_group) continue;
    return true;
  }
  return false;
}

}  // namespace teamgrasp::precompute
