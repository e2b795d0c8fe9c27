#pragma once
/// \file The plan file (JSON, formats/README.md "Plan file"): what the online
/// planner writes and `validate` reads. Plain data; no planner types.
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "formats/atomic_write.hpp"
#include "formats/pose.hpp"

namespace teamgrasp::formats {

/// A robot of the team.
struct PlanRobot {
  int robot = -1;          ///< team-wide index
  std::string name;        ///< "<type>_<index within the type>"
  std::string type;        ///< robot type name
  int type_index = -1, index = -1;  ///< the type's index in the problem, the robot's index within it
};

struct PlanInput {
  std::string input, variable;  ///< input name, "operation/input"
  int robot = -1;               ///< team-wide index
  std::string robot_name, robot_type;
  std::int64_t value = -1;      ///< variable-relative value index in the cache
  std::string part;
  std::int64_t grasp = -1;      ///< global grasp id
  Pose grasp_pose = Pose::Identity();  ///< tool frame in the part frame
  double width = 0;
  double base[3] = {0, 0, 0};   ///< x, y, yaw
  std::vector<std::pair<std::string, double>> joints;  ///< by URDF joint name, in chain order
  double opening = 0;
};

struct PlanOperation {
  std::string name, output;
  std::vector<PlanInput> inputs;
};

struct PlanTransfer {
  std::string assembly, from_operation, to_operation, source, consumer, part;
  int robot = -1;
  std::int64_t grasp = -1;
  std::string robot_name;
};

/// A robot that keeps its grasp on an assembly between two operations.
struct PlanCarry {
  int robot = -1;
  std::string robot_name, assembly, from_operation, to_operation;
  std::vector<std::string> through;  ///< the operations it waits through, holding the assembly
};

struct PlanRegraspStep {
  std::uint32_t placement = 0;
  Pose placement_pose = Pose::Identity();
  std::int64_t release_grasp = -1, pick_grasp = -1;
};

struct PlanRegrasp {
  std::string assembly, from_operation, to_operation, reason;
  bool feasible = false;
  int robot_before = -1, robot_after = -1;
  std::int64_t from_grasp = -1, to_grasp = -1;
  std::vector<PlanRegraspStep> steps;
};

struct PlanImprovement {
  double t = 0;
  int regrasps = 0, transfers = 0;
  std::string algorithm;
};

/// The online changes a plan was made under (Planner requests, `plan
/// --unavailable/--exclude/--obstacle/--changes`); validate checks the plan
/// against the problem plus these.
struct PlanChanges {
  std::vector<std::string> unavailable;  ///< robot names
  std::vector<std::pair<std::string, std::int64_t>> excluded;  ///< variable, value (cache index)
  struct Box {
    std::array<double, 3> size{0, 0, 0};  ///< m
    std::array<double, 6> pose{0, 0, 0, 0, 0, 0};  ///< x, y, z, roll, pitch, yaw
  };
  std::vector<Box> obstacles;
  bool empty() const { return unavailable.empty() && excluded.empty() && obstacles.empty(); }
};

struct PlanFile {
  std::string path;  ///< the file it was read from (read_plan), for messages; not written
  std::string cache, problem, input_hash, hash_parameters, algorithm, status, reason;
  std::uint64_t seed = 0;
  bool has_plan = false;  ///< false for infeasible / no_plan: no operations below
  int regrasps = 0;
  std::vector<PlanRobot> robots;  ///< the whole team
  std::vector<PlanOperation> operations;
  std::vector<PlanTransfer> transfers;
  std::vector<PlanCarry> carrying;
  std::vector<PlanRegrasp> regrasp_steps;
  double time_to_first_s = -1, time_to_best_s = -1, total_s = 0;
  std::uint64_t nodes = 0, steps = 0;
  std::string termination;  ///< why the search stopped
  struct Thread {
    std::string algorithm, termination;
    double seconds = 0;
    std::uint64_t nodes = 0, steps = 0, searches = 0, subproblems = 0;
  };
  std::vector<Thread> threads;
  std::vector<PlanImprovement> improvements;
  PlanChanges changes;  ///< empty: planned on the cache as it is
};

/// Writes the plan (temporary file, then rename). Throws InputError.
void write_plan(const std::string& path, const PlanFile& plan, Flush flush = Flush::ToDisk);
/// The plan as JSON text.
std::string plan_to_json(const PlanFile& plan);
/// Online changes as JSON ({"unavailable": [names], "excluded": [{"variable",
/// "value"}], "obstacles": [{"size": [3], "pose": [6]}]}, each key optional;
/// formats/README.md, "Changes"): from text (`origin` names it in errors) or
/// a file. Throws InputError naming the origin and the JSON pointer.
PlanChanges parse_changes(const std::string& text, const std::string& origin);
PlanChanges read_changes_file(const std::string& path);
/// Reads and checks a plan file; every error names the file and the JSON pointer (InputError).
PlanFile read_plan(const std::string& path);

}  // namespace teamgrasp::formats
