// Problem parsing: the chair, meshes through assimp, derived variables and transfers.
#include <gtest/gtest.h>

#include <filesystem>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "formats/error.hpp"
#include "formats/mesh.hpp"
#include "formats/problem.hpp"
#include "testutil.hpp"

namespace fs = std::filesystem;
using namespace teamgrasp::formats;
using teamgrasp::test::source_path;

namespace {

TEST(Problem, LoadsTheChair) {
  const Problem pb = load_problem(source_path("examples/chair/problem.json"));
  EXPECT_EQ(pb.robot_count, 4);
  EXPECT_EQ(pb.parts.size(), 8u);
  EXPECT_EQ(pb.operations.size(), 3u);
  EXPECT_EQ(pb.variables.size(), 10u);
  ASSERT_EQ(pb.transfers.size(), 2u);
  EXPECT_EQ(pb.transfers[0].producer, 0);
  EXPECT_EQ(pb.transfers[0].consumer, 1);
  EXPECT_EQ(pb.transfers[1].producer, 1);
  EXPECT_EQ(pb.transfers[1].consumer, 2);
  EXPECT_EQ(pb.variables[3].name, "seat_to_A1/A1");
  EXPECT_EQ(pb.robot.dof(), 5);
  EXPECT_EQ(pb.parts[0].shapes.size(), 4u);
  EXPECT_EQ(pb.parts[4].shapes[0].kind, Shape::Kind::Cylinder);
  EXPECT_TRUE(pb.environment.floor);
  EXPECT_DOUBLE_EQ(pb.sampling.base_spacing, 0.05);
}

TEST(Problem, AssemblyPartsComposePoses) {
  const Problem pb = load_problem(source_path("examples/chair/problem.json"));
  // Operation 3's first input is A2: left side, back, screw 1, seat, screw 2.
  const auto parts = pb.input_parts(2, 0);
  ASSERT_EQ(parts.size(), 5u);
  EXPECT_EQ(pb.parts[parts[0].part].name, "left_side");
  EXPECT_EQ(pb.parts[parts[3].part].name, "seat");
  EXPECT_NEAR(parts[0].pose.translation().y(), 0.1025, 1e-12);
  EXPECT_NEAR(parts[3].pose.translation().z(), 0.305, 1e-12);
  EXPECT_EQ(pb.output_parts(2).size(), 8u);
}

TEST(Problem, MeshPartsThroughAssimp) {
  const std::string dir = teamgrasp::test::make_temp_dir("mesh");
  fs::create_directories(dir + "/robots/youbot");
  fs::copy_file(source_path("examples/robots/youbot/youbot.urdf"), dir + "/robots/youbot/youbot.urdf");
  fs::create_directories(dir + "/chair");
  fs::copy_file(source_path("tests/data/realstyle/youbot_description/meshes/arm_link_1.stl"), dir + "/chair/block.stl");
  fs::copy_file(source_path("tests/data/realstyle/youbot_description/meshes/palm.obj"), dir + "/chair/palm.obj");
  auto doc = teamgrasp::test::read_json(source_path("examples/chair/problem.json"));
  doc["parts"][2] = {{"name", "back"}, {"mesh", "block.stl"}};
  doc["parts"][3] = {{"name", "seat"}, {"mesh", {{"file", "palm.obj"}, {"scale", 2.0}, {"pose", {0, 0, 0.1, 0, 0, 0}}}}};
  teamgrasp::test::write_text(dir + "/chair/problem.json", doc.dump());
  const Problem pb = load_problem(dir + "/chair/problem.json");
  ASSERT_EQ(pb.parts[2].shapes.size(), 1u);
  EXPECT_EQ(pb.parts[2].shapes[0].kind, Shape::Kind::Mesh);
  EXPECT_EQ(pb.parts[2].shapes[0].mesh->triangles.size(), 12u);
  Eigen::Vector3d lo, hi;
  shape_bounds(pb.parts[3].shapes[0], lo, hi);
  EXPECT_NEAR(hi.x() - lo.x(), 2 * 0.04, 1e-6);  // assimp stores floats
  EXPECT_NEAR(0.5 * (hi.z() + lo.z()), 0.1, 1e-6);
  fs::remove_all(dir);
}

TEST(Problem, ErrorCarriesFileAndPointer) {
  const std::string dir = teamgrasp::test::make_temp_dir("ptr");
  fs::create_directories(dir + "/robots/youbot");
  fs::copy_file(source_path("examples/robots/youbot/youbot.urdf"), dir + "/robots/youbot/youbot.urdf");
  fs::create_directories(dir + "/chair");
  auto doc = teamgrasp::test::read_json(source_path("examples/chair/problem.json"));
  doc["operations"][2]["inputs"][1] = "A7";
  teamgrasp::test::write_text(dir + "/chair/problem.json", doc.dump());
  try {
    load_problem(dir + "/chair/problem.json");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir + "/chair/problem.json");
    EXPECT_EQ(e.pointer(), "/operations/2/inputs/1");
    EXPECT_EQ(e.message(), "\"A7\" is neither a part nor the output of an earlier operation");
  }
  fs::remove_all(dir);
}

