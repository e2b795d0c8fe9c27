#pragma once
/// \file The motions file (JSON, formats/README.md "Motions file"): what
/// `teamgrasp motion` writes and `validate --motions` and the viewer read.
/// Plain data; no motion-planning types.
#include <cstdint>
#include <string>
#include <vector>

#include "formats/atomic_write.hpp"
#include "formats/pose.hpp"

namespace teamgrasp::formats {

/// One state of a robot on the team's clock.
struct MotionWaypoint {
  double t = 0;                  ///< s, from the start of the timeline
  double base[3] = {0, 0, 0};    ///< x, y (m), yaw (rad)
  std::vector<double> joints;    ///< in the type's joint order (MotionRobot::joint_names)
  double opening = 0;            ///< m
  std::string carries;           ///< the part or assembly held rigidly by the gripper, "" when none
};

/// One robot's move between two states, while every other robot holds still
/// (the timeline moves one robot at a time).
struct MotionSegment {
  int index = 0;                 ///< place in the timeline
  std::string robot;             ///< robot name, as in the plan
  std::string kind;              ///< "approach", "retreat", "carry", "wait", "stow", "set_down", "pick_up", "open", "close"
  std::string from, to;          ///< what the end states are: "home", "op1/left_side", "placement 3 of A1", ...
  std::string transition;        ///< "start -> op1", "op1 -> op2", "op2 -> end"
  std::string carries;           ///< held throughout ("" when none)
  double t_start = 0, t_end = 0; ///< s
  double planning_s = 0;         ///< wall time of its planning (not deterministic; every other field is)
  int iterations = 0;            ///< planner iterations used (0 for a straight move)
  double base_path_m = 0;        ///< distance the base travels (m, in x and y)
  double joint_path_rad = 0;     ///< sum over the arm joints of their travel (rad, or m for prismatic joints)
  std::vector<MotionWaypoint> waypoints;  ///< at least two: the start and the end
};

/// A move the stage could not plan: which, for which robot, and what blocked it.
struct MotionFailure {
  std::string robot, kind, from, to, transition, reason;
  int iterations = 0;
};

struct MotionRobot {
  std::string name, type;
  std::vector<std::string> joint_names;  ///< the arm's joints, in chain order
  double home[3] = {0, 0, 0};            ///< base pose at home
  std::vector<double> home_joints;       ///< arm at home (stowed)
  std::string home_from;                 ///< "/robots/home" or "derived"
};

struct MotionsFile {
  std::string path;                      ///< the file it was read from (read_motions), for messages; not written
  std::string problem, plan;             ///< paths as given
  std::uint64_t seed = 1;
  std::string status;                    ///< "complete" or "incomplete" (some move has no path)
  double makespan_s = 0;                 ///< end of the last segment
  double step_m = 0.01;                  ///< the largest point displacement between checked states
  double planning_s = 0;                 ///< wall time of all planning
  std::vector<MotionRobot> robots;
  std::vector<MotionSegment> segments;   ///< in timeline order; segments never overlap in time
  std::vector<MotionFailure> failures;
};

/// Where a part is during a segment (not written to the file: validate's
/// replay of the timeline computes it for pictures and the viewer): in the
/// world, or rigidly in the moving robot's tool frame.
struct MotionPartPose {
  std::string part;
  bool in_tool = false;
  Pose pose = Pose::Identity();
};

/// The motions as JSON text.
std::string motions_to_json(const MotionsFile& m);
/// Writes the motions (temporary file, then rename). Throws InputError.
void write_motions(const std::string& path, const MotionsFile& m, Flush flush = Flush::ToDisk);
/// Reads and checks a motions file; every error names the file and the JSON pointer (InputError).
MotionsFile read_motions(const std::string& path);

}  // namespace teamgrasp::formats
