// The unary collision filters against FCL on the true geometry: on 10,000
// random configurations near the chair's parts, no configuration that FCL
// finds in collision (beyond the finger-pad allowance) passes our filters.
#include <gtest/gtest.h>


#include <fcl/geometry/bvh/BVH_model.h>
#include <octomap/OcTree.h>

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <iterator>
#include <fstream>
#include <array>
#include <filesystem>
#include <memory>
#include <random>

#include "formats/problem.hpp"
#include "oracles.hpp"
#include "precompute/collision.hpp"
#include "precompute/kinematics.hpp"
#include "precompute/pairs.hpp"
#include "precompute/pipeline.hpp"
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
  // Random box pairs: our separating-axis test against FCL's box-box test.
  // With the contact margin the filters use (kContactMargin), ours may never
  // call a pair free that FCL finds colliding; the other direction is only
  // grazing contacts (gaps below the margin, or FCL's own tolerance), bounded.
  // Margin 0 is reported too.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<> U(-1, 1);
  int hits = 0, unsafe = 0, conservative = 0, unsafe0 = 0, conservative0 = 0;
  const int N = 20000;
  for (int i = 0; i < N; ++i) {
    formats::Shape a = formats::Shape::box({0.1 + 0.2 * (U(rng) + 1), 0.1 + 0.2 * (U(rng) + 1), 0.05 + 0.1 * (U(rng) + 1)},
                                           formats::pose_from_xyzrpy({0, 0, 0, 3 * U(rng), 3 * U(rng), 3 * U(rng)}));
    formats::Shape b = formats::Shape::box({0.1 + 0.1 * (U(rng) + 1), 0.05 + 0.1 * (U(rng) + 1), 0.1},
                                           formats::pose_from_xyzrpy({0.4 * U(rng), 0.4 * U(rng), 0.4 * U(rng), 3 * U(rng), 3 * U(rng), 3 * U(rng)}));
    const bool ours = obb_overlap(obb_of_shape(a), obb_of_shape(b));  // kContactMargin
    const bool ours0 = obb_overlap(obb_of_shape(a), obb_of_shape(b), 0.0);
    Obj fa = make(a, Pose::Identity()), fb = make(b, Pose::Identity());
    const bool theirs = collide(fa.get(), fb.get());
    hits += theirs;
    unsafe += !ours && theirs;
    conservative += ours && !theirs;
    unsafe0 += !ours0 && theirs;
    conservative0 += ours0 && !theirs;
  }
  std::printf("OBB pairs against FCL boxes: %d pairs, %d colliding (FCL); margin %g: ours free & FCL colliding %d, ours "
              "colliding & FCL free %d; margin 0: %d and %d\n",
              N, hits, kContactMargin, unsafe, conservative, unsafe0, conservative0);
  EXPECT_GT(hits, 1000);
  EXPECT_GT(N - hits, 1000);
  EXPECT_EQ(unsafe, 0);
  EXPECT_LE(conservative, 5);  // grazing contacts only
}

// Random box-triangle pairs: our triangle test against FCL (the triangle as a
// one-triangle mesh). FCL tests only the triangle, as ours does.
TEST(Collision, ObbTriangleTestsAgainstFcl) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<> U(-1, 1);
  int hits = 0, unsafe = 0, conservative = 0;
  const int N = 20000;
  for (int i = 0; i < N; ++i) {
    const formats::Shape a = formats::Shape::box(
        {0.1 + 0.2 * (U(rng) + 1), 0.1 + 0.2 * (U(rng) + 1), 0.05 + 0.1 * (U(rng) + 1)},
        formats::pose_from_xyzrpy({0.1 * U(rng), 0.1 * U(rng), 0.1 * U(rng), 3 * U(rng), 3 * U(rng), 3 * U(rng)}));
    const Eigen::Vector3d c(0.5 * U(rng), 0.5 * U(rng), 0.5 * U(rng));
    Eigen::Vector3d v[3];
    for (auto& p : v) p = c + 0.3 * Eigen::Vector3d(U(rng), U(rng), U(rng));
    const bool ours = obb_triangle_overlap(obb_of_shape(a), v[0], v[1], v[2]);
    auto m = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
    m->beginModel();
    m->addTriangle(v[0], v[1], v[2]);
    m->endModel();
    const fcl::CollisionObjectd ft(m, fcl::Transform3d::Identity());
    Obj fa = make(a, Pose::Identity());
    const bool theirs = oracles::fcl_collide(*fa, ft);
    hits += theirs;
    unsafe += !ours && theirs;
    conservative += ours && !theirs;
  }
  std::printf("OBB-triangle pairs against FCL: %d pairs, %d colliding (FCL); ours free & FCL colliding %d, ours "
              "colliding & FCL free %d\n",
              N, hits, unsafe, conservative);
  EXPECT_GT(hits, 1000);
  EXPECT_GT(N - hits, 1000);
  EXPECT_EQ(unsafe, 0);
  EXPECT_LE(conservative, 5);  // grazing contacts only
}

