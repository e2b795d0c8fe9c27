#include "precompute/regrasp.hpp"

#include "precompute/progress.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <memory>
#include <numeric>
#include <set>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include "formats/convex_hull.hpp"
#include "precompute/collision.hpp"
#include "precompute/ik.hpp"
#include "precompute/obb.hpp"
#include "precompute/reach.hpp"

namespace teamgrasp::precompute {

using Eigen::Vector2d;
using Eigen::Vector3d;
using formats::Pose;

namespace {

double shape_volume(const formats::Shape& s) {
  switch (s.kind) {
    case formats::Shape::Kind::Box: return s.size.prod();
    case formats::Shape::Kind::Cylinder: return M_PI * s.radius * s.radius * s.length;
    case formats::Shape::Kind::Sphere: return 4.0 / 3.0 * M_PI * std::pow(s.radius, 3);
    case formats::Shape::Kind::Mesh: {
      Vector3d lo, hi;
      formats::shape_bounds(s, lo, hi);
      return (hi - lo).prod();
    }
  }
  return 0;
}

Vector3d shape_centre(const formats::Shape& s) {
  if (s.kind != formats::Shape::Kind::Mesh) return s.pose.translation();
  Vector3d lo, hi;
  formats::shape_bounds(s, lo, hi);
  return 0.5 * (lo + hi);
}

struct KeyHash {
  std::size_t operator()(const std::array<long long, 3>& k) const {
    std::uint64_t h = 0x9e3779b97f4a7c15ULL;
    for (const long long x : k) h = (h ^ static_cast<std::uint64_t>(x)) * 0x100000001b3ULL;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};


}  // namespace

double cross2(const Vector2d& o, const Vector2d& a, const Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Counter-clockwise convex hull (Andrew's monotone chain).
std::vector<Vector2d> hull2(std::vector<Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Vector2d& a, const Vector2d& b) {
    return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y();
  });
  if (p.size() < 3) return p;
  std::vector<Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross2(h[k - 2], h[k - 1], p[i]) <= 1e-12) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross2(h[k - 2], h[k - 1], p[i]) <= 1e-12) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

Vector3d centre_of_mass(const formats::Problem& pb, const std::vector<formats::PlacedPart>& parts) {
  Vector3d sum = Vector3d::Zero();
  double total = 0;
  for (const auto& pp : parts) {
    const auto& part = pb.parts[pp.part];
    double vol = 0;
    Vector3d c = Vector3d::Zero();
    for (const auto& s : part.shapes) {
      const double v = shape_volume(s);
      vol += v;
      c += v * shape_centre(s);
    }
    if (vol <= 0) continue;
    c /= vol;
    const double m = part.mass ? *part.mass : vol;
    sum += m * (pp.pose * c);
    total += m;
  }
  return total > 0 ? Vector3d(sum / total) : Vector3d::Zero();
}

std::vector<Eigen::Vector3d> hull_input_points(const formats::Problem& pb, const std::vector<formats::PlacedPart>& parts) {
  // Every vertex of the (circumscribing) tessellations, deduplicated, in a
  // deterministic order (first occurrence).
  std::vector<Vector3d> pts;
  std::unordered_set<std::array<long long, 3>, KeyHash> seen;
  for (const auto& pp : parts)
    for (const auto& s : pb.parts[pp.part].shapes) {
      formats::Shape w = s;
      w.pose = pp.pose * s.pose;
      for (const auto& v : tessellate(w, 24).vertices) {
        const std::array<long long, 3> key{std::llround(v.x() * 1e8), std::llround(v.y() * 1e8),
                                           std::llround(v.z() * 1e8)};
        if (seen.insert(key).second) pts.push_back(v);
      }
    }
  return pts;
}

namespace {

// Faces: neighbouring facets merged while all their vertices lie within
// kOnPlane of the seed facet's plane (a flat face tessellated into many
// triangles, or split by rounding, is one face).
constexpr double kOnPlane = 1e-6;

// The facets of face gi grown from seed facet s (marked in group), in the
// order they are reached; stack is scratch space.
std::vector<std::size_t> grow_face(const std::vector<formats::ConvexHull::Facet>& facets, const std::vector<Eigen::Vector3d>& pts,
                                   const HullFace& face, std::size_t s, int gi, std::vector<int>& group,
                                   std::vector<std::size_t>& stack) {
  group[s] = gi;
  stack.assign(1, s);
  std::vector<std::size_t> members;
  while (!stack.empty()) {
    const std::size_t f = stack.back();
    stack.pop_back();
    members.push_back(f);
    for (const std::size_t n : facets[f].neighbours) {
      if (group[n] >= 0 || facets[n].normal.dot(face.normal) <= 0.5) continue;
      bool on_plane = true;
      for (const std::size_t id : facets[n].vertices)
        if (std::abs(face.normal.dot(pts[id]) - face.offset) > kOnPlane) {
          on_plane = false;
          break;
        }
      if (!on_plane) continue;
      group[n] = gi;
      stack.push_back(n);
    }
  }
  return members;
}

// The face's points: vertices of its facets and of their neighbours within
// kOnPlane of the plane (as the points of a face of the exact hull); then the
// plane moved through the face's outermost point, so that nothing of the hull
// lies beyond it.
void add_face_points(const std::vector<formats::ConvexHull::Facet>& facets, const std::vector<Eigen::Vector3d>& pts,
                     const std::vector<std::size_t>& members, HullFace& face) {
  std::vector<std::size_t> ids;
  for (const std::size_t f : members) {
    ids.insert(ids.end(), facets[f].vertices.begin(), facets[f].vertices.end());
    for (const std::size_t n : facets[f].neighbours) ids.insert(ids.end(), facets[n].vertices.begin(), facets[n].vertices.end());
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  double top = -1e300;
  for (const std::size_t id : ids) {
    const double d = face.normal.dot(pts[id]) - face.offset;
    if (std::abs(d) < kOnPlane) {
      face.points.push_back(id);
      top = std::max(top, d);
    }
  }
  if (top > 0) face.offset += top;
}

}  // namespace

std::vector<HullFace> convex_hull_faces(const std::vector<Eigen::Vector3d>& pts, HullStats* stats) {
  std::vector<HullFace> faces;
  if (stats) *stats = HullStats{pts.size(), 0, 0, 0, false};
  // Qhull (formats/convex_hull.hpp): facets coplanar within round-off merged.
  const formats::ConvexHull hull = formats::convex_hull(pts);
  if (hull.degenerate) {
    if (stats) stats->degenerate = true;
    return faces;
  }
  const auto& facets = hull.facets;
  if (stats) {
    stats->hull_facets = facets.size();
    stats->hull_vertices = hull.vertex_count;
  }
  // Seeds in Qhull's facet order, which is deterministic for the same input.
  std::vector<int> group(facets.size(), -1);
  std::vector<std::size_t> stack;
  for (std::size_t s = 0; s < facets.size(); ++s) {
    if (group[s] >= 0) continue;
    const int gi = static_cast<int>(faces.size());
    HullFace face;
    face.normal = facets[s].normal;
    face.offset = facets[s].offset;
    const std::vector<std::size_t> members = grow_face(facets, pts, face, s, gi, group, stack);
    add_face_points(facets, pts, members, face);
    face.facets = members.size();
    faces.push_back(std::move(face));
  }
  if (stats) stats->faces = faces.size();
  return faces;
}

std::vector<Placement> stable_placements(const formats::Problem& pb, const std::vector<formats::PlacedPart>& parts,
                                         const Vector2d& station, double margin, HullStats* stats) {
  const std::vector<Vector3d> pts = hull_input_points(pb, parts);
  const auto faces = convex_hull_faces(pts, stats);
  const Vector3d com = centre_of_mass(pb, parts);
  std::vector<Placement> out;
  for (const auto& f : faces) {
    // The face polygon in a 2-D basis of its plane.
    const Vector3d u = f.normal.unitOrthogonal(), v = f.normal.cross(u);
    std::vector<Vector2d> face;
    face.reserve(f.points.size());
    for (const std::size_t id : f.points) face.emplace_back(u.dot(pts[id]), v.dot(pts[id]));
    const auto poly = hull2(face);
    if (poly.size() < 3) continue;
    const Vector2d c(u.dot(com), v.dot(com));
    double inside = 1e300;
    for (std::size_t e = 0; e < poly.size(); ++e) {
      const Vector2d a = poly[e], b = poly[(e + 1) % poly.size()];
      inside = std::min(inside, cross2(a, b, c) / (b - a).norm());
    }
    if (inside < margin) continue;
    Placement P;
    P.normal = f.normal;
    P.stability = inside;
    // Rotation taking the face normal to -z, then the face onto z = 0 and the
    // centre of mass above the station.
    const Eigen::Matrix3d R = Eigen::Quaterniond::FromTwoVectors(f.normal, -Vector3d::UnitZ()).toRotationMatrix();
    P.pose.linear() = R;
    const Vector3d rc = R * com;
    P.pose.translation() = Vector3d(station.x() - rc.x(), station.y() - rc.y(), f.offset);
    out.push_back(P);
  }
  // A deterministic order: most stable first, ties by normal.
  std::sort(out.begin(), out.end(), [](const Placement& a, const Placement& b) {
    if (a.stability != b.stability) return a.stability > b.stability;
    for (int k = 0; k < 3; ++k)
      if (a.normal[k] != b.normal[k]) return a.normal[k] < b.normal[k];
    return false;
  });
  if (stats) stats->placements = out.size();
  return out;
}

std::vector<RegraspGraph> build_regrasp_graphs(const formats::Problem& pb, const PrecomputeResult& res,
                                               const PrecomputeOptions& opt, const RegraspOptions& ropt) {
  return build_regrasp_graphs(pb, res, opt, std::vector<char>(pb.transfers.size(), 1), ropt);
}

namespace {

// Per type: IK, shapes and gripper (shapes and grippers sized T); the
// longest reach of any type returned.
double make_type_models(const formats::Problem& pb, const PrecomputeOptions& opt,
                        std::vector<std::unique_ptr<WholeBodyIk>>& iks, std::vector<RobotShapes>& shapes,
                        std::vector<GripperModel>& grippers) {
  double reach = 0;
  for (std::size_t t = 0; t < shapes.size(); ++t) {
    iks.push_back(std::make_unique<WholeBodyIk>(pb.types[t].model,
                                                IkOptions{opt.position_tolerance, opt.rotation_tolerance, 50, 8, 4}));
    shapes[t] = make_robot_shapes(pb.types[t].model);
    grippers[t] = make_gripper_model(pb.types[t].model, opt.pad_tolerance);
    reach = std::max(reach, iks[t]->reach());
  }
  return reach;
}

// Everything a graph's search reads, per type: the search contexts refer to
// the models and the environment held here, so it is built in place and never moved.
struct RegraspSetup {
  std::vector<std::unique_ptr<WholeBodyIk>> iks;
  std::vector<RobotShapes> shapes;
  std::vector<GripperModel> grippers;
  Vector2d lo, hi;
  std::unique_ptr<EnvironmentMap> env;
  std::vector<std::unique_ptr<ReachContext>> ctxs;

