// Robots as published (examples/robots/youbot_mesh, examples/mesh_team): mesh
// files read in their own coordinates, the generator reproducing the
// committed meshes, validate's KDL kinematics against the precompute's, the
// pad rule on mesh fingers in both stages (the precompute the conservative
// one), and the mixed team planned by every algorithm and validated.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <sstream>

#include "formats/mesh.hpp"
#include "formats/problem.hpp"
#include "precompute/collision.hpp"
#include "precompute/kinematics.hpp"
#include "precompute/obb.hpp"
#include "precompute/raycast.hpp"
#include "testutil.hpp"
#include "validate/fcl_shapes.hpp"
#include "validate/robot.hpp"

namespace fs = std::filesystem;
using teamgrasp::test::run_cli;
using teamgrasp::test::source_path;
namespace formats = teamgrasp::formats;
namespace precompute = teamgrasp::precompute;
namespace validate = teamgrasp::validate;
using Eigen::Vector3d;

namespace {

// A tetrahedron in a COLLADA file with the given up axis and unit.
std::string tetra_dae(const std::string& up, double unit, const std::vector<Vector3d>& v) {
  std::ostringstream pos;
  pos.precision(17);
  for (const auto& p : v) pos << p.x() << " " << p.y() << " " << p.z() << " ";
  std::ostringstream os;
  os << R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="u" meter=")" << unit << R"("/><up_axis>)" << up << R"(</up_axis></asset>
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="12">)" << pos.str() << R"(</float_array>
      <technique_common><accessor source="#pa" count="4" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="4"><input semantic="VERTEX" source="#v" offset="0"/><p>0 2 1 0 1 3 1 2 3 0 3 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";
  return os.str();
}

formats::Problem mesh_team(const std::string& which = "chair") {
  return formats::load_problem(source_path("examples/mesh_team/" + which + ".json"));
}

const formats::RobotType& type_named(const formats::Problem& pb, const std::string& name) {
  for (const auto& t : pb.types)
    if (t.name == name) return t;
  throw std::runtime_error("no type " + name);
}

}  // namespace

TEST(MeshFiles, ColladaIsReadInItsOwnCoordinatesWithItsUnit) {
  const std::string dir = teamgrasp::test::make_temp_dir("dae");
  const std::vector<Vector3d> v = {{0.1, 0.2, 0.3}, {0.5, 0.2, 0.3}, {0.1, 0.7, 0.3}, {0.1, 0.2, 0.9}};
  struct Case {
    std::string up;
    double unit;
  };
  for (const Case& c : {Case{"Z_UP", 1.0}, Case{"Y_UP", 1.0}, Case{"X_UP", 1.0}, Case{"Z_UP", 0.001}, Case{"Y_UP", 0.0254}}) {
    const std::string path = dir + "/t_" + c.up + "_" + std::to_string(c.unit) + ".dae";
    teamgrasp::test::write_text(path, tetra_dae(c.up, c.unit, v));
    const auto m = formats::load_mesh(path, Vector3d::Ones());
    ASSERT_EQ(m->vertices.size(), 4u) << path;
    for (const auto& p : v) {
      double best = 1e9;
      for (const auto& q : m->vertices) best = std::min(best, (q - c.unit * p).norm());
      EXPECT_LT(best, 1e-6 * std::max(1.0, c.unit)) << c.up << " unit " << c.unit << ": vertex " << p.transpose()
                                                    << " is not where the file puts it";
    }
  }
}

TEST(MeshRobot, GeneratorReproducesTheCommittedMeshes) {
  const std::string dir = teamgrasp::test::make_temp_dir("youbot_mesh");
  const std::string cmd = "python3 " + source_path("examples/robots/youbot_mesh/make_youbot_meshes.py") + " " + dir +
                          " > " + dir + "/gen.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << teamgrasp::test::read_file(dir + "/gen.log");
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(source_path("examples/robots/youbot_mesh/meshes"))) {
    ++files;
    const std::string made = dir + "/" + e.path().filename().string();
    ASSERT_TRUE(fs::exists(made)) << made;
    EXPECT_EQ(teamgrasp::test::read_file(made), teamgrasp::test::read_file(e.path().string())) << e.path().filename() << " differs from what the generator makes";
  }
  EXPECT_GE(files, 15u);
}

