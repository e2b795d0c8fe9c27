// Forward kinematics against KDL built independently from the same URDF.
#include <gtest/gtest.h>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/frames.hpp>
#include <random>

#include "formats/robot_model.hpp"
#include "oracles.hpp"
#include "precompute/kinematics.hpp"
#include "testutil.hpp"

using namespace teamgrasp;
using formats::Pose;
using teamgrasp::test::source_path;

namespace {

formats::RobotModel load(const std::string& urdf) {
  formats::RobotSpec s;
  s.problem_file = "test";
  s.urdf_path = urdf;
  s.base_link = "base_footprint";
  s.arm_root = "arm_link_0";
  s.arm_tip = "gripper_palm_link";
  s.tool_frame = formats::pose_from_xyzrpy({0.01, -0.02, 0.08, 0.1, 0.2, 0.3});
  s.package_path = {source_path("tests/data/realstyle")};
  return formats::load_robot(s);
}

Pose from_kdl(const KDL::Frame& f) {
  Pose p = Pose::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) p.linear()(r, c) = f.M(r, c);
  p.translation() = Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z());
  return p;
}

double rotation_error(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

class FkAgainstKdl : public ::testing::TestWithParam<std::string> {};

TEST_P(FkAgainstKdl, ThousandRandomConfigurations) {
  const std::string urdf = source_path(GetParam());
  const formats::RobotModel robot = load(urdf);
  const precompute::ArmKinematics fk(robot);
  const KDL::Chain chain = oracles::kdl_chain(urdf, "base_footprint", "gripper_palm_link");
  ASSERT_EQ(static_cast<int>(chain.getNrOfJoints()), fk.dof());
  KDL::ChainFkSolverPos_recursive solver(chain);

  const std::size_t N = 1000;
  std::mt19937_64 rng(42);
  precompute::ConfigBatch batch(N, fk.dof());
  for (std::size_t i = 0; i < N; ++i) {
    batch.x[i] = std::uniform_real_distribution<>(-3, 3)(rng);
    batch.y[i] = std::uniform_real_distribution<>(-3, 3)(rng);
    batch.yaw[i] = std::uniform_real_distribution<>(-M_PI, M_PI)(rng);
    for (int j = 0; j < fk.dof(); ++j) {
      const auto& jt = robot.joints[robot.arm_joints[j]];
      batch.joint(j, i) = std::uniform_real_distribution<>(jt.lower, jt.upper)(rng);
    }
  }
  precompute::PoseBatch tips, tools;
  fk.tip_in_base(batch, tips);
  fk.tool_in_world(batch, tools);

  double worst_p = 0, worst_r = 0;
  for (std::size_t i = 0; i < N; ++i) {
    KDL::JntArray q(fk.dof());
    std::vector<double> qi(fk.dof());
    for (int j = 0; j < fk.dof(); ++j) q(j) = qi[j] = batch.joint(j, i);
    KDL::Frame f;
    ASSERT_GE(solver.JntToCart(q, f), 0);
    const Pose ref = from_kdl(f);
    // Batched tip in base frame.
    worst_p = std::max(worst_p, (tips.pose(i).translation() - ref.translation()).norm());
    worst_r = std::max(worst_r, rotation_error(tips.pose(i), ref));
    // Single-configuration paths agree with KDL too.
    const Pose single = fk.tip_in_base(qi.data());
    worst_p = std::max(worst_p, (single.translation() - ref.translation()).norm());
    worst_r = std::max(worst_r, rotation_error(single, ref));
    // World tool frame = planar base * KDL tip * tool.
    const Pose ref_tool = formats::planar_pose(batch.x[i], batch.y[i], batch.yaw[i]) * ref * robot.tool_frame;
    worst_p = std::max(worst_p, (tools.pose(i).translation() - ref_tool.translation()).norm());
    worst_r = std::max(worst_r, rotation_error(tools.pose(i), ref_tool));
    // Whole-body link poses put the tip link where KDL does.
    const auto links = precompute::link_poses(robot, batch.x[i], batch.y[i], batch.yaw[i], qi.data(), 0.01);
    const Pose ref_tip_world = formats::planar_pose(batch.x[i], batch.y[i], batch.yaw[i]) * ref;
    worst_p = std::max(worst_p, (links[robot.tip_link].translation() - ref_tip_world.translation()).norm());
    worst_r = std::max(worst_r, rotation_error(links[robot.tip_link], ref_tip_world));
  }
  EXPECT_LT(worst_p, 1e-9);
  EXPECT_LT(worst_r, 1e-9);
  RecordProperty("worst_position_error_m", std::to_string(worst_p));
  RecordProperty("worst_rotation_error_rad", std::to_string(worst_r));
}

INSTANTIATE_TEST_SUITE_P(Robots, FkAgainstKdl,
                         ::testing::Values("examples/robots/youbot/youbot.urdf",
                                           "tests/data/realstyle/youbot_description/urdf/youbot.urdf"),
                         [](const auto& info) { return info.index == 0 ? std::string("youbot") : std::string("realstyle"); });

TEST(Kinematics, BatchRejectsWrongDof) {
  const formats::RobotModel robot = load(source_path("examples/robots/youbot/youbot.urdf"));
  const precompute::ArmKinematics fk(robot);
  precompute::ConfigBatch b(3, 4);
  precompute::PoseBatch out;
  EXPECT_THROW(fk.tool_in_world(b, out), std::invalid_argument);
}

TEST(Kinematics, YoubotStraightUpReach) {
  // Arm straight up: the tool point is above the arm root by the sum of the
  // joint offsets and the 0.08 m tool offset (published figures).
  formats::RobotSpec s;
  s.problem_file = "test";
  s.urdf_path = source_path("examples/robots/youbot/youbot.urdf");
  s.base_link = "base_footprint";
  s.arm_root = "arm_link_0";
  s.arm_tip = "gripper_palm_link";
  s.tool_frame = formats::pose_from_xyzrpy({0, 0, 0.08, 0, 0, 0});
  const formats::RobotModel robot = formats::load_robot(s);
  const precompute::ArmKinematics fk(robot);
  const double q[5] = {0, 0, 0, 0, 0};
  const Pose t = fk.tool_in_base(q);
  EXPECT_NEAR(t.translation().x(), 0.143 + 0.024 + 0.033 - 0.002, 1e-12);
  EXPECT_NEAR(t.translation().z(), 0.0815 + 0.046 + 0.096 + 0.019 + 0.155 + 0.135 + 0.130 + 0.08, 1e-12);
}

}  // namespace
