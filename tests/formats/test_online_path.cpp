// What the online `teamgrasp plan` does to be fast, checked for what it must
// not change: the checksum's AVX2 build gives the values of Debian's
// libxxhash (a separate build, linked here as the oracle) and of the portable
// build; a plan written without --sync is the
// same file as one flushed to disk, and --timings reports every stage.
#include <gtest/gtest.h>
#include <xxhash.h>  // libxxhash.so: the oracle (the library's own copy is inlined under other names)

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "formats/cache.hpp"
#include "precompute/chair_cache.hpp"
#include "testutil.hpp"

namespace fs = std::filesystem;
using namespace teamgrasp::formats;
using teamgrasp::test::run_cli;

namespace {

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

TEST(Checksum, MatchesLibxxhashAndThePortableBuild) {
  std::mt19937_64 rng(7);
  std::vector<unsigned char> buf((std::size_t{3} << 20) + 77);
  for (auto& c : buf) c = static_cast<unsigned char>(rng());
  // Every length around the short/long boundaries of XXH3 and of the
  // dispatch (1 kB), then long ones up to 3 MB, at offsets that misalign.
  std::vector<std::size_t> sizes;
  for (std::size_t n = 0; n <= 2100; ++n) sizes.push_back(n);
  for (std::size_t n : {std::size_t{4095}, std::size_t{4096}, std::size_t{4097}, std::size_t{65539}, std::size_t{1} << 20, buf.size() - 5})
    sizes.push_back(n);
  int compared = 0;
  for (std::size_t n : sizes)
    for (std::size_t off : {std::size_t{0}, std::size_t{1}, std::size_t{5}})
      for (std::uint64_t seed : {std::uint64_t{0}, std::uint64_t{0x9e3779b97f4a7c15ULL}}) {
        if (off + n > buf.size()) continue;
        const std::uint64_t want = XXH3_64bits_withSeed(buf.data() + off, n, seed);
        ASSERT_EQ(cache::checksum(buf.data() + off, n, seed), want) << "length " << n << " offset " << off;
        ASSERT_EQ(cache::checksum_portable(buf.data() + off, n, seed), want) << "length " << n;
        ++compared;
      }
  EXPECT_GT(compared, 12000);
  // The published value for the empty input (xxHash's test vectors).
  EXPECT_EQ(cache::checksum(nullptr, 0, 0), 0x2D06800538D394C2ULL);
}

TEST(PlanCommand, WithoutSyncTheSameFileAndTimingsForEveryStage) {
  const std::string& cache = teamgrasp::test::coarse_chair_cache();
  const std::string dir = teamgrasp::test::make_temp_dir("online_path");
  const auto plain = run_cli("plan " + cache + " -o " + dir + "/plain.json --algorithm exact --timings");
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const auto synced = run_cli("plan " + cache + " -o " + dir + "/synced.json --algorithm exact --sync");
  ASSERT_EQ(synced.exit_code, 0) << synced.output;
  EXPECT_NE(synced.output.find("(flushed to disk, and its folder)"), std::string::npos) << synced.output;
  std::string a = slurp(dir + "/plain.json"), b = slurp(dir + "/synced.json");
  ASSERT_FALSE(a.empty());
  // The files differ only in their measured times.
  auto no_times = [](std::string s) {
    std::istringstream in(s);
    std::string line, out;
    while (std::getline(in, line))
      if (line.find("\"seconds\"") == std::string::npos && line.find("\"time") == std::string::npos &&
          line.find("\"t\"") == std::string::npos && line.find("_s\"") == std::string::npos)
        out += line + "\n";
    return out;
  };
  EXPECT_EQ(no_times(a), no_times(b));
  // The Planner opens the cache and builds its tables in one step, and
  // hands out the plan decoded: three stages.
  for (const char* stage : {"timings    load and tables ", " ms, search and plan file ", " ms, write ",
                            " ms from the start of the command"})
    EXPECT_NE(plain.output.find(stage), std::string::npos) << stage << "\n" << plain.output;
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}
