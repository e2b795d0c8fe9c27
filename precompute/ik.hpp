#pragma once
/// \file Whole-body inverse kinematics: planar base (x, y, yaw) plus the arm.
///
/// For arms of the youBot's class (a yaw joint about the base's vertical, then
/// a planar chain of parallel pitch joints, then a roll about the approach
/// axis) the arm is solved analytically and the 2-D family of whole-body
/// solutions of a grasp pose is parametrised exactly; any other chain gets
/// random starts of the numeric IK (precompute/numeric_ik.hpp: an SQP and
/// damped least squares racing, with restarts). Analytic solutions are polished with Ceres (joint
/// limits as bounds); every solution is accepted only within the position
/// and rotation tolerances.
///
/// WholeBodyIk is immutable after construction; its methods are thread-safe.
#include <array>
#include <cstdint>
#include <memory>
#include <unordered_set>
#include <vector>

#include "formats/input_file.hpp"
#include "formats/robot_model.hpp"
#include "precompute/kinematics.hpp"

namespace teamgrasp::precompute {

struct IkOptions {
  double position_tolerance = 1e-4;  ///< m
  double rotation_tolerance = 1e-3;  ///< rad
  int max_iterations = 50;           ///< Ceres iterations per refinement
  int sampled_seeds = 8;             ///< seeds per solve when no analytic solution exists
  /// Numeric IK (chains outside the analytic class): starts of the first
  /// solve before a pose counts as out of reach. The precompute uses fewer
  /// (it tries many bases per grasp, and a missed base costs little).
  int first_starts = 32;  // the precompute passes 4
};

struct BasePose {
  double x = 0, y = 0, yaw = 0;
};

class NumericIk;

/// Arm joint values (dof() entries used). The robot loader refuses chains of
/// more movable joints than this holds (formats::limits::kArmJoints).
using ArmConfig = std::array<double, formats::limits::kArmJoints>;

class WholeBodyIk {
 public:
  WholeBodyIk(const formats::RobotModel& robot, const IkOptions& options = {});
  ~WholeBodyIk();

  int dof() const { return fk_.dof(); }
  const ArmKinematics& fk() const { return fk_; }
  const IkOptions& options() const { return opt_; }
  /// Whether the arm is of the analytic class.
  bool analytic() const { return analytic_; }
  /// Horizontal reach of the arm from its yaw axis (m).
  double reach() const { return reach_; }

  /// Arm solutions (base fixed) for a tool pose in the base-link frame, within
  /// joint limits and tolerances; appends to `out` and returns how many.
  /// `seed` drives the sampled seeds of non-analytic chains. With `polish`
  /// false, analytic solutions skip the Ceres refinement (the caller refines
  /// the ones it keeps); sampled seeds are always refined.
  int solve_arm(const Pose& tool_in_base, std::vector<ArmConfig>& out, std::uint64_t seed,
                bool polish = true) const;

  /// Whether the tool position of `tool_in_base` may be reachable: always true
  /// for the analytic class; for other chains a reachability map built once
  /// (the tool positions of 200,000 seeded random configurations in 5 cm
  /// cells, grown by two cells in every direction), so that a base from which
  /// no configuration comes near is skipped without a solve.
  bool may_reach(const Pose& tool_in_base) const;

  /// Candidate base poses for a tool pose in the world: the base grid of
  /// `spacing` (m) and `yaw_step` (rad) restricted to where the arm can reach.
  void base_candidates(const Pose& tool_in_world, double spacing, double yaw_step,
                       std::vector<BasePose>& out) const;
  /// The most base_candidates gives for any tool pose (counted, not made).
  std::size_t base_candidate_bound(double spacing, double yaw_step) const;

  /// Ceres refinement of the arm (and of the base when `move_base`) towards the
  /// tool pose; joint limits are bounds. Returns whether the final error is
  /// within tolerance; writes the final errors.
  bool refine(const Pose& tool_in_world, BasePose& base, double* q, bool move_base, double* position_error,
              double* rotation_error) const;

  /// Position (m) and rotation (rad) error between two poses.
  static void pose_error(const Pose& target, const Pose& actual, double& position, double& rotation);

 private:
  bool detect_analytic();
  int solve_analytic(const Pose& tool_in_base, std::vector<ArmConfig>& out) const;

  const formats::RobotModel& robot_;
  ArmKinematics fk_;
  std::unique_ptr<NumericIk> numeric_;  // chains outside the analytic class
  std::unordered_set<std::uint64_t> reach_cells_;  // reachability map (generic chains)
  static constexpr double kReachCell = 0.05;  // m
  IkOptions opt_;
  bool analytic_ = false;
  double reach_ = 1.0;
  // Analytic-class geometry (base-link frame at q = 0).
  Eigen::Vector3d p1_ = Eigen::Vector3d::Zero();  // a point of the yaw axis (generic chains: the first joint at rest)
  double theta0_ = 0, s1_ = 1;    // plane heading at q1 = 0, yaw axis sign
  double s_[3] = {1, 1, 1};       // pitch axis signs
  double s5_ = 1;                 // roll axis sign along the approach
  Eigen::Vector2d o2_, r23_, r34_, r4t_;  // in-plane (u, w) vectors
  double alpha_t0_ = 0;           // approach angle at q = 0
};

}  // namespace teamgrasp::precompute
