// The numeric IK (precompute/numeric_ik.hpp) on chains outside the analytic
// class: the tilted-axis realstyle youBot, the 7-joint Panda-like arm and the
// 8-joint torso + Panda, on TRAC-IK's protocol (targets from uniform random
// joint values within the limits, the seed at the middle of the limits,
// success within 1e-5 m and 1e-5 rad by KDL's FK and every joint within its
// limits). Asserted as success rates, never as times.
#include <gtest/gtest.h>

#include <random>

#include "formats/input_file.hpp"
#include "formats/robot_model.hpp"
#include "oracles.hpp"
#include "precompute/ik.hpp"
#include "precompute/numeric_ik.hpp"
#include "testutil.hpp"

using namespace teamgrasp;

namespace {

formats::RobotModel load(const std::string& urdf, const std::string& base, const std::string& root, const std::string& tip,
                         const std::vector<double>& tool, const std::vector<std::string>& pkg = {}) {
  formats::RobotSpec s;
  s.problem_file = "test";
  s.urdf_path = test::source_path(urdf);
  s.base_link = base;
  s.arm_root = root;
  s.arm_tip = tip;
  s.tool_frame = formats::pose_from_xyzrpy({tool[0], tool[1], tool[2], tool[3], tool[4], tool[5]});
  for (const auto& p : pkg) s.package_path.push_back(test::source_path(p));
  return formats::load_robot(s);
}

double protocol_rate(const formats::RobotModel& robot, int targets,
                     precompute::IkMethod method = precompute::IkMethod::Race) {
  const precompute::NumericIk ik(robot);
  oracles::KdlFk kfk(oracles::kdl_chain_with_tool(robot));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(0, 1);
  const int n = robot.dof();
  int ok = 0;
  std::vector<double> truth(n), q(n);
  precompute::NumericIkOptions opt;  // 1e-5 m, 1e-5 rad
  opt.method = method;
  for (int t = 0; t < targets; ++t) {
    for (int k = 0; k < n; ++k) {
      const auto& j = robot.joints[robot.arm_joints[k]];
      truth[k] = j.lower + (j.upper - j.lower) * U(rng);
    }
    const formats::Pose target = kfk(truth.data());
    for (int k = 0; k < n; ++k) {
      const auto& j = robot.joints[robot.arm_joints[k]];
      q[k] = 0.5 * (j.lower + j.upper);
    }
    std::mt19937_64 stream(1000 + t);
    ik.solve(target, q.data(), stream, opt);
    const formats::Pose got = kfk(q.data());
    const double pe = (got.translation() - target.translation()).norm();
    const double re = Eigen::AngleAxisd(target.linear().transpose() * got.linear()).angle();
    ok += pe <= 1e-5 && re <= 1e-5 && robot.within_limits(q.data(), 0);
  }
  return static_cast<double>(ok) / targets;
}

}  // namespace

TEST(NumericIk, JacobianMatchesFiniteDifferences) {
  const auto robot = load("examples/robots/panda_mobile/panda_torso.urdf", "base_footprint", "base_link", "panda_hand",
                          {0, 0, 0.0934, 0, 0, 0});
  ASSERT_EQ(robot.dof(), 8);
  const precompute::NumericIk ik(robot);
  std::vector<double> q = {0.2, 0.3, -0.5, 0.4, -1.2, 0.3, 1.5, 0.7};
  std::vector<double> J(6 * 8);
  const formats::Pose p0 = ik.tool_and_jacobian(q.data(), J.data());
  for (int k = 0; k < 8; ++k) {
    auto qp = q;
    const double h = 1e-6;
    qp[k] += h;
    const formats::Pose p1 = ik.tool_and_jacobian(qp.data(), nullptr);
    const Eigen::Vector3d dv = (p1.translation() - p0.translation()) / h;
    const Eigen::AngleAxisd aa(p1.linear() * p0.linear().transpose());
    const Eigen::Vector3d dw = aa.axis() * aa.angle() / h;
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(J[6 * k + r], dv[r], 1e-5) << k;
      EXPECT_NEAR(J[6 * k + 3 + r], dw[r], 1e-5) << k;
    }
  }
}

TEST(NumericIk, ProtocolSuccessOnSixToEightJointChains) {
  struct Chain {
    const char* name;
    formats::RobotModel robot;
  };
  std::vector<Chain> chains;
  chains.push_back({"realstyle", load("tests/data/realstyle/youbot_description/urdf/youbot.urdf", "base_footprint", "arm_link_0",
                                      "gripper_palm_link", {0.01, -0.02, 0.08, 0.1, 0.2, 0.3}, {"tests/data/realstyle"})});
  chains.push_back({"panda (7)", load("examples/robots/panda_mobile/panda_mobile.urdf", "base_footprint", "panda_link0",
                                      "panda_hand", {0, 0, 0.0934, 0, 0, 0})});
  chains.push_back({"torso + panda (8)", load("examples/robots/panda_mobile/panda_torso.urdf", "base_footprint", "base_link",
                                              "panda_hand", {0, 0, 0.0934, 0, 0, 0})});
  for (const auto& c : chains) {
    const double rate = protocol_rate(c.robot, 500);
    const double dls = protocol_rate(c.robot, 500, precompute::IkMethod::Dls);
    const double sqp = protocol_rate(c.robot, 500, precompute::IkMethod::Sqp);
    std::printf("%s: %d joints, %.1f %% of 500 protocol targets (damped least squares alone %.1f %%, SQP alone %.1f %%)\n",
                c.name, c.robot.dof(), 100 * rate, 100 * dls, 100 * sqp);
    EXPECT_GE(rate, 0.995) << c.name;
    // Each side of the race is a solver in its own right.
    EXPECT_GE(dls, 0.98) << c.name;
    EXPECT_GE(sqp, 0.98) << c.name;
  }
}

