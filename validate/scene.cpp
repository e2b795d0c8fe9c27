#include "validate/scene.hpp"

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <cmath>

#include "formats/error.hpp"
#include "formats/input_file.hpp"

namespace teamgrasp::validate {

using formats::Pose;

namespace {

// The OctoMap file, read again (checked first as the problem loader checks it).
std::unique_ptr<octomap::OcTree> read_octree(const std::string& path) {
  formats::check_octomap_file(path);
  if (path.size() > 3 && path.substr(path.size() - 3) == ".bt") {
    auto tree = std::make_unique<octomap::OcTree>(0.1);
    if (!tree->readBinary(path)) throw formats::InputError(path, "", "cannot read OctoMap binary file");
    return tree;
  }
  std::unique_ptr<octomap::AbstractOcTree> t(octomap::AbstractOcTree::read(path));
  auto* ot = dynamic_cast<octomap::OcTree*>(t.get());
  if (!ot) throw formats::InputError(path, "", "not an OcTree OctoMap file");
  t.release();
  return std::unique_ptr<octomap::OcTree>(ot);
}


}  // namespace

// Whether p lies inside the closed mesh (ray parity along a fixed, oblique direction).
bool inside_mesh(const Eigen::Vector3d& p, const formats::TriangleMesh& m) {
  const Eigen::Vector3d d = Eigen::Vector3d(0.5773, 0.5774, 0.5775).normalized();
  int crossings = 0;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d& a = m.vertices[t[0]];
    const Eigen::Vector3d e1 = m.vertices[t[1]] - a, e2 = m.vertices[t[2]] - a;
    const Eigen::Vector3d h = d.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-18) continue;
    const Eigen::Vector3d s = p - a;
    const double u = s.dot(h) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    if (e2.dot(q) / det > 0) ++crossings;
  }
  return crossings % 2 == 1;
}


Environment::Environment(const formats::Problem& pb, const formats::PlanChanges& changes) : floor_(pb.environment.floor) {
  const formats::Shape floor = formats::Shape::box({1e3, 1e3, 1}, formats::pose_from_xyzrpy({0, 0, -0.5, 0, 0, 0}));
  floor_obj_ = fcl_object(floor, Pose::Identity());
  for (const auto& b : pb.environment.boxes) boxes_.push_back(fcl_object(b, Pose::Identity()));
  for (const auto& b : changes.obstacles) {
    const formats::Shape box = formats::Shape::box({b.size[0], b.size[1], b.size[2]}, formats::pose_from_xyzrpy(b.pose));
    boxes_.push_back(fcl_object(box, Pose::Identity()));
    obstacles_.push_back(fcl_object(box, Pose::Identity()));
  }
  if (!pb.environment.octomap_path.empty()) octree_ = read_octree(pb.environment.octomap_path);
}

Environment::~Environment() = default;

// The OctoMap file's occupied voxels, tested as FCL boxes (the file is read
// again; the precompute's occupancy tree is not used).
bool Environment::hits_octree(fcl::CollisionObjectd& obj) const {
  if (!octree_) return false;
  obj.computeAABB();
  const auto& box = obj.getAABB();
  const octomap::point3d lo(box.min_.x(), box.min_.y(), box.min_.z()), hi(box.max_.x(), box.max_.y(), box.max_.z());
  for (auto it = octree_->begin_leafs_bbx(lo, hi), end = octree_->end_leafs_bbx(); it != end; ++it) {
    if (!octree_->isNodeOccupied(*it)) continue;
    const double s = it.getSize();
    const auto c = it.getCoordinate();
    const Obj voxel = fcl_object(formats::Shape::box({s, s, s}, formats::pose_from_xyzrpy({c.x(), c.y(), c.z(), 0, 0, 0})),
                                 Pose::Identity());
    if (fcl_collide(obj, *voxel)) return true;
  }
  return false;
}

}  // namespace teamgrasp::validate
