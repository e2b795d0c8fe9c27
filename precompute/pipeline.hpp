#pragma once
/// \file The offline stage, part 1: grasps per part, then for every CSP
/// variable its values (whole-body configurations that grasp the input during
/// the operation and pass every unary filter). Parallel on TBB, deterministic
/// for a given seed at any thread count.
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "formats/problem.hpp"
#include "precompute/grasps.hpp"

namespace teamgrasp::precompute {

class ProgressMeter;

/// Resolution presets scale the problem's sampling (see formats/README.md).
enum class Resolution { Coarse, Default, Fine };
Resolution parse_resolution(const std::string& s);  ///< throws std::invalid_argument
const char* to_string(Resolution r);

struct PrecomputeOptions {
  std::uint64_t seed = 1;
  int threads = 0;                     ///< 0: all cores
  Resolution resolution = Resolution::Default;
  double position_tolerance = 1e-4;    ///< m, IK acceptance
  double rotation_tolerance = 1e-3;    ///< rad, IK acceptance
  double pad_tolerance = 1e-3;         ///< m, finger-pad contact allowance with the grasped part
  int cap_per_variable = -1;           ///< -1: the preset's (coarse 120, default 2000, fine 6000)
  double env_resolution = -1;          ///< m, OctoMap voxels; -1: the preset's
  double workspace_margin = 1.0;       ///< m around the operations beyond the arm's reach
  /// Called with a line of progress text (stage, counts); may be empty.
  std::function<void(const std::string&)> progress;
  /// Where the work stands, for progress lines with an estimate
  /// (precompute/progress.hpp); may be null. Never changes the results.
  ProgressMeter* meter = nullptr;
};

/// The sampling actually used, after the preset is applied.
struct EffectiveSampling {
  double grasp_spacing, approach_step_deg, base_spacing, base_yaw_step_deg, friction;
  int cap_per_variable;
  double env_resolution;
};
EffectiveSampling effective_sampling(const formats::Problem& pb, const PrecomputeOptions& opt);

/// Values of one variable, structure of arrays. joints is value-major
/// (joints[v * stride + k], stride = PrecomputeResult::dof, the largest dof
/// over the types; a value's type's dof entries come first, the rest are 0).
/// Sorted by grasp id, so the values of one type are contiguous.
struct VariableValues {
  std::vector<std::uint32_t> part, grasp;  ///< problem part index, global grasp id
  std::vector<std::uint32_t> type;         ///< robot type index of each value
  std::vector<double> x, y, yaw, joints, opening, quality;
  std::size_t size() const { return part.size(); }
};

/// What each stage left of one variable.
struct VariableStats {
  std::size_t grasps = 0;           ///< grasps of the input's parts
  std::size_t grasps_tried = 0;     ///< grasps processed before the cap was met
  std::size_t wrench_rejected = 0;  ///< grasps whose squeeze cannot hold the load (formats/README.md, "Grasp wrench")
  /// The least squeeze per pad (N) at which some tried grasp holds the load
  /// (infinity when none does or the type has no wrench check; see wrench_checked).
  double least_force = std::numeric_limits<double>::infinity();
  bool wrench_checked = false;      ///< the type declares a force (not null) and the input has mass
  std::size_t gripper_blocked = 0;  ///< grasps whose gripper alone touches the operation's parts
  std::size_t base_candidates = 0;  ///< base poses tried
  std::size_t ik_solves = 0;        ///< arm IK solves made
  std::size_t ik_skipped = 0;       ///< base poses skipped without a solve (the reachability map, WholeBodyIk::may_reach)
  std::size_t ik_solutions = 0;     ///< analytic/seeded arm solutions within limits
  std::size_t after_workspace = 0, after_self = 0, after_parts = 0, after_environment = 0;
  std::size_t refined = 0;          ///< within tolerance after the Ceres refinement
  std::size_t kept = 0;             ///< after the stratified cap
  double seconds = 0;
};

/// Grasps are per (robot type, part), because grippers differ: slot
/// s = type * parts + part. Global grasp ids are type-major: every grasp of
/// type 0 in part order, then type 1, ... (for one type, slot = part).
struct PrecomputeResult {
  EffectiveSampling sampling;
  int type_count = 1;                      ///< robot types of the problem
  std::size_t part_count = 0;              ///< parts of the problem
  std::vector<std::vector<Grasp>> grasps;  ///< per slot (type * parts + part), part frame
  std::vector<GraspStats> grasp_stats;     ///< per slot
  std::vector<std::uint32_t> grasp_offset; ///< global id of slot s's first grasp (size slots + 1)
  std::vector<VariableValues> values;      ///< per problem variable
  std::vector<VariableStats> stats;        ///< per problem variable (all types summed)
  std::vector<std::vector<VariableStats>> type_stats;  ///< [variable][type]
  std::vector<std::vector<char>> type_eligible;        ///< [variable][type]: the type may hold the input (payload)
  std::vector<std::string> skipped;        ///< "values  op/input: type T skipped: payload ..." lines
  double grasp_seconds = 0, values_seconds = 0;
  int dof = 0;                             ///< joint stride: the largest dof over the types

