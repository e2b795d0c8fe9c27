// The unary collision filters against FCL on the true geometry: on 10,000
// random configurations near the chair's parts, no configuration that FCL
// finds in collision (beyond the finger-pad allowance) passes our filters.
#include <gtest/gtest.h>


#include <octomap/OcTree.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>

#include "formats/problem.hpp"
#include "oracles.hpp"
#include "precompute/collision.hpp"
#include "precompute/kinematics.hpp"
#include "testutil.hpp"

using namespace teamgrasp;
using namespace teamgrasp::precompute;
using formats::Pose;

namespace {

using Obj = std::unique_ptr<fcl::CollisionObjectd>;

Obj make(const formats::Shape& s, const Pose& world, double shrink = 0) { return oracles::fcl_object(s, world, shrink); }
bool collide(const fcl::CollisionObjectd* a, const fcl::CollisionObjectd* b) { return oracles::fcl_collide(*a, *b); }

TEST(Collision, FiltersAreConservativeAgainstFcl) {
  const auto pb = formats::load_problem(teamgrasp::test::source_path("examples/chair/problem.json"));
  const auto& robot = pb.robot;
  const RobotShapes shapes = make_robot_shapes(robot);
  ASSERT_FALSE(shapes.self_pairs.empty());
  std::vector<std::unique_ptr<PartsScene>> scenes;
  for (std::size_t o = 0; o < pb.operations.size(); ++o) scenes.push_back(std::make_unique<PartsScene>(pb, o));
  const EnvironmentMap env(pb, 0.02, {-3, -3}, {6, 3});
  // The floor for FCL: the slab below z = 0.
  formats::Shape floor = formats::Shape::box({20, 20, 1}, formats::pose_from_xyzrpy({0, 0, -0.5, 0, 0, 0}));
  Obj floor_obj = make(floor, Pose::Identity());

  // Robot shapes in shape order, as RobotShapes numbers them.
  std::vector<const formats::Shape*> rshape;
  for (std::size_t l = 0; l < robot.links.size(); ++l)
    for (const auto& s : robot.links[l].collisions) rshape.push_back(&s);
  ASSERT_EQ(rshape.size(), shapes.boxes.size());

  std::mt19937_64 rng(99);
  std::uniform_real_distribution<> U(0, 1);
  const int N = 10000;
  int ours_free = 0, fcl_free = 0, missed = 0, conservative = 0;
  int fcl_self = 0, fcl_parts = 0, fcl_env = 0;
  for (int i = 0; i < N; ++i) {
    const int o = static_cast<int>(rng() % pb.operations.size());
    const auto placed_parts = pb.output_parts(o);
    const int grasped = placed_parts[rng() % placed_parts.size()].part;
    const Eigen::Vector3d c = pb.operations[o].pose.translation();
    const double r = 0.25 + 0.6 * U(rng), a = 2 * M_PI * U(rng);
    const double x = c.x() + r * std::cos(a), y = c.y() + r * std::sin(a), yaw = 2 * M_PI * U(rng) - M_PI;
    std::vector<double> q(robot.dof());
    for (int k = 0; k < robot.dof(); ++k) {
      const auto& j = robot.joints[robot.arm_joints[k]];
      q[k] = j.lower + (j.upper - j.lower) * U(rng);
    }
    const double opening = robot.opening_min + (robot.opening_max - robot.opening_min) * U(rng);
    const auto T = link_poses(robot, x, y, yaw, q.data(), opening);
    std::vector<Obb> placed;
    shapes.place(T, placed);
    const bool ours_collide = shapes.self_collides(placed) ||
                              scenes[o]->collides(shapes, placed, grasped, 1e-3) || env.collides(shapes, placed);
    // FCL on the true shapes.
    std::vector<Obj> robj;
    for (std::size_t k = 0; k < rshape.size(); ++k) robj.push_back(make(*rshape[k], T[shapes.link_of[k]]));
    bool self = false, parts = false, envc = false;
    for (const auto& [p, s] : shapes.self_pairs) self = self || collide(robj[p].get(), robj[s].get());
    for (const auto& pp : placed_parts) {
      const Pose pw = pb.operations[o].pose * pp.pose;
      for (const auto& s : pb.parts[pp.part].shapes) {
        Obj po = make(s, pw);
        for (std::size_t k = 0; k < rshape.size() && !parts; ++k) {
          if (shapes.is_finger[k] && pp.part == grasped) {
            Obj shrunk = make(*rshape[k], T[shapes.link_of[k]], 1e-3);
            parts = collide(shrunk.get(), po.get());
          } else {
            parts = collide(robj[k].get(), po.get());
          }
        }
      }
    }
    for (std::size_t k = 0; k < rshape.size(); ++k)
      if (!shapes.on_base[k]) envc = envc || collide(robj[k].get(), floor_obj.get());
    const bool fcl_collide = self || parts || envc;
    fcl_self += self;
    fcl_parts += parts;
    fcl_env += envc;
    ours_free += !ours_collide;
    fcl_free += !fcl_collide;
    if (!ours_collide && fcl_collide) {
      ++missed;
      if (missed < 5)
        ADD_FAILURE() << "FCL finds a collision our filters missed: operation " << o << ", base " << x << " " << y
                      << " " << yaw << ", q " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << " " << q[4]
                      << ", self " << self << " parts " << parts << " floor " << envc;
    }
    if (ours_collide && !fcl_collide) ++conservative;
  }
  std::printf("collision oracle on %d configurations: FCL free %d (self %d, parts %d, floor %d in collision), ours free %d, "
              "missed %d, rejected though free %d (%.2f %% of FCL-free)\n",
              N, fcl_free, fcl_self, fcl_parts, fcl_env, ours_free, missed, conservative,
              fcl_free ? 100.0 * conservative / fcl_free : 0.0);
  EXPECT_EQ(missed, 0);
  // The test must exercise both outcomes.
  EXPECT_GT(fcl_free, N / 20);
  EXPECT_GT(fcl_parts, N / 20);
  EXPECT_GT(fcl_self, 0);
  EXPECT_GT(fcl_env, 0);
}

TEST(Collision, ObbTestsAgainstFcl) {
  // Random box pairs and box-triangle pairs: our separating-axis tests agree with FCL.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<> U(-1, 1);
  int disagree = 0, hits = 0;
  for (int i = 0; i < 20000; ++i) {
    formats::Shape a = formats::Shape::box({0.1 + 0.2 * (U(rng) + 1), 0.1 + 0.2 * (U(rng) + 1), 0.05 + 0.1 * (U(rng) + 1)},
                                           formats::pose_from_xyzrpy({0, 0, 0, 3 * U(rng), 3 * U(rng), 3 * U(rng)}));
    formats::Shape b = formats::Shape::box({0.1 + 0.1 * (U(rng) + 1), 0.05 + 0.1 * (U(rng) + 1), 0.1},
                                           formats::pose_from_xyzrpy({0.4 * U(rng), 0.4 * U(rng), 0.4 * U(rng), 3 * U(rng), 3 * U(rng), 3 * U(rng)}));
    const bool ours = obb_overlap(obb_of_shape(a), obb_of_shape(b), 0.0);
    Obj fa = make(a, Pose::Identity()), fb = make(b, Pose::Identity());
    const bool theirs = collide(fa.get(), fb.get());
    hits += theirs;
    disagree += ours != theirs;
  }
  EXPECT_GT(hits, 1000);
  EXPECT_LE(disagree, 5);  // grazing contacts only
}

}  // namespace

