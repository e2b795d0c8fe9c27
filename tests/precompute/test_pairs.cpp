// The pair tables against FCL on the true geometry, every value pair of the
// coarse chair cache (172,800 pairs): no pair marked compatible collides; the
// share marked incompatible that FCL finds free stays under 1 %.
#include <gtest/gtest.h>


#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "formats/cache.hpp"
#include "formats/problem.hpp"
#include "oracles.hpp"
#include "precompute/chair_cache.hpp"
#include "precompute/kinematics.hpp"
#include "precompute/pairs.hpp"
#include "precompute/pipeline.hpp"
#include "testutil.hpp"

using namespace teamgrasp;
using formats::Pose;
using S = formats::cache::Section;

namespace {

TEST(PairTables, AgainstFclOnEveryValuePair) {
  const auto pb = formats::load_problem(teamgrasp::test::source_path("examples/chair/problem.json"));
  const auto r = formats::CacheReader::open(teamgrasp::test::coarse_chair_cache());
  const auto vars = r.array<formats::cache::VariableRecord>(S::Variables);
  const auto base = r.array<double>(S::ValueBase);
  const auto joints = r.array<double>(S::ValueJoints);
  const auto opening = r.array<double>(S::ValueOpening);
  const std::size_t N = opening.size();
  std::vector<oracles::FclRobot> robots;
  for (std::size_t i = 0; i < N; ++i)
    robots.push_back(oracles::fcl_robot(
        pb.robot, precompute::link_poses(pb.robot, base[i], base[N + i], base[2 * N + i], &joints[5 * i], opening[i])));
  const auto h = r.at<formats::cache::PairTablesHeader>(S::PairTables, 0, 1)[0];
  ASSERT_EQ(h.table_count, 12u);
  const auto recs = r.at<formats::cache::PairTableRecord>(S::PairTables, 64, h.table_count);
  std::uint64_t pairs = 0, wrong = 0, incompatible = 0, incompatible_free = 0;
  for (const auto& t : recs) {
    const auto ab = r.at<std::uint64_t>(S::PairTables, t.ab_offset, std::uint64_t{t.rows} * t.row_words);
    const auto ba = r.at<std::uint64_t>(S::PairTables, t.ba_offset, std::uint64_t{t.cols} * t.col_words);
    ASSERT_EQ(t.row_words % 8, 0u);
    ASSERT_EQ(t.ab_offset % 64, 0u);
    const auto fa = vars[t.var_a].first_value, fb = vars[t.var_b].first_value;
    std::uint64_t compatible = 0;
    for (std::uint32_t i = 0; i < t.rows; ++i)
      for (std::uint32_t j = 0; j < t.cols; ++j) {
        const bool bit = (ab[i * t.row_words + j / 64] >> (j % 64)) & 1u;
        const bool bit_t = (ba[j * t.col_words + i / 64] >> (i % 64)) & 1u;
        ASSERT_EQ(bit, bit_t) << "transpose differs at " << i << ", " << j;
        compatible += bit;
        const bool collide = robots[fa + i].collides(robots[fb + j]);
        ++pairs;
        if (bit && collide) {
          ++wrong;
          if (wrong < 4) ADD_FAILURE() << "marked compatible but FCL finds a collision: table " << t.var_a << "x" << t.var_b << " (" << i << ", " << j << ")";
        }
        if (!bit) {
          ++incompatible;
          incompatible_free += !collide;
        }
      }
    EXPECT_EQ(compatible, t.compatible);
    // Padding bits stay clear.
    for (std::uint32_t i = 0; i < t.rows; ++i)
      for (std::uint32_t j = t.cols; j < t.row_words * 64; ++j)
        ASSERT_FALSE((ab[i * t.row_words + j / 64] >> (j % 64)) & 1u);
  }
  const double fraction = incompatible ? static_cast<double>(incompatible_free) / incompatible : 0;
  std::printf("pair tables vs FCL: %llu pairs, %llu marked compatible but colliding, %llu of %llu incompatible are free (%.3f %%)\n",
              static_cast<unsigned long long>(pairs), static_cast<unsigned long long>(wrong),
              static_cast<unsigned long long>(incompatible_free), static_cast<unsigned long long>(incompatible), 100 * fraction);
  RecordProperty("incompatible_but_free_fraction", std::to_string(fraction));
  EXPECT_GE(pairs, 100000u);
  EXPECT_EQ(wrong, 0u);
  EXPECT_LT(fraction, 0.01);
}

TEST(TransferKeys, MatchEqualGraspsInConstantTime) {
  const auto r = formats::CacheReader::open(teamgrasp::test::coarse_chair_cache());
  const auto vars = r.array<formats::cache::VariableRecord>(S::Variables);
  const auto vgrasp = r.array<std::uint32_t>(S::ValueGrasp);
  const auto h = r.at<formats::cache::TransferKeysHeader>(S::TransferKeys, 0, 1)[0];
  ASSERT_EQ(h.variable_count, 10u);
  ASSERT_EQ(h.link_count, 6u);  // 3 producer variables for each of the 2 transfers
  const auto idx = r.at<formats::cache::KeyIndexRecord>(S::TransferKeys, 64, h.variable_count);
  const auto links = r.at<formats::cache::TransferLinkRecord>(S::TransferKeys, 64 + 32 * h.variable_count, h.link_count);
  for (std::uint32_t v = 0; v < h.variable_count; ++v) {
    const auto keys = r.at<std::uint32_t>(S::TransferKeys, idx[v].keys_offset, idx[v].key_count);
    const auto ranges = r.at<std::uint32_t>(S::TransferKeys, idx[v].ranges_offset, idx[v].key_count + 1);
    EXPECT_EQ(ranges[idx[v].key_count], vars[v].value_count);
    for (std::uint32_t k = 0; k < idx[v].key_count; ++k)
      for (std::uint32_t i = ranges[k]; i < ranges[k + 1]; ++i) EXPECT_EQ(vgrasp[vars[v].first_value + i], keys[k]);
  }
  std::size_t matches = 0;
  for (const auto& l : links) {
    const auto& pv = vars[l.producer_variable];
    const auto& cv = vars[l.consumer_variable];
    const auto first = r.at<std::uint32_t>(S::TransferKeys, l.first_offset, pv.value_count);
    const auto count = r.at<std::uint32_t>(S::TransferKeys, l.count_offset, pv.value_count);
    for (std::uint64_t i = 0; i < pv.value_count; ++i) {
      const std::uint32_t g = vgrasp[pv.first_value + i];
      std::uint32_t brute = 0;
      for (std::uint64_t j = 0; j < cv.value_count; ++j) brute += vgrasp[cv.first_value + j] == g;
      EXPECT_EQ(count[i], brute);
      for (std::uint32_t j = first[i]; j < first[i] + count[i]; ++j) EXPECT_EQ(vgrasp[cv.first_value + j], g);
      matches += count[i] > 0;
    }
  }
  // The shared grasp priority makes transfers possible: some producer values
  // have a consumer value with the same grasp.
  EXPECT_GT(matches, 0u);
}

// The mixed team (examples/chair_mixed): two youBot types with different
// grippers and payloads.
TEST(MixedTeam, GraspIdsAreTypeMajorAndValuesOfATypeContiguous) {
  const auto pb = formats::load_problem(teamgrasp::test::source_path("examples/chair_mixed/problem.json"));
  const auto r = formats::CacheReader::open(teamgrasp::test::coarse_chair_mixed_cache());
  EXPECT_EQ(r.meta("type_count"), "2");
  EXPECT_EQ(r.meta("robot_count"), "4");
  EXPECT_EQ(r.meta("joint_stride"), "5");
  EXPECT_EQ(r.meta("type.0.name"), "youbot_long");
  EXPECT_EQ(r.meta("type.1.name"), "youbot_std");
  EXPECT_EQ(r.meta("type.1.count"), "2");
  EXPECT_EQ(r.meta("type.1.first_index"), "2");
  EXPECT_EQ(r.meta("type.1.dof"), "5");
  EXPECT_EQ(r.meta("type.1.joint_names"), "arm_joint_1,arm_joint_2,arm_joint_3,arm_joint_4,arm_joint_5");
  EXPECT_EQ(r.meta("type.1.payload"), "0.5");
  EXPECT_EQ(r.meta("type.1.model"), pb.types[1].model.urdf_path);
  EXPECT_EQ(r.meta("dof"), "");  // removed in version 2
  EXPECT_EQ(r.meta("joint_names"), "");
  const auto gtype = r.array<std::uint32_t>(S::GraspType);
  const auto gpart = r.array<std::uint32_t>(S::GraspPart);
  ASSERT_EQ(gtype.size(), gpart.size());
  // Type-major: all grasps of type 0 in part order, then type 1.
  for (std::size_t g = 1; g < gtype.size(); ++g) {
    ASSERT_LE(gtype[g - 1], gtype[g]) << g;
    if (gtype[g - 1] == gtype[g]) {
      ASSERT_LE(gpart[g - 1], gpart[g]) << g;
    }
  }
  ASSERT_EQ(gtype.back(), 1u);
  const auto vars = r.array<formats::cache::VariableRecord>(S::Variables);
  const auto vgrasp = r.array<std::uint32_t>(S::ValueGrasp);
  const auto vpart = r.array<std::uint32_t>(S::ValuePart);
  std::size_t std_values = 0;
  for (std::size_t v = 0; v < vars.size(); ++v) {
    const auto& var = vars[v];
    const std::string& in = pb.operations[var.operation].inputs[var.input];
    std::uint32_t prev = 0;
    std::size_t of_std = 0;
    for (std::uint64_t i = 0; i < var.value_count; ++i) {
      const std::uint32_t g = vgrasp[var.first_value + i];
      ASSERT_EQ(gpart[g], vpart[var.first_value + i]);
      const std::uint32_t t = gtype[g];
      ASSERT_GE(t, prev) << "values of one type not contiguous in " << r.meta("variable." + std::to_string(v));
      prev = t;
      of_std += t == 1;
    }
    std_values += of_std;
    // The standard gripper (23 mm) fits neither the sides (25-30 mm) nor the
    // seat, and its payload (0.5 kg) excludes the seat and A1, A2.
    if (in == "left_side" || in == "right_side" || in == "seat" || in == "A1" || in == "A2") {
      EXPECT_EQ(of_std, 0u) << in;
    } else {
      EXPECT_GT(of_std, 0u) << in;  // the back and the screws: both types
    }
    if (in == "back" || in.rfind("screw", 0) == 0) {
      EXPECT_LT(of_std, var.value_count) << in;
    }
  }
  EXPECT_GT(std_values, 0u);
}

TEST(MixedTeam, PairBitsAgreeWithFclOnBothModels) {
  const auto pb = formats::load_problem(teamgrasp::test::source_path("examples/chair_mixed/problem.json"));
  ASSERT_EQ(pb.types.size(), 2u);
  const auto r = formats::CacheReader::open(teamgrasp::test::coarse_chair_mixed_cache());
  const int stride = std::stoi(r.meta("joint_stride"));
  const auto vars = r.array<formats::cache::VariableRecord>(S::Variables);
  const auto base = r.array<double>(S::ValueBase);
  const auto joints = r.array<double>(S::ValueJoints);
  const auto opening = r.array<double>(S::ValueOpening);
  const auto vgrasp = r.array<std::uint32_t>(S::ValueGrasp);
  const auto gtype = r.array<std::uint32_t>(S::GraspType);
  const std::size_t N = opening.size();
  ASSERT_EQ(joints.size(), N * stride);
  std::vector<oracles::FclRobot> robots;
  std::vector<int> type_of(N);
  for (std::size_t i = 0; i < N; ++i) {
    type_of[i] = static_cast<int>(gtype[vgrasp[i]]);
    const auto& model = pb.types[type_of[i]].model;
    robots.push_back(oracles::fcl_robot(
        model, precompute::link_poses(model, base[i], base[N + i], base[2 * N + i], &joints[stride * i], opening[i])));
  }
  const auto h = r.at<formats::cache::PairTablesHeader>(S::PairTables, 0, 1)[0];
  ASSERT_EQ(h.table_count, 12u);
  const auto recs = r.at<formats::cache::PairTableRecord>(S::PairTables, 64, h.table_count);
  std::uint64_t pairs = 0, unsafe = 0, mixed_pairs = 0, incompatible = 0, incompatible_free = 0;
  for (const auto& t : recs) {
    const auto ab = r.at<std::uint64_t>(S::PairTables, t.ab_offset, std::uint64_t{t.rows} * t.row_words);
    const auto fa = vars[t.var_a].first_value, fb = vars[t.var_b].first_value;
    for (std::uint32_t i = 0; i < t.rows; ++i)
      for (std::uint32_t j = 0; j < t.cols; ++j) {
        const bool bit = (ab[i * t.row_words + j / 64] >> (j % 64)) & 1u;
        const bool collide = robots[fa + i].collides(robots[fb + j]);
        ++pairs;
        mixed_pairs += type_of[fa + i] != type_of[fb + j];
        if (bit && collide && ++unsafe < 4)
          ADD_FAILURE() << "marked compatible but FCL finds a collision: table " << t.var_a << "x" << t.var_b << " ("
                        << i << ", " << j << "), types " << type_of[fa + i] << ", " << type_of[fb + j];
        if (!bit) {
          ++incompatible;
          incompatible_free += !collide;
        }
      }
  }
  std::printf("mixed pair tables vs FCL: %llu pairs (%llu between types), %llu unsafe, %llu of %llu incompatible are free\n",
              static_cast<unsigned long long>(pairs), static_cast<unsigned long long>(mixed_pairs),
              static_cast<unsigned long long>(unsafe), static_cast<unsigned long long>(incompatible_free),
              static_cast<unsigned long long>(incompatible));
  EXPECT_EQ(unsafe, 0u);
  EXPECT_GT(mixed_pairs, 10000u);
  EXPECT_LT(incompatible ? static_cast<double>(incompatible_free) / incompatible : 0.0, 0.01);
}

// One box layout for both types, padded with empty boxes: a type with fewer
// boxes (here a model without its fingers' boxes) still tests exactly.
TEST(MixedTeam, PaddedBoxLayoutIsExact) {
  const auto pb = formats::load_problem(teamgrasp::test::source_path("examples/chair_mixed/problem.json"));
  const auto& full = pb.types[0].model;
  formats::RobotModel fewer = pb.types[1].model;
  for (int f : fewer.finger_joints) fewer.links[fewer.joints[f].child_link].collisions.clear();
  const precompute::RobotShapes sf = precompute::make_robot_shapes(full), sl = precompute::make_robot_shapes(fewer);
  ASSERT_LT(sl.boxes.size(), sf.boxes.size());
  precompute::VariableValues a, b;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<> U(0, 1);
  const int n = 300;
  for (auto* v : {&a, &b})
    for (int i = 0; i < n; ++i) {
      v->x.push_back(0.9 * U(rng));
      v->y.push_back(0.9 * U(rng));
      v->yaw.push_back(2 * M_PI * U(rng));
      v->type.push_back(static_cast<std::uint32_t>(i % 2));
      for (int k = 0; k < 5; ++k) {
        const auto& j = full.joints[full.arm_joints[k]];
        v->joints.push_back(j.lower + (j.upper - j.lower) * U(rng));
      }
      v->opening.push_back(0.01);
      v->part.push_back(0);
      v->grasp.push_back(0);
      v->quality.push_back(1);
    }
  const auto ga = precompute::make_value_geometry({&full, &fewer}, {&sf, &sl}, a, 5, 0);
  const auto gb = precompute::make_value_geometry({&full, &fewer}, {&sf, &sl}, b, 5, 0);
  EXPECT_EQ(ga.boxes, sf.boxes.size());
  std::size_t unsafe = 0, colliding = 0;
  for (int i = 0; i < n; ++i) {
    const auto& mi = a.type[i] ? fewer : full;
    const auto ri = oracles::fcl_robot(mi, precompute::link_poses(mi, a.x[i], a.y[i], a.yaw[i], &a.joints[5 * i], 0.01));
    for (int j = 0; j < n; ++j) {
      const auto& mj = b.type[j] ? fewer : full;
      const auto rj = oracles::fcl_robot(mj, precompute::link_poses(mj, b.x[j], b.y[j], b.yaw[j], &b.joints[5 * j], 0.01));
      const bool fcl = ri.collides(rj);
      colliding += fcl;
      unsafe += fcl && !precompute::values_collide(ga, i, gb, j);
    }
  }
  EXPECT_GT(colliding, 100u);
  EXPECT_EQ(unsafe, 0u);
}

}  // namespace