  /// Slot, type and part of a global grasp id.
  std::size_t grasp_slot(std::uint32_t gid) const;
  int grasp_type(std::uint32_t gid) const { return static_cast<int>(grasp_slot(gid) / part_count); }
  int grasp_part(std::uint32_t gid) const { return static_cast<int>(grasp_slot(gid) % part_count); }
  const Grasp& grasp(std::uint32_t gid) const {
    const std::size_t s = grasp_slot(gid);
    return grasps[s][gid - grasp_offset[s]];
  }
};

/// The largest arm dof over the problem's types.
int joint_stride(const formats::Problem& pb);

/// Thrown when a variable ends with no value; names the operation, the input
/// and the stage that emptied it.
class NoValuesError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The workspace in x and y: the operations' bounding box grown by the arm's
/// reach, 0.5 m for the base and `margin`.
void workspace_bounds(const formats::Problem& pb, double reach, double margin, Eigen::Vector2d& lo, Eigen::Vector2d& hi);

/// Runs grasps and values for the whole problem.
PrecomputeResult run_precompute(const formats::Problem& pb, const PrecomputeOptions& opt);

/// The first stage alone: the grasps of every (type, part), and `values`,
/// `stats`, `type_stats` and `type_eligible` sized to the problem's variables
/// and empty. Cheap next to the values; every process of a sharded or
/// distributed precompute runs it (the same grasps, the same ids).
PrecomputeResult run_grasp_stage(const formats::Problem& pb, const PrecomputeOptions& opt);
/// The values of the variables v with which[v] != 0, into res (after
/// run_grasp_stage). A variable's values depend on the seed, the grasps, its
/// operation and the environment only, never on which other variables are
/// computed, in which process or at how many threads.
void run_value_stage(const formats::Problem& pb, const PrecomputeOptions& opt, PrecomputeResult& res,
                     const std::vector<char>& which);
/// The least squeeze per pad (N) at which `grasp` (of problem part `part`)
/// holds variable v's load: its input at its operation and, for an assembly
/// input, the producer's output at the producer's pose (formats/README.md,
/// "Grasp wrench"); infinity when no force does.
double needed_grip_force(const formats::Problem& pb, std::size_t v, int part, const Grasp& grasp,
                         const formats::GripperMeasure& pads, double mu);
/// Variable v's loads, gathered once for all its grasps (an assembly of k
/// parts would cost k per grasp otherwise): per load (the input at the
/// operation; an assembly input's producer output at the producer), its mass,
/// centre of mass and the world pose of each of its parts.
struct GripLoad {
  struct Load {
    double mass = 0;
    Eigen::Vector3d com = Eigen::Vector3d::Zero();
    std::vector<std::pair<int, formats::Pose>> parts;  ///< (part, world pose of the part frame), by part
  };
  std::vector<Load> loads;
};
GripLoad grip_load(const formats::Problem& pb, std::size_t v);
double needed_grip_force(const formats::Problem& pb, const GripLoad& load, int part, const Grasp& grasp,
                         const formats::GripperMeasure& pads, double mu);
/// Per variable and robot type: the least force at which some grasp of the
/// type on the input's parts holds the load (after run_grasp_stage; infinity
/// when the type has no grasp there). What `teamgrasp check` reports.
std::vector<std::vector<double>> least_grip_forces(const formats::Problem& pb, const PrecomputeResult& grasps);

/// The "values  op/input: type T skipped: payload ..." lines of the problem.
std::vector<std::string> payload_skips(const formats::Problem& pb);

}  // namespace teamgrasp::precompute
