#include "precompute/ik.hpp"
#include "precompute/numeric_ik.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <array>

namespace teamgrasp::precompute {

using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

// A reachability-map cell's key (21 bits per axis, offset to stay positive).
std::uint64_t reach_key(long long x, long long y, long long z) {
  auto part = [](long long v) { return static_cast<std::uint64_t>((v + (1LL << 20)) & ((1LL << 21) - 1)); };
  return (part(x) << 42) | (part(y) << 21) | part(z);
}

double wrap(double a) {
  a = std::fmod(a + M_PI, 2 * M_PI);
  if (a < 0) a += 2 * M_PI;
  return a - M_PI;
}

// Brings an angle into [lo, hi] by whole turns when possible.
bool into_limits(double& q, double lo, double hi) {
  for (double k : {0.0, -2 * M_PI, 2 * M_PI}) {
    if (q + k >= lo - 1e-12 && q + k <= hi + 1e-12) {
      q = std::clamp(q + k, lo, hi);
      return true;
    }
  }
  return false;
}

Vector2d rot2(double c, const Vector2d& v) {
  // Rotation of an in-plane (u, w) vector by a pitch angle c (angle measured from w towards u).
  return {v.x() * std::cos(c) + v.y() * std::sin(c), -v.x() * std::sin(c) + v.y() * std::cos(c)};
}

double angle_of(const Vector2d& v) { return std::atan2(v.x(), v.y()); }

// Templated whole-body FK for Ceres.
template <typename T>
void compose(const T R[9], const T t[3], const T M[9], const T m[3], T Ro[9], T to[3]) {
  T Rn[9], tn[3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Rn[3 * r + c] = R[3 * r] * M[c] + R[3 * r + 1] * M[3 + c] + R[3 * r + 2] * M[6 + c];
    tn[r] = R[3 * r] * m[0] + R[3 * r + 1] * m[1] + R[3 * r + 2] * m[2] + t[r];
  }
  for (int k = 0; k < 9; ++k) Ro[k] = Rn[k];
  for (int k = 0; k < 3; ++k) to[k] = tn[k];
}

template <typename T>
void fixed_to(const Pose& p, T M[9], T m[3]) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) M[3 * r + c] = T(p.linear()(r, c));
    m[r] = T(p.translation()[r]);
  }
}

struct PoseResidual {
  const ArmKinematics* fk;
  Pose target;
  const double* fixed_base;  // null when the base is a parameter block
  double rotation_weight;

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    const T* base = fixed_base ? nullptr : params[0];
    const T* q = params[fixed_base ? 0 : 1];
    T bx = fixed_base ? T(fixed_base[0]) : base[0];
    T by = fixed_base ? T(fixed_base[1]) : base[1];
    T byaw = fixed_base ? T(fixed_base[2]) : base[2];
    using std::cos;
    using std::sin;
    T R[9] = {cos(byaw), -sin(byaw), T(0), sin(byaw), cos(byaw), T(0), T(0), T(0), T(1)};
    T t[3] = {bx, by, T(0)};
    const auto& segs = fk->segments();
    for (std::size_t k = 0; k < segs.size(); ++k) {
      const auto& s = segs[k];
      T M[9], m[3];
      Pose fixed = Pose::Identity();
      fixed.linear() = s.R;
      fixed.translation() = s.t;
      fixed_to(fixed, M, m);
      compose(R, t, M, m, R, t);
      T J[9], j[3] = {T(0), T(0), T(0)};
      if (s.prismatic) {
        for (int a = 0; a < 9; ++a) J[a] = T((a % 4) == 0 ? 1.0 : 0.0);
        for (int a = 0; a < 3; ++a) j[a] = T(s.axis[a]) * q[k];
      } else {
        const T c = cos(q[k]), sn = sin(q[k]), v = T(1) - c;
        const T ax = T(s.axis.x()), ay = T(s.axis.y()), az = T(s.axis.z());
        J[0] = c + ax * ax * v;      J[1] = ax * ay * v - az * sn; J[2] = ax * az * v + ay * sn;
        J[3] = ay * ax * v + az * sn; J[4] = c + ay * ay * v;     J[5] = ay * az * v - ax * sn;
        J[6] = az * ax * v - ay * sn; J[7] = az * ay * v + ax * sn; J[8] = c + az * az * v;
      }
      compose(R, t, J, j, R, t);
    }
    {
      T M[9], m[3];
      fixed_to(Pose(fk->tail() * fk->tool()), M, m);
      compose(R, t, M, m, R, t);
    }
    for (int k = 0; k < 3; ++k) residual[k] = t[k] - T(target.translation()[k]);
    // Rotation error: angle-axis of target^T * R (column-major for Ceres).
    T E[9];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        T acc = T(0);
        for (int k = 0; k < 3; ++k) acc += T(target.linear()(k, r)) * R[3 * k + c];
        E[3 * c + r] = acc;  // column-major
      }
    T aa[3];
    ceres::RotationMatrixToAngleAxis(E, aa);
    for (int k = 0; k < 3; ++k) residual[3 + k] = T(rotation_weight) * aa[k];
    return true;
  }
};

}  // namespace