// The robot-robot pair test (values_collide, as the pair tables use it) never
// calls a pair free that FCL finds colliding, on FCL's boxes (the same shapes:
// no disagreement in either direction beyond grazing) and on the true shapes
// (cylinders: ours is conservative). Pairs of the chair's coarse values
// (every variable pair of every operation, made in process) and of random
// configurations 0.35-1.0 m apart.
TEST(Collision, PairTestNeverFreeWhereFclCollides) {
  const auto pb = formats::load_problem(teamgrasp::test::source_path("examples/chair/problem.json"));
  const auto& robot = pb.robot;
  precompute::PrecomputeOptions opt;
  opt.resolution = precompute::Resolution::Coarse;
  opt.threads = 2;
  const auto res = precompute::run_precompute(pb, opt);
  const RobotShapes shapes = make_robot_shapes(robot);
  const oracles::FclRobotGeometry geo[2] = {oracles::fcl_robot_geometry(robot, shapes, oracles::FclShapes::OurBoxes),
                                            oracles::fcl_robot_geometry(robot, shapes, oracles::FclShapes::TrueShapes)};
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<> u(0, 1);
  std::size_t pairs = 0, colliding[2] = {0, 0}, unsafe[2] = {0, 0}, conservative[2] = {0, 0};
  auto judge = [&](const ValueGeometry& A, std::size_t i, const std::vector<Pose>& Ta, const ValueGeometry& B, std::size_t j,
                   const std::vector<Pose>& Tb) {
    const bool ours = values_collide(A, i, B, j);
    ++pairs;
    for (int k = 0; k < 2; ++k) {
      const bool theirs = oracles::fcl_robot(geo[k], Ta).collides(oracles::fcl_robot(geo[k], Tb));
      colliding[k] += theirs;
      if (!ours && theirs && ++unsafe[k] < 4) 
        ADD_FAILURE() << "pair free for ours, colliding for FCL on "
                      << oracles::to_string(k ? oracles::FclShapes::TrueShapes : oracles::FclShapes::OurBoxes);
      conservative[k] += ours && !theirs;
    }
  };
  auto poses_of = [&](const precompute::VariableValues& v, std::size_t i) {
    return link_poses(robot, v.x[i], v.y[i], v.yaw[i], &v.joints[i * res.dof], v.opening[i]);
  };
  std::vector<ValueGeometry> geos;
  for (const auto& v : res.values) geos.push_back(make_value_geometry(robot, shapes, v, 0));
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    std::vector<int> vs;
    for (std::size_t v = 0; v < pb.variables.size(); ++v)
      if (pb.variables[v].operation == static_cast<int>(o)) vs.push_back(static_cast<int>(v));
    for (std::size_t a = 0; a < vs.size(); ++a)
      for (std::size_t b = a + 1; b < vs.size(); ++b) {
        const auto &va = res.values[vs[a]], &vb = res.values[vs[b]];
        if (va.size() == 0 || vb.size() == 0) continue;
        for (int n = 0; n < 500; ++n) {
          const std::size_t i = rng() % va.size(), j = rng() % vb.size();
          judge(geos[vs[a]], i, poses_of(va, i), geos[vs[b]], j, poses_of(vb, j));
        }
      }
  }
  const std::size_t from_values = pairs;
  // Random configurations: robot A at the origin, B 0.35-1.0 m away.
  precompute::VariableValues rv;
  for (int n = 0; n < 8000; ++n) {
    const bool second = n % 2;
    const double d = 0.35 + 0.65 * u(rng), th = 2 * M_PI * u(rng);
    rv.x.push_back(second ? d * std::cos(th) : 0);
    rv.y.push_back(second ? d * std::sin(th) : 0);
    rv.yaw.push_back(2 * M_PI * u(rng));
    for (int k = 0; k < robot.dof(); ++k) {
      const auto& jt = robot.joints[robot.arm_joints[k]];
      rv.joints.push_back(jt.lower + (jt.upper - jt.lower) * u(rng));
    }
    rv.opening.push_back(robot.opening_min + (robot.opening_max - robot.opening_min) * u(rng));
    rv.part.push_back(0);
    rv.grasp.push_back(0);
    rv.quality.push_back(0);
  }
  const ValueGeometry rg = make_value_geometry(robot, shapes, rv, 0);
  for (std::size_t i = 0; i + 1 < rv.size(); i += 2) {
    auto T = [&](std::size_t k) { return link_poses(robot, rv.x[k], rv.y[k], rv.yaw[k], &rv.joints[k * robot.dof()], rv.opening[k]); };
    judge(rg, i, T(i), rg, i + 1, T(i + 1));
  }
  std::printf("pair test against FCL: %zu pairs (%zu of the chair's coarse values, %zu random); FCL on our boxes: %zu "
              "colliding, ours free & FCL colliding %zu, ours colliding & FCL free %zu; FCL on the true shapes: %zu "
              "colliding, %zu and %zu\n",
              pairs, from_values, pairs - from_values, colliding[0], unsafe[0], conservative[0], colliding[1], unsafe[1],
              conservative[1]);
  EXPECT_GE(from_values, 5000u);
  EXPECT_GT(colliding[1], pairs / 20);       // both outcomes are exercised
  EXPECT_GT(pairs - colliding[1], pairs / 20);
  EXPECT_EQ(unsafe[0], 0u);
  EXPECT_EQ(unsafe[1], 0u);
  EXPECT_LE(conservative[0], 2u);           // the same boxes: grazing contacts only (our margin 1e-7 m)
  EXPECT_GE(conservative[1], conservative[0]);  // enclosing boxes of cylinders reject more than the cylinders
}

