// Every bad input exits 2 with a message naming the file and the JSON pointer.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>

#include "testutil.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using teamgrasp::test::run_cli;

namespace {

struct BadCase {
  const char* name;
  std::function<void(json&, const std::string& dir)> mutate;
  std::string expect_in_message;  // the JSON pointer (or field) that must be named
};

// A copy of the chair with its robot, in a scratch folder, so that relative
// paths resolve exactly as in the example.
std::string make_workspace() {
  const std::string root = teamgrasp::test::make_temp_dir("bad");
  fs::create_directories(fs::path(root) / "chair");
  fs::create_directories(fs::path(root) / "robots" / "youbot");
  fs::copy_file(teamgrasp::test::source_path("examples/robots/youbot/youbot.urdf"),
                fs::path(root) / "robots/youbot/youbot.urdf");
  return root;
}

// The chair's single robot object as a list of two types named a and b.
json two_types(const json& d, const std::string& a, const std::string& b) {
  json t0 = d["robots"], t1 = d["robots"];
  t0["name"] = a;
  t0["count"] = 2;
  t1["name"] = b;
  t1["count"] = 2;
  return json::array({t0, t1});
}

// An OBJ box of sides a x a x h with the triangle `skip` left out (-1: closed).
std::string box_obj(double a, double h, int skip = -1) {
  static const int tris[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                                  {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  std::string s;
  for (int i = 0; i < 8; ++i)
    s += "v " + std::to_string((i == 1 || i == 2 || i == 5 || i == 6) ? a : 0.0) + " " +
         std::to_string((i == 2 || i == 3 || i == 6 || i == 7) ? a : 0.0) + " " + std::to_string(i >= 4 ? h : 0.0) + "\n";
  for (int t = 0; t < 12; ++t)
    if (t != skip)
      s += "f " + std::to_string(tris[t][0] + 1) + " " + std::to_string(tris[t][1] + 1) + " " + std::to_string(tris[t][2] + 1) + "\n";
  return s;
}

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, ExitsTwoAndNamesTheField) {
  const BadCase& c = GetParam();
  const std::string root = make_workspace();
  json doc = teamgrasp::test::read_json(teamgrasp::test::source_path("examples/chair/problem.json"));
  c.mutate(doc, root);
  const std::string file = root + "/chair/problem.json";
  if (!doc.is_null()) teamgrasp::test::write_text(file, doc.dump(2));
  const auto r = run_cli("check '" + file + "'");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(c.expect_in_message), std::string::npos)
      << "expected the message to name '" << c.expect_in_message << "', got: " << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  fs::remove_all(root);
}

const BadCase kCases[] = {
    {"missing_robots", [](json& d, auto&) { d.erase("robots"); }, "problem.json: missing required field \"robots\""},
    {"count_wrong_type", [](json& d, auto&) { d["robots"]["count"] = "four"; }, "problem.json: /robots/count: expected an integer"},
    {"count_zero", [](json& d, auto&) { d["robots"]["count"] = 0; }, "/robots/count"},
    {"unknown_input", [](json& d, auto&) { d["operations"][2]["inputs"][1] = "A7"; },
     "problem.json: /operations/2/inputs/1: \"A7\" is neither a part nor the output of an earlier operation"},
    {"part_used_twice", [](json& d, auto&) { d["operations"][1]["inputs"][2] = "screw_1"; }, "/operations/1/inputs/2"},
    {"output_used_twice", [](json& d, auto&) { d["operations"][2]["inputs"][1] = "A1"; }, "/operations/2/inputs/1"},
    {"input_from_later_operation", [](json& d, auto&) { d["operations"][0]["inputs"][0] = "A2"; },
     "/operations/0/inputs/0: \"A2\" is the output of a later operation"},
    // Robot types (the list form of /robots).
    {"empty_type_list", [](json& d, auto&) { d["robots"] = json::array(); }, "problem.json: /robots: at least one robot type"},
    {"duplicate_type_name",
     [](json& d, auto&) { d["robots"] = two_types(d, "a", "a"); },
     "problem.json: /robots/1/name: duplicate robot type name \"a\" (first defined at /robots/0)"},
    {"default_type_names_collide",
     [](json& d, auto&) {
       d["robots"] = two_types(d, "a", "b");
       d["robots"][0].erase("name");
       d["robots"][1].erase("name");
     },
     "problem.json: /robots/1: duplicate robot type name \"youbot\""},
    {"type_count_zero", [](json& d, auto&) { d["robots"] = two_types(d, "a", "b"); d["robots"][1]["count"] = 0; },
     "problem.json: /robots/1/count: robot count must be between 1 and 64, got 0"},
    {"type_payload_negative", [](json& d, auto&) { d["robots"] = two_types(d, "a", "b"); d["robots"][1]["payload"] = -1; },
     "problem.json: /robots/1/payload: payload must be a number > 0 (kg), got -1"},
    {"type_payload_string", [](json& d, auto&) { d["robots"] = two_types(d, "a", "b"); d["robots"][0]["payload"] = "heavy"; },
     "problem.json: /robots/0/payload: payload must be a number > 0"},
    {"team_over_64",
     [](json& d, auto&) {
       d["robots"] = two_types(d, "a", "b");
       d["robots"][0]["count"] = 40;
       d["robots"][1]["count"] = 30;
     },
     "problem.json: /robots/1/count: the team would have 70 robots; a team has at most 64"},
    {"type_unknown_field", [](json& d, auto&) { d["robots"] = two_types(d, "a", "b"); d["robots"][1]["speed"] = 1; },
     "problem.json: /robots/1/speed: unknown field"},
    {"type_bad_tip", [](json& d, auto&) { d["robots"] = two_types(d, "a", "b"); d["robots"][1]["arm"]["tip"] = "hand"; },
     "/robots/1/arm/tip: \"hand\" is not a link"},
    {"payload_needs_masses",
     [](json& d, auto&) {
       d["robots"]["payload"] = 2.0;
       d["parts"][3].erase("mass");
     },
     "problem.json: /parts/3: part \"seat\" has no \"mass\"; robot type \"youbot\" has a payload (/robots/payload)"},
    {"missing_mesh_file", [](json& d, auto&) { d["parts"][2] = {{"name", "back"}, {"mesh", "missing.stl"}}; }, "/parts/2/mesh"},
    {"malformed_urdf",
     [](json& d, const std::string& dir) {
       teamgrasp::test::write_text(dir + "/robots/youbot/broken.urdf", "<robot name=\"x\"><link name=\"a\"><joint></robot>");
       d["robots"]["model"] = "../robots/youbot/broken.urdf";
     },
     "broken.urdf: malformed URDF"},
    {"open_part_mesh",
     [](json& d, const std::string& dir) {
       teamgrasp::test::write_text(dir + "/chair/open.obj", box_obj(0.2, 0.02, 0));
       d["parts"][3] = {{"name", "seat"}, {"mesh", "open.obj"}};
     },
     "problem.json: /parts/3/mesh: mesh \"open.obj\" is not closed: 3 boundary edges"},
    {"part_mesh_in_millimetres",
     [](json& d, const std::string& dir) {
       teamgrasp::test::write_text(dir + "/chair/seat_mm.obj", box_obj(290, 60));
       d["parts"][3] = {{"name", "seat"}, {"mesh", {{"file", "seat_mm.obj"}}}};
     },
     "/parts/3/mesh: mesh \"seat_mm.obj\" is 290 m across"},
    {"flat_mesh_has_no_hull",
     [](json& d, const std::string& dir) {
       teamgrasp::test::write_text(dir + "/chair/sheet.obj", "v 0 0 0\nv 0.1 0 0\nv 0.1 0.1 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 4\n");
       d["parts"][3] = {{"name", "seat"}, {"mesh", {{"file", "sheet.obj"}, {"use_convex_hull", true}}}};
     },
     "/parts/3/mesh: cannot make the convex hull of mesh \"sheet.obj\""},
    {"convex_hull_not_bool",
     [](json& d, const std::string& dir) {
       teamgrasp::test::write_text(dir + "/chair/seat.obj", box_obj(0.2, 0.02));
       d["parts"][3] = {{"name", "seat"}, {"mesh", {{"file", "seat.obj"}, {"use_convex_hull", "yes"}}}};
     },
     "/parts/3/mesh/use_convex_hull"},
    {"base_height_not_a_number", [](json& d, auto&) { d["robots"]["base"]["height"] = {0.1}; }, "/robots/base/height"},
    {"missing_robot_model", [](json& d, auto&) { d["robots"]["model"] = "nowhere.urdf"; }, "/robots/model"},
    {"tip_not_below_root", [](json& d, auto&) { d["robots"]["arm"]["tip"] = "base_link"; }, "/robots/arm/tip"},
    {"unknown_tip", [](json& d, auto&) { d["robots"]["arm"]["tip"] = "hand"; }, "/robots/arm/tip: \"hand\" is not a link"},
    {"unknown_base_link", [](json& d, auto&) { d["robots"]["base"]["link"] = "chassis"; }, "/robots/base/link"},
    {"base_type", [](json& d, auto&) { d["robots"]["base"]["type"] = "differential"; }, "/robots/base/type"},
    {"missing_part_pose", [](json& d, auto&) { d["operations"][0]["part_poses"].erase("back"); }, "/operations/0/part_poses"},
    {"extra_part_pose", [](json& d, auto&) { d["operations"][0]["part_poses"]["seat"] = {0, 0, 0, 0, 0, 0}; }, "/operations/0/part_poses/seat"},
    {"short_pose", [](json& d, auto&) { d["operations"][1]["pose"] = {1, 2, 3}; }, "/operations/1/pose: expected an array of 6"},
    {"negative_box_size", [](json& d, auto&) { d["parts"][3]["boxes"][0]["size"][1] = -0.1; }, "/parts/3/boxes/0/size/1"},
    {"unknown_field", [](json& d, auto&) { d["robots"]["colour"] = "orange"; }, "/robots/colour: unknown field"},
    {"duplicate_part_name", [](json& d, auto&) { d["parts"][1]["name"] = "left_side"; }, "/parts/1/name"},
    {"bad_opening", [](json& d, auto&) { d["robots"]["gripper"]["opening"] = {0.05, 0.01}; }, "/robots/gripper/opening"},
    {"opening_beyond_finger_travel", [](json& d, auto&) { d["robots"]["gripper"]["opening"] = {0.0, 0.2}; }, "/robots/gripper/opening"},
    {"finger_not_prismatic", [](json& d, auto&) { d["robots"]["gripper"]["finger_joints"][0] = "arm_joint_1"; }, "/robots/gripper/finger_joints/0"},
    {"unused_part", [](json& d, auto&) { d["parts"].push_back({{"name", "extra"}, {"boxes", {{{"size", {0.1, 0.1, 0.1}}}}}}); }, "/parts/8/name"},
    {"unused_output",
     [](json& d, auto&) {
       d["parts"].push_back({{"name", "extra"}, {"boxes", {{{"size", {0.1, 0.1, 0.1}}}}}});
       d["operations"].push_back({{"name", "extra_op"}, {"pose", {0, 0, 0, 0, 0, 0}}, {"inputs", {"extra"}},
                                  {"output", "E"}, {"part_poses", {{"extra", {0, 0, 0, 0, 0, 0}}}}});
     },
     "/operations/2/output: output \"chair\" is consumed by no later operation"},
    {"part_without_geometry", [](json& d, auto&) { d["parts"][2].erase("boxes"); }, "/parts/2"},
    {"units", [](json& d, auto&) { d["units"] = "mm"; }, "/units"},
    {"no_operations", [](json& d, auto&) { d["operations"] = json::array(); }, "/operations"},
    {"sampling_not_positive", [](json& d, auto&) { d["sampling"]["grasp_spacing"] = 0; }, "/sampling/grasp_spacing"},
    {"invalid_json",
     [](json& d, const std::string& dir) {
       teamgrasp::test::write_text(dir + "/chair/problem.json", "{\n  \"units\": \"m\",\n  \"robots\": [1, 2,\n}\n");
       d = nullptr;
     },
     "problem.json: invalid JSON at line 4"},
};

INSTANTIATE_TEST_SUITE_P(Problem, BadInput, ::testing::ValuesIn(kCases),
                         [](const auto& info) { return std::string(info.param.name); });

// An operation with more inputs than the team has robots is no input error
// but has no solution: check and precompute exit 1 naming the operation, the
// robots it needs and those the team has; precompute before any work.
TEST(BadInput, TeamTooSmallExitsOne) {
  const std::string root = make_workspace();
  json doc = teamgrasp::test::read_json(teamgrasp::test::source_path("examples/chair/problem.json"));
  doc["robots"]["count"] = 3;
  const std::string file = root + "/chair/problem.json";
  teamgrasp::test::write_text(file, doc.dump(2));
  const std::string expect = "operation \"right_side_to_A2\" needs 4 robots";
  const auto c = run_cli("check '" + file + "'");
  EXPECT_EQ(c.exit_code, 1) << c.output;
  EXPECT_NE(c.output.find(expect), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("the team has 3 robots"), std::string::npos) << c.output;
  const auto j = run_cli("check --json '" + file + "'");
  EXPECT_EQ(j.exit_code, 1) << j.output;
  const std::string cache = root + "/c.tgc";
  const auto p = run_cli("precompute '" + file + "' -o '" + cache + "' --resolution coarse");
  EXPECT_EQ(p.exit_code, 1) << p.output;
  EXPECT_NE(p.output.find(expect), std::string::npos) << p.output;
  EXPECT_NE(p.output.find("the team has 3 robots"), std::string::npos) << p.output;
  EXPECT_EQ(p.output.find("grasps"), std::string::npos) << "precompute did work first: " << p.output;
  EXPECT_FALSE(fs::exists(cache));
  fs::remove_all(root);
}

// Two inputs only one type can hold (payload) and one robot of that type.
TEST(BadInput, TypesTooWeakExitsOne) {
  const std::string root = make_workspace();
  json doc = teamgrasp::test::read_json(teamgrasp::test::source_path("examples/chair/problem.json"));
  doc["robots"] = two_types(doc, "strong", "weak");
  doc["robots"][0]["count"] = 1;
  doc["robots"][0]["payload"] = 5.0;
  doc["robots"][1]["count"] = 3;
  doc["robots"][1]["payload"] = 0.5;
  const std::string file = root + "/chair/problem.json";
  teamgrasp::test::write_text(file, doc.dump(2));
  const auto c = run_cli("check '" + file + "'");
  EXPECT_EQ(c.exit_code, 1) << c.output;
  // seat_to_A1: A1 (0.66 kg) and the seat (1.2 kg) both need the one strong robot.
  EXPECT_NE(c.output.find("operation \"seat_to_A1\" needs 3 robots"), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("the team has 4 robots (1 x strong (payload 5 kg), 3 x weak (payload 0.5 kg))"),
            std::string::npos) << c.output;
  EXPECT_NE(c.output.find("at most 2 can hold its inputs"), std::string::npos) << c.output;
  fs::remove_all(root);
}

TEST(BadInput, MissingProblemFile) {
  const auto r = run_cli("check /nonexistent/problem.json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("/nonexistent/problem.json: cannot open file"), std::string::npos) << r.output;
}

TEST(BadInput, UsageErrorExitsTwo) {
  const auto r = run_cli("check");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  const auto h = run_cli("check --help");
  EXPECT_EQ(h.exit_code, 0) << h.output;
  EXPECT_NE(h.output.find("--json"), std::string::npos);
}

}  // namespace
