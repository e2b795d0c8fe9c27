#include "precompute/wrench.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace teamgrasp::precompute {

GraspLoad gravity_load(const formats::Pose& tool_world, double mass, const Eigen::Vector3d& com_world) {
  const Eigen::Matrix3d R = tool_world.linear();
  const Eigen::Vector3d g_world(0, 0, -kGravity * mass);
  const Eigen::Vector3d r_world = com_world - tool_world.translation();
  GraspLoad L;
  // The pads balance gravity: they supply minus its force and moment.
  L.force = -(R.transpose() * g_world);
  L.torque = -(R.transpose() * r_world.cross(g_world));
  return L;
}

bool grasp_holds(const GraspLoad& L, double width, double mu, double e, double F) {
  const double fx = L.force.x(), fy = L.force.y(), fz = L.force.z();
  const double tx = L.torque.x(), ty = L.torque.y(), tz = L.torque.z();
  const double scale = 1e-12 * (1 + L.force.norm() + L.torque.norm());
  // Normal forces: the pad at +y pushes along -y, the one at -y along +y.
  const double n1 = F - 0.5 * fy, n2 = F + 0.5 * fy;
  if (n1 < -scale || n2 < -scale) return false;
  // Tangential forces: their sum is (fx, fz); their difference makes the
  // moments about x and z (a couple `width` apart along y).
  const double moment = std::abs(tx) + std::abs(tz);
  if (moment > scale && !(width > 0)) return false;
  const double dx = width > 0 ? -2 * tz / width : 0, dz = width > 0 ? 2 * tx / width : 0;
  const double t1 = 0.5 * std::hypot(fx + dx, fz + dz), t2 = 0.5 * std::hypot(fx - dx, fz - dz);
  // Per pad: the torsional moment it can add with its tangential force.
  auto capacity = [&](double n, double t) {
    const double limit = mu * std::max(n, 0.0);
    if (t > limit + scale) return -1.0;
    if (limit <= 0) return 0.0;
    const double u = std::min(1.0, t / limit);
    return mu * e * std::max(n, 0.0) * std::sqrt(std::max(0.0, 1 - u * u));
  };
  const double c1 = capacity(n1, t1), c2 = capacity(n2, t2);
  if (c1 < 0 || c2 < 0) return false;
  return std::abs(ty) <= c1 + c2 + scale;
}

double least_grip_force(const GraspLoad& L, double width, double mu, double e) {
  if (grasp_holds(L, width, mu, e, 0)) return 0;
  // Holding is monotone in the force: bracket, then bisect.
  double hi = 1;
  while (!grasp_holds(L, width, mu, e, hi)) {
    hi *= 2;
    if (hi > 1e12) return std::numeric_limits<double>::infinity();
  }
  double lo = hi / 2;
  if (hi == 1) lo = 0;
  for (int it = 0; it < 60 && hi - lo > 1e-9 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (grasp_holds(L, width, mu, e, mid) ? hi : lo) = mid;
  }
  return hi;
}

}  // namespace teamgrasp::precompute
