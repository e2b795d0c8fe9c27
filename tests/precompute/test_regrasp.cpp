// Regrasp graphs: the stable placements of a box are its six faces; an
// L-shaped assembly loses the faces its centre of mass overhangs; every
// incidence's witness holds its grasp in its placement, free of the floor and
// the assembly by FCL.
#include <gtest/gtest.h>

#include <memory>

#include <fcl/narrowphase/collision.h>

#include <set>
#include <tuple>

#include "formats/cache.hpp"
#include "formats/problem.hpp"
#include "oracles.hpp"
#include "precompute/ik.hpp"
#include "precompute/kinematics.hpp"
#include "precompute/regrasp.hpp"
#include "testutil.hpp"

using namespace teamgrasp;
using formats::Pose;
using S = formats::cache::Section;

namespace {

TEST(Regrasp, BoxRestsOnSixFaces) {
  const auto pb = formats::load_problem(teamgrasp::test::source_path("tests/data/blocks/problem.json"));
  const auto parts = pb.output_parts(0);
  const auto P = precompute::stable_placements(pb, parts, {0.5, -0.5});
  ASSERT_EQ(P.size(), 6u);
  std::set<std::tuple<int, int, int>> normals;
  for (const auto& p : P) {
    normals.insert({static_cast<int>(std::lround(p.normal.x())), static_cast<int>(std::lround(p.normal.y())),
                    static_cast<int>(std::lround(p.normal.z()))});
    // The face on the floor, nothing below it; the centre of mass above the station.
    formats::Shape s = pb.parts[0].shapes[0];
    s.pose = p.pose * s.pose;
    Eigen::Vector3d lo, hi;
    formats::shape_bounds(s, lo, hi);
    EXPECT_NEAR(lo.z(), 0, 1e-9);
    const Eigen::Vector3d com = p.pose * precompute::centre_of_mass(pb, parts);
    EXPECT_NEAR(com.x(), 0.5, 1e-9);
    EXPECT_NEAR(com.y(), -0.5, 1e-9);
    EXPECT_NEAR(p.normal.norm(), 1, 1e-12);
  }
  EXPECT_EQ(normals.size(), 6u);
}

TEST(Regrasp, CentreOfMassRulesOutOverhangingFaces) {
  // A light column with a heavy cube on its side near the top: the column's
  // foot (the -z face) cannot hold the assembly; the cube's top (+z) can.
  auto pb = formats::load_problem(teamgrasp::test::source_path("tests/data/blocks/problem.json"));
  formats::Part column, cube;
  column.shapes.push_back(formats::Shape::box({0.02, 0.02, 0.4}, Pose::Identity()));
  column.mass = 0.01;
  cube.shapes.push_back(formats::Shape::box({0.1, 0.1, 0.1}, Pose::Identity()));
  cube.mass = 5.0;
  pb.parts = {column, cube};
  const std::vector<formats::PlacedPart> parts{{0, Pose::Identity()}, {1, formats::pose_from_xyzrpy({0.06, 0, 0.25, 0, 0, 0})}};
  auto has = [](const std::vector<precompute::Placement>& P, const Eigen::Vector3d& n) {
    for (const auto& p : P)
      if ((p.normal - n).norm() < 1e-6) return true;
    return false;
  };
  const auto all = precompute::stable_placements(pb, parts, {0, 0}, -1e9);  // every hull face
  const auto stable = precompute::stable_placements(pb, parts, {0, 0});
  EXPECT_TRUE(has(all, -Eigen::Vector3d::UnitZ()));
  EXPECT_FALSE(has(stable, -Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(has(stable, Eigen::Vector3d::UnitZ()));
  EXPECT_LT(stable.size(), all.size());
  // Independently: in every stable placement the centre of mass lies above the
  // support polygon (the hull of the vertices on the floor), and nothing is below the floor.
  const Eigen::Vector3d com = precompute::centre_of_mass(pb, parts);
  EXPECT_NEAR(com.x(), (0.01 * 0 + 5 * 0.06) / 5.01, 1e-12);
  for (const auto& p : stable) {
    std::vector<Eigen::Vector2d> support;
    for (const auto& pp : parts)
      for (const auto& s : pb.parts[pp.part].shapes) {
        const Eigen::Vector3d h = 0.5 * s.size;
        for (int k = 0; k < 8; ++k) {
          const Eigen::Vector3d v = p.pose * pp.pose * Eigen::Vector3d((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(), (k & 4) ? h.z() : -h.z());
          EXPECT_GT(v.z(), -1e-9);
          if (v.z() < 1e-9) support.push_back(v.head<2>());
        }
      }
    const Eigen::Vector2d c = (p.pose * com).head<2>();
    // c inside the support points' bounding region along every support edge
    // direction: check it is a convex combination via the winding of a fan.
    double min_cross = 1e9;
    const Eigen::Vector2d centroid = [&] { Eigen::Vector2d m = Eigen::Vector2d::Zero(); for (auto& q : support) m += q; return Eigen::Vector2d(m / support.size()); }();
    std::sort(support.begin(), support.end(), [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return std::atan2(a.y() - centroid.y(), a.x() - centroid.x()) < std::atan2(b.y() - centroid.y(), b.x() - centroid.x());
    });
    for (std::size_t e = 0; e < support.size(); ++e) {
      const Eigen::Vector2d a = support[e], b = support[(e + 1) % support.size()];
      if ((b - a).norm() < 1e-12) continue;
      min_cross = std::min(min_cross, ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x()) / (b - a).norm());
    }
    EXPECT_GE(min_cross, 0.002 - 1e-9) << "normal " << p.normal.transpose();
  }
}

std::unique_ptr<fcl::CollisionObjectd> make(const formats::Shape& s, const Pose& world, double shrink = 0) {
  return oracles::fcl_object(s, world, shrink);
}

TEST(Regrasp, WitnessesHoldTheirGraspFreeOfFloorAndAssembly) {
  const std::string dir = teamgrasp::test::make_temp_dir("regrasp");
  const auto out = teamgrasp::test::run_cli("precompute " + teamgrasp::test::source_path("tests/data/blocks/problem.json") +
                                            " -o " + dir + "/b.tgc --resolution coarse");
  ASSERT_EQ(out.exit_code, 0) << out.output;
  const auto pb = formats::load_problem(teamgrasp::test::source_path("tests/data/blocks/problem.json"));
  const auto r = formats::CacheReader::open(dir + "/b.tgc");
  const auto h = r.at<formats::cache::RegraspHeader>(S::RegraspGraphs, 0, 1)[0];
  ASSERT_EQ(h.graph_count, 1u);
  const auto g = r.at<formats::cache::RegraspGraphRecord>(S::RegraspGraphs, 64, 1)[0];
  EXPECT_EQ(g.placements, 6u);
  ASSERT_GT(g.incidences, 0u);
  const auto placements = r.at<double>(S::RegraspGraphs, g.placements_offset, 13 * g.placements);
  const auto node_grasp = r.at<std::uint32_t>(S::RegraspGraphs, g.node_grasp_offset, g.nodes);
  const auto node_first = r.at<std::uint32_t>(S::RegraspGraphs, g.node_first_offset, g.nodes + 1);
  const auto inc_pl = r.at<std::uint32_t>(S::RegraspGraphs, g.inc_placement_offset, g.incidences);
  const auto witness = r.at<double>(S::RegraspGraphs, g.inc_witness_offset, g.incidences * (3 + h.dof));
  const auto gpose = r.array<double>(S::GraspPose);
  const auto gwidth = r.array<double>(S::GraspWidth);
  const precompute::ArmKinematics fk(pb.robot);
  const auto& block = pb.parts[0];
  const formats::Shape floor = formats::Shape::box({20, 20, 1}, formats::pose_from_xyzrpy({0, 0, -0.5, 0, 0, 0}));
  auto floor_obj = make(floor, Pose::Identity());
  std::uint64_t edges = 0;
  std::vector<std::uint64_t> per(g.placements, 0);
  for (std::uint32_t n = 0; n < g.nodes; ++n)
    for (std::uint32_t i = node_first[n]; i < node_first[n + 1]; ++i) {
      const double* P = &placements[13 * inc_pl[i]];
      Pose place = Pose::Identity();
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) place.linear()(a, b) = P[3 * a + b];
      place.translation() = Eigen::Vector3d(P[9], P[10], P[11]);
      Pose grasp = Pose::Identity();
      const double* G = &gpose[12 * node_grasp[n]];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) grasp.linear()(a, b) = G[3 * a + b];
      grasp.translation() = Eigen::Vector3d(G[9], G[10], G[11]);
      const double* w = &witness[(3 + h.dof) * i];
      // Reaches the grasp on the resting block.
      double pe, re;
      precompute::WholeBodyIk::pose_error(place * grasp, fk.tool_in_world(w[0], w[1], w[2], w + 3), pe, re);
      EXPECT_LE(pe, 1e-4);
      EXPECT_LE(re, 1e-3);
      // Free of the floor (links off the base) and of the block (fingers: beyond the pads).
      const auto T = precompute::link_poses(pb.robot, w[0], w[1], w[2], w + 3, gwidth[node_grasp[n]]);
      auto block_obj = make(block.shapes[0], place);
      for (std::size_t l = 0; l < pb.robot.links.size(); ++l) {
        const bool finger = pb.robot.links[l].name.find("finger") != std::string::npos;
        bool on_base = true;
        for (int j = pb.robot.links[l].parent_joint; j >= 0; j = pb.robot.links[pb.robot.joints[j].parent_link].parent_joint)
          on_base = on_base && pb.robot.joints[j].type != formats::JointType::Revolute &&
                    pb.robot.joints[j].type != formats::JointType::Prismatic;
        for (const auto& s : pb.robot.links[l].collisions) {
          auto o = make(s, T[l], finger ? 1e-3 : 0);
          fcl::CollisionRequestd req;
          fcl::CollisionResultd res1, res2;
          fcl::collide(o.get(), block_obj.get(), req, res1);
          EXPECT_FALSE(res1.isCollision()) << "link " << pb.robot.links[l].name << " touches the block";
          if (!on_base) {
            fcl::collide(o.get(), floor_obj.get(), req, res2);
            EXPECT_FALSE(res2.isCollision()) << "link " << pb.robot.links[l].name << " touches the floor";
          }
        }
      }
      ++per[inc_pl[i]];
    }
  for (auto c : per) edges += c > 1 ? c * (c - 1) / 2 : 0;
  EXPECT_EQ(edges, g.edges);
}

// Mixed team: every witness is a configuration of its grasp's own type, and
// reaches that grasp on the resting assembly.
TEST(Regrasp, MixedTeamWitnessesUseTheirGraspsType) {
  const std::string dir = teamgrasp::test::make_temp_dir("regraspmixed");
  const std::string problem = teamgrasp::test::source_path("examples/chair_mixed/problem.json");
  const auto out = teamgrasp::test::run_cli("precompute " + problem + " -o " + dir + "/m.tgc --resolution coarse");
  ASSERT_EQ(out.exit_code, 0) << out.output;
  const auto pb = formats::load_problem(problem);
  const auto r = formats::CacheReader::open(dir + "/m.tgc");
  const auto h = r.at<formats::cache::RegraspHeader>(S::RegraspGraphs, 0, 1)[0];
  ASSERT_EQ(h.graph_count, 2u);
  ASSERT_EQ(h.dof, 5u);  // the joint stride
  const auto gpose = r.array<double>(S::GraspPose);
  const auto gwidth = r.array<double>(S::GraspWidth);
  const auto gpart = r.array<std::uint32_t>(S::GraspPart);
  const auto gtype = r.array<std::uint32_t>(S::GraspType);
  std::vector<std::unique_ptr<precompute::ArmKinematics>> fk;
  for (const auto& t : pb.types) fk.push_back(std::make_unique<precompute::ArmKinematics>(t.model));
  const auto recs = r.at<formats::cache::RegraspGraphRecord>(S::RegraspGraphs, 64, h.graph_count);
  std::size_t checked = 0;
  for (const auto& g : recs) {
    const auto parts = pb.output_parts(static_cast<int>(g.producer_operation));
    const auto placements = r.at<double>(S::RegraspGraphs, g.placements_offset, 13 * g.placements);
    const auto node_grasp = r.at<std::uint32_t>(S::RegraspGraphs, g.node_grasp_offset, g.nodes);
    const auto node_first = r.at<std::uint32_t>(S::RegraspGraphs, g.node_first_offset, g.nodes + 1);
    const auto inc_pl = r.at<std::uint32_t>(S::RegraspGraphs, g.inc_placement_offset, g.incidences);
    const auto witness = r.at<double>(S::RegraspGraphs, g.inc_witness_offset, g.incidences * (3 + h.dof));
    for (std::uint32_t n = 0; n < g.nodes; ++n) {
      const std::uint32_t gid = node_grasp[n];
      const int type = static_cast<int>(gtype[gid]);
      // The assembly A1/A2 weighs more than the standard type's payload.
      EXPECT_EQ(type, 0) << "grasp " << gid;
      const auto& model = pb.types[type].model;
      EXPECT_GE(gwidth[gid], model.opening_min - 1e-12);
      EXPECT_LE(gwidth[gid], model.opening_max + 1e-12);
      Pose part_in_asm = Pose::Identity();
      for (const auto& pp : parts)
        if (pp.part == static_cast<int>(gpart[gid])) part_in_asm = pp.pose;
      Pose grasp = Pose::Identity();
      const double* G = &gpose[12 * gid];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) grasp.linear()(a, b) = G[3 * a + b];
      grasp.translation() = Eigen::Vector3d(G[9], G[10], G[11]);
      for (std::uint32_t i = node_first[n]; i < node_first[n + 1]; ++i) {
        const double* P = &placements[13 * inc_pl[i]];
        Pose place = Pose::Identity();
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) place.linear()(a, b) = P[3 * a + b];
        place.translation() = Eigen::Vector3d(P[9], P[10], P[11]);
        const double* w = &witness[(3 + h.dof) * i];
        double pe, re;
        precompute::WholeBodyIk::pose_error(place * part_in_asm * grasp, fk[type]->tool_in_world(w[0], w[1], w[2], w + 3),
                                            pe, re);
        EXPECT_LE(pe, 1e-4);
        EXPECT_LE(re, 1e-3);
        EXPECT_TRUE(model.within_limits(w + 3, 1e-9));
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 100u);
}


// ---- Qhull against a brute-force hull (the project's former O(n^4) search) ----

// Every plane through three points with all points on one side (within 1e-7),
// deduplicated; each face = the points within 1e-6 of its plane, as a 2-D hull;
// placements as in stable_placements.
std::vector<precompute::Placement> brute_force_placements(const formats::Problem& pb,
                                                          const std::vector<formats::PlacedPart>& parts,
                                                          const Eigen::Vector2d& station, double margin,
                                                          std::size_t* face_count = nullptr) {
  using Eigen::Vector2d;
  using Eigen::Vector3d;
  const auto pts = precompute::hull_input_points(pb, parts);
  const Vector3d com = precompute::centre_of_mass(pb, parts);
  struct Plane {
    Vector3d n;
    double d;
  };
  std::vector<Plane> planes;
  const std::size_t n = pts.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k) {
        Vector3d nn = (pts[j] - pts[i]).cross(pts[k] - pts[i]);
        const double len = nn.norm();
        if (len < 1e-10) continue;
        nn /= len;
        const double d = nn.dot(pts[i]);
        double mx = -1e300, mn = 1e300;
        for (const auto& p : pts) {
          const double s = nn.dot(p) - d;
          mx = std::max(mx, s);
          mn = std::min(mn, s);
          if (mx > 1e-7 && mn < -1e-7) break;
        }
        Plane pl;
        if (mx <= 1e-7) pl = {nn, d};
        else if (mn >= -1e-7) pl = {-nn, -d};
        else continue;
        bool dup = false;
        for (const auto& q : planes) dup = dup || ((q.n - pl.n).norm() < 1e-6 && std::abs(q.d - pl.d) < 1e-6);
        if (!dup) planes.push_back(pl);
      }
  // The face polygons use the production 2-D hull; the 3-D hull above is the oracle.
  if (face_count) *face_count = planes.size();
  std::vector<precompute::Placement> out;
  for (const auto& pl : planes) {
    const Vector3d u = pl.n.unitOrthogonal(), v = pl.n.cross(u);
    std::vector<Vector2d> face;
    for (const auto& p : pts)
      if (std::abs(pl.n.dot(p) - pl.d) < 1e-6) face.emplace_back(u.dot(p), v.dot(p));
    const auto poly = precompute::hull2(face);
    if (poly.size() < 3) continue;
    const Vector2d c(u.dot(com), v.dot(com));
    double inside = 1e300;
    for (std::size_t e = 0; e < poly.size(); ++e) {
      const Vector2d a = poly[e], b = poly[(e + 1) % poly.size()];
      inside = std::min(inside, precompute::cross2(a, b, c) / (b - a).norm());
    }
    if (inside < margin) continue;
    precompute::Placement P;
    P.normal = pl.n;
    P.stability = inside;
    const Eigen::Matrix3d R = Eigen::Quaterniond::FromTwoVectors(pl.n, -Vector3d::UnitZ()).toRotationMatrix();
    P.pose.linear() = R;
    const Vector3d rc = R * com;
    P.pose.translation() = Vector3d(station.x() - rc.x(), station.y() - rc.y(), pl.d);
    out.push_back(P);
  }
  return out;
}

