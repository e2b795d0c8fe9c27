// URDF loading through urdfdom: a real-style description and the youBot.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "formats/error.hpp"
#include "formats/robot_model.hpp"
#include "testutil.hpp"

namespace fs = std::filesystem;
using namespace teamgrasp::formats;
using teamgrasp::test::source_path;

namespace {

RobotSpec realstyle_spec() {
  RobotSpec s;
  s.problem_file = "problem.json";
  s.urdf_path = source_path("tests/data/realstyle/youbot_description/urdf/youbot.urdf");
  s.base_link = "base_footprint";
  s.arm_root = "arm_link_0";
  s.arm_tip = "gripper_palm_link";
  s.tool_frame = pose_from_xyzrpy({0, 0, 0.08, 0, 0, 0});
  s.opening_min = 0.0;
  s.opening_max = 0.023;
  s.finger_joints = {"gripper_finger_joint_l", "gripper_finger_joint_r"};
  s.package_path = {source_path("tests/data/realstyle")};
  return s;
}

TEST(RobotModel, LoadsRealStyleDescription) {
  const RobotModel m = load_robot(realstyle_spec());
  EXPECT_EQ(m.name, "youbot_realstyle");
  EXPECT_EQ(m.dof(), 5);
  // Every link below the base, off-chain ones (laser, wheel, fingers) included.
  EXPECT_EQ(m.links.size(), 13u);
  EXPECT_GE(m.find_link("base_laser_front_link"), 0);
  EXPECT_GE(m.find_link("wheel_link_fl"), 0);
  EXPECT_EQ(m.links[0].name, "base_footprint");
  // Joint types along the chain.
  EXPECT_EQ(m.joints[m.arm_joints[0]].type, JointType::Revolute);
  EXPECT_EQ(m.joints[m.arm_joints[3]].type, JointType::Prismatic);
  EXPECT_EQ(m.joints[m.arm_joints[4]].type, JointType::Continuous);
  EXPECT_NEAR(m.joints[m.arm_joints[2]].axis.norm(), 1.0, 1e-12);
  EXPECT_NEAR(m.joints[m.arm_joints[0]].lower, -2.9395, 1e-12);
  // package:// mesh (STL) and a relative mesh (OBJ) are loaded.
  const Link& l1 = m.links[m.find_link("arm_link_1")];
  ASSERT_EQ(l1.collisions.size(), 1u);
  ASSERT_EQ(l1.collisions[0].kind, Shape::Kind::Mesh);
  EXPECT_EQ(l1.collisions[0].mesh->triangles.size(), 12u);
  const Link& palm = m.links[m.find_link("gripper_palm_link")];
  ASSERT_EQ(palm.collisions.size(), 1u);
  EXPECT_EQ(palm.collisions[0].kind, Shape::Kind::Mesh);
  Eigen::Vector3d lo, hi;
  shape_bounds(palm.collisions[0], lo, hi);
  EXPECT_NEAR(hi.x() - lo.x(), 0.04, 1e-6);  // assimp stores floats
  // A sphere and a cylinder survive too.
  EXPECT_EQ(m.links[m.find_link("arm_link_4")].collisions[0].kind, Shape::Kind::Sphere);
  EXPECT_EQ(m.links[m.find_link("base_laser_front_link")].collisions[0].kind, Shape::Kind::Cylinder);
  // Finger joints map the opening onto half-travel each.
  ASSERT_EQ(m.finger_joints.size(), 2u);
  const double q[5] = {0, 0, 0, 0, 0};
  const auto v = m.joint_values(q, 0.023);
  EXPECT_NEAR(v[m.finger_joints[0]], 0.0115, 1e-12);
}

TEST(RobotModel, PackagePathFromEnvironment) {
  RobotSpec s = realstyle_spec();
  s.package_path.clear();
  EXPECT_THROW(load_robot(s), InputError);
  try {
    load_robot(s);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("package://youbot_description/meshes/arm_link_1.stl"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("arm_link_1"), std::string::npos);
  }
}

TEST(RobotModel, FileUriResolves) {
  const std::string mesh = source_path("tests/data/realstyle/youbot_description/meshes/arm_link_1.stl");
  EXPECT_EQ(resolve_mesh_uri("file://" + mesh, "/nowhere", {}), mesh);
  EXPECT_EQ(resolve_mesh_uri("package://youbot_description/meshes/arm_link_1.stl", "/",
                             {source_path("tests/data/realstyle/youbot_description")}),
            mesh);
  EXPECT_EQ(resolve_mesh_uri("package://other/x.stl", "/", {source_path("tests/data/realstyle")}), "");
}

TEST(RobotModel, YoubotExample) {
  RobotSpec s = realstyle_spec();
  s.urdf_path = source_path("examples/robots/youbot/youbot.urdf");
  s.opening_min = 0.005;
  s.opening_max = 0.065;
  const RobotModel m = load_robot(s);
  EXPECT_EQ(m.dof(), 5);
  for (int ji : m.arm_joints) EXPECT_EQ(m.joints[ji].type, JointType::Revolute);
  EXPECT_EQ(m.links[m.arm_root_link].name, "arm_link_0");
  EXPECT_EQ(m.links[m.tip_link].name, "gripper_palm_link");
}

TEST(RobotModel, RootMustBeRigidToBase) {
  RobotSpec s = realstyle_spec();
  s.arm_root = "arm_link_2";  // arm_joint_1 and _2 lie between base and root
  try {
    load_robot(s);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "problem.json");
    EXPECT_EQ(e.pointer(), s.root_pointer);
    EXPECT_NE(e.message().find("not fixed"), std::string::npos) << e.what();
  }
}

}  // namespace
