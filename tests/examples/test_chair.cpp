// The chair makes physical sense, checked with FCL as an independent oracle:
// no two parts interpenetrate, the inputs of every operation touch where they
// are fastened, and every operation holds its assembly above the floor.
#include <gtest/gtest.h>


#include <memory>

#include "formats/problem.hpp"
#include "oracles.hpp"
#include "testutil.hpp"

using namespace teamgrasp::formats;

namespace {

bool collide(const Part& a, const Pose& pa, const Part& b, const Pose& pb, double delta) {
  // Shapes grown (delta > 0) or shrunk (delta < 0) on every side.
  for (const auto& sa : a.shapes)
    for (const auto& sb : b.shapes)
      if (teamgrasp::oracles::fcl_collide(*teamgrasp::oracles::fcl_object(sa, pa, -delta),
                                          *teamgrasp::oracles::fcl_object(sb, pb, -delta)))
        return true;
  return false;
}

class Chair : public ::testing::Test {
 protected:
  Problem pb = load_problem(teamgrasp::test::source_path("examples/chair/problem.json"));
};

TEST_F(Chair, NoTwoPartsInterpenetrate) {
  const auto parts = pb.output_parts(2);
  for (std::size_t i = 0; i < parts.size(); ++i)
    for (std::size_t j = i + 1; j < parts.size(); ++j)
      EXPECT_FALSE(collide(pb.parts[parts[i].part], parts[i].pose, pb.parts[parts[j].part], parts[j].pose, -1e-4))
          << pb.parts[parts[i].part].name << " and " << pb.parts[parts[j].part].name << " interpenetrate";
}

TEST_F(Chair, InputsTouchWhereFastened) {
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    const auto& op = pb.operations[o];
    // Every input touches (within 0.1 mm) some other input of its operation.
    for (std::size_t a = 0; a < op.inputs.size(); ++a) {
      bool touches = false;
      for (std::size_t b = 0; b < op.inputs.size() && !touches; ++b) {
        if (a == b) continue;
        for (const auto& pa : pb.input_parts(o, a))
          for (const auto& pbp : pb.input_parts(o, b))
            touches = touches || collide(pb.parts[pa.part], pa.pose, pb.parts[pbp.part], pbp.pose, 1e-4);
      }
      EXPECT_TRUE(touches) << op.name << ": input " << op.inputs[a] << " touches no other input";
    }
  }
  // Each screw sits where it is driven: screws 1 and 3 against a rear leg,
  // screws 2 and 4 on the seat, above a seat rail of a side.
  auto touching = [&](const char* a, const char* b) {
    const auto parts = pb.output_parts(2);
    for (const auto& p : parts)
      for (const auto& q : parts)
        if (pb.parts[p.part].name == a && pb.parts[q.part].name == b &&
            collide(pb.parts[p.part], p.pose, pb.parts[q.part], q.pose, 1e-4))
          return true;
    return false;
  };
  EXPECT_TRUE(touching("screw_1", "left_side"));
  EXPECT_TRUE(touching("screw_3", "right_side"));
  EXPECT_TRUE(touching("screw_2", "seat"));
  EXPECT_TRUE(touching("screw_4", "seat"));
  EXPECT_TRUE(touching("seat", "left_side"));
  EXPECT_TRUE(touching("seat", "right_side"));
  EXPECT_TRUE(touching("back", "left_side"));
  EXPECT_TRUE(touching("back", "right_side"));
}

TEST_F(Chair, EveryOperationAboveTheFloor) {
  for (std::size_t o = 0; o < pb.operations.size(); ++o)
    for (const auto& p : pb.output_parts(o))
      for (const auto& s : pb.parts[p.part].shapes) {
        Shape placed = s;
        placed.pose = pb.operations[o].pose * p.pose * s.pose;
        Eigen::Vector3d lo, hi;
        shape_bounds(placed, lo, hi);
        EXPECT_GT(lo.z(), 0.0) << pb.operations[o].name << ": " << pb.parts[p.part].name;
      }
}

TEST_F(Chair, PartSizesAreTheSundvikFigures) {
  const auto& back = pb.parts[pb.find_part("back")].shapes[0].size;
  EXPECT_DOUBLE_EQ(back.x() * back.y() * back.z(), 0.200 * 0.175 * 0.020);
  const auto& seat = pb.parts[pb.find_part("seat")].shapes[0].size;
  EXPECT_DOUBLE_EQ(seat.x() * seat.y() * seat.z(), 0.290 * 0.280 * 0.060);
  const auto& screw = pb.parts[pb.find_part("screw_1")].shapes[0];
  EXPECT_DOUBLE_EQ(screw.radius, 0.005);
  EXPECT_DOUBLE_EQ(screw.length, 0.050);
}

}  // namespace