// Same faces (normals), same stabilities and poses, whatever the order.
void expect_same_placements(const std::vector<precompute::Placement>& a, const std::vector<precompute::Placement>& b,
                            const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  std::vector<bool> used(b.size(), false);
  for (const auto& p : a) {
    std::size_t hit = b.size();
    for (std::size_t i = 0; i < b.size(); ++i)
      if (!used[i] && (b[i].normal - p.normal).norm() < 1e-6) hit = i;
    ASSERT_LT(hit, b.size()) << what << ": no brute-force face with normal " << p.normal.transpose();
    used[hit] = true;
    const auto& q = b[hit];
    EXPECT_NEAR(p.stability, q.stability, 1e-7) << what << " normal " << p.normal.transpose();
    EXPECT_LT((p.pose.linear() - q.pose.linear()).norm(), 1e-5) << what;
    EXPECT_LT((p.pose.translation() - q.pose.translation()).norm(), 1e-6) << what;
  }
}

// A box of extents e as a closed mesh with every face cut into g x g quads
// (many coplanar triangles per face).
formats::Shape tessellated_box(const Eigen::Vector3d& e, int g, const Pose& pose) {
  auto m = std::make_shared<formats::TriangleMesh>();
  const Eigen::Vector3d h = 0.5 * e;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = -1; side <= 1; side += 2) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const auto base = static_cast<std::uint32_t>(m->vertices.size());
      for (int i = 0; i <= g; ++i)
        for (int j = 0; j <= g; ++j) {
          Eigen::Vector3d p;
          p[axis] = side * h[axis];
          p[u] = -h[u] + e[u] * i / g;
          p[v] = -h[v] + e[v] * j / g;
          m->vertices.push_back(p);
        }
      for (int i = 0; i < g; ++i)
        for (int j = 0; j < g; ++j) {
          const std::uint32_t a = base + i * (g + 1) + j, b = a + (g + 1), c = b + 1, d = a + 1;
          if (side > 0) {
            m->triangles.push_back({a, b, c});
            m->triangles.push_back({a, c, d});
          } else {
            m->triangles.push_back({a, c, b});
            m->triangles.push_back({a, d, c});
          }
        }
    }
  formats::Shape s;
  s.kind = formats::Shape::Kind::Mesh;
  s.mesh = m;
  s.pose = pose;
  return s;
}