// The unary filters against FCL with prebuilt objects and its dynamic AABB
// tree (oracles::FclUnary), filter by filter, on the same model: the same
// self pairs, the same finger-pad allowance (1e-3 m), the same floor (the
// 0.02 m voxel layer). On our boxes self and floor agree exactly; on the
// parts ours rejects more, because TriangleScene::overlaps also reports a box
// whose centre its ray-parity test calls inside a part (see bench/README.md);
// never fewer, on either geometry.
TEST(Collision, UnaryFiltersAgainstFclBroadPhase) {
  const auto pb = formats::load_problem(teamgrasp::test::source_path("examples/chair/problem.json"));
  const auto& robot = pb.robot;
  const RobotShapes shapes = make_robot_shapes(robot);
  std::vector<std::unique_ptr<PartsScene>> scenes;
  for (std::size_t o = 0; o < pb.operations.size(); ++o) scenes.push_back(std::make_unique<PartsScene>(pb, o));
  const Eigen::Vector2d lo(-3, -3), hi(6, 3);
  const EnvironmentMap env(pb, 0.02, lo, hi);
  oracles::FclUnary boxes(pb, shapes, oracles::FclShapes::OurBoxes, 1e-3, 0.02, lo, hi);
  oracles::FclUnary truth(pb, shapes, oracles::FclShapes::TrueShapes, 1e-3, 0.02, lo, hi);
  std::mt19937_64 rng(123);
  std::uniform_real_distribution<> U(0, 1);
  const int N = 5000;
  // [geometry][filter: self, parts, floor]
  std::size_t unsafe[2][3] = {}, conservative[2][3] = {}, fcl_hits[2][3] = {};
  std::vector<Obb> placed;
  for (int i = 0; i < N; ++i) {
    const int o = static_cast<int>(rng() % pb.operations.size());
    const auto parts = pb.output_parts(o);
    const int grasped = parts[rng() % parts.size()].part;
    const Eigen::Vector3d c = pb.operations[o].pose.translation();
    const double r = 0.25 + 0.6 * U(rng), a = 2 * M_PI * U(rng);
    std::vector<double> q(robot.dof());
    for (int k = 0; k < robot.dof(); ++k) {
      const auto& j = robot.joints[robot.arm_joints[k]];
      q[k] = j.lower + (j.upper - j.lower) * U(rng);
    }
    const double opening = robot.opening_min + (robot.opening_max - robot.opening_min) * U(rng);
    const auto T = link_poses(robot, c.x() + r * std::cos(a), c.y() + r * std::sin(a), 2 * M_PI * U(rng), q.data(), opening);
    shapes.place(T, placed);
    const bool ours[3] = {shapes.self_collides(placed), scenes[o]->collides(shapes, placed, grasped, 1e-3),
                          env.collides(shapes, placed)};
    for (int g = 0; g < 2; ++g) {
      const auto v = (g == 0 ? boxes : truth).collides(o, grasped, T, true);
      const bool theirs[3] = {v.self, v.parts, v.floor};
      for (int f = 0; f < 3; ++f) {
        fcl_hits[g][f] += theirs[f];
        unsafe[g][f] += !ours[f] && theirs[f];
        conservative[g][f] += ours[f] && !theirs[f];
      }
    }
  }
  const char* names[3] = {"self", "parts", "floor"};
  for (int g = 0; g < 2; ++g)
    for (int f = 0; f < 3; ++f)
      std::printf("unary %s against FCL on %s: FCL colliding %zu of %d, ours free & FCL colliding %zu, ours colliding & "
                  "FCL free %zu\n",
                  names[f], g ? "the true shapes" : "our boxes", fcl_hits[g][f], N, unsafe[g][f], conservative[g][f]);
  for (int g = 0; g < 2; ++g)
    for (int f = 0; f < 3; ++f) {
      EXPECT_EQ(unsafe[g][f], 0u) << names[f] << (g ? " (true shapes)" : " (our boxes)");
      EXPECT_GT(fcl_hits[g][f], 20u) << names[f];  // every filter is exercised
    }
  EXPECT_LE(conservative[0][0], 2u);  // self: the same boxes, the same pairs
  EXPECT_LE(conservative[0][2], 2u);  // floor: the same layer
  // Parts: the parity false positives, a few per cent of the configurations.
  EXPECT_LE(conservative[0][1], static_cast<std::size_t>(N / 10));
}

