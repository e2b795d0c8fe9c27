#pragma once
/// \file The independent plan checker: every constraint of a plan is derived
/// again from the problem's geometry and team, with code of its own: link
/// poses by KDL from the URDF, shapes from the URDF's <collision> elements
/// (validate/robot.hpp), FCL on them; neither the cache's tables nor the
/// precompute's kinematics or collision models are consulted (it links
/// nothing of precompute/). The CLI's `validate`, the tests and the benchmarks call it.
///
/// Checks, each violation named: the input hash; per input, the robot (in
/// the team, of the type the plan says, able to hold the input's mass), the
/// tool reaching its grasp with that type's model, joint limits, the gripper
/// opening, self-collision, collision with the operation's parts (the
/// fingers may touch the grasped part within the pad tolerance), the floor,
/// boxes and OctoMap voxels; robot against robot in each operation; no robot
/// in two places in one operation; every transfer keeps part, grasp, robot
/// and type; no carrying robot is used in an operation between its producer
/// and its consumer; the plan's carrying list agrees with its transfers; the
/// regrasp count.
#include <cstddef>
#include <string>
#include <vector>

#include "formats/plan.hpp"
#include "formats/problem.hpp"

namespace teamgrasp::validate {

struct Options {
  double position_tolerance = 1e-4;  ///< m
  double rotation_tolerance = 1e-3;  ///< rad
  double pad_tolerance = 1e-3;       ///< m behind a finger's inner face that may touch the grasped part (formats/README.md, "Finger pads")
};

struct Report {
  bool valid = false;
  std::size_t checks = 0;
  std::vector<std::string> violations;  ///< lines starting with "note:" are not violations
};

/// Hash of the canonical inputs, as the precompute stored it (formats::input_hash).
Report validate_plan(const formats::Problem& pb, const formats::PlanFile& plan, const Options& options = {});

}  // namespace teamgrasp::validate
