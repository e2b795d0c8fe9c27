// The pair tables against FCL on the true geometry, every value pair of the
// coarse chair cache (172,800 pairs): no pair marked compatible collides; the
// share marked incompatible that FCL finds free stays under 1 %.
#include <gtest/gtest.h>


#include <cstdio>

#include "formats/cache.hpp"
#include "formats/problem.hpp"
#include "oracles.hpp"
#include "precompute/chair_cache.hpp"
#include "precompute/kinematics.hpp"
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

}  // namespace
