#include "planner/obstacles.hpp"

#include <cmath>
#include <string>

namespace teamgrasp::planner {

namespace {

using V3 = std::array<double, 3>;
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 neg(const V3& a) { return {-a[0], -a[1], -a[2]}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 cross(const V3& a, const V3& b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
V3 triple(const V3& a, const V3& b, const V3& c) { return cross(cross(a, b), c); }

// The box as GJK sees it: centre, axes (columns of R) and half extents (grown by the margin).
struct Box {
  V3 c, axis[3], h;
  V3 lo, hi;  // world bounds
  explicit Box(const ObstacleBox& b, double margin) {
    const double cr = std::cos(b.pose[3]), sr = std::sin(b.pose[3]);
    const double cp = std::cos(b.pose[4]), sp = std::sin(b.pose[4]);
    const double cy = std::cos(b.pose[5]), sy = std::sin(b.pose[5]);
    // R = Rz(yaw) Ry(pitch) Rx(roll), as URDF and the problem file.
    const double R[3][3] = {{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
                            {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
                            {-sp, cp * sr, cp * cr}};
    c = {b.pose[0], b.pose[1], b.pose[2]};
    for (int i = 0; i < 3; ++i) {
      axis[i] = {R[0][i], R[1][i], R[2][i]};
      h[i] = 0.5 * b.size[i] + margin;
    }
    for (int k = 0; k < 3; ++k) {
      double e = 0;
      for (int i = 0; i < 3; ++i) e += std::abs(axis[i][k]) * h[i];
      lo[k] = c[k] - e;
      hi[k] = c[k] + e;
    }
  }
  V3 support(const V3& d) const {
    V3 p = c;
    for (int i = 0; i < 3; ++i) {
      const double s = dot(d, axis[i]) >= 0 ? h[i] : -h[i];
      for (int k = 0; k < 3; ++k) p[k] += s * axis[i][k];
    }
    return p;
  }
};

V3 hull_support(const double* p, std::size_t n, const V3& d) {
  std::size_t best = 0;
  double bv = -INFINITY;
  for (std::size_t i = 0; i < n; ++i) {
    const double v = p[3 * i] * d[0] + p[3 * i + 1] * d[1] + p[3 * i + 2] * d[2];
    if (v > bv) {
      bv = v;
      best = i;
    }
  }
  return {p[3 * best], p[3 * best + 1], p[3 * best + 2]};
}

// Whether the box and an oriented box (axes: the columns of R, centre c,
// half extents h) overlap: the 15 separating axes.
bool obb_overlap(const Box& a, const formats::cell::Pose12& P, const std::array<double, 3>& lc, const std::array<double, 3>& h) {
  V3 bx[3];
  for (int i = 0; i < 3; ++i) bx[i] = {P[i], P[3 + i], P[6 + i]};  // column i of R
  const V3 c = {P[0] * lc[0] + P[1] * lc[1] + P[2] * lc[2] + P[9], P[3] * lc[0] + P[4] * lc[1] + P[5] * lc[2] + P[10],
                P[6] * lc[0] + P[7] * lc[1] + P[8] * lc[2] + P[11]};
  const V3 t = sub(c, a.c);
  double R[3][3], AR[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      R[i][j] = dot(a.axis[i], bx[j]);
      AR[i][j] = std::abs(R[i][j]) + 1e-9;
    }
  const double ta[3] = {dot(t, a.axis[0]), dot(t, a.axis[1]), dot(t, a.axis[2])};
  for (int i = 0; i < 3; ++i)
    if (std::abs(ta[i]) > a.h[i] + h[0] * AR[i][0] + h[1] * AR[i][1] + h[2] * AR[i][2]) return false;
  for (int j = 0; j < 3; ++j)
    if (std::abs(ta[0] * R[0][j] + ta[1] * R[1][j] + ta[2] * R[2][j]) >
        a.h[0] * AR[0][j] + a.h[1] * AR[1][j] + a.h[2] * AR[2][j] + h[j])
      return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = a.h[i1] * AR[i2][j] + a.h[i2] * AR[i1][j];
      const double rb = h[j1] * AR[i][j2] + h[j2] * AR[i][j1];
      if (std::abs(ta[i2] * R[i1][j] - ta[i1] * R[i2][j]) > ra + rb) return false;
    }
  return true;
}

bool tiny(const V3& d) { return dot(d, d) < 1e-30; }

// GJK's simplex step: whether the simplex holds the origin; else the
// simplex reduced to the feature nearest the origin and the next direction.
bool do_simplex(V3* s, int& n, V3& d) {
  const V3 a = s[n - 1], ao = neg(a);
  if (n == 2) {
    const V3 b = s[0], ab = sub(b, a);
    if (dot(ab, ao) > 0) {
      d = triple(ab, ao, ab);
      if (tiny(d)) return true;  // the origin is on the segment
    } else {
      s[0] = a;
      n = 1;
      d = ao;
    }
    return false;
  }
  if (n == 3) {
    const V3 b = s[1], c = s[0], ab = sub(b, a), ac = sub(c, a), abc = cross(ab, ac);
    if (dot(cross(abc, ac), ao) > 0) {
      if (dot(ac, ao) > 0) {
        s[0] = c;
        s[1] = a;
        n = 2;
        d = triple(ac, ao, ac);
        return tiny(d);
      }
      s[0] = b;
      s[1] = a;
      n = 2;
      return do_simplex(s, n, d);
    }
    if (dot(cross(ab, abc), ao) > 0) {
      s[0] = b;
      s[1] = a;
      n = 2;
      return do_simplex(s, n, d);
    }
    const double side = dot(abc, ao);
    if (std::abs(side) < 1e-18) return true;  // the origin is on the triangle
    if (side > 0) {
      d = abc;
    } else {
      s[0] = b;
      s[1] = c;
      d = neg(abc);
    }
    return false;
  }
  // n == 4: tetrahedron a (newest), b, c, d; faces through a.
  const V3 b = s[2], c = s[1], e = s[0];
  const V3 ab = sub(b, a), ac = sub(c, a), ae = sub(e, a);
  const V3 abc = cross(ab, ac), ace = cross(ac, ae), aeb = cross(ae, ab);
  if (dot(abc, ao) > 0) {
    s[0] = c;
    s[1] = b;
    s[2] = a;
    n = 3;
    return do_simplex(s, n, d);
  }
  if (dot(ace, ao) > 0) {
    s[0] = e;
    s[1] = c;
    s[2] = a;
    n = 3;
    return do_simplex(s, n, d);
  }
  if (dot(aeb, ao) > 0) {
    s[0] = b;
    s[1] = e;
    s[2] = a;
    n = 3;
    return do_simplex(s, n, d);
  }
  return true;
}

bool gjk(const Box& box, const double* pts, std::size_t count) {
  auto support = [&](const V3& d) { return sub(box.support(d), hull_support(pts, count, neg(d))); };
  V3 d = sub(box.c, {pts[0], pts[1], pts[2]});
  if (tiny(d)) return true;
  V3 s[4];
  int n = 1;
  s[0] = support(d);
  d = neg(s[0]);
  for (int it = 0; it < 64; ++it) {
    if (tiny(d)) return true;
    const V3 a = support(d);
    if (dot(a, d) < 0) return false;  // a separating direction
    s[n++] = a;
    if (do_simplex(s, n, d)) return true;
  }
  return true;  // not settled: conservative
}

}  // namespace

bool box_touches_hull(const ObstacleBox& b, const double* points, std::size_t count, double margin) {
  if (count == 0) return false;
  const Box box(b, margin);
  return gjk(box, points, count);
}

std::optional<CellGeometry> CellGeometry::from_cache(const formats::CacheView& view, const Csp& csp) {
  if (!view.geometry()) return std::nullopt;
  CellGeometry g;
  g.geo_ = view.geometry();
  g.view_ = &view;
  const auto vars = view.variables();
  if (vars.size() != static_cast<std::size_t>(csp.variable_count()) || g.geo_->types.size() != static_cast<std::size_t>(csp.type_count()))
    throw formats::CacheError(view.path() + ": the CSP is not this cache's");
  g.boxes_ = view.value_boxes().data();
  // The frame's box of points (x, y, z each): of each hull, and of each part's triangles.
  auto box_of = [](const std::vector<double>& pts) {
    std::array<double, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (std::size_t k = 0; k + 2 < pts.size(); k += 3)
      for (int c = 0; c < 3; ++c) {
        lo[c] = std::min(lo[c], pts[k + c]);
        hi[c] = std::max(hi[c], pts[k + c]);
      }
    HullBox b{};
    if (pts.empty()) return b;
    for (int c = 0; c < 3; ++c) {
      b.c[c] = 0.5 * (lo[c] + hi[c]);
      b.h[c] = 0.5 * (hi[c] - lo[c]) + 1e-9;
    }
    return b;
  };
  for (const auto& t : g.geo_->types) {
    // The joint that places each link; a hull needs every joint up to the
    // latest one on its link's chain (parents come first).
    std::vector<std::size_t> end_of_link(t.links, 0);
    for (std::size_t j = 0; j < t.joints.size(); ++j)
      end_of_link[t.joints[j].child_link] = std::max(end_of_link[t.joints[j].parent_link], j + 1);
    auto& ends = g.hull_joint_end_.emplace_back();
    for (const auto& h : t.hulls) ends.push_back(end_of_link[h.link]);
    auto& boxes_of = g.hull_boxes_.emplace_back();
    for (const auto& h : t.hulls) boxes_of.push_back(box_of(h.vertices));
  }
  for (const auto& tri : g.geo_->part_triangles) g.part_boxes_.push_back(box_of(tri));
  for (std::size_t v = 0; v < vars.size(); ++v) {
    if (vars[v].value_count != csp.variable(static_cast<int>(v)).size)
      throw formats::CacheError(view.path() + ": variable " + std::to_string(v) + ": the CSP is not the cache's own");
    g.vars_.push_back({vars[v].first_value, vars[v].value_count, csp.variable(static_cast<int>(v)).type});
  }
  return g;
}

namespace {

// Whether `box` touches a part's triangles (x, y, z of three corners each, in
// the part's frame) placed at `pose`: the triangles put in the world one at
// a time, each first against the box's bounds.
bool part_touches(const Box& box, const std::vector<double>& local, const formats::cell::Pose12& pose) {
  for (std::size_t t = 0; t + 8 < local.size(); t += 9) {
    double tri[9];
    for (int k = 0; k < 3; ++k) {
      const auto w = formats::cell::apply(pose, {local[t + 3 * k], local[t + 3 * k + 1], local[t + 3 * k + 2]});
      for (int c = 0; c < 3; ++c) tri[3 * k + c] = w[c];
    }
    bool apart = false;
    for (int k = 0; k < 3 && !apart; ++k) {
      const double lo = std::min({tri[k], tri[3 + k], tri[6 + k]});
      const double hi = std::max({tri[k], tri[3 + k], tri[6 + k]});
      apart = hi < box.lo[k] || lo > box.hi[k];
    }
    if (!apart && gjk(box, tri, 3)) return true;
  }
  return false;
}

// Whether `box` touches a link's convex hull at the link pose `P`; `world`
// is scratch for the hull's vertices in the world.
bool hull_touches(const Box& box, const formats::cell::Pose12& P, const std::vector<double>& vertices,
                  std::vector<double>& world) {
  const std::size_t n = vertices.size() / 3;
  world.resize(vertices.size());
  bool apart_lo[3] = {true, true, true}, apart_hi[3] = {true, true, true};
  for (std::size_t k = 0; k < n; ++k) {
    const auto w = formats::cell::apply(P, {vertices[3 * k], vertices[3 * k + 1], vertices[3 * k + 2]});
    for (int c = 0; c < 3; ++c) {
      world[3 * k + c] = w[c];
      apart_lo[c] = apart_lo[c] && w[c] < box.lo[c];
      apart_hi[c] = apart_hi[c] && w[c] > box.hi[c];
    }
  }
  bool apart = false;
  for (int c = 0; c < 3; ++c) apart = apart || apart_lo[c] || apart_hi[c];
  return !apart && gjk(box, world.data(), n);
}

bool bounds_apart(const float* vb, const Box& box) {
  return vb[3] < box.lo[0] || vb[0] > box.hi[0] || vb[4] < box.lo[1] || vb[1] > box.hi[1] || vb[5] < box.lo[2] ||
         vb[2] > box.hi[2];
}

}  // namespace

std::vector<Bitset> CellGeometry::touching(const std::vector<ObstacleBox>& list) const {
  std::vector<Bitset> out;
  for (const auto& v : vars_) out.emplace_back(static_cast<std::size_t>(v.count));
  std::vector<Box> boxes;
  for (const auto& b : list) boxes.emplace_back(b, kObstacleMargin);
  std::vector<formats::cell::Pose12> poses;
  std::vector<double> world;
  for (std::size_t v = 0; v < vars_.size(); ++v) {
    const Var& var = vars_[v];
    // The parts of the input, at the operation: a box that touches them
    // leaves the variable no value.
    bool parts_hit = false;
    for (const auto& pl : geo_->placements[v]) {
      const auto& local = geo_->part_triangles[pl.part];
      const HullBox& pb = part_boxes_[pl.part];
      for (const Box& box : boxes)
        if (!local.empty() && obb_overlap(box, pl.pose, pb.c, pb.h) && part_touches(box, local, pl.pose)) {
          parts_hit = true;
          break;
        }
      if (parts_hit) break;
    }
    if (parts_hit) {
      out[v].set_all();
      continue;
    }
    for (std::uint64_t i = 0; i < var.count; ++i) {
      const std::uint64_t g = var.first + i;
      const float* vb = boxes_ + 6 * g;
      bool computed = false;
      std::size_t stepped = 0;
      for (const Box& box : boxes) {
        if (bounds_apart(vb, box)) continue;
        const auto& type = geo_->types[var.type[i]];
        if (!computed) {
          // Link poses on demand: only as far along the tree as the hulls tested need.
          poses.resize(type.links);
          poses[0] = formats::cell::base_pose(view_->value_x(g), view_->value_y(g), view_->value_yaw(g));
          stepped = 0;
          computed = true;
        }
        bool hit = false;
        const auto& hboxes = hull_boxes_[var.type[i]];
        const auto& ends = hull_joint_end_[var.type[i]];
        for (std::size_t hi = 0; hi < type.hulls.size() && !hit; ++hi) {
          const auto& h = type.hulls[hi];
          for (; stepped < ends[hi]; ++stepped)
            formats::cell::joint_step(type, stepped, view_->value_joints(g), view_->joint_stride(), view_->value_opening(g), poses);
          const auto& P = poses[h.link];
          hit = obb_overlap(box, P, hboxes[hi].c, hboxes[hi].h) && hull_touches(box, P, h.vertices, world);
        }
        if (hit) {
          out[v].set(static_cast<std::size_t>(i));
          break;
        }
      }
    }
  }
  return out;
}

}  // namespace teamgrasp::planner