WholeBodyIk::WholeBodyIk(const formats::RobotModel& robot, const IkOptions& options)
    : robot_(robot), fk_(robot), opt_(options) {
  if (robot.dof() > static_cast<int>(formats::limits::kArmJoints))  // ArmConfig's size; the loader refuses more
    throw std::invalid_argument("WholeBodyIk: " + std::to_string(robot.dof()) + " arm joints, at most " +
                                std::to_string(formats::limits::kArmJoints));
  analytic_ = detect_analytic();
  if (!analytic_) numeric_ = std::make_unique<NumericIk>(robot);
  if (!analytic_) {
    // The first joint's position at rest (the centre of the reachable ring of
    // base_candidates), and the reach: the offsets along the chain beyond it
    // plus every prismatic joint's longest travel.
    p1_ = fk_.segments().empty() ? Vector3d::Zero() : fk_.segments()[0].t;
    double r = 0;
    for (std::size_t k = 1; k < fk_.segments().size(); ++k) r += fk_.segments()[k].t.norm();
    for (int k = 0; k < dof(); ++k)
      if (fk_.segments()[k].prismatic) {
        const auto& j = robot_.joints[robot_.arm_joints[k]];
        r += std::max(std::abs(j.lower), std::abs(j.upper));
      }
    reach_ = r + (fk_.tail() * fk_.tool()).translation().norm();
    // The reachability map: tool positions of seeded random configurations.
    std::mt19937_64 rng(0x7ea5c4);
    std::uniform_real_distribution<double> U(0, 1);
    std::vector<double> q(dof());
    std::set<std::array<long long, 3>> occupied;
    for (int n = 0; n < 200000; ++n) {
      for (int k = 0; k < dof(); ++k) {
        const auto& j = robot_.joints[robot_.arm_joints[k]];
        q[k] = j.lower + (j.upper - j.lower) * U(rng);
      }
      const Vector3d p = fk_.tool_in_base(q.data()).translation();
      occupied.insert({std::llround(std::floor(p.x() / kReachCell)), std::llround(std::floor(p.y() / kReachCell)),
                       std::llround(std::floor(p.z() / kReachCell))});
    }
    // Grown by two cells in every direction (sampling thins out at the workspace's edge).
    for (const auto& c : occupied)
      for (int dx = -2; dx <= 2; ++dx)
        for (int dy = -2; dy <= 2; ++dy)
          for (int dz = -2; dz <= 2; ++dz) reach_cells_.insert(reach_key(c[0] + dx, c[1] + dy, c[2] + dz));
  }
}

bool WholeBodyIk::may_reach(const Pose& tool_in_base) const {
  if (analytic_) return true;
  const Vector3d p = tool_in_base.translation();
  return reach_cells_.count(reach_key(std::llround(std::floor(p.x() / kReachCell)), std::llround(std::floor(p.y() / kReachCell)),
                                      std::llround(std::floor(p.z() / kReachCell)))) > 0;
}

WholeBodyIk::~WholeBodyIk() = default;