// ---- link meshes: link-frame boxes against tight boxes, on the true meshes ----

// A closed prism along z through the shape's cross-section polygon (counter-
// clockwise), from -h to +h, with fans on both caps.
void add_prism(std::vector<Eigen::Vector3d>& V, std::vector<std::array<int, 3>>& F,
               const std::vector<Eigen::Vector2d>& poly, double h) {
  const int n = static_cast<int>(poly.size()), base = static_cast<int>(V.size());
  for (const auto& p : poly) V.emplace_back(p.x(), p.y(), -h);
  for (const auto& p : poly) V.emplace_back(p.x(), p.y(), h);
  V.emplace_back(0, 0, -h);
  V.emplace_back(0, 0, h);
  const int cb = base + 2 * n, ct = cb + 1;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    F.push_back({base + i, base + j, base + n + j});
    F.push_back({base + i, base + n + j, base + n + i});
    F.push_back({cb, base + j, base + i});
    F.push_back({ct, base + n + i, base + n + j});
  }
}

// The youBot with every collision shape replaced by a tessellated mesh in the
// link frame: boxes become rounded-rectangle prisms, cylinders 24-gon prisms,
// each tilted about its centre, so that the link-frame box of the mesh is
// larger than a tight box. Returns the problem file (the chair with that robot).
std::string write_mesh_youbot(const std::string& dir) {
  std::ifstream in(teamgrasp::test::source_path("examples/robots/youbot/youbot.urdf"));
  std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string out;
  std::size_t pos = 0;
  int count = 0;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<> tilt(-0.6, 0.6);
  while (true) {
    const std::size_t a = urdf.find("<collision>", pos);
    if (a == std::string::npos) break;
    const std::size_t b = urdf.find("</collision>", a) + std::string("</collision>").size();
    out += urdf.substr(pos, a - pos);
    const std::string block = urdf.substr(a, b - a);
    auto attr = [&](const std::string& key) {
      const auto k = block.find(key + "=\"");
      const auto e = block.find('"', k + key.size() + 2);
      std::stringstream ss(block.substr(k + key.size() + 2, e - k - key.size() - 2));
      std::vector<double> v;
      for (double x; ss >> x;) v.push_back(x);
      return v;
    };
    const auto xyz = attr("xyz"), rpy = attr("rpy");
    const Pose origin = formats::pose_from_xyzrpy({xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]});
    std::vector<Eigen::Vector3d> V;
    std::vector<std::array<int, 3>> F;
    if (block.find("<box") != std::string::npos) {
      const auto sz = attr("size");
      const double hx = sz[0] / 2, hy = sz[1] / 2, r = 0.3 * std::min(hx, hy);
      std::vector<Eigen::Vector2d> poly;
      const double cx[4] = {hx - r, -(hx - r), -(hx - r), hx - r}, cy[4] = {hy - r, hy - r, -(hy - r), -(hy - r)};
      for (int c = 0; c < 4; ++c)
        for (int k = 0; k <= 4; ++k) {
          const double t = (c + k / 4.0) * M_PI / 2;
          poly.emplace_back(cx[c] + r * std::cos(t), cy[c] + r * std::sin(t));
        }
      add_prism(V, F, poly, sz[2] / 2);
    } else {
      const double rad = attr("radius")[0], len = attr("length")[0];
      std::vector<Eigen::Vector2d> poly;
      for (int k = 0; k < 24; ++k) poly.emplace_back(rad * std::cos(k * M_PI / 12), rad * std::sin(k * M_PI / 12));
      add_prism(V, F, poly, len / 2);
    }
    // Fingers and wheels keep their orientation (the gripper model relies on
    // the finger pads' faces); every other shape is tilted.
    const bool keep = block.find("0.02 0.01 0.04") != std::string::npos || block.find("0.0475") != std::string::npos;
    const Pose T = origin * (keep ? Pose::Identity() : formats::pose_from_xyzrpy({0, 0, 0, tilt(rng), tilt(rng), tilt(rng)}));
    const std::string file = dir + "/link_" + std::to_string(count++) + ".stl";
    std::ofstream stl(file);
    stl << "solid m\n";
    for (const auto& f : F) {
      stl << " facet normal 0 0 0\n  outer loop\n";
      for (int k : f) {
        const Eigen::Vector3d p = T * V[k];
        stl << "   vertex " << p.x() << " " << p.y() << " " << p.z() << "\n";
      }
      stl << "  endloop\n endfacet\n";
    }
    stl << "endsolid m\n";
    out += "<collision><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/><geometry><mesh filename=\"" + file +
           "\"/></geometry></collision>";
    pos = b;
  }
  out += urdf.substr(pos);
  teamgrasp::test::write_text(dir + "/youbot_meshes.urdf", out);
  auto doc = teamgrasp::test::read_json(teamgrasp::test::source_path("examples/chair/problem.json"));
  doc["robots"]["model"] = dir + "/youbot_meshes.urdf";
  teamgrasp::test::write_text(dir + "/problem.json", doc.dump());
  return dir + "/problem.json";
}

