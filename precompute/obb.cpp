#include "precompute/obb.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>

#include <algorithm>
#include <cmath>

namespace teamgrasp::precompute {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Obb Obb::transformed(const formats::Pose& pose) const {
  Obb o;
  o.R = pose.linear() * R;
  o.c = pose * c;
  o.h = h;
  return o;
}

Obb Obb::inflated(double delta) const {
  Obb o = *this;
  o.h = (h.array() + delta).max(0.0).matrix();
  return o;
}

void Obb::aabb(Vector3d& lo, Vector3d& hi) const {
  const Vector3d e = R.cwiseAbs() * h;
  lo = c - e;
  hi = c + e;
}

namespace {

// The box of the points along the orthonormal axes R (columns); its volume.
double fit_axes(const std::vector<Vector3d>& pts, const Eigen::Matrix3d& R, Obb& out) {
  Vector3d lo = Vector3d::Constant(1e300), hi = Vector3d::Constant(-1e300);
  for (const auto& p : pts) {
    const Vector3d q = R.transpose() * p;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  out.R = R;
  out.c = R * (0.5 * (lo + hi));
  out.h = 0.5 * (hi - lo);
  return (hi - lo).prod();
}

}  // namespace

Obb tight_obb(const std::vector<Vector3d>& pts) {
  Obb best;
  if (pts.empty()) return best;
  double vol = fit_axes(pts, Eigen::Matrix3d::Identity(), best);
  // Principal axes.
  Vector3d mean = Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) C += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  Eigen::Matrix3d P = es.eigenvectors();
  if (P.determinant() < 0) P.col(2) = -P.col(2);
  Obb cand;
  if (const double v = fit_axes(pts, P, cand); v < vol) vol = v, best = cand;
  // Rotations of the best about each of its axes.
  for (int round = 0; round < 2; ++round)
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Matrix3d R0 = best.R;
      for (int k = 1; k < 60; ++k) {
        const double a = k * (M_PI / 120.0);  // 1.5 degree steps over 90 degrees
        const Eigen::Matrix3d R = R0 * Eigen::AngleAxisd(a, Vector3d::Unit(axis)).toRotationMatrix();
        if (const double v = fit_axes(pts, R, cand); v < vol) vol = v, best = cand;
      }
    }
  return best;
}

Obb obb_of_shape(const formats::Shape& s) { return obb_of_shape(s, MeshBound::TightBox); }

Obb obb_of_shape(const formats::Shape& s, MeshBound bound) {
  Obb o;
  switch (s.kind) {
    case formats::Shape::Kind::Box: o.h = 0.5 * s.size; break;
    case formats::Shape::Kind::Cylinder: o.h = Vector3d(s.radius, s.radius, 0.5 * s.length); break;
    case formats::Shape::Kind::Sphere: o.h = Vector3d::Constant(s.radius); break;
    case formats::Shape::Kind::Mesh: {
      if (bound == MeshBound::TightBox) {
        o = tight_obb(s.mesh->vertices);
        break;
      }
      Vector3d lo = Vector3d::Constant(1e300), hi = Vector3d::Constant(-1e300);
      for (const auto& v : s.mesh->vertices) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
      o.c = 0.5 * (lo + hi);
      o.h = 0.5 * (hi - lo);
      break;
    }
  }
  return o.transformed(s.pose);
}

Obb finger_box(const formats::Shape& s, const Vector3d& closing, MeshBound bound) {
  // The shape's own axes in the owner's frame.
  const Obb own = obb_of_shape(s, bound);
  const Vector3d d = closing.normalized();
  int par = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(own.R.col(a).dot(d)) > std::abs(own.R.col(par).dot(d))) par = a;
  // The next axis, made orthogonal to d (the one least parallel to it).
  int other = (par + 1) % 3;
  if (std::abs(own.R.col((par + 2) % 3).dot(d)) < std::abs(own.R.col(other).dot(d))) other = (par + 2) % 3;
  Vector3d u = own.R.col(other) - own.R.col(other).dot(d) * d;
  if (u.norm() < 1e-9) u = d.unitOrthogonal();
  u.normalize();
  Matrix3d R;
  R.col(0) = d;
  R.col(1) = u;
  R.col(2) = d.cross(u);
  // The shape's extent along each axis: its support function.
  Vector3d lo, hi;
  const Matrix3d Rs = s.pose.linear();
  const Vector3d ts = s.pose.translation();
  for (int a = 0; a < 3; ++a) {
    const Vector3d w = R.col(a);
    double centre = w.dot(ts), half = 0;
    switch (s.kind) {
      case formats::Shape::Kind::Box:
        half = 0.5 * (s.size.array() * (Rs.transpose() * w).array().abs()).sum();
        break;
      case formats::Shape::Kind::Cylinder: {
        // 1 % wider than the cylinder: validate tests a circumscribed 32-gon prism (formats/README.md, "Finger pads").
        const double c = std::abs(Rs.col(2).dot(w));
        half = 0.5 * s.length * c + kFingerCylinderScale * s.radius * std::sqrt(std::max(0.0, 1 - c * c));
        break;
      }
      case formats::Shape::Kind::Sphere: half = kFingerSphereScale * s.radius; break;
      case formats::Shape::Kind::Mesh: {
        double mn = 1e300, mx = -1e300;
        for (const auto& v : s.mesh->vertices) {
          const double x = w.dot(s.pose * v);
          mn = std::min(mn, x);
          mx = std::max(mx, x);
        }
        centre = 0.5 * (mn + mx);
        half = 0.5 * (mx - mn);
        break;
      }
    }
    lo[a] = centre - half;
    hi[a] = centre + half;
  }
  Obb o;
  o.R = R;
  o.c = R * (0.5 * (lo + hi));
  o.h = 0.5 * (hi - lo);
  return o;
}

