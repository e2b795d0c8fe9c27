#include "validate/wrench.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace teamgrasp::validate {

bool pads_hold(const Eigen::Vector3d& f, const Eigen::Vector3d& t, double w, double mu, double e, double squeeze) {
  const double tol = 1e-9 * (1 + f.norm() + t.norm());
  // Unknowns: pad 1 (at +w/2 on y) tangential x, z; pad 2 (at -w/2) x, z;
  // normal forces n1 (pushing -y), n2 (pushing +y).
  // Equations: force x, z; moments x, z about the tool point; force y; the actuator.
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b;
  A(0, 0) = 1, A(0, 2) = 1;                      // fx
  A(1, 1) = 1, A(1, 3) = 1;                      // fz
  // Moment of a tangential force (x, 0, z) at (0, y, 0): (y z, 0, -y x).
  A(2, 1) = 0.5 * w, A(2, 3) = -0.5 * w;         // tx
  A(3, 0) = -0.5 * w, A(3, 2) = 0.5 * w;         // tz
  A(4, 4) = -1, A(4, 5) = 1;                     // fy
  A(5, 4) = 1, A(5, 5) = 1;                      // n1 + n2 = 2 squeeze
  b << f.x(), f.z(), t.x(), t.z(), f.y(), 2 * squeeze;
  Eigen::Matrix<double, 6, 1> x;
  if (!(w > 0)) {
    // No lever for moments across the jaw: they must vanish.
    if (std::abs(t.x()) > tol || std::abs(t.z()) > tol) return false;
    x << 0.5 * f.x(), 0.5 * f.z(), 0.5 * f.x(), 0.5 * f.z(), squeeze - 0.5 * f.y(), squeeze + 0.5 * f.y();
  } else {
    x = A.colPivHouseholderQr().solve(b);
  }
  const double n[2] = {x(4), x(5)};
  const double ft[2] = {std::hypot(x(0), x(1)), std::hypot(x(2), x(3))};
  double cap[2];
  for (int i = 0; i < 2; ++i) {
    if (n[i] < -tol) return false;
    const double limit = mu * std::max(0.0, n[i]);
    if (ft[i] > limit + tol) return false;
    const double r = limit > 0 ? std::min(1.0, ft[i] / limit) : 1.0;
    cap[i] = mu * e * std::max(0.0, n[i]) * std::sqrt(std::max(0.0, 1 - r * r));
  }
  // m1 + m2 = t.y with |m1| <= cap1, |m2| <= cap2: m1 in [-cap1, cap1] and in [t.y - cap2, t.y + cap2].
  const double lo = std::max(-cap[0], t.y() - cap[1]), hi = std::min(cap[0], t.y() + cap[1]);
  return lo <= hi + tol;
}

WrenchVerdict check_wrench(const formats::Pose& tool_world, double mass, const Eigen::Vector3d& com_world, double width,
                           double mu, double e, double force) {
  WrenchVerdict v;
  const Eigen::Vector3d weight(0, 0, -9.81 * mass);
  const Eigen::Matrix3d Rt = tool_world.linear().transpose();
  v.force = -(Rt * weight);
  v.torque = -(Rt * (com_world - tool_world.translation()).cross(weight));
  v.holds = pads_hold(v.force, v.torque, width, mu, e, force);
  // The least force, by bisection (holding is monotone in the squeeze).
  if (pads_hold(v.force, v.torque, width, mu, e, 0)) {
    v.needed = 0;
    return v;
  }
  double lo = 0, hi = 1;
  while (!pads_hold(v.force, v.torque, width, mu, e, hi)) {
    lo = hi;
    hi *= 2;
    if (hi > 1e12) {
      v.needed = std::numeric_limits<double>::infinity();
      return v;
    }
  }
  for (int k = 0; k < 80 && hi - lo > 1e-9 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (pads_hold(v.force, v.torque, width, mu, e, mid) ? hi : lo) = mid;
  }
  v.needed = hi;
  return v;
}

}  // namespace teamgrasp::validate