formats::Problem blocks_with(const std::vector<formats::Part>& parts) {
  auto pb = formats::load_problem(teamgrasp::test::source_path("tests/data/blocks/problem.json"));
  pb.parts = parts;
  return pb;
}

void compare_with_brute_force(const formats::Problem& pb, const std::vector<formats::PlacedPart>& parts,
                              const std::string& what, std::size_t expect_faces = 0) {
  std::size_t bf_faces = 0;
  precompute::HullStats hs;
  const auto all = precompute::stable_placements(pb, parts, {0.3, -0.2}, -1e9, &hs);  // every hull face
  const auto bf_all = brute_force_placements(pb, parts, {0.3, -0.2}, -1e9, &bf_faces);
  EXPECT_FALSE(hs.degenerate) << what;
  EXPECT_EQ(hs.faces, bf_faces) << what;
  if (expect_faces) {
    EXPECT_EQ(hs.faces, expect_faces) << what;
  }
  expect_same_placements(all, bf_all, what + " (all faces)");
  const auto stable = precompute::stable_placements(pb, parts, {0.3, -0.2});
  expect_same_placements(stable, brute_force_placements(pb, parts, {0.3, -0.2}, 0.002), what + " (stable)");
  // Deterministic: the same input gives the same placements in the same order.
  const auto again = precompute::stable_placements(pb, parts, {0.3, -0.2});
  ASSERT_EQ(again.size(), stable.size());
  for (std::size_t i = 0; i < stable.size(); ++i) {
    EXPECT_EQ(again[i].normal, stable[i].normal) << what;
    EXPECT_EQ(again[i].stability, stable[i].stability) << what;
    EXPECT_EQ(again[i].pose.matrix(), stable[i].pose.matrix()) << what;
    if (i > 0) {
      EXPECT_GE(stable[i - 1].stability, stable[i].stability) << what;
    }
  }
}