// Against FCL on the true meshes: robot-robot pairs and single-robot
// configurations (self-collision on the model's pair policy, the floor) at
// random configurations; neither representation may call a colliding pair or
// configuration free; the free ones each rejects are counted.
// Free-pair and free-configuration rates of a mesh robot's boxes (link-frame
// and tight) against FCL on its true meshes; 0 unsafe.
void mesh_robot_against_fcl(const formats::RobotModel& robot, const char* name) {
  std::printf("robot %s (%s)\n", name, robot.urdf_path.c_str());
  std::size_t meshes = 0;
  for (const auto& l : robot.links)
    for (const auto& sh : l.collisions) meshes += sh.kind == formats::Shape::Kind::Mesh;
  ASSERT_GE(meshes, 14u);
  const RobotShapes loose = make_robot_shapes(robot, MeshBound::LinkFrameBox);
  const RobotShapes tight = make_robot_shapes(robot, MeshBound::TightBox);
  double vl = 0, vt = 0;
  for (std::size_t i = 0; i < loose.boxes.size(); ++i) {
    vl += 8 * loose.boxes[i].h.prod();
    vt += 8 * tight.boxes[i].h.prod();
  }
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<> u(0, 1);
  auto random_q = [&]() {
    std::vector<double> q(robot.dof());
    for (int d = 0; d < robot.dof(); ++d) {
      const auto& j = robot.joints[robot.arm_joints[d]];
      q[d] = j.lower + (j.upper - j.lower) * u(rng);
    }
    return q;
  };
  auto any_overlap = [](const std::vector<Obb>& A, const std::vector<Obb>& B) {
    for (const auto& a : A)
      for (const auto& b : B)
        if (obb_overlap(a, b)) return true;
    return false;
  };
  // FCL objects of the true shapes, geometry built once; FCL's own AABBs as
  // its broad phase.
  std::vector<std::pair<int, const formats::Shape*>> rshape;
  for (std::size_t l = 0; l < robot.links.size(); ++l)
    for (const auto& sh : robot.links[l].collisions) rshape.emplace_back(static_cast<int>(l), &sh);
  std::vector<std::shared_ptr<fcl::CollisionGeometryd>> geom;
  for (const auto& [l, sh] : rshape) geom.push_back(oracles::fcl_geometry(*sh));
  auto fcl_objects = [&](const std::vector<Pose>& T) {
    std::vector<Obj> objs;
    for (std::size_t i = 0; i < rshape.size(); ++i) {
      objs.push_back(std::make_unique<fcl::CollisionObjectd>(
          geom[i], fcl::Transform3d((T[rshape[i].first] * rshape[i].second->pose).matrix())));
      objs.back()->computeAABB();
    }
    return objs;
  };
  auto fcl_pair = [&](const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
    return a.getAABB().overlap(b.getAABB()) && oracles::fcl_collide(a, b);
  };
  // Pairs of robots 0.35 to 1.0 m apart.
  const int N = std::getenv("TEAMGRASP_MESH_SAMPLES") ? std::atoi(std::getenv("TEAMGRASP_MESH_SAMPLES")) : 100000;
  std::size_t truth_free = 0, unsafe_l = 0, unsafe_t = 0, rej_l = 0, rej_t = 0;
  std::vector<Obb> al, bl, at, bt;
  for (int n = 0; n < N; ++n) {
    const auto qa = random_q(), qb = random_q();
    const double d = 0.35 + 0.65 * u(rng), th = 2 * M_PI * u(rng);
    const auto Ta = link_poses(robot, 0, 0, 2 * M_PI * u(rng), qa.data(), robot.opening_min);
    const auto Tb = link_poses(robot, d * std::cos(th), d * std::sin(th), 2 * M_PI * u(rng), qb.data(), robot.opening_min);
    const auto fa = fcl_objects(Ta), fb = fcl_objects(Tb);
    bool truth = false;
    for (std::size_t i = 0; i < fa.size() && !truth; ++i)
      for (std::size_t k = 0; k < fb.size() && !truth; ++k) truth = fcl_pair(*fa[i], *fb[k]);
    loose.place(Ta, al);
    loose.place(Tb, bl);
    tight.place(Ta, at);
    tight.place(Tb, bt);
    const bool l = any_overlap(al, bl), t = any_overlap(at, bt);
    truth_free += !truth;
    unsafe_l += truth && !l;
    unsafe_t += truth && !t;
    rej_l += !truth && l;
    rej_t += !truth && t;
  }
  // Single configurations: self-collision on each representation's own pair
  // policy (the truth on the same pairs) and the floor.
  std::size_t cfg_free_l = 0, cfg_free_t = 0, cunsafe_l = 0, cunsafe_t = 0, crej_l = 0, crej_t = 0;
  const Obj floor = make(formats::Shape::box({20, 20, 1}, formats::pose_from_xyzrpy({0, 0, -0.5, 0, 0, 0})), Pose::Identity());
  floor->computeAABB();
  auto below_floor = [](const Obb& b) {
    Eigen::Vector3d lo, hi;
    b.aabb(lo, hi);
    return lo.z() <= 1e-7;
  };
  for (int n = 0; n < N; ++n) {
    const auto q = random_q();
    const auto T = link_poses(robot, 0, 0, 0, q.data(), robot.opening_min + (robot.opening_max - robot.opening_min) * u(rng));
    const auto objs = fcl_objects(T);
    loose.place(T, al);
    tight.place(T, at);
    bool on_floor = false;
    for (std::size_t i = 0; i < objs.size() && !on_floor; ++i) on_floor = !tight.on_base[i] && fcl_pair(*objs[i], *floor);
    auto judge = [&](const RobotShapes& rs, const std::vector<Obb>& P, std::size_t& free, std::size_t& unsafe,
                     std::size_t& rejected) {
      bool truth = on_floor;
      for (const auto& [i, j] : rs.self_pairs) truth = truth || fcl_pair(*objs[i], *objs[j]);
      bool ours = false;
      for (const auto& [i, j] : rs.self_pairs) ours = ours || obb_overlap(P[i], P[j]);
      for (std::size_t i = 0; i < P.size(); ++i) ours = ours || (!rs.on_base[i] && below_floor(P[i]));
      free += !truth;
      unsafe += truth && !ours;
      rejected += !truth && ours;
    };
    judge(loose, al, cfg_free_l, cunsafe_l, crej_l);
    judge(tight, at, cfg_free_t, cunsafe_t, crej_t);
  }
  std::printf("link meshes: box volume link-frame %.5f m3, tight %.5f m3 (ratio %.2f)\n", vl, vt, vl / vt);
  std::printf("robot pairs: %d, FCL free %zu; unsafe: link-frame %zu, tight %zu; free rejected: link-frame %zu (%.2f %%), tight %zu (%.2f %%)\n",
              N, truth_free, unsafe_l, unsafe_t, rej_l, 100.0 * rej_l / truth_free, rej_t, 100.0 * rej_t / truth_free);
  std::printf("configurations: %d; link-frame boxes: %zu self pairs, FCL free %zu, unsafe %zu, free rejected %zu (%.2f %%); "
              "tight boxes: %zu self pairs, FCL free %zu, unsafe %zu, free rejected %zu (%.2f %%)\n",
              N, loose.self_pairs.size(), cfg_free_l, cunsafe_l, crej_l, 100.0 * crej_l / std::max<std::size_t>(cfg_free_l, 1),
              tight.self_pairs.size(), cfg_free_t, cunsafe_t, crej_t, 100.0 * crej_t / std::max<std::size_t>(cfg_free_t, 1));
  EXPECT_EQ(unsafe_l, 0u);
  EXPECT_EQ(unsafe_t, 0u);
  EXPECT_EQ(cunsafe_l, 0u);
  EXPECT_EQ(cunsafe_t, 0u);
  EXPECT_LE(vt, vl * (1 + 1e-9));  // equal for meshes already aligned with their link frame
  EXPECT_LE(rej_t, rej_l);
  EXPECT_LE(100.0 * crej_t / std::max<std::size_t>(cfg_free_t, 1), 100.0 * crej_l / std::max<std::size_t>(cfg_free_l, 1));
  EXPECT_GT(truth_free, 1000u);
}

TEST(Collision, LinkMeshBoxesAgainstFclOnTheTrueMeshes) {
  const std::string dir = teamgrasp::test::make_temp_dir("meshbot");
  const auto pb = formats::load_problem(write_mesh_youbot(dir));
  mesh_robot_against_fcl(pb.robot, "tilted meshes of the youBot");
}

// The mesh robot as published (examples/robots/youbot_mesh: COLLADA and STL).
TEST(Collision, PublishedMeshRobotAgainstFclOnTheTrueMeshes) {
  const auto pb = formats::load_problem(teamgrasp::test::source_path("examples/mesh_team/chair.json"));
  for (const auto& t : pb.types)
    if (t.name == "youbot_mesh") mesh_robot_against_fcl(t.model, "youbot_mesh");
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