  // The environment is laid over the workspace of the longest-reaching type, as in run_precompute.
  RegraspSetup(const formats::Problem& pb, const PrecomputeResult& res, const PrecomputeOptions& opt)
      : shapes(pb.types.size()), grippers(pb.types.size()) {
    const auto& es = res.sampling;
    const double reach = make_type_models(pb, opt, iks, shapes, grippers);
    workspace_bounds(pb, reach, opt.workspace_margin, lo, hi);
    env = std::make_unique<EnvironmentMap>(pb, es.env_resolution, lo, hi);
    for (std::size_t t = 0; t < pb.types.size(); ++t)
      ctxs.push_back(std::make_unique<ReachContext>(ReachContext{pb.types[t].model, *iks[t], shapes[t], grippers[t], *env,
                                                                 lo, hi, es.base_spacing,
                                                                 es.base_yaw_step_deg * M_PI / 180, opt.pad_tolerance}));
  }
  RegraspSetup(const RegraspSetup&) = delete;
  RegraspSetup& operator=(const RegraspSetup&) = delete;
};

// The graph's nodes (g.node_grasp, sorted): grasps used by the values of the
// producer's variables and of the consumer's input. Only grasps of types that
// may hold the whole assembly (payload): a robot that cannot lift it can
// neither set it down nor pick it up.
void collect_nodes(const formats::Problem& pb, const PrecomputeResult& res, const formats::Transfer& t,
                   RegraspGraph& g) {
  std::set<std::uint32_t> used;
  for (std::size_t v = 0; v < pb.variables.size(); ++v) {
    const auto& var = pb.variables[v];
    if (var.operation == t.producer || (var.operation == t.consumer && var.input == t.consumer_input))
      for (const std::uint32_t gid : res.values[v].grasp)
        if (pb.type_can_hold(res.grasp_type(gid), t.consumer, t.consumer_input)) used.insert(gid);
  }
  g.node_grasp.assign(used.begin(), used.end());
}

// Part index and local grasp of each global grasp id.
void locate(const PrecomputeResult& res, std::uint32_t gid, int& type, int& part, int& local) {
  const std::size_t slot = res.grasp_slot(gid);
  type = static_cast<int>(slot / res.part_count);
  part = static_cast<int>(slot % res.part_count);
  local = static_cast<int>(gid - res.grasp_offset[slot]);
}

void report_graph(const formats::Problem& pb, const PrecomputeOptions& opt, const formats::Transfer& t,
                  const HullStats& hs, double hull_seconds, const RegraspGraph& g) {
  if (!opt.progress) return;
  char line[256];
  std::snprintf(line, sizeof line, "regrasp %s: %zu points, hull %zu faces (%.2f s), %zu placements, %zu grasps",
                pb.operations[t.producer].output.c_str(), hs.points, hs.faces, hull_seconds, g.placements.size(),
                g.node_grasp.size());
  opt.progress(line);
}

// The witness of one (node, placement) pair: a configuration holding the
// node's grasp with the assembly at the placement, if the search finds one.
void find_witness(const RegraspSetup& setup, const PrecomputeResult& res, const PrecomputeOptions& opt,
                  const RegraspOptions& ropt, const std::vector<formats::PlacedPart>& parts, const RegraspGraph& g,
                  const PartsScene& scene, std::size_t node, std::size_t pl, std::vector<FoundValue>& witness) {
  int type, part, local;
  locate(res, g.node_grasp[node], type, part, local);
  const ReachContext& ctx = *setup.ctxs[type];
  Pose part_in_asm = Pose::Identity();
  for (const auto& pp : parts)
    if (pp.part == part) part_in_asm = pp.pose;
  const Grasp& grasp = res.grasps[res.grasp_slot(g.node_grasp[node])][local];
  const Pose tool_world = g.placements[pl].pose * part_in_asm * grasp.pose;
  if (tool_world.translation().z() < 0) return;
  if (gripper_blocked(ctx, scene, part, grasp.width, tool_world)) return;
  VariableStats counts;
  reach_grasp(ctx, scene, part, grasp.width, tool_world, 1, ropt.max_attempts,
              opt.seed ^ (0x5e9a55ULL * (g.node_grasp[node] + 1)) ^ (pl << 40), counts, witness);
}

// Per (node, placement), node-major: a witness configuration, if any (in parallel).
std::vector<std::vector<FoundValue>> find_witnesses(const formats::Problem& pb, const RegraspSetup& setup,
                                                    const PrecomputeResult& res, const PrecomputeOptions& opt,
                                                    const RegraspOptions& ropt,
                                                    const std::vector<formats::PlacedPart>& parts,
                                                    const RegraspGraph& g) {
  std::vector<std::unique_ptr<PartsScene>> scenes;
  for (const auto& P : g.placements) scenes.push_back(std::make_unique<PartsScene>(pb, parts, P.pose));
  const std::size_t N = g.node_grasp.size(), NP = g.placements.size();
  std::vector<std::vector<FoundValue>> witness(N * NP);
  const double share = N * NP > 0 ? 1000.0 / static_cast<double>(N * NP) : 0;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, N * NP, 8), [&](const tbb::blocked_range<std::size_t>& r) {
    if (opt.meter) opt.meter->add(share * static_cast<double>(r.size()));
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      const std::size_t node = k / NP, pl = k % NP;
      find_witness(setup, res, opt, ropt, parts, g, *scenes[pl], node, pl, witness[k]);
    }
  });
  return witness;
}