bool WholeBodyIk::detect_analytic() {
  if (dof() != 5) return false;
  for (int ji : robot_.arm_joints)
    if (robot_.joints[ji].type == formats::JointType::Prismatic) return false;
  // Joint frames at q = 0 in the base-link frame.
  std::vector<Vector3d> O, A;
  Pose T = Pose::Identity();
  for (const auto& s : fk_.segments()) {
    Pose f = Pose::Identity();
    f.linear() = s.R;
    f.translation() = s.t;
    T = T * f;
    O.push_back(T.translation());
    A.push_back(T.linear() * s.axis);
  }
  const Pose tool = T * fk_.tail() * fk_.tool();
  const Vector3d z = Vector3d::UnitZ();
  const double eps = 1e-9;
  if (A[0].cross(z).norm() > eps) return false;
  const Vector3d n = A[1];
  if (std::abs(n.dot(z)) > eps) return false;
  if (A[2].cross(n).norm() > eps || A[3].cross(n).norm() > eps) return false;
  const Vector3d at = tool.linear().col(2), Ot = tool.translation();
  if (A[4].cross(at).norm() > eps) return false;
  if ((Ot - O[4]).cross(A[4]).norm() > 1e-9) return false;  // tool point on the roll axis
  const Vector3d u = n.cross(z);
  auto in_plane = [&](const Vector3d& p) { return std::abs((p - O[0]).dot(n)) < eps; };
  for (int k = 1; k < 5; ++k)
    if (!in_plane(O[k])) return false;
  if (!in_plane(Ot) || std::abs(at.dot(n)) > eps) return false;
  auto uv = [&](const Vector3d& p) { return Vector2d((p - O[0]).dot(u), (p - O[0]).dot(z)); };
  p1_ = O[0];
  s1_ = A[0].dot(z) > 0 ? 1 : -1;
  theta0_ = std::atan2(u.y(), u.x());
  for (int k = 0; k < 3; ++k) s_[k] = A[1 + k].dot(n) > 0 ? 1 : -1;
  s5_ = A[4].dot(at) > 0 ? 1 : -1;
  o2_ = uv(O[1]);
  r23_ = uv(O[2]) - uv(O[1]);
  r34_ = uv(O[3]) - uv(O[2]);
  r4t_ = uv(Ot) - uv(O[3]);
  alpha_t0_ = std::atan2(at.dot(u), at.dot(z));
  reach_ = o2_.norm() + r23_.norm() + r34_.norm() + r4t_.norm();
  return true;
}

void WholeBodyIk::pose_error(const Pose& target, const Pose& actual, double& position, double& rotation) {
  position = (target.translation() - actual.translation()).norm();
  rotation = Eigen::AngleAxisd(target.linear().transpose() * actual.linear()).angle();
}

int WholeBodyIk::solve_analytic(const Pose& tb, std::vector<ArmConfig>& out) const {
  const Vector3d p = tb.translation(), a = tb.linear().col(2), ystar = tb.linear().col(1);
  const Vector3d z = Vector3d::UnitZ();
  Vector3d v = p - p1_;
  v.z() = 0;
  std::vector<double> headings;
  if (v.norm() > 1e-9) {
    headings = {std::atan2(v.y(), v.x()), std::atan2(v.y(), v.x()) + M_PI};
  } else if (std::hypot(a.x(), a.y()) > 1e-9) {
    headings = {std::atan2(a.y(), a.x()), std::atan2(a.y(), a.x()) + M_PI};
  } else {
    headings = {0.0, M_PI};
  }
  const auto& J = robot_.joints;
  const auto& arm = robot_.arm_joints;
  const double L1 = r23_.norm(), L2 = r34_.norm();
  int found = 0;
  for (double th : headings) {
    const Vector3d u(std::cos(th), std::sin(th), 0), n = z.cross(u);
    if (std::abs(a.dot(n)) > 1e-7 || std::abs((p - p1_).dot(n)) > 1e-7) continue;
    double q1 = s1_ * wrap(th - theta0_);
    if (!into_limits(q1, J[arm[0]].lower, J[arm[0]].upper)) continue;
    const Vector2d tp((p - p1_).dot(u), (p - p1_).dot(z));
    const double alpha = std::atan2(a.dot(u), a.dot(z));
    const double c4 = alpha - alpha_t0_;
    const Vector2d W = tp - o2_ - rot2(c4, r4t_);
    const double D = (W.squaredNorm() - L1 * L1 - L2 * L2) / (2 * L1 * L2);
    if (std::abs(D) > 1 + 1e-12) continue;
    const double g0 = std::acos(std::clamp(D, -1.0, 1.0));
    for (double gamma : {g0, -g0}) {
      const double phi1 = angle_of(W) - std::atan2(L2 * std::sin(gamma), L1 + L2 * std::cos(gamma));
      const double c2 = phi1 - angle_of(r23_);
      const double c3 = phi1 + gamma - angle_of(r34_);
      ArmConfig q{};
      q[0] = q1;
      q[1] = wrap(c2 / s_[0]);
      q[2] = wrap((c3 - c2) / s_[1]);
      q[3] = wrap((c4 - c3) / s_[2]);
      q[4] = 0;
      bool ok = true;
      for (int k = 1; k < 4 && ok; ++k) ok = into_limits(q[k], J[arm[k]].lower, J[arm[k]].upper);
      if (!ok) continue;
      const Pose T0 = fk_.tool_in_base(q.data());
      const Vector3d y0 = T0.linear().col(1), a0 = T0.linear().col(2);
      q[4] = s5_ * std::atan2(y0.cross(ystar).dot(a0), y0.dot(ystar));
      if (!into_limits(q[4], J[arm[4]].lower, J[arm[4]].upper)) continue;
      double pe, re;
      pose_error(tb, fk_.tool_in_base(q.data()), pe, re);
      if (pe > opt_.position_tolerance || re > opt_.rotation_tolerance) continue;
      out.push_back(q);
      ++found;
      if (gamma == 0) break;  // both elbows coincide
    }
  }
  return found;
}

