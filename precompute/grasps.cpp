#include "precompute/grasps.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "precompute/collision.hpp"
#include "precompute/kinematics.hpp"
#include "precompute/raycast.hpp"

namespace teamgrasp::precompute {

using Eigen::Vector3d;
using formats::Pose;

std::vector<Obb> GripperModel::fingers_at(double opening) const {
  std::vector<Obb> out = fingers;
  const double d = 0.5 * (opening - opening_ref);
  for (std::size_t i = 0; i < out.size(); ++i) out[i].c += finger_axis[i] * d;
  return out;
}

GripperModel make_gripper_model(const formats::RobotModel& robot, double pad_tolerance) {
  GripperModel g;
  g.opening_ref = robot.opening_min;
  g.pad_tolerance = pad_tolerance;
  std::vector<double> q(robot.dof(), 0.0);
  const auto T = link_poses(robot, 0, 0, 0, q.data(), robot.opening_min);
  const auto closing = finger_closing(robot);
  const Pose tool = T[robot.tip_link] * robot.tool_frame;
  const Pose inv = tool.inverse();
  // Links below the tip: rigid (fixed joints only) or carried by a finger joint.
  std::vector<int> finger_of(robot.links.size(), -1);  // finger joint carrying the link
  std::vector<char> in_gripper(robot.links.size(), 0);
  in_gripper[robot.tip_link] = 1;
  for (std::size_t ji = 0; ji < robot.joints.size(); ++ji) {
    const auto& j = robot.joints[ji];
    if (!in_gripper[j.parent_link]) continue;
    const bool is_finger = std::find(robot.finger_joints.begin(), robot.finger_joints.end(),
                                     static_cast<int>(ji)) != robot.finger_joints.end();
    if (j.type != formats::JointType::Fixed && !is_finger) continue;  // another movable joint: not gripper
    in_gripper[j.child_link] = 1;
    finger_of[j.child_link] = is_finger ? static_cast<int>(ji) : finger_of[j.parent_link];
  }
  for (std::size_t l = 0; l < robot.links.size(); ++l) {
    if (!in_gripper[l]) continue;
    for (const auto& s : robot.links[l].collisions) {
      if (finger_of[l] < 0) {
        g.palm.push_back(obb_of_shape(s).transformed(inv * T[l]));
      } else {
        const Obb box = finger_box(s, closing[l]).transformed(inv * T[l]);
        const auto& j = robot.joints[finger_of[l]];
        const Vector3d axis = (inv * T[j.parent_link]).linear() * (j.origin.linear() * j.axis);
        g.fingers.push_back(box);
        g.finger_axis.push_back(axis.normalized());
      }
    }
  }
  return g;
}

namespace {

void add_grid(const Vector3d& origin, const Vector3d& u, double lu, const Vector3d& v, double lv,
              const Vector3d& n, double spacing, std::vector<Vector3d>& pts, std::vector<Vector3d>& nrm) {
  const int nu = std::max(1, static_cast<int>(std::ceil(lu / spacing - 1e-9)));
  const int nv = std::max(1, static_cast<int>(std::ceil(lv / spacing - 1e-9)));
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      pts.push_back(origin + u * ((i + 0.5) * lu / nu) + v * ((j + 0.5) * lv / nv));
      nrm.push_back(n);
    }
}

}  // namespace

namespace {

// A grid on each face of the box.
void sample_box(const formats::Shape& s, double spacing, std::vector<Vector3d>& p, std::vector<Vector3d>& n) {
  const Vector3d h = 0.5 * s.size;
  for (int axis = 0; axis < 3; ++axis) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    for (int sign : {-1, 1}) {
      Vector3d origin = -h;
      origin[axis] = sign * h[axis];
      add_grid(origin, Vector3d::Unit(a), s.size[a], Vector3d::Unit(b), s.size[b], sign * Vector3d::Unit(axis),
               spacing, p, n);
    }
  }
}

