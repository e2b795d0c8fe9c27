#include "precompute/numeric_ik.hpp"

#include "formats/input_file.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace teamgrasp::precompute {

using Eigen::Matrix3d;
using Eigen::Vector3d;

NumericIk::NumericIk(const formats::RobotModel& robot) : fk_(robot) {
  if (robot.dof() > static_cast<int>(formats::limits::kArmJoints))  // the loader refuses such arms; one built by hand is caught here
    throw std::invalid_argument("NumericIk: " + std::to_string(robot.dof()) + " arm joints, at most " +
                                std::to_string(formats::limits::kArmJoints));
  for (int k = 0; k < robot.dof(); ++k) {
    const auto& j = robot.joints[robot.arm_joints[k]];
    lower_.push_back(j.lower);
    upper_.push_back(j.upper);
    continuous_.push_back(j.type == formats::JointType::Continuous);
  }
}

Pose NumericIk::tool_and_jacobian(const double* q, double* jac) const {
  const auto& segs = fk_.segments();
  const int n = dof();
  Matrix3d R = Matrix3d::Identity();
  Vector3d t = Vector3d::Zero();
  std::array<Vector3d, formats::limits::kArmJoints> axis, origin;  // no allocation per call
  for (int k = 0; k < n; ++k) {
    const auto& s = segs[k];
    t = t + R * s.t;
    R = R * s.R;
    axis[k] = R * s.axis;
    origin[k] = t;
    if (s.prismatic) t = t + axis[k] * q[k];
    else R = R * Eigen::AngleAxisd(q[k], s.axis).toRotationMatrix();
  }
  const Pose end = fk_.tail() * fk_.tool();
  Pose tool = Pose::Identity();
  tool.linear() = R * end.linear();
  tool.translation() = t + R * end.translation();
  if (jac) {
    const Vector3d p = tool.translation();
    for (int k = 0; k < n; ++k) {
      double* c = jac + 6 * k;
      Vector3d lin, ang;
      if (segs[k].prismatic) {
        lin = axis[k];
        ang = Vector3d::Zero();
      } else {
        lin = axis[k].cross(p - origin[k]);
        ang = axis[k];
      }
      for (int r = 0; r < 3; ++r) c[r] = lin[r], c[3 + r] = ang[r];
    }
  }
  return tool;
}

namespace {

// The 6-D error (position, then rotation as an angle-axis vector in the base frame).
Eigen::Matrix<double, 6, 1> pose_error(const Pose& target, const Pose& got, double& pe, double& re) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = target.translation() - got.translation();
  const Eigen::AngleAxisd aa(target.linear() * got.linear().transpose());
  e.tail<3>() = aa.axis() * aa.angle();
  pe = e.head<3>().norm();
  re = std::abs(aa.angle());
  return e;
}

}  // namespace

namespace {

// Sized at run time up to the arm-joint limit, on the stack (no allocation per step).
constexpr int kMax = static_cast<int>(formats::limits::kArmJoints);
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Jac = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMax>;
using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMax, 1>;
using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMax, kMax>;

// Rotation errors weigh as if at this lever (m), so that both parts converge together.
constexpr double kLever = 0.2;
// A start whose cost has not fallen fourfold in this many steps is abandoned.
constexpr int kCheck = 8;

double weighted_cost(const Vec6& e) { return e.head<3>().squaredNorm() + kLever * kLever * e.tail<3>().squaredNorm(); }

// The pose error of x (and its Jacobian into J when given): e, its position
// and rotation parts pe and re, and the weighted cost, returned.
double evaluate(const NumericIk& ik, const Pose& target, const double* x, Jac* J, Vec6& e, double& pe, double& re) {
  e = pose_error(target, ik.tool_and_jacobian(x, J ? J->data() : nullptr), pe, re);
  return weighted_cost(e);
}

bool converged(double pe, double re, const NumericIkOptions& opt) {
  return pe <= opt.position_tolerance && re <= opt.rotation_tolerance;
}

// The stall test of both solvers: every kCheck steps the cost must have
// fallen fourfold since the last check, else the start is abandoned (a local
// minimum or a limit).
bool still_converging(int it, double cost, double& cost_before) {
  if (it == 0 || it % kCheck != 0) return true;
  if (cost > 0.25 * cost_before) return false;
  cost_before = cost;
  return true;
}

}  // namespace