int WholeBodyIk::solve_arm(const Pose& tool_in_base, std::vector<ArmConfig>& out, std::uint64_t seed,
                           bool polish) const {
  const std::size_t before = out.size();
  if (analytic_) {
    std::vector<ArmConfig> raw;
    solve_analytic(tool_in_base, raw);
    if (!polish) {
      out.insert(out.end(), raw.begin(), raw.end());
      return static_cast<int>(raw.size());
    }
    for (auto& q : raw) {
      // Polish with Ceres (the analytic solution is already within tolerance;
      // the refinement keeps the contract for every chain).
      BasePose b;
      double pe, re;
      if (refine(tool_in_base, b, q.data(), false, &pe, &re)) out.push_back(q);
    }
    return static_cast<int>(out.size() - before);
  }
  // Other chains: the numeric IK (precompute/numeric_ik.hpp, the SQP and the
  // damped least squares racing, analytic Jacobian). A first solve from a
  // random start within the limits with up to first_starts starts in all
  // (the race: SQP, damped least squares, SQP, ...); when it succeeds,
  // sampled_seeds - 1 further single starts (each the race's first turn, an
  // SQP start) look for other solutions.
  std::mt19937_64 rng(seed);
  NumericIkOptions no;
  no.position_tolerance = std::min(1e-6, opt_.position_tolerance);
  no.rotation_tolerance = std::min(1e-6, opt_.rotation_tolerance);
  no.iterations = 60;
  for (int s = 0; s < opt_.sampled_seeds; ++s) {
    ArmConfig q{};
    for (int k = 0; k < dof(); ++k) {
      const auto& j = robot_.joints[robot_.arm_joints[k]];
      q[k] = std::uniform_real_distribution<>(j.lower, j.upper)(rng);
    }
    no.restarts = s == 0 ? std::max(0, opt_.first_starts - 1) : 0;
    if (!numeric_->solve(tool_in_base, q.data(), rng, no)) {
      if (s == 0) break;  // no solution from first_starts starts: taken as out of reach
      continue;
    }
    double pe, re;
    pose_error(tool_in_base, fk_.tool_in_base(q.data()), pe, re);
    if (pe > opt_.position_tolerance || re > opt_.rotation_tolerance || !robot_.within_limits(q.data(), 1e-12)) continue;
    bool dup = false;
    for (std::size_t i = before; i < out.size() && !dup; ++i) {
      double d = 0;
      for (int k = 0; k < dof(); ++k) d = std::max(d, std::abs(out[i][k] - q[k]));
      dup = d < 1e-3;
    }
    if (!dup) out.push_back(q);
  }
  return static_cast<int>(out.size() - before);
}

