#include "precompute/numeric_ik.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>

namespace teamgrasp::precompute {

using Eigen::Matrix3d;
using Eigen::Vector3d;

NumericIk::NumericIk(const formats::RobotModel& robot) : fk_(robot) {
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
  std::vector<Vector3d> axis(n), origin(n);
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

bool NumericIk::solve(const Pose& target, double* q, std::mt19937_64& rng, const NumericIkOptions& opt,
                      NumericIkStats* stats) const {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const int n = dof();
  // Rotation errors weigh as if at this lever (m), so that both parts converge together.
  const double w = 0.2;
  std::vector<double> x(q, q + n), cand(n), best(q, q + n);
  double best_cost = 1e300;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, n);
  auto clamp = [&](std::vector<double>& v) {
    for (int k = 0; k < n; ++k) {
      if (continuous_[k]) v[k] = std::remainder(v[k], 2 * M_PI);
      else v[k] = std::clamp(v[k], lower_[k], upper_[k]);
    }
  };
  NumericIkStats st;
  std::uniform_real_distribution<double> U(0, 1);
  for (int start = 0; start <= opt.restarts; ++start) {
    if (start > 0) {
      if (opt.budget_s > 0 && std::chrono::duration<double>(Clock::now() - t0).count() >= opt.budget_s) break;
      for (int k = 0; k < n; ++k) x[k] = continuous_[k] ? (2 * U(rng) - 1) * M_PI : lower_[k] + (upper_[k] - lower_[k]) * U(rng);
    }
    clamp(x);
    ++st.starts;
    double pe, re;
    Pose got = tool_and_jacobian(x.data(), J.data());
    Eigen::Matrix<double, 6, 1> e = pose_error(target, got, pe, re);
    auto cost_of = [&](const Eigen::Matrix<double, 6, 1>& v) { return v.head<3>().squaredNorm() + w * w * v.tail<3>().squaredNorm(); };
    double cost = cost_of(e);
    double lambda = 1e-3;
    double cost_before = cost;  // the cost kCheck steps ago: a start that stops converging is abandoned
    constexpr int kCheck = 8;
    for (int it = 0; it < opt.iterations; ++it) {
      if (it > 0 && it % kCheck == 0) {
        if (cost > 0.25 * cost_before) break;  // slow progress: a local minimum or a limit; restart
        cost_before = cost;
      }
      if (pe <= opt.position_tolerance && re <= opt.rotation_tolerance) {
        std::copy(x.begin(), x.end(), q);
        st.iterations += it;
        if (stats) *stats = st;
        return true;
      }
      // Weighted damped least squares: dq = J^T (J J^T + lambda^2 I)^-1 e, rows scaled by the weights.
      Eigen::Matrix<double, 6, Eigen::Dynamic> Jw = J;
      Jw.bottomRows<3>() *= w;
      Eigen::Matrix<double, 6, 1> ew = e;
      ew.tail<3>() *= w;
      bool improved = false;
      for (int tries = 0; tries < 6 && !improved; ++tries) {
        const Eigen::Matrix<double, 6, 6> A = Jw * Jw.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
        const Eigen::VectorXd dq = Jw.transpose() * A.ldlt().solve(ew);
        for (int k = 0; k < n; ++k) cand[k] = x[k] + dq[k];
        clamp(cand);
        double cpe, cre;
        const Pose cgot = tool_and_jacobian(cand.data(), nullptr);
        const Eigen::Matrix<double, 6, 1> ce = pose_error(target, cgot, cpe, cre);
        const double ccost = cost_of(ce);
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
      if (!improved) break;  // stalled (a limit or a local minimum): restart
      got = tool_and_jacobian(x.data(), J.data());
      e = pose_error(target, got, pe, re);
    }
    if (pe <= opt.position_tolerance && re <= opt.rotation_tolerance) {
      std::copy(x.begin(), x.end(), q);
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
