#pragma once
/// \file A numeric inverse kinematics for any serial arm (revolute, continuous
/// and prismatic joints), in the spirit of TRAC-IK: two solvers on the 6-D
/// pose error with the analytic geometric Jacobian race each other, with
/// random restarts within the limits when a start stalls:
/// - damped least squares (Levenberg-Marquardt damping adapted per step),
///   joint limits enforced by projection after every step (TRAC-IK's KDL side);
/// - a sequential quadratic programme (Gauss-Newton model, joint limits as
///   bounds of each step's quadratic programme solved by an active set, Armijo
///   line search), TRAC-IK's SQP side.
/// The race runs in one thread, the solvers taking turns start by start, so
/// that results do not depend on timing. Deterministic: it stops on iteration
/// and restart counts (a wall-clock budget is an option for benchmarks only).
///
/// NumericIk is immutable after construction and safe to share between
/// threads; each call takes its own random stream.
#include <cstdint>
#include <random>
#include <vector>

#include "formats/robot_model.hpp"
#include "precompute/kinematics.hpp"

namespace teamgrasp::precompute {

enum class IkMethod : std::uint8_t {
  Race,  ///< the two take turns (the SQP first), the first start that converges wins
  Dls,   ///< damped least squares alone
  Sqp,   ///< the sequential quadratic programme alone
};

struct NumericIkOptions {
  IkMethod method = IkMethod::Race;
  double position_tolerance = 1e-5;  ///< m
  double rotation_tolerance = 1e-5;  ///< rad
  int iterations = 60;               ///< damped steps per start before it counts as stalled
  int restarts = 200;                ///< starts after the first (random within the limits; in the race, the second also from the seed)
  double budget_s = 0;               ///< > 0: also stop when this much wall time has passed (benchmarks)
};

struct NumericIkStats {
  int starts = 0;      ///< starts made (the seed and the restarts)
  int iterations = 0;  ///< steps in all
  IkMethod solved_by = IkMethod::Race;  ///< the solver whose start converged (Race: none did)
};

class NumericIk {
 public:
  /// The arm of `robot` (its tool frame included).
  explicit NumericIk(const formats::RobotModel& robot);

  int dof() const { return fk_.dof(); }
  /// Solves for the tool pose `target` in the base-link frame from the seed in
  /// q (dof() values; out: the solution when true, else the best found).
  bool solve(const Pose& target, double* q, std::mt19937_64& rng, const NumericIkOptions& options,
             NumericIkStats* stats = nullptr) const;

  /// Tool pose for q and the 6 x dof geometric Jacobian (linear rows first, in
  /// the base-link frame, about the tool point), column-major in `jac`.
  Pose tool_and_jacobian(const double* q, double* jac) const;

 private:
  bool start_dls(const Pose& target, std::vector<double>& x, const NumericIkOptions& opt, double& cost,
                 NumericIkStats& st) const;
  bool start_sqp(const Pose& target, std::vector<double>& x, const NumericIkOptions& opt, double& cost,
                 NumericIkStats& st) const;
  void clamp(double* v) const;  // into the limits; continuous joints wrapped into [-pi, pi]

  ArmKinematics fk_;
  std::vector<double> lower_, upper_;
  std::vector<char> continuous_;
};

}  // namespace teamgrasp::precompute
