#pragma once
/// \file Antipodal parallel-jaw grasps on a part, found by casting Embree rays
/// through it. One grasp set per part, in the part's frame, shared by every
/// operation (so a transfer is an equality of grasp ids).
#include <cstdint>
#include <vector>

#include "formats/problem.hpp"
#include "precompute/obb.hpp"

namespace teamgrasp::precompute {

/// One grasp: the tool frame in the part frame (z = approach, y = jaw axis,
/// origin midway between the contacts), the jaw width and a quality in (0, 1].
struct Grasp {
  formats::Pose pose = formats::Pose::Identity();
  double width = 0;
  double quality = 0;
};

/// The gripper's collision boxes in the tool frame at a given opening.
struct GripperModel {
  std::vector<Obb> palm;     ///< every gripper link that is not a finger (tool frame)
  std::vector<Obb> fingers;  ///< finger boxes (finger_box: axis 0 = closing) at opening `opening_ref` (tool frame)
  std::vector<Eigen::Vector3d> finger_axis;  ///< unit direction each finger moves as the opening grows (tool frame)
  double opening_ref = 0;
  double pad_tolerance = 1e-3;   ///< m of each finger box behind its inner face that may touch the grasped part (pad_forbidden)

  /// Finger boxes at `opening` (tool frame).
  std::vector<Obb> fingers_at(double opening) const;
};

/// The gripper of the robot: links rigidly attached to the tip plus the finger links.
GripperModel make_gripper_model(const formats::RobotModel& robot, double pad_tolerance);

struct GraspOptions {
  double spacing = 0.01;           ///< m between surface samples
  double approach_step_deg = 15;   ///< deg between approach directions about the jaw axis
  double friction = 0.5;           ///< friction coefficient (cone half-angle atan(mu))
  double opening_min = 0, opening_max = 0.1;
};

struct GraspStats {
  std::size_t samples = 0, antipodal = 0, width_rejected = 0, friction_rejected = 0,
              penetration_rejected = 0, kept = 0;
};

/// The surface samples of a part: points and outward normals in the part frame.
/// Boxes: a grid per face (ceil(edge / spacing) cells per edge, sample at cell
/// centres); cylinders: rings along the axis and around the side, polar grids
/// on the caps; meshes: stratified per triangle (deterministic).
void sample_surface(const formats::Part& part, double spacing, std::vector<Eigen::Vector3d>& points,
                    std::vector<Eigen::Vector3d>& normals);

/// All antipodal grasps of the part, in a deterministic order (sample order,
/// then approach angle). Runs the samples in parallel with TBB.
std::vector<Grasp> find_grasps(const formats::Part& part, const GripperModel& gripper, const GraspOptions& opt,
                               GraspStats* stats = nullptr);

}  // namespace teamgrasp::precompute