// One start of the damped least squares: dq = J^T (J J^T + lambda^2 I)^-1 e on
// the weighted rows, the step projected into the limits, lambda adapted by the
// outcome (Levenberg-Marquardt).
bool NumericIk::start_dls(const Pose& target, std::vector<double>& x, const NumericIkOptions& opt, double& cost,
                          NumericIkStats& st) const {
  const int n = dof();
  std::vector<double> cand(n);
  Jac J(6, n);
  double pe, re;
  Vec6 e;
  cost = evaluate(*this, target, x.data(), &J, e, pe, re);
  double lambda = 1e-3, cost_before = cost;
  for (int it = 0; it < opt.iterations; ++it) {
    if (converged(pe, re, opt)) return true;
    if (!still_converging(it, cost, cost_before)) return false;
    Jac Jw = J;
    Jw.bottomRows<3>() *= kLever;
    Vec6 ew = e;
    ew.tail<3>() *= kLever;
    bool improved = false;
    for (int tries = 0; tries < 6 && !improved; ++tries) {
      const Eigen::Matrix<double, 6, 6> A = Jw * Jw.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
      const VecN dq = Jw.transpose() * A.ldlt().solve(ew);
      for (int k = 0; k < n; ++k) cand[k] = x[k] + dq[k];
      clamp(cand.data());
      double cpe, cre;
      Vec6 ce;
      const double ccost = evaluate(*this, target, cand.data(), nullptr, ce, cpe, cre);
      if (ccost < cost) {
        x = cand;
        cost = ccost;
        lambda = std::max(1e-7, lambda * 0.3);
        improved = true;
      } else {
        lambda = std::min(1e3, lambda * 10);
      }
    }
    ++st.iterations;
    if (!improved) return false;  // stalled
    evaluate(*this, target, x.data(), &J, e, pe, re);  // the cost is the candidate's already
  }
  return converged(pe, re, opt);
}

namespace {

using Held = std::array<signed char, kMax>;  // -1: held at its lower bound, +1: at its upper, 0: free

// The bounds on the step from x (continuous joints unbounded), and the joints
// held from the start: at a limit with the descent pointing out of it.
void step_bounds(int n, const std::vector<double>& x, const std::vector<double>& lower, const std::vector<double>& upper,
                 const std::vector<char>& continuous, const VecN& g, VecN& lo, VecN& hi, Held& held) {
  for (int k = 0; k < n; ++k) {
    lo[k] = continuous[k] ? -1e9 : lower[k] - x[k];
    hi[k] = continuous[k] ? 1e9 : upper[k] - x[k];
    held[k] = lo[k] >= 0 && g[k] > 0 ? -1 : (hi[k] <= 0 && g[k] < 0 ? 1 : 0);
  }
}

// One round of the active set: the free joints solved with the held ones at
// their limits, then the worst crossing one held at its limit. False when no
// joint is free or none crosses.
bool active_set_round(int n, const MatN& H, const VecN& g, const VecN& lo, const VecN& hi, Held& held, VecN& dq) {
  std::array<int, kMax> freej;
  int m = 0;
  for (int k = 0; k < n; ++k) {
    if (held[k]) dq[k] = held[k] < 0 ? lo[k] : hi[k];
    else freej[m++] = k;
  }
  if (m == 0) return false;
  MatN Hf(m, m);
  VecN rf(m);
  for (int a = 0; a < m; ++a) {
    double r = -g[freej[a]];
    for (int k = 0; k < n; ++k)
      if (held[k]) r -= H(freej[a], k) * dq[k];
    rf[a] = r;
    for (int b = 0; b < m; ++b) Hf(a, b) = H(freej[a], freej[b]);
  }
  const VecN sf = Hf.ldlt().solve(rf);
  int worst = -1;
  signed char side = 0;
  double excess = 0;
  for (int a = 0; a < m; ++a) {
    const int k = freej[a];
    dq[k] = sf[a];
    if (sf[a] - hi[k] > excess) excess = sf[a] - hi[k], worst = k, side = 1;
    if (lo[k] - sf[a] > excess) excess = lo[k] - sf[a], worst = k, side = -1;
  }
  if (worst < 0) return false;
  held[worst] = side;
  dq[worst] = side < 0 ? lo[worst] : hi[worst];
  return true;
}

// Primal active set on the box: solve the free joints, hold the worst
// crossing one at its limit, repeat (at most n rounds), then release held
// joints whose multiplier has the wrong sign (one pass). The step in dq,
// clamped into its bounds.
void bounded_step(int n, const MatN& H, const VecN& g, const VecN& lo, const VecN& hi, Held& held, VecN& dq) {
  for (int pass = 0; pass < 2; ++pass) {
    for (int round = 0; round <= n; ++round)
      if (!active_set_round(n, H, g, lo, hi, held, dq)) break;
    if (pass == 1) break;
    // Multipliers of the held joints: the model's gradient there.
    const VecN grad = H * dq + g;
    bool released = false;
    for (int k = 0; k < n; ++k)  // at the lower bound the multiplier is grad >= 0, at the upper grad <= 0
      if ((held[k] < 0 && grad[k] < 0) || (held[k] > 0 && grad[k] > 0)) held[k] = 0, released = true;
    if (!released) break;
  }
  for (int k = 0; k < n; ++k) dq[k] = std::clamp(dq[k], lo[k], hi[k]);
}

}  // namespace

