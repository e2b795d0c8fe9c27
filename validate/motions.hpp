#pragma once
/// \file The independent check of a motions file (formats/README.md,
/// "Motions file") against the problem and its plan, with validate's own
/// models (KDL link poses from the URDF, FCL on the URDF's and the parts'
/// true shapes; validate/robot.hpp); nothing of the motion stage or the
/// precompute is used.
///
/// Checks, each violation named: the robots are the plan's, with their
/// types' joints in order; segments follow one another in time (one robot
/// moves at a time) and each robot's segments join up, from its home on;
/// joint limits and the gripper's range at every waypoint, the URDF's joint
/// velocity limits between waypoints; each segment interpolated densely
/// (no point of a link or of a carried part moves more than `step` between
/// checked states), and at every checked state: self-collision, the floor,
/// boxes and OctoMap voxels, the other robots where they stand, every part
/// where it is (held or resting), for the robot's links and for what it
/// carries; a carried part or assembly rigidly attached from the moment it is
/// taken, and where its operation needs it when its operation takes place.
/// The exemptions are the stage's documented model: a carried input may touch
/// the other inputs of the operation it is brought to; fingers opening away
/// from what they let go of, then only their pads, may touch it.
#include <cstddef>
#include <string>
#include <vector>

#include "formats/motions.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "validate/validate.hpp"

namespace teamgrasp::validate {

struct MotionCheckOptions {
  double step = 0.01;               ///< m: the largest displacement of any point between checked states
  double pad_tolerance = 1e-3;      ///< m (formats/README.md, "Finger pads")
  double placement_tolerance = 2e-3;  ///< m: a carried input at its operation, against where the operation needs it
};

struct MotionReport {
  bool valid = false;
  std::size_t poses = 0;            ///< robot states checked
  std::size_t checks = 0;           ///< collision and limit tests
  double min_clearance = -1;        ///< m: the least distance between the moving robot (with its load) and another robot (with its load), -1 when none was measured
  std::vector<std::string> violations;
};

MotionReport validate_motions(const formats::Problem& pb, const formats::PlanFile& plan, const formats::MotionsFile& m,
                              const MotionCheckOptions& options = {});

/// The same reading of the timeline without the checks: per segment, where
/// every part that is in the cell is (parts not handed over yet are absent).
std::vector<std::vector<formats::MotionPartPose>> replay_parts(const formats::Problem& pb, const formats::PlanFile& plan,
                                                              const formats::MotionsFile& m);

}  // namespace teamgrasp::validate
