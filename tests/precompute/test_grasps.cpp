// Antipodal grasps on a box and a cylinder: contacts on opposite faces, widths
// inside the opening, counts equal to the analytic expectation at the spacing,
// and every kept grasp's gripper free of the part (FCL as the oracle).
#include <gtest/gtest.h>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/narrowphase/collision.h>

#include <cmath>

#include "formats/problem.hpp"
#include "precompute/grasps.hpp"
#include "testutil.hpp"

using namespace teamgrasp;
using namespace teamgrasp::precompute;
using formats::Pose;

namespace {

// Two thin fingers and no palm: nothing but the pads can reject a grasp.
GripperModel thin_fingers() {
  GripperModel g;
  g.opening_ref = 0.0;
  for (int side : {1, -1}) {
    Obb f;
    f.c = Eigen::Vector3d(0, side * 0.001, -0.01);
    f.h = Eigen::Vector3d(0.002, 0.001, 0.01);
    g.fingers.push_back(f);
    g.finger_axis.push_back(Eigen::Vector3d(0, side, 0));
  }
  g.pad_tolerance = 1e-3;
  return g;
}

int cells(double len, double s) { return std::max(1, static_cast<int>(std::ceil(len / s - 1e-9))); }

TEST(Grasps, BoxCountsAndContacts) {
  formats::Part box;
  box.name = "box";
  const Eigen::Vector3d size(0.03, 0.04, 0.2);
  box.shapes.push_back(formats::Shape::box(size, Pose::Identity()));
  GraspOptions opt;
  opt.spacing = 0.01;
  opt.approach_step_deg = 30;
  opt.opening_min = 0.005;
  opt.opening_max = 0.065;
  GraspStats st;
  const auto grasps = find_grasps(box, thin_fingers(), opt, &st);
  // Samples: a grid per face.
  const int nx = cells(size.x(), 0.01), ny = cells(size.y(), 0.01), nz = cells(size.z(), 0.01);
  EXPECT_EQ(st.samples, static_cast<std::size_t>(2 * (ny * nz + nx * nz + nx * ny)));
  // Antipodal within the opening: the x and y faces (0.03 and 0.04 apart); the z faces are 0.2 apart.
  const std::size_t valid = 2 * (ny * nz + nx * nz);
  EXPECT_EQ(st.samples - st.width_rejected - st.friction_rejected, valid);
  EXPECT_EQ(st.width_rejected, static_cast<std::size_t>(2 * nx * ny));
  // With thin fingers every approach direction survives: grasps = valid x 12.
  EXPECT_EQ(grasps.size(), valid * 12);
  for (const auto& g : grasps) {
    const Eigen::Vector3d y = g.pose.linear().col(1);
    const Eigen::Vector3d p = g.pose.translation() - 0.5 * g.width * y, q = g.pose.translation() + 0.5 * g.width * y;
    // Both contacts on the surface, on opposite faces (the jaw axis is a face normal).
    int axis = -1;
    for (int k = 0; k < 3; ++k)
      if (std::abs(std::abs(y[k]) - 1) < 1e-9) axis = k;
    ASSERT_GE(axis, 0) << "jaw axis is not a face normal";
    EXPECT_NEAR(std::abs(p[axis]), 0.5 * size[axis], 1e-5);
    EXPECT_NEAR(std::abs(q[axis]), 0.5 * size[axis], 1e-5);
    EXPECT_LT(p[axis] * q[axis], 0);
    EXPECT_NEAR(g.width, size[axis], 1e-5);
    EXPECT_GE(g.width, opt.opening_min);
    EXPECT_LE(g.width, opt.opening_max);
    EXPECT_GT(g.quality, 0);
    EXPECT_LE(g.quality, 1);
    // A right-handed frame with z orthogonal to the jaw axis.
    EXPECT_NEAR(g.pose.linear().determinant(), 1, 1e-12);
  }
}

TEST(Grasps, CylinderCountsAndContacts) {
  formats::Part cyl;
  cyl.name = "cyl";
  cyl.shapes.push_back(formats::Shape::cylinder(0.01, 0.05, Pose::Identity()));
  GraspOptions opt;
  opt.spacing = 0.01;
  opt.approach_step_deg = 30;
  opt.opening_min = 0.005;
  opt.opening_max = 0.065;
  GraspStats st;
  const auto grasps = find_grasps(cyl, thin_fingers(), opt, &st);
  // Side: ceil(L/s) rings x max(12, ceil(2 pi r / s)) around; caps: one ring of
  // ceil(2 pi (r/2) / s) samples each.
  const int side = cells(0.05, 0.01) * std::max(12, cells(2 * M_PI * 0.01, 0.01));
  const int caps = 2 * cells(2 * M_PI * 0.005, 0.01);
  EXPECT_EQ(st.samples, static_cast<std::size_t>(side + caps));
  EXPECT_EQ(grasps.size(), static_cast<std::size_t>((side + caps) * 12));
  std::size_t across = 0, along = 0;
  for (const auto& g : grasps) {
    const Eigen::Vector3d y = g.pose.linear().col(1);
    const Eigen::Vector3d p = g.pose.translation() - 0.5 * g.width * y, q = g.pose.translation() + 0.5 * g.width * y;
    if (std::abs(y.z()) > 1 - 1e-9) {  // end to end
      ++along;
      EXPECT_NEAR(g.width, 0.05, 1e-5);
      EXPECT_NEAR(std::abs(p.z()), 0.025, 1e-5);
      EXPECT_NEAR(std::abs(q.z()), 0.025, 1e-5);
    } else {  // across the diameter: the sample on the true surface, the exit on the
      ++across;  // circumscribed 24-gon (at most 1/cos(7.5 deg) - 1 = 0.86 % further out)
      EXPECT_NEAR(std::abs(y.z()), 0, 1e-9);
      EXPECT_NEAR(p.head<2>().norm(), 0.01, 1e-6);
      EXPECT_GE(q.head<2>().norm(), 0.01 - 1e-6);
      EXPECT_LE(q.head<2>().norm(), 0.01 / std::cos(M_PI / 24) + 1e-6);
      EXPECT_LT(p.head<2>().dot(q.head<2>()), 0);
    }
  }
  EXPECT_EQ(across, static_cast<std::size_t>(side * 12));
  EXPECT_EQ(along, static_cast<std::size_t>(caps * 12));
}

TEST(Grasps, WidthOutsideOpeningIsRejected) {
  formats::Part box;
  box.shapes.push_back(formats::Shape::box({0.1, 0.1, 0.1}, Pose::Identity()));
  GraspOptions opt;
  opt.opening_min = 0.005;
  opt.opening_max = 0.065;
  GraspStats st;
  EXPECT_TRUE(find_grasps(box, thin_fingers(), opt, &st).empty());
  EXPECT_EQ(st.width_rejected, st.samples);
}

std::unique_ptr<fcl::CollisionObjectd> fcl_box(const Obb& b) {
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = b.R;
  T.translation() = b.c;
  return std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(2 * b.h.x(), 2 * b.h.y(), 2 * b.h.z()), T);
}

