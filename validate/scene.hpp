#pragma once
/// \file Internal to validate: the environment as FCL objects (the floor, the
/// problem's boxes, the obstacle boxes of a plan's changes, the OctoMap file's
/// occupied voxels read again) and the mesh inside test, shared by the plan's
/// and the motions' checks. None of the precompute's models is used.
#include <memory>
#include <vector>

#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "validate/fcl_shapes.hpp"

namespace octomap {
class OcTree;
}

namespace teamgrasp::validate {

using Obj = std::unique_ptr<fcl::CollisionObjectd>;

/// Whether p lies inside the closed mesh (ray parity along a fixed, oblique direction).
bool inside_mesh(const Eigen::Vector3d& p, const formats::TriangleMesh& m);

class Environment {
 public:
  Environment(const formats::Problem& pb, const formats::PlanChanges& changes);
  ~Environment();
  Environment(const Environment&) = delete;
  Environment& operator=(const Environment&) = delete;

  bool has_floor() const { return floor_; }
  /// The half-space z < 0 as a 1 km box 1 m deep.
  const fcl::CollisionObjectd& floor() const { return *floor_obj_; }
  /// The problem's boxes and the changes' obstacle boxes.
  const std::vector<Obj>& boxes() const { return boxes_; }
  /// The changes' obstacle boxes alone.
  const std::vector<Obj>& obstacles() const { return obstacles_; }
  /// Whether the object touches an occupied voxel of the OctoMap file (none without one).
  bool hits_octree(fcl::CollisionObjectd& obj) const;

 private:
  bool floor_ = true;
  Obj floor_obj_;
  std::vector<Obj> boxes_, obstacles_;
  std::unique_ptr<octomap::OcTree> octree_;
};

}  // namespace teamgrasp::validate
