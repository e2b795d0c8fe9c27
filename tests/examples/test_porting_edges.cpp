// The rough edges a user porting a robot meets (docs/porting.md): check's
// joint table lines up for long joint names; a collision mesh that is not
// found names every folder searched; a missing visual mesh is a warning, the
// link drawn with its collision geometry.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "testutil.hpp"

namespace fs = std::filesystem;
using teamgrasp::test::run_cli;
using teamgrasp::test::source_path;

TEST(PortingEdges, CheckAlignsTheJointTableForLongNames) {
  const auto r = run_cli("check " + source_path("tests/data/long_arms/problem9.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream in(r.output);
  std::string line;
  std::size_t rows = 0, column = std::string::npos;
  while (std::getline(in, line)) {
    const bool joint = line.find("_joint") != std::string::npos && line.find(" [") != std::string::npos &&
                       line.rfind("            ", 0) == 0;
    if (!joint) continue;
    ++rows;
    const std::size_t type_at = line.find_first_not_of(' ', line.find(' ', 12));
    if (column == std::string::npos) column = type_at;
    EXPECT_EQ(type_at, column) << line;
  }
  EXPECT_EQ(rows, 9u) << r.output;
  EXPECT_NE(r.output.find("torso_twist_joint revolute   ["), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("torso_lift_joint  prismatic  ["), std::string::npos) << r.output;
}

namespace {

// A copy of the mesh robot (URDF and meshes) in its own package folder, and a
// problem for one of them.
std::string copy_mesh_robot(const std::string& dir) {
  fs::copy(source_path("examples/robots/youbot_mesh"), dir + "/youbot_mesh", fs::copy_options::recursive);
  const std::string problem = R"({"name": "one_mesh_youbot", "robots": {"model": "youbot_mesh/urdf/youbot_mesh.urdf",
    "count": 1, "base": {"type": "planar", "link": "base_link", "height": 0.0815},
    "arm": {"root": "arm_link_0", "tip": "gripper_palm_link"},
    "gripper": {"force": null, "tool_frame": [0, 0, 0.08, 0, 0, 0], "opening": [0.005, 0.065],
                "finger_joints": ["gripper_finger_joint_l", "gripper_finger_joint_r"]}},
    "parts": [{"name": "a", "boxes": [{"size": [0.03, 0.03, 0.03], "pose": [0, 0, 0, 0, 0, 0]}]}],
    "operations": [{"name": "hold", "pose": [0, 0, 0.2, 0, 0, 0], "inputs": ["a"], "output": "held",
                    "part_poses": {"a": [0, 0, 0, 0, 0, 0]}}]})";
  teamgrasp::test::write_text(dir + "/problem.json", problem);
  return dir + "/problem.json";
}

}  // namespace

TEST(PortingEdges, AMissingCollisionMeshNamesTheFoldersSearched) {
  const std::string dir = teamgrasp::test::make_temp_dir("edges_collision");
  const std::string problem = copy_mesh_robot(dir);
  fs::remove(dir + "/youbot_mesh/meshes/base_collision.dae");
  ::unsetenv("TEAMGRASP_PACKAGE_PATH");  // the folders searched are exactly these
  const auto r = run_cli("check " + problem + " --package-path /nowhere/one --package-path /nowhere/two");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("collision mesh \"package://youbot_mesh/meshes/base_collision.dae\" not found; searched for "
                          "package \"youbot_mesh\" in /nowhere/one, /nowhere/two, " + dir),
            std::string::npos)
      << r.output;
}

TEST(PortingEdges, AMissingVisualMeshIsAWarningAndTheLinkIsDrawnWithItsCollision) {
  const std::string dir = teamgrasp::test::make_temp_dir("edges_visual");
  const std::string problem = copy_mesh_robot(dir);
  fs::remove(dir + "/youbot_mesh/meshes/base.dae");  // the base's visual only
  const auto r = run_cli("check " + problem);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("teamgrasp: warning: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("visual mesh \"package://youbot_mesh/meshes/base.dae\" not found"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("drawing the link's collision geometry instead"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("could not be loaded"), std::string::npos) << r.output;
}
