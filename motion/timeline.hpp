#pragma once
/// \file From a plan's still pictures to the team's motions
/// (formats/README.md, "Motions file"): every robot starts and ends at its
/// home; between consecutive operations the robots that let go open their
/// grippers and go home, the robots that keep their grasp carry the assembly
/// on (to the next operation, or home to wait there when their consumer is
/// later), and each robot of the next operation comes from home with its part
/// or brings what it carries. One robot moves at a time while the others hold
/// still, so no two robots can meet (robots leave an operation in the reverse
/// of the order they came in); the moves are planned in parallel
/// (each has its start, goal and surroundings fixed by the schedule alone, and
/// its own random stream), then timed one after another from the joints'
/// velocity limits. A regrasp: robot_before sets the assembly down on the
/// regrasp graph's first placement right after its producer and goes home;
/// robot_after comes for it just before the consumer, open-handed, closes on
/// it (setting it down and picking it up again at each further placement of
/// the sequence) and carries it on; the states are the cache's witnesses.
#include <cstdint>
#include <functional>
#include <string>

#include "formats/motions.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"

namespace teamgrasp::motion {

struct MotionOptions {
  std::uint64_t seed = 1;
  int max_iterations = 20000;      ///< RRT-Connect iterations per move
  double step = 0.01;              ///< m between checked states (any point of a robot or its load)
  double env_resolution = 0.02;    ///< m, the OctoMap voxels of the environment
  int threads = 0;                 ///< 0: all cores
  double base_speed = 0.5;         ///< m/s (a URDF has no base velocity limit)
  double base_turn_speed = 1.0;    ///< rad/s
  double joint_speed = 1.0;        ///< rad/s or m/s, for a joint whose URDF gives no velocity
  /// The cache whose regrasp graphs give the set-down and pick-up states of
  /// the plan's regrasps; empty: the plan's `cache`.
  std::string cache;
  /// Progress lines (may be empty).
  std::function<void(const std::string&)> progress;
};

/// Plans every move of the plan's timeline. A move with no path is listed in
/// `failures` (which robot, which move, what blocked it) and the file's status
/// is "incomplete"; the moves after it are still planned, from where the
/// schedule puts the robot. Throws formats::InputError for a plan that does
/// not fit the problem (names the plan file and what does not match).
formats::MotionsFile plan_motions(const formats::Problem& pb, const formats::PlanFile& plan, const MotionOptions& opt);

}  // namespace teamgrasp::motion