// Rings along the axis and around the side, then polar grids on the caps.
void sample_cylinder(const formats::Shape& s, double spacing, std::vector<Vector3d>& p, std::vector<Vector3d>& n) {
  const int nz = std::max(1, static_cast<int>(std::ceil(s.length / spacing - 1e-9)));
  // At least 12 jaw directions around a thin cylinder (every 30 deg).
  const int na = std::max(12, static_cast<int>(std::ceil(2 * M_PI * s.radius / spacing - 1e-9)));
  for (int i = 0; i < nz; ++i)
    for (int k = 0; k < na; ++k) {
      const double a = 2 * M_PI * (k + 0.5) / na, z = -0.5 * s.length + (i + 0.5) * s.length / nz;
      p.emplace_back(s.radius * std::cos(a), s.radius * std::sin(a), z);
      n.emplace_back(std::cos(a), std::sin(a), 0);
    }
  const int nr = std::max(1, static_cast<int>(std::ceil(s.radius / spacing - 1e-9)));
  for (int sign : {-1, 1})
    for (int r = 0; r < nr; ++r) {
      const double rr = (r + 0.5) * s.radius / nr;
      const int nk = std::max(1, static_cast<int>(std::ceil(2 * M_PI * rr / spacing - 1e-9)));
      for (int k = 0; k < nk; ++k) {
        const double a = 2 * M_PI * (k + 0.5) / nk;
        p.emplace_back(rr * std::cos(a), rr * std::sin(a), sign * 0.5 * s.length);
        n.emplace_back(0, 0, sign);
      }
    }
}

// Rings of latitude, each with samples spaced around it.
void sample_sphere(const formats::Shape& s, double spacing, std::vector<Vector3d>& p, std::vector<Vector3d>& n) {
  const int nl = std::max(2, static_cast<int>(std::ceil(M_PI * s.radius / spacing - 1e-9)));
  for (int i = 0; i < nl; ++i) {
    const double phi = -M_PI / 2 + M_PI * (i + 0.5) / nl;
    const int nk = std::max(1, static_cast<int>(std::ceil(2 * M_PI * s.radius * std::cos(phi) / spacing - 1e-9)));
    for (int k = 0; k < nk; ++k) {
      const double a = 2 * M_PI * (k + 0.5) / nk;
      const Vector3d d(std::cos(phi) * std::cos(a), std::cos(phi) * std::sin(a), std::sin(phi));
      p.push_back(s.radius * d);
      n.push_back(d);
    }
  }
}

// Regular subdivision of triangle abc (normal nn) into k*k sub-triangles, one
// sample at each centroid.
void sample_triangle(const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& nn, int k,
                     std::vector<Vector3d>& p, std::vector<Vector3d>& n) {
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k - i; ++j) {
      // Upward sub-triangle (i, j).
      const double u = (i + 1.0 / 3) / k, v = (j + 1.0 / 3) / k;
      p.push_back(a + u * (b - a) + v * (c - a));
      n.push_back(nn);
      if (j + 1 < k - i) {  // downward sub-triangle
        const double u2 = (i + 2.0 / 3) / k, v2 = (j + 2.0 / 3) / k;
        p.push_back(a + u2 * (b - a) + v2 * (c - a));
        n.push_back(nn);
      }
    }
}

// Triangles smaller than a sample's share of the surface (spacing^2) pool
// their area: one sample, at a centroid, per spacing^2 gathered, so that the
// samples follow the surface area and not the number of triangles (a finely
// tessellated mesh gets as many as a coarse one). Larger ones are subdivided.
void sample_mesh(const formats::Shape& s, double spacing, std::vector<Vector3d>& p, std::vector<Vector3d>& n) {
  const auto& m = *s.mesh;
  const double cell = spacing * spacing;
  double pooled = 0;
  for (const auto& t : m.triangles) {
    const Vector3d& a = m.vertices[t[0]];
    const Vector3d& b = m.vertices[t[1]];
    const Vector3d& c = m.vertices[t[2]];
    const Vector3d cr = (b - a).cross(c - a);
    const double area = 0.5 * cr.norm();
    if (area <= 0) continue;
    if (area < 0.5 * cell) {
      pooled += area;
      if (pooled >= cell) {
        pooled -= cell;
        p.push_back((a + b + c) / 3);
        n.push_back(cr.normalized());
      }
      continue;
    }
    const int k = std::max(1, static_cast<int>(std::lround(std::sqrt(area / (spacing * spacing)))));
    sample_triangle(a, b, c, cr.normalized(), k, p, n);
  }
}

// The samples of one shape, in the shape's frame.
void sample_shape(const formats::Shape& s, double spacing, std::vector<Vector3d>& p, std::vector<Vector3d>& n) {
  switch (s.kind) {
    case formats::Shape::Kind::Box: sample_box(s, spacing, p, n); break;
    case formats::Shape::Kind::Cylinder: sample_cylinder(s, spacing, p, n); break;
    case formats::Shape::Kind::Sphere: sample_sphere(s, spacing, p, n); break;
    case formats::Shape::Kind::Mesh: sample_mesh(s, spacing, p, n); break;
  }
}

}  // namespace

