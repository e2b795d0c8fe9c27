#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "planner/bitset.hpp"

using teamgrasp::planner::Bitset;

TEST(Bitset, AgainstVectorBool) {
  std::mt19937 rng(7);
  for (std::size_t n : {1u, 63u, 64u, 65u, 130u, 1000u}) {
    Bitset a(n), b(n);
    std::vector<bool> ra(n), rb(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (rng() % 3 == 0) { a.set(i); ra[i] = true; }
      if (rng() % 2 == 0) { b.set(i); rb[i] = true; }
    }
    std::size_t expect = 0;
    for (std::size_t i = 0; i < n; ++i) expect += ra[i] && rb[i];
    const bool any = a.and_with(b);
    EXPECT_EQ(a.count(), expect);
    EXPECT_EQ(any, expect > 0);
    std::size_t seen = 0;
    for (std::size_t i = a.find_first(); i < n; i = a.find_next(i + 1)) {
      EXPECT_TRUE(ra[i] && rb[i]);
      ++seen;
    }
    EXPECT_EQ(seen, expect);
  }
}

TEST(Bitset, PaddingStaysClear) {
  Bitset a(70, true);
  EXPECT_EQ(a.count(), 70u);
  EXPECT_EQ(a.find_next(70), 70u);
  a.reset(69);
  EXPECT_EQ(a.to_string().substr(66), "1110");
  a.reset_all();
  EXPECT_TRUE(a.none());
}