// One start of the sequential quadratic programme: each step solves the
// quadratic model of the weighted squared error (the Gauss-Newton Hessian
// J^T J, a small Tikhonov term) subject to the joint limits as bounds on the
// step, by a primal active set (a joint whose step would cross its limit is
// held at the limit and the rest solved again; a held joint is released when
// the model's gradient points back inside); then an Armijo backtracking line
// search on the true error. Unlike the projection of the damped least
// squares, the step stays optimal for the free joints when a limit binds.
bool NumericIk::start_sqp(const Pose& target, std::vector<double>& x, const NumericIkOptions& opt, double& cost,
                          NumericIkStats& st) const {
  const int n = dof();
  std::vector<double> cand(n);
  Jac J(6, n);
  double pe, re;
  Vec6 e;
  cost = evaluate(*this, target, x.data(), &J, e, pe, re);
  double mu = 1e-6, cost_before = cost;
  VecN lo(n), hi(n), dq(n);
  Held held{};
  for (int it = 0; it < opt.iterations; ++it) {
    if (converged(pe, re, opt)) return true;
    if (!still_converging(it, cost, cost_before)) return false;
    Jac Jw = J;
    Jw.bottomRows<3>() *= kLever;
    Vec6 ew = e;
    ew.tail<3>() *= kLever;
    const MatN H = Jw.transpose() * Jw + mu * MatN::Identity(n, n);
    const VecN g = -(Jw.transpose() * ew);  // gradient of the model at dq = 0
    dq.setZero();
    step_bounds(n, x, lower_, upper_, continuous_, g, lo, hi, held);
    bounded_step(n, H, g, lo, hi, held, dq);
    // Armijo backtracking on the true cost along the (feasible) step.
    const double slope = g.dot(dq);  // < 0 for a descent step
    bool improved = false;
    for (double alpha = 1; alpha > 1e-3 && !improved; alpha *= 0.5) {
      for (int k = 0; k < n; ++k) cand[k] = x[k] + alpha * dq[k];
      clamp(cand.data());
      double cpe, cre;
      Vec6 ce;
      const double ccost = evaluate(*this, target, cand.data(), nullptr, ce, cpe, cre);
      if (ccost < cost + 1e-4 * alpha * 2 * std::min(0.0, slope) || (ccost < cost && alpha < 0.1)) {
        x = cand;
        cost = ccost;
        improved = true;
      }
    }
    ++st.iterations;
    if (!improved) {
      if (mu > 1e-1) return false;  // stalled
      mu *= 100;                    // a shorter, steeper step next
    } else {
      mu = std::max(1e-9, mu * 0.1);
    }
    evaluate(*this, target, x.data(), &J, e, pe, re);  // the cost is the candidate's already
  }
  return converged(pe, re, opt);
}

void NumericIk::clamp(double* v) const {
  for (int k = 0; k < dof(); ++k) {
    if (continuous_[k]) v[k] = std::remainder(v[k], 2 * M_PI);
    else v[k] = std::clamp(v[k], lower_[k], upper_[k]);
  }
}

bool NumericIk::solve(const Pose& target, double* q, std::mt19937_64& rng, const NumericIkOptions& opt,
                      NumericIkStats* stats) const {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const int n = dof();
  std::vector<double> seed(q, q + n), x(n), best(q, q + n);
  clamp(seed.data());
  double best_cost = 1e300;
  NumericIkStats st;
  std::uniform_real_distribution<double> U(0, 1);
  // The race, in one thread so that it stays deterministic (the precompute
  // already runs one solve per core): the two solvers take turns, each from
  // the seed first and then from random starts, and the first start that
  // converges wins. The SQP takes the first turn (alone, it needs fewer
  // steps on 7- and 8-joint chains: bench/README.md, "ik"). One method alone
  // takes every turn.
  const bool race = opt.method == IkMethod::Race;
  for (int start = 0; start <= opt.restarts; ++start) {
    if (start > 0 && opt.budget_s > 0 && std::chrono::duration<double>(Clock::now() - t0).count() >= opt.budget_s) break;
    const bool sqp = race ? start % 2 == 0 : opt.method == IkMethod::Sqp;
    const bool from_seed = race ? start < 2 : start == 0;
    if (from_seed) x = seed;
    else
      for (int k = 0; k < n; ++k) x[k] = continuous_[k] ? (2 * U(rng) - 1) * M_PI : lower_[k] + (upper_[k] - lower_[k]) * U(rng);
    clamp(x.data());
    ++st.starts;
    double cost;
    const bool ok = sqp ? start_sqp(target, x, opt, cost, st) : start_dls(target, x, opt, cost, st);
    if (ok) {
      std::copy(x.begin(), x.end(), q);
      st.solved_by = sqp ? IkMethod::Sqp : IkMethod::Dls;
      if (stats) *stats = st;
      return true;
    }
    if (cost < best_cost) best_cost = cost, best = x;
  }
  std::copy(best.begin(), best.end(), q);
  if (stats) *stats = st;
  return false;
}

}  // namespace teamgrasp::precompute