TEST(MeshRobot, MeshesAreClosedAndOutward) {
  const auto pb = mesh_team();
  const auto& robot = type_named(pb, "youbot_mesh").model;
  std::size_t meshes = 0;
  for (const auto& l : robot.links)
    for (const auto& s : l.collisions) {
      ASSERT_EQ(s.kind, formats::Shape::Kind::Mesh) << l.name;
      ++meshes;
      formats::MeshReport rep;
      formats::repair_mesh(*s.mesh, rep);
      EXPECT_TRUE(rep.closed()) << s.mesh->source << ": " << rep.defects();
      EXPECT_GT(formats::signed_volume(*s.mesh), 0) << s.mesh->source;
    }
  EXPECT_EQ(meshes, 14u);
  // The palm is written in millimetres: its box is 0.04 x 0.10 x 0.03 m at z 0.02..0.05.
  const auto& palm = robot.links[robot.find_link("gripper_palm_link")].collisions.at(0);
  Vector3d lo, hi;
  formats::shape_bounds(palm, lo, hi);
  EXPECT_NEAR(hi.y() - lo.y(), 0.10, 1e-6);
  EXPECT_NEAR(lo.z(), 0.02, 1e-6);
  EXPECT_NEAR(hi.z(), 0.05, 1e-6);
}