bool pad_forbidden(const Obb& finger, const Vector3d& closing, double pad_tolerance, Obb& out) {
  out = finger;
  int a = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(finger.R.col(k).dot(closing)) > std::abs(finger.R.col(a).dot(closing))) a = k;
  const double along = finger.R.col(a).dot(closing);
  if (std::abs(along) < 1 - 1e-9) return true;
  const double t = std::max(0.0, pad_tolerance);
  if (2 * finger.h[a] <= t) return false;
  out.h[a] = finger.h[a] - 0.5 * t;
  out.c = finger.c - (along > 0 ? 0.5 : -0.5) * t * finger.R.col(a);
  return true;
}

bool obb_overlap(const Obb& a, const Obb& b, double margin) {
  // Gottschalk's separating axis test in a's frame; the rows of R = a^T b are
  // made one at a time so that a separation along one of a's axes exits early.
  const double tol = -margin;
  const Vector3d d = b.c - a.c;
  double Rm[3][3], AbsR[3][3], t[3];
  for (int i = 0; i < 3; ++i) {
    const Vector3d ai = a.R.col(i);
    t[i] = ai.dot(d);
    for (int j = 0; j < 3; ++j) {
      Rm[i][j] = ai.dot(b.R.col(j));
      AbsR[i][j] = std::abs(Rm[i][j]) + 1e-12;
    }
    const double rb = b.h[0] * AbsR[i][0] + b.h[1] * AbsR[i][1] + b.h[2] * AbsR[i][2];
    if (std::abs(t[i]) > a.h[i] + rb - tol) return false;
  }
  for (int j = 0; j < 3; ++j) {
    const double ra = a.h[0] * AbsR[0][j] + a.h[1] * AbsR[1][j] + a.h[2] * AbsR[2][j];
    const double tj = t[0] * Rm[0][j] + t[1] * Rm[1][j] + t[2] * Rm[2][j];
    if (std::abs(tj) > ra + b.h[j] - tol) return false;
  }
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = a.h[i1] * AbsR[i2][j] + a.h[i2] * AbsR[i1][j];
      const double rb = b.h[j1] * AbsR[i][j2] + b.h[j2] * AbsR[i][j1];
      const double dd = std::abs(t[i2] * Rm[i1][j] - t[i1] * Rm[i2][j]);
      if (dd > ra + rb - tol) return false;
    }
  }
  return true;
}

bool obb_triangle_overlap(const Obb& box, const Vector3d& w0, const Vector3d& w1, const Vector3d& w2,
                          double margin) {
  const double tol = -margin;
  // Akenine-Möller's test in the box frame.
  const Vector3d v0 = box.R.transpose() * (w0 - box.c);
  const Vector3d v1 = box.R.transpose() * (w1 - box.c);
  const Vector3d v2 = box.R.transpose() * (w2 - box.c);
  const Vector3d& h = box.h;
  // Box face normals.
  for (int k = 0; k < 3; ++k) {
    const double mn = std::min({v0[k], v1[k], v2[k]}), mx = std::max({v0[k], v1[k], v2[k]});
    if (mn > h[k] - tol || mx < -h[k] + tol) return false;
  }
  // Triangle normal.
  const Vector3d e0 = v1 - v0, e1 = v2 - v1, e2 = v0 - v2;
  const Vector3d n = e0.cross(e1);
  const double nn = n.norm();
  if (nn > 1e-15) {
    const double d = n.dot(v0);
    const double r = h.dot(n.cwiseAbs());
    if (std::abs(d) > r - tol * nn) return false;
  }
  // Edge cross products.
  const Vector3d edges[3] = {e0, e1, e2};
  for (const auto& e : edges) {
    for (int k = 0; k < 3; ++k) {
      Vector3d axis = Vector3d::Zero();
      axis = Vector3d::Unit(k).cross(e);
      const double len = axis.norm();
      if (len < 1e-15) continue;
      const double p0 = axis.dot(v0), p1 = axis.dot(v1), p2 = axis.dot(v2);
      const double r = h.dot(axis.cwiseAbs());
      if (std::min({p0, p1, p2}) > r - tol * len || std::max({p0, p1, p2}) < -r + tol * len) return false;
    }
  }
  return true;
}