void WholeBodyIk::base_candidates(const Pose& tw, double spacing, double yaw_step, std::vector<BasePose>& out) const {
  out.clear();
  const Vector3d p = tw.translation(), a = tw.linear().col(2);
  const int n_yaw = std::max(1, static_cast<int>(std::lround(2 * M_PI / yaw_step)));
  if (analytic_) {
    // The exact 2-D family: the arm plane contains the grasp's approach, the
    // yaw axis stands at horizontal distance d from the tool point along it,
    // and the base heading psi is free.
    std::vector<Vector3d> dirs;
    const double ah = std::hypot(a.x(), a.y());
    if (ah > 1e-6) {
      const Vector3d u(a.x() / ah, a.y() / ah, 0);
      dirs = {u, -u};
    } else {
      for (int k = 0; k < n_yaw; ++k) {
        const double b = 2 * M_PI * k / n_yaw;
        dirs.emplace_back(std::cos(b), std::sin(b), 0);
      }
    }
    const Vector3d p1h(p1_.x(), p1_.y(), 0);
    for (const auto& u : dirs)
      for (double d = 0.5 * spacing; d <= reach_; d += spacing) {
        const Vector3d axis_point = Vector3d(p.x(), p.y(), 0) - d * u;
        for (int k = 0; k < n_yaw; ++k) {
          const double psi = wrap(2 * M_PI * k / n_yaw);
          const Vector3d off = Eigen::AngleAxisd(psi, Vector3d::UnitZ()) * p1h;
          out.push_back({axis_point.x() - off.x(), axis_point.y() - off.y(), psi});
        }
      }
    return;
  }
  // Generic chains: a grid of base positions in the reachable ring around the
  // tool point, every heading; the whole-body refinement moves the base.
  const double rmax = reach_ + p1_.head<2>().norm();
  for (double x = -rmax; x <= rmax; x += spacing)
    for (double y = -rmax; y <= rmax; y += spacing) {
      const double r = std::hypot(x, y);
      if (r > rmax || r < 0.5 * spacing) continue;
      for (int k = 0; k < n_yaw; ++k) out.push_back({p.x() + x, p.y() + y, wrap(2 * M_PI * k / n_yaw)});
    }
}

std::size_t WholeBodyIk::base_candidate_bound(double spacing, double yaw_step) const {
  const auto n_yaw = static_cast<std::size_t>(std::max(1, static_cast<int>(std::lround(2 * M_PI / yaw_step))));
  if (analytic_) {
    // A vertical approach: every heading of the arm plane (the most directions).
    const auto steps = static_cast<std::size_t>(std::max(0.0, std::floor((reach_ - 0.5 * spacing) / spacing) + 1));
    return n_yaw * steps * n_yaw;
  }
  const double rmax = reach_ + p1_.head<2>().norm();
  const auto side = static_cast<std::size_t>(std::floor(2 * rmax / spacing) + 1);
  return side * side * n_yaw;
}

bool WholeBodyIk::refine(const Pose& tool_in_world, BasePose& base, double* q, bool move_base, double* pe,
                         double* re) const {
  const int n = dof();
  double b[3] = {base.x, base.y, base.yaw};
  auto* functor = new PoseResidual{&fk_, tool_in_world, move_base ? nullptr : b, 0.1};
  auto* cost = new ceres::DynamicAutoDiffCostFunction<PoseResidual, 8>(functor);
  std::vector<double*> blocks;
  if (move_base) {
    cost->AddParameterBlock(3);
    blocks.push_back(b);
  }
  cost->AddParameterBlock(n);
  blocks.push_back(q);
  cost->SetNumResiduals(6);
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  problem.AddResidualBlock(cost, nullptr, blocks);
  for (int k = 0; k < n; ++k) {
    const auto& j = robot_.joints[robot_.arm_joints[k]];
    q[k] = std::clamp(q[k], j.lower, j.upper);
    problem.SetParameterLowerBound(q, k, j.lower);
    problem.SetParameterUpperBound(q, k, j.upper);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = opt_.max_iterations;
  so.function_tolerance = 1e-14;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  base = {b[0], b[1], wrap(b[2])};
  double perr, rerr;
  pose_error(tool_in_world, fk_.tool_in_world(base.x, base.y, base.yaw, q), perr, rerr);
  if (pe) *pe = perr;
  if (re) *re = rerr;
  return perr <= opt_.position_tolerance && rerr <= opt_.rotation_tolerance && robot_.within_limits(q, 1e-12);
}

}  // namespace teamgrasp::precompute