TEST(RegraspHull, QhullAgreesWithBruteForceOnBoxes) {
  const auto pb = formats::load_problem(teamgrasp::test::source_path("tests/data/blocks/problem.json"));
  compare_with_brute_force(pb, pb.output_parts(0), "blocks", 6);
  // The L-shaped column and cube (faces lost to the overhang).
  formats::Part column, cube;
  column.shapes.push_back(formats::Shape::box({0.02, 0.02, 0.4}, Pose::Identity()));
  column.mass = 0.01;
  cube.shapes.push_back(formats::Shape::box({0.1, 0.1, 0.1}, Pose::Identity()));
  cube.mass = 5.0;
  compare_with_brute_force(blocks_with({column, cube}),
                           {{0, Pose::Identity()}, {1, formats::pose_from_xyzrpy({0.06, 0, 0.25, 0, 0, 0})}}, "column+cube");
}

TEST(RegraspHull, TessellatedBoxHasSixFaces) {
  formats::Part p;
  p.shapes.push_back(tessellated_box({0.3, 0.12, 0.05}, 4, Pose::Identity()));
  p.mass = 1;
  const auto pb = blocks_with({p});
  const std::vector<formats::PlacedPart> parts{{0, Pose::Identity()}};
  compare_with_brute_force(pb, parts, "tessellated box", 6);
  EXPECT_EQ(precompute::stable_placements(pb, parts, {0, 0}).size(), 6u);
  // Tilted in the assembly frame: coplanar triangles on tilted planes merge too.
  const std::vector<formats::PlacedPart> tilted{{0, formats::pose_from_xyzrpy({0.1, -0.2, 0.3, 0.4, -0.7, 1.1})}};
  compare_with_brute_force(pb, tilted, "tilted tessellated box", 6);
}