void sample_surface(const formats::Part& part, double spacing, std::vector<Vector3d>& points,
                    std::vector<Vector3d>& normals) {
  points.clear();
  normals.clear();
  for (const auto& s : part.shapes) {
    std::vector<Vector3d> p, n;
    sample_shape(s, spacing, p, n);
    for (std::size_t i = 0; i < p.size(); ++i) {
      points.push_back(s.pose * p[i]);
      normals.push_back(s.pose.linear() * n[i]);
    }
  }
}

namespace {

// Per-sample result: the grasps found from one surface sample.
struct SampleResult {
  std::vector<Grasp> grasps;
  GraspStats stats;
};

Pose tool_frame(const Vector3d& mid, const Vector3d& y, double theta) {
  // A fixed basis orthogonal to the jaw axis, then the approach angle.
  const int k = std::abs(y.x()) < 0.9 ? 0 : 1;
  const Vector3d e1 = y.cross(Vector3d::Unit(k)).normalized();
  const Vector3d e2 = y.cross(e1);
  const Vector3d z = std::cos(theta) * e1 + std::sin(theta) * e2;
  const Vector3d x = y.cross(z);
  Pose p = Pose::Identity();
  p.linear().col(0) = x;
  p.linear().col(1) = y;
  p.linear().col(2) = z;
  p.translation() = mid;
  return p;
}

// The part as closed meshes, one per shape, so that internal faces between
// touching shapes can be told apart from the outer surface.
TriangleScene part_scene(const formats::Part& part) {
  std::vector<formats::TriangleMesh> meshes;
  std::vector<int> groups;
  for (const auto& s : part.shapes) {
    meshes.push_back(tessellate(s));
    groups.push_back(0);
  }
  return TriangleScene(std::move(meshes), std::move(groups));
}

// Which shape each sample belongs to (samples are emitted shape by shape).
std::vector<int> sample_shapes(const formats::Part& part, double spacing) {
  std::vector<int> shape_of;
  std::vector<Vector3d> p, n;
  for (std::size_t s = 0; s < part.shapes.size(); ++s) {
    formats::Part single;
    single.shapes = {part.shapes[s]};
    sample_surface(single, spacing, p, n);
    shape_of.insert(shape_of.end(), p.size(), static_cast<int>(s));
  }
  return shape_of;
}

// What every sample's search reads: the part, its samples, the gripper and
// the constants of the quality score.
struct GraspSearch {
  const TriangleScene& scene;
  const GripperModel& gripper;
  const GraspOptions& opt;
  const std::vector<Vector3d>& pts;
  const std::vector<Vector3d>& nrm;
  const std::vector<int>& shape_of;
  Vector3d centre;  // part centroid and size for the quality score
  double size;
  int n_approach;   // approach angles about the jaw axis
  double cos_cone;  // cosine of the friction cone's half-angle
};

// The part's centroid and size (half the diagonal of its bounds).
void part_extent(const formats::Part& part, Vector3d& centre, double& size) {
  Vector3d lo = Vector3d::Constant(1e300), hi = Vector3d::Constant(-1e300);
  for (const auto& s : part.shapes) {
    Vector3d a, b;
    formats::shape_bounds(s, a, b);
    lo = lo.cwiseMin(a);
    hi = hi.cwiseMax(b);
  }
  centre = 0.5 * (lo + hi);
  size = 0.5 * (hi - lo).norm();
}

// March inward from p along d to the point where the ray leaves the part for
// good: the jaw width and the exit normal, or -1 if it never leaves.
double jaw_width(const TriangleScene& scene, const Vector3d& p, const Vector3d& n, const Vector3d& d,
                 Vector3d& exit_normal) {
  double t = 0;
  double width = -1;
  for (int guard = 0; guard < 64; ++guard) {
    const RayHit h = scene.intersect(p - 1e-6 * n, d, t, 10.0);
    if (!h.hit) break;
    if (h.normal.dot(d) > 0 && !scene.inside(p + (h.t + 1e-5) * d)) {
      width = h.t + 1e-6;
      exit_normal = h.normal;
      break;
    }
    t = h.t + 1e-6;
  }
  return width;
}

// Whether the palm, or a finger beyond its pad tolerance, overlaps the part at tool frame T.
bool gripper_penetrates(const GraspSearch& gs, const std::vector<Obb>& fingers, const Pose& T) {
  const GripperModel& gripper = gs.gripper;
  bool hit = false;
  for (const auto& b : gripper.palm) hit = hit || gs.scene.overlaps(b.transformed(T));
  for (std::size_t f = 0; f < fingers.size(); ++f) {
    Obb forbidden;
    hit = hit || (pad_forbidden(fingers[f], -gripper.finger_axis[f], gripper.pad_tolerance, forbidden) &&
                  gs.scene.overlaps(forbidden.transformed(T)));
  }
  return hit;
}

// The grasps of one sample: every approach angle about the jaw axis d at
// which the gripper, opened to width around mid, does not penetrate the part.
void add_approaches(const GraspSearch& gs, const Vector3d& mid, const Vector3d& d, double width, double align,
                    SampleResult& res) {
  const auto fingers = gs.gripper.fingers_at(width);
  for (int k = 0; k < gs.n_approach; ++k) {
    const Pose T = tool_frame(mid, d, 2 * M_PI * k / gs.n_approach);
    if (gripper_penetrates(gs, fingers, T)) {
      ++res.stats.penetration_rejected;
      continue;
    }
    Grasp g;
    g.pose = T;
    g.width = width;
    g.quality = align * std::exp(-(mid - gs.centre).norm() / std::max(gs.size, 1e-6));
    res.grasps.push_back(g);
  }
}

// Sample i: an antipodal contact pair through the part within the opening
// range and the friction cone, then its approaches.
void grasps_of_sample(const GraspSearch& gs, std::size_t i, SampleResult& res) {
  res.stats.samples = 1;
  const Vector3d p = gs.pts[i], n = gs.nrm[i], d = -n;
  // Only samples on the outer surface: just outside p must be free of the other shapes.
  if (gs.scene.inside(p + 1e-5 * n, gs.shape_of[i])) return;
  Vector3d exit_normal;
  const double width = jaw_width(gs.scene, p, n, d, exit_normal);
  if (width < 0) return;
  res.stats.antipodal = 1;
  if (width < gs.opt.opening_min || width > gs.opt.opening_max) {
    res.stats.width_rejected = 1;
    return;
  }
  const double align = exit_normal.dot(d);
  if (align < gs.cos_cone) {
    res.stats.friction_rejected = 1;
    return;
  }
  const Vector3d mid = p + 0.5 * width * d;
  add_approaches(gs, mid, d, width, align, res);
}

// Gathered into one vector of the exact size, each sample's freed once
// copied: at most the samples' grasps and the gathered ones at once.
std::vector<Grasp> gather_grasps(std::vector<SampleResult>& results, GraspStats* stats) {
  std::size_t n = 0;
  for (const auto& r : results) n += r.grasps.size();
  std::vector<Grasp> out;
  out.reserve(n);
  GraspStats total;
  for (auto& r : results) {
    out.insert(out.end(), r.grasps.begin(), r.grasps.end());
    std::vector<Grasp>().swap(r.grasps);
    total.samples += r.stats.samples;
    total.antipodal += r.stats.antipodal;
    total.width_rejected += r.stats.width_rejected;
    total.friction_rejected += r.stats.friction_rejected;
    total.penetration_rejected += r.stats.penetration_rejected;
  }
  total.kept = out.size();
  if (stats) *stats = total;
  return out;
}

}  // namespace

std::vector<Grasp> find_grasps(const formats::Part& part, const GripperModel& gripper, const GraspOptions& opt,
                               GraspStats* stats) {
  const TriangleScene scene = part_scene(part);
  std::vector<Vector3d> pts, nrm;
  sample_surface(part, opt.spacing, pts, nrm);
  const std::vector<int> shape_of = sample_shapes(part, opt.spacing);
  Vector3d centre;
  double size;
  part_extent(part, centre, size);
  const int n_approach = std::max(1, static_cast<int>(std::lround(360.0 / opt.approach_step_deg)));
  const double cos_cone = std::cos(std::atan(opt.friction));
  const GraspSearch gs{scene, gripper, opt, pts, nrm, shape_of, centre, size, n_approach, cos_cone};

  std::vector<SampleResult> results(pts.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pts.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) grasps_of_sample(gs, i, results[i]);
  });
  return gather_grasps(results, stats);
}

}  // namespace teamgrasp::precompute