// Two implementations of forward kinematics, one answer: validate's (KDL from
// the URDF) against the precompute's, on every bundled robot.
TEST(ValidateKinematics, AgreesWithThePrecomputeTo1e9) {
  std::vector<formats::RobotModel> robots;
  for (const auto& t : mesh_team().types) robots.push_back(t.model);
  for (const auto& t : formats::load_problem(source_path("examples/chair_mixed/problem.json")).types) robots.push_back(t.model);
  {
    formats::RobotSpec s;
    s.problem_file = "test";
    s.urdf_path = source_path("tests/data/realstyle/youbot_description/urdf/youbot.urdf");
    s.base_link = "base_footprint";
    s.arm_root = "arm_link_0";
    s.arm_tip = "gripper_palm_link";
    s.tool_frame = formats::pose_from_xyzrpy({0.01, -0.02, 0.08, 0.1, 0.2, 0.3});
    s.package_path = {source_path("tests/data/realstyle")};
    robots.push_back(formats::load_robot(s));
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0, 1);
  for (const auto& robot : robots) {
    const validate::UrdfRobot urdf(robot);
    std::vector<int> map;
    for (const auto& name : urdf.link_names()) {
      map.push_back(robot.find_link(name));
      ASSERT_GE(map.back(), 0) << name;
    }
    double worst = 0;
    std::vector<double> q(robot.dof());
    for (int n = 0; n < 10000; ++n) {
      const double x = 4 * U(rng) - 2, y = 4 * U(rng) - 2, yaw = 2 * M_PI * U(rng) - M_PI;
      for (int k = 0; k < robot.dof(); ++k) {
        const auto& j = robot.joints[robot.arm_joints[k]];
        q[k] = j.lower + (j.upper - j.lower) * U(rng);
      }
      const double opening = robot.opening_min + (robot.opening_max - robot.opening_min) * U(rng);
      const auto A = precompute::link_poses(robot, x, y, yaw, q.data(), opening);
      const auto B = urdf.link_poses(x, y, yaw, q.data(), opening);
      // The precompute's base frame is the floor point under the base link
      // (the base height folded into the model, formats/README.md); validate's is the link's own.
      formats::Pose lift = formats::Pose::Identity();
      lift.translation().z() = robot.base_height;
      for (std::size_t l = 0; l < B.size(); ++l)
        worst = std::max(worst, ((l == 0 ? A[map[l]] * lift : A[map[l]]).matrix() - B[l].matrix()).cwiseAbs().maxCoeff());
      worst = std::max(worst, ((A[robot.tip_link] * robot.tool_frame).matrix() - urdf.tool(B).matrix()).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-9) << robot.urdf_path;
  }
}

namespace {

// The left finger of youbot_mesh: its mesh, closing direction and the
// precompute's finger box, all in the finger link's frame.
struct Finger {
  formats::Shape shape;
  Vector3d closing;
  precompute::Obb box;
};

Finger left_finger() {
  static const formats::Problem pb = mesh_team();
  const auto& robot = type_named(pb, "youbot_mesh").model;
  const int l = robot.find_link("gripper_finger_link_l");
  Finger f;
  f.shape = robot.links[l].collisions.at(0);
  f.closing = precompute::finger_closing(robot)[l];
  f.box = precompute::finger_box(f.shape, f.closing);
  return f;
}

bool validate_hits(const Finger& f, const formats::Shape& part, double tol) {
  const auto m = validate::pad_forbidden_mesh(f.shape, f.closing, tol);
  if (m.triangles.empty()) return false;
  const fcl::CollisionObjectd fo(validate::fcl_mesh(m), fcl::Transform3d::Identity());
  return validate::fcl_collide(fo, *validate::fcl_object(part, formats::Pose::Identity()));
}

bool precompute_hits(const Finger& f, const formats::Shape& part, double tol) {
  precompute::Obb forbidden;
  if (!precompute::pad_forbidden(f.box, f.closing, tol, forbidden)) return false;
  const precompute::TriangleScene scene({precompute::tessellate(part)}, {0});
  return scene.overlaps(forbidden, -1, 0);
}

}  // namespace

TEST(PadRule, MeshFingerClosingAndInnerFace) {
  const Finger f = left_finger();
  // The left finger closes along -y of its link; its inner face is y = 0.
  EXPECT_NEAR(f.closing.y(), -1, 1e-12);
  EXPECT_NEAR(f.box.R.col(0).dot(f.closing), 1, 1e-12);
  EXPECT_NEAR(f.closing.dot(f.box.c) + f.box.h[0], 0.0, 1e-7);
}

TEST(PadRule, AFingerPushedPastItsInnerFaceIsRejectedByBothStages) {
  const Finger f = left_finger();
  const double tol = 1e-3;
  // A 0.1 m box part whose face touches the finger's inner face (y = 0),
  // pushed into the finger by `depth`.
  for (double depth : {0.0, 0.0005, 0.0009, 0.0011, 0.002, 0.005}) {
    const formats::Shape part =
        formats::Shape::box({0.1, 0.1, 0.1}, formats::pose_from_xyzrpy({0, -0.05 + depth, 0.02, 0, 0, 0}));
    const bool v = validate_hits(f, part, tol), p = precompute_hits(f, part, tol);
    EXPECT_EQ(v, depth > tol) << "validate at " << depth << " m";
    EXPECT_EQ(p, depth > tol) << "precompute at " << depth << " m";
  }
}

// 10,000 random parts around the finger's pad: a box or cylinder whose face
// lies within a few millimetres of the inner face, turned a little. The
// precompute may reject what validate keeps, never the reverse.
namespace {

// Primitive fingers with their inner face on y = 0 and closing along -y: a
// cylinder (axis along z) and a sphere turned anyhow (validate's polyhedra
// are not symmetric about every axis).
Finger primitive_finger(formats::Shape s) {
  Finger f;
  f.shape = s;
  f.closing = Vector3d(0, -1, 0);
  f.box = precompute::finger_box(f.shape, f.closing);
  return f;
}

void pad_rule_random_poses(const Finger& f, const char* name);

}  // namespace

TEST(PadRule, PrecomputeIsConservativeOnRandomPosesAroundGrasps) {
  pad_rule_random_poses(left_finger(), "mesh finger");
  pad_rule_random_poses(primitive_finger(formats::Shape::cylinder(0.006, 0.04, formats::pose_from_xyzrpy({0, 0.006, 0.02, 0, 0, 0}))),
                        "cylinder finger");
  pad_rule_random_poses(primitive_finger(formats::Shape::sphere(0.008, formats::pose_from_xyzrpy({0, 0.008, 0.02, 0.3, 0.7, 1.1}))),
                        "sphere fingertip");
}

namespace {

void pad_rule_random_poses(const Finger& f, const char* name) {
  const double tol = 1e-3;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  std::size_t unsafe = 0, conservative = 0, both_free = 0, both_hit = 0;
  for (int n = 0; n < 10000; ++n) {
    const double depth = 0.004 * U(rng);  // into the finger (> 0) or clear of it (< 0)
    const double roll = 0.15 * U(rng), pitch = 0.15 * U(rng), yaw = 0.15 * U(rng);
    formats::Shape part;
    if (n % 2 == 0) {
      const double t = 0.02 + 0.02 * (U(rng) + 1);
      part = formats::Shape::box({0.03 + 0.03 * (U(rng) + 1), t, 0.03 + 0.03 * (U(rng) + 1)}, formats::Pose::Identity());
      part.pose = formats::pose_from_xyzrpy({0.01 * U(rng), -0.5 * t + depth, 0.02 + 0.02 * U(rng), roll, pitch, yaw});
    } else {
      const double r = 0.005 + 0.02 * (U(rng) + 1);
      part = formats::Shape::cylinder(r, 0.08, formats::Pose::Identity());
      part.pose = formats::pose_from_xyzrpy({0.01 * U(rng), -r + depth, 0.02 + 0.02 * U(rng), roll, pitch, yaw});
    }
    const bool v = validate_hits(f, part, tol), p = precompute_hits(f, part, tol);
    unsafe += !p && v;
    conservative += p && !v;
    both_free += !p && !v;
    both_hit += p && v;
  }
  EXPECT_EQ(unsafe, 0u) << name << ": poses the precompute keeps and validate rejects";
  EXPECT_GT(both_free, 1000u) << name;
  EXPECT_GT(both_hit, 1000u) << name;
  std::printf("pad rule, %s, 10000 poses: both free %zu, both hit %zu, precompute only %zu, validate only %zu\n", name,
              both_free, both_hit, conservative, unsafe);
}

}  // namespace

namespace {

void precompute_and_plan_all(const std::string& which, const std::string& dir) {
  const std::string problem = source_path("examples/mesh_team/" + which + ".json");
  const std::string cache = dir + "/" + which + ".tgc";
  const auto pre = run_cli("precompute " + problem + " -o " + cache + " --resolution coarse");
  ASSERT_EQ(pre.exit_code, 0) << pre.output;
  for (const std::string alg : {"anytime", "exact", "naive", "portfolio", "all-regrasps"}) {
    const std::string plan = dir + "/" + which + "-" + alg + ".json";
    const auto pl = run_cli("plan " + cache + " -o " + plan + " --algorithm " + alg + " --time-limit 20");
    ASSERT_EQ(pl.exit_code, 0) << alg << "\n" << pl.output;
    const auto va = run_cli("validate " + problem + " " + plan);
    EXPECT_EQ(va.exit_code, 0) << which << " " << alg << "\n" << va.output;
    // Both robot types hold something in the plan.
    const auto j = teamgrasp::test::read_json(plan);
    std::set<std::string> types;
    for (const auto& op : j["operations"])
      for (const auto& in : op["inputs"]) types.insert(in["robot_type"].get<std::string>());
    EXPECT_EQ(types.count("youbot_mesh"), 1u) << which << " " << alg << ": no mesh robot in the plan";
  }
}

}  // namespace

TEST(MeshTeam, ChairPlansWithEveryAlgorithmAndValidates) {
  precompute_and_plan_all("chair", teamgrasp::test::make_temp_dir("mesh_chair"));
}

TEST(MeshTeam, TreePlansWithEveryAlgorithmAndValidates) {
  precompute_and_plan_all("tree", teamgrasp::test::make_temp_dir("mesh_tree"));
}

// A hand-edited plan whose mesh-finger robot closes 5 mm below the grasped
// part's width: its fingers sink 2.5 mm into the part, beyond the pads.
TEST(MeshTeam, ValidateRejectsAnOpeningBelowThePartsWidth) {
  const std::string dir = teamgrasp::test::make_temp_dir("mesh_narrow");
  const std::string problem = source_path("examples/mesh_team/chair.json");
  ASSERT_EQ(run_cli("precompute " + problem + " -o " + dir + "/c.tgc --resolution coarse").exit_code, 0);
  ASSERT_EQ(run_cli("plan " + dir + "/c.tgc -o " + dir + "/p.json --algorithm exact").exit_code, 0);
  auto j = teamgrasp::test::read_json(dir + "/p.json");
  bool edited = false;
  std::string which;
  for (auto& op : j["operations"])
    for (auto& in : op["inputs"])
      if (!edited && in["robot_type"] == "youbot_mesh" && in["width"].get<double>() > 0.012) {
        in["width"] = in["width"].get<double>() - 0.005;
        in["opening"] = in["opening"].get<double>() - 0.005;
        which = in["variable"].get<std::string>();
        edited = true;
      }
  ASSERT_TRUE(edited);
  teamgrasp::test::write_text(dir + "/narrow.json", j.dump(2));
  const auto va = run_cli("validate " + problem + " " + dir + "/narrow.json");
  EXPECT_NE(va.exit_code, 0) << va.output;
  EXPECT_NE(va.output.find(which + ": gripper_finger_link_"), std::string::npos) << va.output;
  EXPECT_NE(va.output.find("beyond the finger pads"), std::string::npos) << va.output;
}

// ---- what `check` says about robots as published ---------------------------------

namespace {

// examples/mesh_team/chair.json with its model paths made absolute (or the
// mesh robot's pointed at `mesh_urdf`), and `edit` applied; written to dir.
std::string mesh_problem(const std::string& dir, const std::string& mesh_urdf,
                         const std::function<void(nlohmann::json&)>& edit = nullptr) {
  auto pb = teamgrasp::test::read_json(source_path("examples/mesh_team/chair.json"));
  for (auto& t : pb["robots"])
    t["model"] = t["name"] == "youbot_mesh" && !mesh_urdf.empty()
                     ? mesh_urdf
                     : (fs::path(source_path("examples/mesh_team")) / t["model"].get<std::string>()).lexically_normal().string();
  if (edit) edit(pb);
  const std::string path = dir + "/problem.json";
  teamgrasp::test::write_text(path, pb.dump(2));
  return path;
}

}  // namespace

TEST(CheckOnRobots, QuietOnTheBundledRobots) {
  for (const std::string p : {"examples/chair/problem.json", "examples/chair_mixed/problem.json",
                              "examples/mesh_team/chair.json", "examples/mesh_team/tree.json", "examples/tree/problem.json"}) {
    const auto r = run_cli("check " + source_path(p));
    EXPECT_EQ(r.exit_code, 0) << p << "\n" << r.output;
    EXPECT_EQ(r.output.find("gripper: "), std::string::npos) << p << "\n" << r.output;
    EXPECT_EQ(r.output.find("overlap little"), std::string::npos) << p << "\n" << r.output;
    EXPECT_NE(r.output.find("pads 5.0 mm apart"), std::string::npos) << p << "\n" << r.output;
  }
}

TEST(CheckOnRobots, WarnsAboutAVisualTurnedOnItsSide) {
  const std::string dir = teamgrasp::test::make_temp_dir("turned");
  fs::copy(source_path("examples/robots/youbot_mesh"), dir + "/youbot_mesh", fs::copy_options::recursive);
  const std::string urdf = dir + "/youbot_mesh/urdf/youbot_mesh.urdf";
  std::string text = teamgrasp::test::read_file(urdf);
  const std::string from = R"(<visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/base.dae"/>)";
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, from.size(),
               R"(<visual><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/base.dae"/>)");
  teamgrasp::test::write_text(urdf, text);
  const auto r = run_cli("check " + mesh_problem(dir, urdf));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("link \"base_link\": its visual geometry"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("base.dae"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("base_collision.dae"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("overlap little"), std::string::npos) << r.output;
}

TEST(CheckOnRobots, WarnsWhenTheGripperDeclarationDisagreesWithTheModel) {
  const std::string dir = teamgrasp::test::make_temp_dir("gripper");
  // The tool point at the very tip of the fingers (0.02 m beyond it), and an
  // opening whose minimum the pads cannot reach.
  const auto r = run_cli("check " + mesh_problem(dir, "", [](nlohmann::json& pb) {
                           auto& g = pb["robots"][1]["gripper"];
                           g["tool_frame"] = {0, 0, 0.11, 0, 0, 0};
                           g["opening"] = {0.010, 0.065};
                         }));
  EXPECT_NE(r.output.find("robot type \"youbot_mesh\": gripper: the tool point lies outside the pads"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("declared opening minimum is 10.0 mm, but the finger pads are 5.0 mm apart"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("robot type \"youbot_box\": gripper:"), std::string::npos) << r.output;
}