TEST(RegraspHull, TiltedShapesAgreeWithBruteForce) {
  // A tilted plate with a tilted cylinder (a 24-sided prism) standing on it
  // and a heavy offset block: many slanted faces, some unstable.
  formats::Part plate, peg, block;
  plate.shapes.push_back(formats::Shape::box({0.25, 0.15, 0.02}, Pose::Identity()));
  plate.mass = 1.0;
  peg.shapes.push_back(formats::Shape::cylinder(0.02, 0.2, formats::pose_from_xyzrpy({0, 0, 0.1, 0.3, 0.2, 0})));
  peg.mass = 0.2;
  block.shapes.push_back(formats::Shape::box({0.05, 0.04, 0.03}, formats::pose_from_xyzrpy({0.1, 0.05, 0.03, 0.1, 0.2, 0.3})));
  block.mass = 2.0;
  const auto pb = blocks_with({plate, peg, block});
  const Pose tilt = formats::pose_from_xyzrpy({0.2, 0.1, 0.4, 0.5, -0.3, 0.9});
  compare_with_brute_force(pb, {{0, tilt}, {1, tilt}, {2, tilt}}, "tilted plate+peg+block");
}

TEST(RegraspHull, DegenerateInputHasNoPlacementAndNoCrash) {
  // All points on one plane: a flat square grid (and its tilted copy), a
  // single triangle, collinear points.
  auto flat = std::make_shared<formats::TriangleMesh>();
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; j <= 3; ++j) flat->vertices.emplace_back(0.1 * i, 0.1 * j, 0.05);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t a = i * 4 + j;
      flat->triangles.push_back({a, a + 4, a + 5});
      flat->triangles.push_back({a, a + 5, a + 1});
    }
  auto tri = std::make_shared<formats::TriangleMesh>();
  tri->vertices = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}};
  tri->triangles = {{0, 1, 2}};
  auto line = std::make_shared<formats::TriangleMesh>();
  line->vertices = {{0, 0, 0}, {0.1, 0.1, 0.1}, {0.2, 0.2, 0.2}, {0.3, 0.3, 0.3}, {0.4, 0.4, 0.4}};
  line->triangles = {{0, 1, 2}, {2, 3, 4}};
  for (const auto& [name, mesh, pose] :
       {std::tuple{"flat grid", flat, Pose::Identity()},
        std::tuple{"tilted flat grid", flat, formats::pose_from_xyzrpy({0.1, 0.2, 0.3, 0.7, -0.4, 0.2})},
        std::tuple{"triangle", tri, Pose::Identity()}, std::tuple{"collinear", line, Pose::Identity()}}) {
    formats::Part p;
    formats::Shape s;
    s.kind = formats::Shape::Kind::Mesh;
    s.mesh = mesh;
    p.shapes.push_back(s);
    p.mass = 1;
    const auto pb = blocks_with({p});
    precompute::HullStats hs;
    std::vector<precompute::Placement> P;
    EXPECT_NO_THROW(P = precompute::stable_placements(pb, {{0, pose}}, {0, 0}, -1e9, &hs)) << name;
    EXPECT_TRUE(P.empty()) << name;
    EXPECT_TRUE(hs.degenerate) << name;
    EXPECT_EQ(hs.faces, 0u) << name;
  }
}

}  // namespace