// The reachability map never removes a pose the arm reaches: the tool poses of
// 20,000 random configurations (another seed than the map's) all pass it, and
// so does every pose the full solver solves on a sample around the arm.
TEST(NumericIk, ReachabilityMapKeepsEveryReachablePose) {
  const auto robot = load("examples/robots/panda_mobile/panda_torso.urdf", "base_footprint", "base_link", "panda_hand",
                          {0, 0, 0.0934, 0, 0, 0});
  const precompute::WholeBodyIk ik(robot);
  ASSERT_FALSE(ik.analytic());
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> U(0, 1);
  precompute::ArmConfig q{};
  int kept = 0;
  for (int n = 0; n < 20000; ++n) {
    for (int k = 0; k < robot.dof(); ++k) {
      const auto& j = robot.joints[robot.arm_joints[k]];
      q[k] = j.lower + (j.upper - j.lower) * U(rng);
    }
    kept += ik.may_reach(ik.fk().tool_in_base(q.data()));
  }
  EXPECT_EQ(kept, 20000);
  int solved = 0, solved_kept = 0, skipped = 0;
  for (int n = 0; n < 400; ++n) {
    formats::Pose target = formats::Pose::Identity();
    target.linear() = Eigen::Quaterniond(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized().toRotationMatrix();
    target.translation() = Eigen::Vector3d(2.4 * U(rng) - 1.2, 2.4 * U(rng) - 1.2, 1.8 * U(rng) - 0.2);
    std::vector<precompute::ArmConfig> sols;
    const bool reach = ik.may_reach(target);
    skipped += !reach;
    if (ik.solve_arm(target, sols, static_cast<std::uint64_t>(n)) > 0) {
      ++solved;
      solved_kept += reach;
    }
  }
  EXPECT_EQ(solved_kept, solved);
  EXPECT_GT(skipped, 50);
  std::printf("reachability map: %d of 400 random poses skipped; %d solved, all kept\n", skipped, solved);
}

// At the arm-joint limit (formats::limits::kArmJoints, 16): a chain of 16
// revolute joints solves on the protocol and through WholeBodyIk, whose
// ArmConfig holds exactly that many joints.
TEST(NumericIk, SixteenJointChainAtTheLimit) {
  const int n = static_cast<int>(formats::limits::kArmJoints);
  const std::string dir = test::make_temp_dir("chain16");
  std::string urdf = "<?xml version=\"1.0\"?>\n<robot name=\"chain16\">\n  <link name=\"base_footprint\"/>\n";
  std::string parent = "base_footprint";
  for (int k = 0; k < n; ++k) {
    const std::string child = "l" + std::to_string(k);
    urdf += "  <link name=\"" + child + "\"/>\n  <joint name=\"j" + std::to_string(k) + "\" type=\"revolute\"><parent link=\"" +
            parent + "\"/><child link=\"" + child + "\"/><origin xyz=\"0 0 " + (k ? "0.06" : "0.3") + "\"/><axis xyz=\"" +
            (k % 2 ? "0 1 0" : "0 0 1") + "\"/><limit lower=\"-2\" upper=\"2\" effort=\"1\" velocity=\"1\"/></joint>\n";
    parent = child;
  }
  test::write_text(dir + "/chain16.urdf", urdf + "</robot>\n");
  formats::RobotSpec s;
  s.problem_file = "test";
  s.urdf_path = dir + "/chain16.urdf";
  s.base_link = "base_footprint";
  s.arm_root = "base_footprint";
  s.arm_tip = parent;
  s.tool_frame = formats::pose_from_xyzrpy({0, 0, 0.05, 0, 0, 0});
  const auto robot = formats::load_robot(s);
  ASSERT_EQ(robot.dof(), n);
  const double rate = protocol_rate(robot, 100);
  std::printf("16 joints: %.1f %% of 100 protocol targets\n", 100 * rate);
  EXPECT_GE(rate, 0.95);
  const precompute::WholeBodyIk whole(robot);
  oracles::KdlFk kfk(oracles::kdl_chain_with_tool(robot));
  std::vector<double> truth(n, 0.3);
  const formats::Pose target = kfk(truth.data());
  std::vector<precompute::ArmConfig> sols;
  ASSERT_GT(whole.solve_arm(target, sols, 7), 0);
  for (const auto& q : sols) {
    const formats::Pose got = kfk(q.data());
    EXPECT_LT((got.translation() - target.translation()).norm(), 1e-4);
    EXPECT_TRUE(robot.within_limits(q.data(), 1e-12));
  }
}