TEST(Grasps, RealGripperIsFreeOfThePartByFcl) {
  // The youBot gripper on the chair's seat: every kept grasp has its palm
  // clear of the part and its fingers clear beyond the pad tolerance.
  const auto pb = formats::load_problem(teamgrasp::test::source_path("examples/chair/problem.json"));
  const GripperModel gripper = make_gripper_model(pb.robot, 1e-3);
  ASSERT_FALSE(gripper.palm.empty());
  ASSERT_EQ(gripper.fingers.size(), 2u);
  for (const char* name : {"seat", "screw_1", "left_side"}) {
    const auto& part = pb.parts[pb.find_part(name)];
    GraspOptions opt;
    opt.spacing = 0.02;
    opt.approach_step_deg = 30;
    opt.opening_min = pb.robot.opening_min;
    opt.opening_max = pb.robot.opening_max;
    GraspStats st;
    const auto grasps = find_grasps(part, gripper, opt, &st);
    EXPECT_GT(grasps.size(), 0u) << name;
    EXPECT_GT(st.penetration_rejected, 0u) << name;
    std::vector<std::unique_ptr<fcl::CollisionObjectd>> part_objs;
    for (const auto& s : part.shapes) {
      fcl::Transform3d T(s.pose.matrix());
      if (s.kind == formats::Shape::Kind::Box)
        part_objs.push_back(std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z()), T));
      else
        part_objs.push_back(std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Cylinderd>(s.radius, s.length), T));
    }
    std::size_t bad = 0;
    for (const auto& g : grasps) {
      std::vector<Obb> boxes;
      for (const auto& b : gripper.palm) boxes.push_back(b.transformed(g.pose));
      for (const auto& b : gripper.fingers_at(g.width)) boxes.push_back(b.inflated(-gripper.pad_tolerance).transformed(g.pose));
      for (const auto& b : boxes) {
        auto ob = fcl_box(b);
        for (const auto& po : part_objs) {
          fcl::CollisionRequestd req;
          fcl::CollisionResultd out;
          fcl::collide(ob.get(), po.get(), req, out);
          bad += out.isCollision();
        }
      }
    }
    EXPECT_EQ(bad, 0u) << name;
  }
}

// Grasps are per (type, part): the stock youBot gripper (23 mm) of the mixed
// chair finds none on the sides (25-30 mm rails and legs) or the seat, some on
// the 20 mm back and the screws; the long-stroke one finds some on each.
TEST(Grasps, PerTypeGrippersOfTheMixedChair) {
  const auto pb = formats::load_problem(teamgrasp::test::source_path("examples/chair_mixed/problem.json"));
  ASSERT_EQ(pb.types.size(), 2u);
  for (std::size_t t = 0; t < pb.types.size(); ++t) {
    const auto& robot = pb.types[t].model;
    const GripperModel gripper = make_gripper_model(robot, 1e-3);
    GraspOptions opt;
    opt.spacing = 0.025;
    opt.approach_step_deg = 30;
    opt.opening_min = robot.opening_min;
    opt.opening_max = robot.opening_max;
    for (const auto& part : pb.parts) {
      const auto grasps = find_grasps(part, gripper, opt);
      for (const auto& g : grasps) {
        EXPECT_GE(g.width, robot.opening_min);
        EXPECT_LE(g.width, robot.opening_max);
      }
      const bool wide = part.name == "left_side" || part.name == "right_side" || part.name == "seat";
      if (t == 1 && wide) EXPECT_TRUE(grasps.empty()) << pb.types[t].name << " on " << part.name;
      else EXPECT_FALSE(grasps.empty()) << pb.types[t].name << " on " << part.name;
    }
  }
}

}  // namespace
