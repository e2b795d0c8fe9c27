// Regrasp graphs: the stable placements of a box are its six faces; an
// L-shaped assembly loses the faces its centre of mass overhangs; every
// incidence's witness holds its grasp in its placement, free of the floor and
// the assembly by FCL.
#include <gtest/gtest.h>

#include <memory>

#include <fcl/narrowphase/collision.h>

#include <set>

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

}  // namespace
