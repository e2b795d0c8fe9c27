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
    {"more_inputs_than_robots", [](json& d, auto&) { d["robots"]["count"] = 3; }, "/operations/2/inputs"},
    {"missing_mesh_file", [](json& d, auto&) { d["parts"][2] = {{"name", "back"}, {"mesh", "missing.stl"}}; }, "/parts/2/mesh"},
    {"malformed_urdf",
     [](json& d, const std::string& dir) {
       teamgrasp::test::write_text(dir + "/robots/youbot/broken.urdf", "<robot name=\"x\"><link name=\"a\"><joint></robot>");
       d["robots"]["model"] = "../robots/youbot/broken.urdf";
     },
     "broken.urdf: malformed URDF"},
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