namespace {

TEST(Collision, OctoMapFileObstaclesAreFiltered) {
  // An OctoMap file with a small occupied block 1 m in front of the origin.
  const std::string dir = teamgrasp::test::make_temp_dir("octo");
  {
    octomap::OcTree tree(0.05);
    for (double x = 0.95; x <= 1.05; x += 0.05)
      for (double y = -0.05; y <= 0.05; y += 0.05)
        for (double z = 0.05; z <= 0.4; z += 0.05) tree.updateNode(octomap::point3d(x, y, z), true);
    tree.updateInnerOccupancy();
    ASSERT_TRUE(tree.writeBinary(dir + "/cell.bt"));
  }
  std::filesystem::create_directories(dir + "/robots/youbot");
  std::filesystem::create_directories(dir + "/chair");
  std::filesystem::copy_file(teamgrasp::test::source_path("examples/robots/youbot/youbot.urdf"), dir + "/robots/youbot/youbot.urdf");
  auto doc = teamgrasp::test::read_json(teamgrasp::test::source_path("examples/chair/problem.json"));
  doc["environment"]["octomap"] = "../cell.bt";
  teamgrasp::test::write_text(dir + "/chair/problem.json", doc.dump());
  const auto pb = formats::load_problem(dir + "/chair/problem.json");
  ASSERT_FALSE(pb.environment.octomap_path.empty());
  const EnvironmentMap env(pb, 0.02, {-3, -3}, {6, 3});
  Obb inside;
  inside.c = Eigen::Vector3d(1.0, 0.0, 0.2);
  inside.h = Eigen::Vector3d(0.01, 0.01, 0.01);
  Obb beside = inside;
  beside.c.y() = 0.5;
  Obb floor_box = inside;
  floor_box.c = Eigen::Vector3d(0.5, 0.5, 0.005);
  EXPECT_TRUE(env.collides(inside));
  EXPECT_FALSE(env.collides(beside));
  EXPECT_TRUE(env.collides(floor_box));             // the floor layer
  EXPECT_FALSE(env.collides(floor_box, true));      // ignored for links on the base
  std::filesystem::remove_all(dir);
}

// The world model never misses an obstacle: boxes whose faces lie in the
// lower or the upper half of a voxel, tilted boxes, and OctoMap files at a
// coarser and a finer resolution than the map's. Small random probe boxes
// near every obstacle: each one FCL finds touching an obstacle (the file's
// occupied voxels, the boxes, the floor) must collide with the map.
TEST(Collision, OffGridObstaclesAreNeverMissed) {
  const double res = 0.04;
  const std::string dir = teamgrasp::test::make_temp_dir("offgrid");
  auto write_block = [&](const std::string& name, double r, Eigen::Vector3d lo, Eigen::Vector3d hi) {
    octomap::OcTree tree(r);
    for (double x = lo.x(); x < hi.x(); x += r)
      for (double y = lo.y(); y < hi.y(); y += r)
        for (double z = lo.z(); z < hi.z(); z += r) tree.updateNode(octomap::point3d(x + r / 2, y + r / 2, z + r / 2), true);
    tree.updateInnerOccupancy();
    EXPECT_TRUE(tree.writeBinary(dir + "/" + name));
    return dir + "/" + name;
  };
  const std::string coarse = write_block("coarse.bt", 0.08, {0.96, -0.16, 0.08}, {1.12, 0.0, 0.24});
  const std::string fine = write_block("fine.bt", 0.01, {-1.13, 0.37, 0.11}, {-1.05, 0.45, 0.27});
  const auto base = formats::load_problem(teamgrasp::test::source_path("examples/chair/problem.json"));
  // Boxes with faces in the lower half (x lo 0.503 = 12.6 cells) and the upper half (x hi 0.637) of a cell, one tilted.
  std::vector<formats::Shape> boxes = {
      formats::Shape::box({0.134, 0.05, 0.093}, formats::pose_from_xyzrpy({0.570, 0.515, 0.1615, 0, 0, 0})),
      formats::Shape::box({0.07, 0.11, 0.05}, formats::pose_from_xyzrpy({-0.41, -0.63, 0.337, 0.3, -0.2, 0.7})),
  };
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<> u(-1, 1);
  std::size_t probes = 0, hits = 0, missed = 0, extra = 0;
  for (const std::string& octo : {coarse, fine}) {
    formats::Problem pb = base;
    pb.environment.boxes = boxes;
    pb.environment.octomap_path = octo;
    const EnvironmentMap env(pb, res, {-3, -3}, {6, 3});
    // The oracle's obstacles.
    std::vector<Obj> obstacles;
    for (const auto& b : boxes) obstacles.push_back(make(b, Pose::Identity()));
    // The floor as the map holds it: one layer of voxels under z = 0, which
    // every body that reaches the floor from above meets.
    obstacles.push_back(
        make(formats::Shape::box({20, 20, res}, formats::pose_from_xyzrpy({0, 0, -res / 2, 0, 0, 0})), Pose::Identity()));
    const auto tree = read_octomap(octo);
    std::vector<Eigen::Vector3d> centres;
    for (auto it = tree->begin_leafs(); it != tree->end_leafs(); ++it) {
      if (!tree->isNodeOccupied(*it)) continue;
      const double sz = it.getSize();
      const auto c = it.getCoordinate();
      obstacles.push_back(make(formats::Shape::box({sz, sz, sz}, formats::pose_from_xyzrpy({c.x(), c.y(), c.z(), 0, 0, 0})),
                               Pose::Identity()));
      centres.emplace_back(c.x(), c.y(), c.z());
    }
    for (const auto& b : boxes) centres.push_back(b.pose.translation());
    centres.emplace_back(0.3, 0.2, 0.0);  // the floor
    for (int n = 0; n < 20000; ++n) {
      const Eigen::Vector3d& c0 = centres[rng() % centres.size()];
      const Eigen::Vector3d half(0.0005 + 0.0045 * (u(rng) + 1) / 2, 0.0005 + 0.0045 * (u(rng) + 1) / 2,
                                 0.0005 + 0.0045 * (u(rng) + 1) / 2);
      const Eigen::Vector3d c = c0 + Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.09;
      const formats::Pose pose = formats::pose_from_xyzrpy({c.x(), c.y(), c.z(), 3 * u(rng), 3 * u(rng), 3 * u(rng)});
      const formats::Shape probe = formats::Shape::box(2 * half, Pose::Identity());
      const Obj po = make(probe, pose);
      bool truth = false;
      int which = -1;
      for (std::size_t oi = 0; oi < obstacles.size() && !truth; ++oi)
        if (collide(po.get(), obstacles[oi].get())) truth = true, which = static_cast<int>(oi);
      Obb box;
      box.R = pose.linear();
      box.c = pose.translation();
      box.h = half;
      const bool ours = env.collides(box);
      ++probes;
      hits += truth;
      missed += truth && !ours;
      if (truth && !ours && missed < 6)
        std::printf("missed: obstacle %d (boxes, the floor, then voxels), probe at (%g, %g, %g) half (%g, %g, %g)\n", which,
                    c.x(), c.y(), c.z(), half.x(), half.y(), half.z());
      extra += !truth && ours;
    }
  }
  std::printf("off-grid probes: %zu, %zu touch an obstacle, %zu missed, %zu free ones reported occupied\n", probes, hits,
              missed, extra);
  EXPECT_EQ(missed, 0u);
  EXPECT_GT(hits, 2000u);
}

}  // namespace
