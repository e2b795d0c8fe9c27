// Problem parsing: the chair, meshes through assimp, derived variables and transfers.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "formats/error.hpp"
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

}  // namespace