// The incidences (node, placement) with a witness, node by node: placement,
// base pose and the joints padded to the stride.
void add_incidences(const formats::Problem& pb, const PrecomputeResult& res,
                    const std::vector<std::vector<FoundValue>>& witness, RegraspGraph& g) {
  const std::size_t N = g.node_grasp.size(), NP = g.placements.size();
  const int stride = res.dof;
  g.node_first.push_back(0);
  for (std::size_t node = 0; node < N; ++node) {
    for (std::size_t pl = 0; pl < NP; ++pl) {
      const auto& w = witness[node * NP + pl];
      if (w.empty()) continue;
      g.inc_placement.push_back(static_cast<std::uint32_t>(pl));
      g.inc_witness.push_back(w[0].base.x);
      g.inc_witness.push_back(w[0].base.y);
      g.inc_witness.push_back(w[0].base.yaw);
      const int dof = pb.types[res.grasp_type(g.node_grasp[node])].model.dof();
      for (int j = 0; j < stride; ++j) g.inc_witness.push_back(j < dof ? w[0].q[j] : 0.0);
    }
    g.node_first.push_back(static_cast<std::uint32_t>(g.inc_placement.size()));
  }
}

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Components: union-find over nodes sharing a placement; the edges (pairs of
// nodes sharing a placement) counted, and the nodes without any incidence.
void add_components(RegraspGraph& g) {
  const std::size_t N = g.node_grasp.size(), NP = g.placements.size();
  std::vector<std::uint32_t> parent(N);
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<std::int64_t> first_of(NP, -1);
  std::vector<std::uint64_t> per_placement(NP, 0);
  for (std::size_t node = 0; node < N; ++node)
    for (std::uint32_t i = g.node_first[node]; i < g.node_first[node + 1]; ++i) {
      const auto pl = g.inc_placement[i];
      ++per_placement[pl];
      if (first_of[pl] < 0) first_of[pl] = static_cast<std::int64_t>(node);
      else parent[find_root(parent, static_cast<std::uint32_t>(node))] = find_root(parent, static_cast<std::uint32_t>(first_of[pl]));
    }
  for (auto c : per_placement)
    if (c > 1) g.edges += c * (c - 1) / 2;
  g.component.assign(N, UINT32_MAX);
  std::vector<std::uint32_t> label(N, UINT32_MAX);
  for (std::size_t node = 0; node < N; ++node) {
    if (g.node_first[node] == g.node_first[node + 1]) {
      ++g.unreachable;
      continue;
    }
    const auto root = find_root(parent, static_cast<std::uint32_t>(node));
    if (label[root] == UINT32_MAX) label[root] = g.components++;
    g.component[node] = label[root];
  }
}

// The regrasp graph of one transfer: the stable placements of the producer's
// output, the nodes, their witnesses, incidences and components.
RegraspGraph build_graph(const formats::Problem& pb, const RegraspSetup& setup, const PrecomputeResult& res,
                         const PrecomputeOptions& opt, const RegraspOptions& ropt, const formats::Transfer& t) {
  const auto t0 = std::chrono::steady_clock::now();
  RegraspGraph g;
  g.producer = t.producer;
  const auto parts = pb.output_parts(t.producer);
  const Vector2d station = pb.operations[t.producer].pose.translation().head<2>();
  HullStats hs;
  const auto th = std::chrono::steady_clock::now();
  g.placements = stable_placements(pb, parts, station, ropt.com_margin, &hs);
  const double hull_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - th).count();
  collect_nodes(pb, res, t, g);
  report_graph(pb, opt, t, hs, hull_seconds, g);
  const auto witness = find_witnesses(pb, setup, res, opt, ropt, parts, g);
  add_incidences(pb, res, witness, g);
  add_components(g);
  g.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return g;
}

}  // namespace

std::vector<RegraspGraph> build_regrasp_graphs(const formats::Problem& pb, const PrecomputeResult& res,
                                               const PrecomputeOptions& opt, const std::vector<char>& which,
                                               const RegraspOptions& ropt) {
  const RegraspSetup setup(pb, res, opt);
  std::vector<RegraspGraph> graphs;
  std::size_t to_build = 0, built = 0;
  for (std::size_t ti = 0; ti < pb.transfers.size(); ++ti) to_build += ti < which.size() && which[ti];
  if (opt.meter)
    opt.meter->stage("regrasp graphs", 1000.0 * static_cast<double>(to_build),
                     std::to_string(to_build) + " transfers",
                     "only the check of regrasps needs them, not planning: --skip-regrasp leaves them out");
  for (std::size_t ti = 0; ti < pb.transfers.size(); ++ti) {
    if (ti >= which.size() || !which[ti]) {
      graphs.emplace_back();  // not asked for: producer -1
      continue;
    }
    if (opt.meter) opt.meter->set_done(1000.0 * static_cast<double>(built));
    ++built;
    graphs.push_back(build_graph(pb, setup, res, opt, ropt, pb.transfers[ti]));
  }
  return graphs;
}

}  // namespace teamgrasp::precompute