TEST(Pose, RpyRoundTrip) {
  const std::array<double, 6> v{0.1, -0.2, 0.3, 0.4, -0.5, 0.6};
  const auto back = xyzrpy_from_pose(pose_from_xyzrpy(v));
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(back[k], v[k], 1e-12);
  // URDF order: yaw applied last.
  const Pose p = pose_from_xyzrpy({0, 0, 0, 0, 0, M_PI / 2});
  EXPECT_NEAR((p.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
}

TEST(CheckCommand, ChairSummaryJson) {
  const auto r = teamgrasp::test::run_cli("check --json " + source_path("examples/chair/problem.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["variables"], 10);
  EXPECT_EQ(j["transfers"], 2);
  EXPECT_EQ(j["robots"]["count"], 4);
  EXPECT_EQ(j["robots"]["dof"], 5);
  EXPECT_EQ(j["operations"].size(), 3u);
  EXPECT_EQ(j["parts"].size(), 8u);
  EXPECT_EQ(j["operations"][2]["robots_needed"], 4);
  EXPECT_EQ(j["robots"]["joints"][1]["name"], "arm_joint_2");
}

TEST(CheckCommand, ChairSummaryText) {
  const auto r = teamgrasp::test::run_cli("check " + source_path("examples/chair/problem.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("variables   10"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("transfers   2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("arm_joint_5"), std::string::npos) << r.output;
}

TEST(Problem, ObjectFormIsOneType) {
  const Problem pb = load_problem(source_path("examples/chair/problem.json"));
  ASSERT_EQ(pb.types.size(), 1u);
  EXPECT_EQ(pb.types[0].name, "youbot");  // the URDF's robot name
  EXPECT_EQ(pb.types[0].count, 4);
  EXPECT_EQ(pb.types[0].first_index, 0);
  EXPECT_FALSE(pb.types[0].payload.has_value());
  EXPECT_EQ(pb.types[0].pointer, "/robots");
  EXPECT_EQ(pb.types[0].model.urdf_path, pb.robot.urdf_path);
  EXPECT_TRUE(pb.type_can_hold(0, 2, 0));
}

TEST(Problem, ListFormLoadsTypesInFileOrder) {
  const Problem pb = load_problem(source_path("examples/chair_mixed/problem.json"));
  ASSERT_EQ(pb.types.size(), 2u);
  EXPECT_EQ(pb.robot_count, 4);
  EXPECT_EQ(pb.types[0].name, "youbot_long");
  EXPECT_EQ(pb.types[1].name, "youbot_std");
  EXPECT_EQ(pb.types[0].first_index, 0);
  EXPECT_EQ(pb.types[1].first_index, 2);
  EXPECT_EQ(pb.types[1].pointer, "/robots/1");
  EXPECT_EQ(pb.types[1].model.name, "youbot_standard");
  EXPECT_DOUBLE_EQ(*pb.types[0].payload, 2.5);
  EXPECT_DOUBLE_EQ(*pb.types[1].payload, 0.5);
  EXPECT_DOUBLE_EQ(pb.types[1].model.opening_max, 0.023);
  EXPECT_EQ(pb.robot.urdf_path, pb.types[0].model.urdf_path);
  EXPECT_EQ(pb.find_type("youbot_std"), 1);
  // Masses: a sub-assembly weighs the sum of its parts.
  EXPECT_NEAR(pb.input_mass(1, 0), 0.35 + 0.3 + 0.01, 1e-12);      // A1
  EXPECT_NEAR(pb.input_mass(2, 0), 0.66 + 1.2 + 0.01, 1e-12);      // A2
  EXPECT_TRUE(pb.type_can_hold(1, 0, 1));   // the back, 0.3 kg
  EXPECT_FALSE(pb.type_can_hold(1, 1, 0));  // A1, 0.66 kg > 0.5
  EXPECT_FALSE(pb.type_can_hold(1, 1, 1));  // the seat
  EXPECT_TRUE(pb.type_can_hold(0, 2, 0));   // A2 by a long-stroke one
}

TEST(CheckCommand, MixedTeamDemandJson) {
  const auto r = teamgrasp::test::run_cli("check --json " + source_path("examples/chair_mixed/problem.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j["types"].size(), 2u);
  EXPECT_EQ(j["types"][1]["name"], "youbot_std");
  EXPECT_EQ(j["types"][1]["count"], 2);
  EXPECT_EQ(j["types"][1]["first_index"], 2);
  EXPECT_DOUBLE_EQ(j["types"][1]["payload"].get<double>(), 0.5);
  ASSERT_EQ(j["demand"].size(), 3u);
  EXPECT_EQ(j["demand"][2]["operation"], "right_side_to_A2");
  EXPECT_EQ(j["demand"][2]["inputs"], 4);
  EXPECT_EQ(j["demand"][2]["carriers_if_all_transfers"], 0);
  EXPECT_EQ(j["demand"][2]["total_if_all_transfers"], 4);
  EXPECT_EQ(j["demand"][2]["holders"][0]["types"], nlohmann::json::array({"youbot_long"}));
  EXPECT_EQ(j["demand"][2]["holders"][2]["types"].size(), 2u);
  EXPECT_EQ(j["peak_demand_if_all_transfers"], 4);
  const auto t = teamgrasp::test::run_cli("check " + source_path("examples/chair_mixed/problem.json"));
  ASSERT_EQ(t.exit_code, 0) << t.output;
  EXPECT_NE(t.output.find("team        4 robots: 2 x youbot_long (payload 2.5 kg), 2 x youbot_std (payload 0.5 kg)"),
            std::string::npos) << t.output;
  EXPECT_NE(t.output.find("A2              1.87 kg, held by youbot_long\n"), std::string::npos) << t.output;
}

// An output consumed two operations later is carried through the one between.
TEST(CheckCommand, CarriersCountTowardsDemand) {
  auto doc = teamgrasp::test::read_json(source_path("examples/chair/problem.json"));
  doc["robots"]["model"] = source_path("examples/robots/youbot/youbot.urdf");
  doc["robots"]["count"] = 5;
  auto& ops = doc["operations"];
  ops[1]["inputs"] = {"seat", "screw_2"};
  ops[1]["output"] = "B";
  ops[1]["part_poses"].erase("A1");
  ops[2]["inputs"] = {"A1", "B", "right_side", "screw_3", "screw_4"};
  ops[2]["part_poses"].erase("A2");
  ops[2]["part_poses"]["A1"] = {0, 0, 0, 0, 0, 0};
  ops[2]["part_poses"]["B"] = {0, 0, 0, 0, 0, 0};
  const std::string dir = teamgrasp::test::make_temp_dir("carriers");
  teamgrasp::test::write_text(dir + "/p.json", doc.dump());
  const auto r = teamgrasp::test::run_cli("check --json " + dir + "/p.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["demand"][1]["carriers_if_all_transfers"], 1);  // A1 through seat_to_A1
  EXPECT_EQ(j["demand"][1]["total_if_all_transfers"], 3);
  EXPECT_EQ(j["demand"][2]["total_if_all_transfers"], 5);
  EXPECT_EQ(j["peak_demand_if_all_transfers"], 5);
  fs::remove_all(dir);
}

// A youBot whose base_footprint sits at the base link's height (zero offset),
// so that its wheels reach 0.0815 m below the floor until /robots/base/height
// lifts the base link.
std::string sunken_youbot_problem(const std::string& dir, const nlohmann::json* height) {
  std::ifstream in(source_path("examples/robots/youbot/youbot.urdf"));
  std::stringstream ss;
  ss << in.rdbuf();
  std::string urdf = ss.str();
  const std::string from = "<origin xyz=\"0 0 0.0815\" rpy=\"0 0 0\"/>";
  const auto at = urdf.find(from);
  EXPECT_NE(at, std::string::npos);
  urdf.replace(at, from.size(), "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>");
  teamgrasp::test::write_text(dir + "/youbot_sunken.urdf", urdf);
  auto doc = teamgrasp::test::read_json(source_path("examples/chair/problem.json"));
  doc["robots"]["model"] = dir + "/youbot_sunken.urdf";
  if (height) doc["robots"]["base"]["height"] = *height;
  teamgrasp::test::write_text(dir + "/p.json", doc.dump());
  return dir + "/p.json";
}

TEST(CheckCommand, WarnsWhenTheBaseIsBelowTheFloor) {
  const std::string dir = teamgrasp::test::make_temp_dir("sunken");
  const auto r = teamgrasp::test::run_cli("check " + sunken_youbot_problem(dir, nullptr));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("link \"wheel_link_fl\""), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0.0815 m below the floor"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("link \"base_link\" (fixed to the base) lies 0.05 m below"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"height\": 0.0815 in /robots/base"), std::string::npos) << r.output;
  const Problem sunk = load_problem(dir + "/p.json");
  const auto below = base_shapes_below_floor(sunk.robot);
  ASSERT_EQ(below.size(), 5u);  // the base box (0.05 m) and the four wheels
  EXPECT_EQ(below[0].link, "base_link");
  EXPECT_NEAR(below[0].depth, 0.05, 1e-9);
  EXPECT_NEAR(below[1].depth, 0.0815, 1e-9);
  fs::remove_all(dir);
}

TEST(CheckCommand, BaseHeightPutsTheWheelsOnTheFloor) {
  const std::string dir = teamgrasp::test::make_temp_dir("lifted");
  const nlohmann::json h = 0.0815;
  const std::string p = sunken_youbot_problem(dir, &h);
  const auto r = teamgrasp::test::run_cli("check " + p);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
  const Problem pb = load_problem(p);
  EXPECT_DOUBLE_EQ(pb.robot.base_height, 0.0815);
  EXPECT_TRUE(base_shapes_below_floor(pb.robot).empty());
  // Forward kinematics: the lowest point of every wheel is on the floor, and
  // the lifted model places every link where the stock youBot does.
  const auto T = rest_link_poses(pb.robot);
  for (const char* w : {"wheel_link_fl", "wheel_link_fr", "wheel_link_bl", "wheel_link_br"}) {
    const int l = pb.robot.find_link(w);
    ASSERT_GE(l, 0);
    EXPECT_NEAR(lowest_z(pb.robot.links[l].collisions.at(0), T[l]), 0.0, 1e-9) << w;
  }
  const Problem stock = load_problem(source_path("examples/chair/problem.json"));
  const auto S = rest_link_poses(stock.robot);
  for (const auto& link : stock.robot.links) {
    const int a = stock.robot.find_link(link.name), b = pb.robot.find_link(link.name);
    if (b < 0) continue;  // base_link is a child of base_footprint in both; names agree
    EXPECT_LT((S[a].translation() - T[b].translation()).norm(), 1e-9) << link.name;
  }
  const int base = pb.robot.find_link("base_link");
  EXPECT_NEAR(T[base].translation().z(), 0.0815, 1e-12);
  // A height that is not a number is an input error naming the field.
  const nlohmann::json bad = "high";
  const auto e = teamgrasp::test::run_cli("check " + sunken_youbot_problem(dir, &bad));
  EXPECT_EQ(e.exit_code, 2) << e.output;
  EXPECT_NE(e.output.find("/robots/base/height"), std::string::npos) << e.output;
  fs::remove_all(dir);
}

// The lifted model is the stock youBot: precompute finds the same values,
// and the plan validates.
TEST(CheckCommand, BaseHeightPrecomputesPlansAndValidates) {
  const std::string dir = teamgrasp::test::make_temp_dir("liftedplan");
  const nlohmann::json h = 0.0815;
  const std::string p = sunken_youbot_problem(dir, &h);
  auto stock = teamgrasp::test::read_json(source_path("examples/chair/problem.json"));
  stock["robots"]["model"] = source_path("examples/robots/youbot/youbot.urdf");
  teamgrasp::test::write_text(dir + "/stock.json", stock.dump());
  const std::string opts = " --resolution coarse --skip-regrasp --threads 1 --seed 3";
  const auto a = teamgrasp::test::run_cli("precompute " + p + " -o " + dir + "/a.tgc" + opts);
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto b = teamgrasp::test::run_cli("precompute " + dir + "/stock.json -o " + dir + "/b.tgc" + opts);
  ASSERT_EQ(b.exit_code, 0) << b.output;
  auto bytes_of = [](const std::string& cache, const char* section) {
    const auto j = teamgrasp::test::run_cli("inspect --json " + cache);
    const auto doc = nlohmann::json::parse(j.output);
    for (const auto& s : doc["sections"])
      if (s["kind"] == section) return s["checksum"].get<std::string>();
    return std::string();
  };
  for (const char* s : {"value_base", "value_joints", "value_grasp", "pair_tables"}) {
    EXPECT_FALSE(bytes_of(dir + "/a.tgc", s).empty()) << s;
    EXPECT_EQ(bytes_of(dir + "/a.tgc", s), bytes_of(dir + "/b.tgc", s)) << s;
  }
  const auto plan = teamgrasp::test::run_cli("plan " + dir + "/a.tgc -o " + dir + "/plan.json --time-limit 5");
  ASSERT_EQ(plan.exit_code, 0) << plan.output;
  const auto val = teamgrasp::test::run_cli("validate " + p + " " + dir + "/plan.json");
  EXPECT_EQ(val.exit_code, 0) << val.output;
  fs::remove_all(dir);
}

// ---- part meshes: closed, open, degenerate, wrong unit, repaired ----------

const int kCubeTris[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                              {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};

// An OBJ cube of side `a` (outward faces), with the triangles `skip` left out,
// `reverse` reversed, every vertex listed twice when `duplicate` (the second
// copy 10 nm off, used by every other triangle) and every face inwards when `inside_out`.
std::string cube_obj(double a, int skip = -1, int reverse = -1, bool duplicate = false, bool inside_out = false) {
  std::ostringstream os;
  os.precision(17);
  for (int copy = 0; copy < (duplicate ? 2 : 1); ++copy)
    for (int i = 0; i < 8; ++i)
      os << "v " << ((i == 1 || i == 2 || i == 5 || i == 6) ? a : 0.0) + copy * 1e-8 << " "
         << ((i == 2 || i == 3 || i == 6 || i == 7) ? a : 0.0) << " " << (i >= 4 ? a : 0.0) << "\n";
  for (int t = 0; t < 12; ++t) {
    if (t == skip) continue;
    int v[3] = {kCubeTris[t][0], kCubeTris[t][1], kCubeTris[t][2]};
    if (t == reverse || inside_out) std::swap(v[1], v[2]);
    os << "f";
    for (int k : v) os << " " << (duplicate && t % 2 ? k + 8 : k) + 1;
    os << "\n";
  }
  return os.str();
}

// An ASCII STL cube of side a with one extra zero-area triangle.
std::string cube_stl_with_degenerate(double a) {
  std::ostringstream os;
  auto vtx = [&](int i) {
    os << "      vertex " << ((i == 1 || i == 2 || i == 5 || i == 6) ? a : 0.0) << " "
       << ((i == 2 || i == 3 || i == 6 || i == 7) ? a : 0.0) << " " << (i >= 4 ? a : 0.0) << "\n";
  };
  os << "solid cube\n";
  for (int t = 0; t <= 12; ++t) {
    os << "  facet normal 0 0 0\n    outer loop\n";
    if (t < 12) for (int k : kCubeTris[t]) vtx(k);
    else vtx(0), vtx(1), vtx(1);  // zero area
    os << "    endloop\n  endfacet\n";
  }
  os << "endsolid cube\n";
  return os.str();
}

// The chair with its back replaced by the mesh `file` (written from `text`),
// `mesh` being the value of /parts/2/mesh.
std::string mesh_problem(const std::string& dir, const std::string& file, const std::string& text,
                         const nlohmann::json& mesh) {
  teamgrasp::test::write_text(dir + "/" + file, text);
  auto doc = teamgrasp::test::read_json(source_path("examples/chair/problem.json"));
  doc["robots"]["model"] = source_path("examples/robots/youbot/youbot.urdf");
  doc["parts"][2] = {{"name", "back"}, {"mesh", mesh}};
  teamgrasp::test::write_text(dir + "/p.json", doc.dump());
  return dir + "/p.json";
}

TEST(PartMesh, ClosedMeshLoadsWithoutRepairs) {
  const std::string dir = teamgrasp::test::make_temp_dir("closed");
  const Problem pb = load_problem(mesh_problem(dir, "cube.obj", cube_obj(0.1), "cube.obj"));
  EXPECT_TRUE(pb.parts[2].repairs.empty());
  EXPECT_FALSE(pb.parts[2].convex_hull);
  EXPECT_EQ(pb.parts[2].shapes[0].mesh->triangles.size(), 12u);
  EXPECT_NEAR(signed_volume(*pb.parts[2].shapes[0].mesh), 1e-3, 1e-9);  // assimp stores floats
  const auto r = teamgrasp::test::run_cli("check " + dir + "/p.json");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(PartMesh, OpenMeshIsAnErrorThatSaysHowToUseTheHull) {
  const std::string dir = teamgrasp::test::make_temp_dir("open");
  const auto r = teamgrasp::test::run_cli("check " + mesh_problem(dir, "open.obj", cube_obj(0.1, 3), "open.obj"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("p.json: /parts/2/mesh: mesh \"open.obj\" is not closed: 3 boundary edges"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("\"use_convex_hull\": true"), std::string::npos) << r.output;
  // Opted in: the part is the hull of the vertices, closed, and check says so.
  const std::string p = mesh_problem(dir, "open.obj", cube_obj(0.1, 3), {{"file", "open.obj"}, {"use_convex_hull", true}});
  const Problem pb = load_problem(p);
  EXPECT_TRUE(pb.parts[2].convex_hull);
  const auto& m = *pb.parts[2].shapes[0].mesh;
  EXPECT_EQ(m.vertices.size(), 8u);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_NEAR(signed_volume(m), 1e-3, 1e-9);  // assimp stores floats
  MeshReport rep;
  repair_mesh(m, rep);
  EXPECT_TRUE(rep.closed());
  const auto c = teamgrasp::test::run_cli("check --json " + p);
  EXPECT_EQ(c.exit_code, 0) << c.output;
  EXPECT_NE(c.output.find("warning: " + p + ": /parts/2/mesh: mesh \"open.obj\": replaced by its convex hull (8 vertices, 12 triangles)"),
            std::string::npos) << c.output;
  fs::remove_all(dir);
}

TEST(PartMesh, InconsistentOrientationIsNamed) {
  const std::string dir = teamgrasp::test::make_temp_dir("flip");
  const auto r = teamgrasp::test::run_cli("check " + mesh_problem(dir, "flip.obj", cube_obj(0.1, -1, 5), "flip.obj"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/parts/2/mesh: mesh \"flip.obj\" is not closed: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("3 edges whose two triangles have the same direction (inconsistent orientation)"), std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

TEST(PartMesh, RepairsAreReported) {
  const std::string dir = teamgrasp::test::make_temp_dir("repair");
  {  // duplicate vertices (an OBJ whose faces use two copies of each corner)
    const std::string p = mesh_problem(dir, "dup.obj", cube_obj(0.1, -1, -1, true), "dup.obj");
    const Problem pb = load_problem(p);
    ASSERT_EQ(pb.parts[2].repairs.size(), 1u);
    EXPECT_EQ(pb.parts[2].repairs[0], "/parts/2/mesh: mesh \"dup.obj\": repaired: merged 8 duplicate vertices");
    EXPECT_EQ(pb.parts[2].shapes[0].mesh->vertices.size(), 8u);
    const auto r = teamgrasp::test::run_cli("check " + p);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("teamgrasp: warning: " + p + ": /parts/2/mesh: mesh \"dup.obj\": repaired: merged 8 duplicate vertices"),
              std::string::npos) << r.output;
    const auto j = teamgrasp::test::run_cli("check --json " + p);  // the warning follows the JSON
    const auto doc = nlohmann::json::parse(j.output.substr(0, j.output.rfind('}') + 1));
    EXPECT_EQ(doc["parts"][2]["repairs"][0], pb.parts[2].repairs[0]);
  }
  {  // a zero-area triangle in an STL (its corners merged silently: that is STL)
    const Problem pb = load_problem(mesh_problem(dir, "deg.stl", cube_stl_with_degenerate(0.1), "deg.stl"));
    ASSERT_EQ(pb.parts[2].repairs.size(), 1u);
    EXPECT_EQ(pb.parts[2].repairs[0], "/parts/2/mesh: mesh \"deg.stl\": repaired: dropped 1 degenerate (zero-area) triangle");
    EXPECT_EQ(pb.parts[2].shapes[0].mesh->triangles.size(), 12u);
  }
  {  // a closed surface facing inwards is reversed
    const Problem pb = load_problem(mesh_problem(dir, "in.obj", cube_obj(0.1, -1, -1, false, true), "in.obj"));
    ASSERT_EQ(pb.parts[2].repairs.size(), 1u);
    EXPECT_EQ(pb.parts[2].repairs[0], "/parts/2/mesh: mesh \"in.obj\": repaired: reversed every triangle (the surface faced inwards)");
    EXPECT_NEAR(signed_volume(*pb.parts[2].shapes[0].mesh), 1e-3, 1e-9);  // assimp stores floats
  }
  fs::remove_all(dir);
}

TEST(PartMesh, WrongUnitSuggestsScale) {
  const std::string dir = teamgrasp::test::make_temp_dir("unit");
  const auto mm = teamgrasp::test::run_cli("check " + mesh_problem(dir, "mm.obj", cube_obj(100), "mm.obj"));
  EXPECT_EQ(mm.exit_code, 2) << mm.output;
  EXPECT_NE(mm.output.find("/parts/2/mesh: mesh \"mm.obj\" is 100 m across"), std::string::npos) << mm.output;
  EXPECT_NE(mm.output.find("a file in millimetres needs \"scale\": 0.001 in /parts/2/mesh"), std::string::npos) << mm.output;
  const auto tiny = teamgrasp::test::run_cli("check " + mesh_problem(dir, "tiny.obj", cube_obj(0.0005), "tiny.obj"));
  EXPECT_EQ(tiny.exit_code, 2) << tiny.output;
  EXPECT_NE(tiny.output.find("mesh \"tiny.obj\" is 0.0005 m across"), std::string::npos) << tiny.output;
  EXPECT_NE(tiny.output.find("\"scale\": 1000"), std::string::npos) << tiny.output;
  // With the scale the same file is fine.
  const auto ok = teamgrasp::test::run_cli(
      "check " + mesh_problem(dir, "mm.obj", cube_obj(100), {{"file", "mm.obj"}, {"scale", 0.001}}));
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  fs::remove_all(dir);
}

TEST(ConvexHull, PointsInsideAndOnTheHull) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<Eigen::Vector3d> pts;
    // Cube corners, points inside, points on a sphere inside the cube's corners' reach.
    for (int i = 0; i < 8; ++i) pts.emplace_back(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
    for (int i = 0; i < 3000; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
    for (int i = 0; i < 500; ++i) pts.push_back(Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized() * 1.4);
    const auto h = convex_hull_mesh(pts);
    MeshReport rep;
    repair_mesh(*h, rep);
    EXPECT_TRUE(rep.closed()) << rep.defects();
    for (const auto& t : h->triangles) {
      const Eigen::Vector3d a = h->vertices[t[0]], n = (h->vertices[t[1]] - a).cross(h->vertices[t[2]] - a).normalized();
      double worst = -1e300;
      for (const auto& p : pts) worst = std::max(worst, n.dot(p - a));
      ASSERT_LT(worst, 1e-9);
    }
    EXPECT_EQ(h->triangles.size(), 2 * h->vertices.size() - 4);  // a triangulated sphere
    EXPECT_GT(signed_volume(*h), 8.0);
  }
  // Points on a sphere: all of them are hull vertices.
  std::vector<Eigen::Vector3d> sphere;
  for (int i = 0; i < 2000; ++i) sphere.push_back(Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized());
  const auto hs = convex_hull_mesh(sphere);
  EXPECT_EQ(hs->vertices.size(), 2000u);
  EXPECT_EQ(hs->triangles.size(), 3996u);
  EXPECT_NEAR(signed_volume(*hs), 4.0 / 3.0 * M_PI, 0.05);
  // Flat input has no hull.
  std::vector<Eigen::Vector3d> flat = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.5, 0}};
  EXPECT_THROW(convex_hull_mesh(flat), std::runtime_error);
}

}  // namespace