formats::TriangleMesh tessellate(const formats::Shape& s, int segments) {
  formats::TriangleMesh m;
  auto add = [&](const Vector3d& v) {
    m.vertices.push_back(s.pose * v);
    return static_cast<std::uint32_t>(m.vertices.size() - 1);
  };
  auto quad = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    m.triangles.push_back({a, b, c});
    m.triangles.push_back({a, c, d});
  };
  switch (s.kind) {
    case formats::Shape::Kind::Box: {
      const Vector3d h = 0.5 * s.size;
      std::uint32_t v[8];
      for (int i = 0; i < 8; ++i)
        v[i] = add(Vector3d((i & 4) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 1) ? h.z() : -h.z()));
      // Outward-facing, counter-clockwise seen from outside.
      quad(v[0], v[2], v[6], v[4]);  // z-
      quad(v[1], v[5], v[7], v[3]);  // z+
      quad(v[0], v[4], v[5], v[1]);  // y-
      quad(v[2], v[3], v[7], v[6]);  // y+
      quad(v[0], v[1], v[3], v[2]);  // x-
      quad(v[4], v[6], v[7], v[5]);  // x+
      break;
    }
    case formats::Shape::Kind::Cylinder: {
      // Circumscribed prism: its inscribed circle is the cylinder's.
      const double R = s.radius / std::cos(M_PI / segments), hz = 0.5 * s.length;
      const std::uint32_t cb = add({0, 0, -hz}), ct = add({0, 0, hz});
      std::vector<std::uint32_t> bot(segments), top(segments);
      for (int i = 0; i < segments; ++i) {
        const double a = 2 * M_PI * i / segments;
        bot[i] = add({R * std::cos(a), R * std::sin(a), -hz});
        top[i] = add({R * std::cos(a), R * std::sin(a), hz});
      }
      for (int i = 0; i < segments; ++i) {
        const int j = (i + 1) % segments;
        quad(bot[i], bot[j], top[j], top[i]);
        m.triangles.push_back({cb, bot[j], bot[i]});
        m.triangles.push_back({ct, top[i], top[j]});
      }
      break;
    }
    case formats::Shape::Kind::Sphere: {
      // A UV sphere scaled so that it contains the true sphere.
      const int rings = std::max(4, segments / 2);
      const double R = s.radius / (std::cos(M_PI / segments) * std::cos(M_PI / (2 * rings)));
      const std::uint32_t south = add({0, 0, -R}), north = add({0, 0, R});
      std::vector<std::vector<std::uint32_t>> ring(rings - 1, std::vector<std::uint32_t>(segments));
      for (int r = 1; r < rings; ++r) {
        const double phi = -M_PI / 2 + M_PI * r / rings;
        for (int i = 0; i < segments; ++i) {
          const double a = 2 * M_PI * i / segments;
          ring[r - 1][i] = add({R * std::cos(phi) * std::cos(a), R * std::cos(phi) * std::sin(a), R * std::sin(phi)});
        }
      }
      for (int i = 0; i < segments; ++i) {
        const int j = (i + 1) % segments;
        m.triangles.push_back({south, ring[0][j], ring[0][i]});
        m.triangles.push_back({north, ring[rings - 2][i], ring[rings - 2][j]});
        for (int r = 0; r + 1 < rings - 1; ++r) quad(ring[r][i], ring[r][j], ring[r + 1][j], ring[r + 1][i]);
      }
      break;
    }
    case formats::Shape::Kind::Mesh: {
      for (const auto& v : s.mesh->vertices) m.vertices.push_back(s.pose * v);
      m.triangles = s.mesh->triangles;
      break;
    }
  }
  return m;
}

}  // namespace teamgrasp::precompute
