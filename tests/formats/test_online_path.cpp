// What the online `teamgrasp plan` does to be fast, checked for what it must
// not change: the checksum's AVX2 build gives the values of Debian's
// libxxhash (a separate build, linked here as the oracle) and of the portable
// build; the heap on huge pages still allocates correctly (and is on huge
// pages where the kernel gives them); a plan written without --sync is the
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
#include "formats/huge_pages.hpp"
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

// The kernel's transparent huge page mode: "always", "madvise" or "never".
std::string thp_mode() {
  const std::string s = slurp("/sys/kernel/mm/transparent_hugepage/enabled");
  const auto a = s.find('['), b = s.find(']');
  return a == std::string::npos || b == std::string::npos ? "" : s.substr(a + 1, b - a - 1);
}

// AnonHugePages of the mappings named [heap] in /proc/self/smaps, in kB.
long heap_huge_kb() {
  std::ifstream in("/proc/self/smaps");
  std::string line;
  bool heap = false;
  long kb = 0;
  while (std::getline(in, line)) {
    if (line.find(" rw-p ") != std::string::npos || line.find(" r--p ") != std::string::npos ||
        line.find(" r-xp ") != std::string::npos || line.find(" ---p ") != std::string::npos)
      heap = line.find("[heap]") != std::string::npos;
    if (heap && line.rfind("AnonHugePages:", 0) == 0) kb += std::strtol(line.c_str() + 14, nullptr, 10);
  }
  return kb;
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

TEST(HugePages, TheHeapStillAllocatesAndIsOnHugePagesWhereTheKernelGivesThem) {
  // In a child: the setting changes the process's malloc for good.
  EXPECT_EXIT(
      {
        const bool ok = heap_on_huge_pages();
#if defined(__linux__) && defined(__GLIBC__)
        if (!ok) {
          std::fprintf(stderr, "heap_on_huge_pages returned false on glibc\n");
          std::exit(3);
        }
#endif
        // 200,000 small blocks and some large ones, written and read back.
        std::vector<std::uint64_t*> blocks;
        for (std::uint64_t i = 0; i < 200000; ++i) {
          const std::size_t n = 1 + i % 13;
          auto* p = static_cast<std::uint64_t*>(std::malloc(n * sizeof(std::uint64_t)));
          for (std::size_t k = 0; k < n; ++k) p[k] = i * 31 + k;
          blocks.push_back(p);
        }
        std::vector<std::vector<char>> large;
        for (int i = 0; i < 6; ++i) large.emplace_back(std::size_t{3} << 20, static_cast<char>(i));
        for (std::uint64_t i = 0; i < blocks.size(); ++i)
          for (std::size_t k = 0; k < 1 + i % 13; ++k)
            if (blocks[i][k] != i * 31 + k) std::exit(4);
        for (int i = 0; i < 6; ++i)
          if (large[i][12345] != static_cast<char>(i)) std::exit(4);
        const long kb = heap_huge_kb();
        for (auto* p : blocks) std::free(p);
        const std::string mode = thp_mode();
        if (ok && (mode == "always" || mode == "madvise") && kb < 2048) {
          std::fprintf(stderr, "transparent huge pages are '%s' but the heap holds %ld kB of them\n", mode.c_str(), kb);
          std::exit(5);
        }
        std::exit(0);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST(HugePages, RefusesReservesOutsideItsRange) {
  EXPECT_EXIT(
      {
        // Too small, too large (glibc would map it on its own): false, the heap usable.
        if (heap_on_huge_pages(1 << 20) || heap_on_huge_pages(std::size_t{64} << 20)) std::exit(3);
        void* p = std::malloc(100);
        std::memset(p, 1, 100);
        std::free(p);
        std::exit(0);
      },
      ::testing::ExitedWithCode(0), "");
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
