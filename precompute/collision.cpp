#include "precompute/collision.hpp"

#include <octomap/OcTree.h>
#include <octomap/AbstractOcTree.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "formats/error.hpp"
#include "formats/input_file.hpp"
#include "precompute/kinematics.hpp"

namespace teamgrasp::precompute {

using Eigen::Vector3d;
using formats::Pose;

void RobotShapes::place(const std::vector<Pose>& link_poses, std::vector<Obb>& out) const {
  out.resize(boxes.size());
  for (std::size_t i = 0; i < boxes.size(); ++i) out[i] = boxes[i].transformed(link_poses[link_of[i]]);
}

bool RobotShapes::self_collides(const std::vector<Obb>& placed) const {
  for (const auto& [a, b] : self_pairs)
    if (obb_overlap(placed[a], placed[b])) return true;
  return false;
}

std::vector<Vector3d> finger_closing(const formats::RobotModel& robot) {
  std::vector<Vector3d> out(robot.links.size(), Vector3d::Zero());
  const auto T = formats::rest_link_poses(robot);
  for (std::size_t ji = 0; ji < robot.joints.size(); ++ji) {
    const auto& j = robot.joints[ji];
    const bool is_f = std::find(robot.finger_joints.begin(), robot.finger_joints.end(), static_cast<int>(ji)) !=
                      robot.finger_joints.end();
    if (is_f) {
      // The opening axis in the world at rest, then in the child link's frame.
      const Vector3d open_world = T[j.parent_link].linear() * (j.origin.linear() * j.axis);
      out[j.child_link] = -(T[j.child_link].linear().transpose() * open_world).normalized();
    } else if (out[j.parent_link].squaredNorm() > 0) {
      // Carried rigidly (or by another joint) below a finger link: the finger's direction in this frame.
      const Vector3d d_world = T[j.parent_link].linear() * out[j.parent_link];
      out[j.child_link] = T[j.child_link].linear().transpose() * d_world;
    }
  }
  return out;
}

RobotShapes make_robot_shapes(const formats::RobotModel& robot, MeshBound bound) {
  RobotShapes rs;
  const auto closing = finger_closing(robot);
  const std::size_t L = robot.links.size();
  // Rigid body of each link: the last arm or finger joint on its path from the base.
  std::vector<int> body(L, -1);
  std::vector<char> finger(L, 0);
  auto movable = [&](int ji) {
    return std::find(robot.arm_joints.begin(), robot.arm_joints.end(), ji) != robot.arm_joints.end() ||
           std::find(robot.finger_joints.begin(), robot.finger_joints.end(), ji) != robot.finger_joints.end();
  };
  for (std::size_t ji = 0; ji < robot.joints.size(); ++ji) {
    const auto& j = robot.joints[ji];
    body[j.child_link] = movable(static_cast<int>(ji)) ? static_cast<int>(ji) : body[j.parent_link];
    const bool is_f = std::find(robot.finger_joints.begin(), robot.finger_joints.end(), static_cast<int>(ji)) !=
                      robot.finger_joints.end();
    finger[j.child_link] = is_f || finger[j.parent_link];
  }
  for (std::size_t l = 0; l < L; ++l)
    for (const auto& s : robot.links[l].collisions) {
      rs.boxes.push_back(finger[l] && closing[l].squaredNorm() > 0 ? finger_box(s, closing[l], bound) : obb_of_shape(s, bound));
      rs.link_of.push_back(static_cast<int>(l));
      rs.is_finger.push_back(finger[l]);
      rs.on_base.push_back(body[l] < 0);
    }
  // The pairs of formats::self_collision_pairs (one definition for precompute and validate).
  std::vector<std::vector<int>> index(L);
  for (std::size_t i = 0; i < rs.link_of.size(); ++i) index[rs.link_of[i]].push_back(static_cast<int>(i));
  for (const auto& [a, b] : formats::self_collision_pairs(robot))
    rs.self_pairs.emplace_back(index[a.link][a.index], index[b.link][b.index]);
  return rs;
}

PartsScene::PartsScene(const formats::Problem& problem, int operation)
    : PartsScene(problem, problem.output_parts(operation), problem.operations.at(operation).pose) {}

PartsScene::PartsScene(const formats::Problem& problem, const std::vector<formats::PlacedPart>& parts,
                       const formats::Pose& op) {
  std::vector<formats::TriangleMesh> meshes;
  std::vector<int> groups;
  for (const auto& placed : parts)
    for (const auto& s : problem.parts[placed.part].shapes) {
      formats::Shape w = s;
      w.pose = op * placed.pose * s.pose;
      meshes.push_back(tessellate(w));
      groups.push_back(placed.part);
    }
  scene_ = std::make_unique<TriangleScene>(std::move(meshes), std::move(groups));
}

bool PartsScene::collides(const RobotShapes& robot, const std::vector<Obb>& placed, int grasped_part,
                          double pad_tolerance) const {
  for (std::size_t i = 0; i < placed.size(); ++i) {
    if (robot.is_finger[i]) {
      if (scene_->overlaps(placed[i], grasped_part)) return true;
      Obb forbidden;
      // A finger's box has the closing direction as its first axis (finger_box).
      if (pad_forbidden(placed[i], placed[i].R.col(0), pad_tolerance, forbidden) &&
          scene_->overlaps(forbidden, -1, grasped_part))
        return true;
    } else if (scene_->overlaps(placed[i])) {
      return true;
    }
  }
  return false;
}

namespace {

// Marks occupied every voxel (cell [k res, (k + 1) res) per axis) that the
// box [lo, hi] overlaps or touches, and, with `exact`, that the oriented box
// itself overlaps or touches: conservative wherever the obstacle lies
// relative to the grid. The cells are enumerated by index, so a face in the
// upper half of a cell marks that cell too.
//
// Bounded work: the cells are counted first (in double, so that no index can
// overflow) and taken from `budget` (limits::kEnvironmentVoxels for the whole
// map); a box, floor or OctoMap voxel that would exceed it, or that is not
// finite, is an InputError naming `file` and `pointer` (`what` says which).
struct VoxelBudget {
  double left = formats::limits::kEnvironmentVoxels;
};

void fill_aabb(octomap::OcTree& tree, const Vector3d& lo, const Vector3d& hi, double res, VoxelBudget& budget,
               const std::string& file, const std::string& pointer, const std::string& what,
               const Obb* exact = nullptr) {
  const Obb* box = exact;
  if (!lo.allFinite() || !hi.allFinite() || !(res > 0))
    throw formats::InputError(file, pointer, what + ": not finite");
  double cells = 1;
  for (int a = 0; a < 3; ++a) cells *= std::floor(hi[a] / res) - std::floor(lo[a] / res) + 1;
  // octomap's keys reach +-2^15 cells of the resolution from the origin.
  const double reach = res * 32768.0;
  if (lo.cwiseAbs().maxCoeff() >= reach || hi.cwiseAbs().maxCoeff() >= reach)
    throw formats::InputError(file, pointer, what + " reaches beyond the environment map (+-" + std::to_string(reach) +
                                                 " m at a voxel size of " + std::to_string(res) + " m)");
  if (!(cells <= budget.left)) {
    std::ostringstream os;
    os << what << " covers about " << cells << " voxels of " << res << " m; the environment map holds at most "
       << formats::limits::kEnvironmentVoxels
       << " (formats/README.md, \"Limits\"): make it smaller, or use a coarser --resolution";
    throw formats::InputError(file, pointer, os.str());
  }
  budget.left -= cells;
  auto first = [&](double v) { return static_cast<long long>(std::floor(v / res)); };
  const long long x0 = first(lo.x()), x1 = first(hi.x()), y0 = first(lo.y()), y1 = first(hi.y()), z0 = first(lo.z()),
                  z1 = first(hi.z());
  for (long long i = x0; i <= x1; ++i)
    for (long long j = y0; j <= y1; ++j)
      for (long long k = z0; k <= z1; ++k) {
        const double x = (static_cast<double>(i) + 0.5) * res, y = (static_cast<double>(j) + 0.5) * res,
                     z = (static_cast<double>(k) + 0.5) * res;
        if (box) {
          Obb voxel;
          voxel.c = Vector3d(x, y, z);
          voxel.h = Vector3d::Constant(0.5 * res);
          if (!obb_overlap(*box, voxel)) continue;  // touching (within the contact margin) counts
        }
        tree.updateNode(tree.coordToKey(x, y, z), true, true);
      }
}

}  // namespace

std::unique_ptr<octomap::OcTree> read_octomap(const std::string& path) {
  // The whole tree is checked first (header, every node present, depth at
  // most 16, the node count), so that OctoMap's recursive reader only ever
  // sees a well-formed file.
  formats::check_octomap_file(path);
  std::unique_ptr<octomap::OcTree> out;
  if (path.size() > 3 && path.substr(path.size() - 3) == ".bt") {
    auto tree = std::make_unique<octomap::OcTree>(0.1);  // the file sets the resolution
    if (!tree->readBinary(path)) throw formats::InputError(path, "", "cannot read OctoMap binary file");
    out = std::move(tree);
  } else {
    std::unique_ptr<octomap::AbstractOcTree> t(octomap::AbstractOcTree::read(path));
    auto* ot = dynamic_cast<octomap::OcTree*>(t.get());
    if (!ot) throw formats::InputError(path, "", "not an OcTree OctoMap file");
    t.release();
    out.reset(ot);
  }
  if (out->size() == 0) throw formats::InputError(path, "", "the OctoMap file holds no tree");
  return out;
}

EnvironmentMap::EnvironmentMap(const formats::Problem& pb, double resolution, const Eigen::Vector2d& lo,
                               const Eigen::Vector2d& hi)
    : tree_(std::make_unique<octomap::OcTree>(resolution)), resolution_(resolution) {
  auto& tree = *tree_;
  VoxelBudget budget;
  // The floor: the layer of cells just below z = 0 (the half-space z < 0).
  if (pb.environment.floor)
    fill_aabb(tree, {lo.x(), lo.y(), -0.5 * resolution}, {hi.x(), hi.y(), -0.5 * resolution}, resolution, budget,
              pb.path, "/environment/floor", "the floor under the operations (their poses and the robots' reach)");
  for (std::size_t i = 0; i < pb.environment.boxes.size(); ++i) {
    const Obb box = obb_of_shape(pb.environment.boxes[i]);
    Vector3d a, c;
    box.aabb(a, c);
    fill_aabb(tree, a, c, resolution, budget, pb.path, "/environment/boxes/" + std::to_string(i), "the obstacle box", &box);
  }
  if (!pb.environment.octomap_path.empty()) {
    const auto loaded = read_octomap(pb.environment.octomap_path);
    for (auto it = loaded->begin_leafs(); it != loaded->end_leafs(); ++it) {
      if (!loaded->isNodeOccupied(*it)) continue;
      const auto c = it.getCoordinate();
      const double h = 0.5 * it.getSize();
      const Vector3d ctr(c.x(), c.y(), c.z());
      // Every cell of ours that the file's voxel overlaps (its faces may lie
      // anywhere in our cells when the resolutions differ); a face exactly on
      // one of our cell faces does not mark the neighbour.
      const double eps = 1e-9 * std::max(1.0, h / resolution);
      fill_aabb(tree, ctr - Vector3d::Constant(h - eps), ctr + Vector3d::Constant(h - eps), resolution, budget,
                pb.environment.octomap_path, "", "the OctoMap's occupied voxels");
    }
  }
  tree.updateInnerOccupancy();
}

EnvironmentMap::~EnvironmentMap() = default;

bool EnvironmentMap::collides(const Obb& box, bool ignore_floor) const {
  Vector3d lo, hi;
  box.aabb(lo, hi);
  const auto& tree = *tree_;
  // The query box grown a little, so that float rounding of its corners and
  // voxels that only touch it are not left out.
  const double g = 1e-6;
  const octomap::point3d mn(static_cast<float>(lo.x() - g), static_cast<float>(lo.y() - g), static_cast<float>(lo.z() - g));
  const octomap::point3d mx(static_cast<float>(hi.x() + g), static_cast<float>(hi.y() + g), static_cast<float>(hi.z() + g));
  for (auto it = tree.begin_leafs_bbx(mn, mx), end = tree.end_leafs_bbx(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const auto c = it.getCoordinate();
    if (ignore_floor && c.z() < 0) continue;
    Obb voxel;
    voxel.c = Vector3d(c.x(), c.y(), c.z());
    voxel.h = Vector3d::Constant(0.5 * it.getSize());
    if (obb_overlap(box, voxel)) return true;
  }
  return false;
}

bool EnvironmentMap::collides(const RobotShapes& robot, const std::vector<Obb>& placed) const {
  for (std::size_t i = 0; i < placed.size(); ++i)
    if (collides(placed[i], robot.on_base[i] != 0)) return true;
  return false;
}

std::size_t EnvironmentMap::occupied_voxels() const {
  std::size_t n = 0;
  for (auto it = tree_->begin_leafs(); it != tree_->end_leafs(); ++it)
    if (tree_->isNodeOccupied(*it)) ++n;
  return n;
}

}  // namespace teamgrasp::precompute
