// The database beyond one run: shards and merge, --reuse, and their refusals.
// Every cache made another way must be byte-identical to a plain precompute.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <regex>
#include <set>

#include <sys/stat.h>

#include "formats/cache.hpp"
#include "testutil.hpp"

namespace fs = std::filesystem;
using teamgrasp::test::run_cli;

namespace {

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// A copy of the chair (problem and URDF) that a test may change.
struct ChairCopy {
  std::string dir, problem, urdf;
  nlohmann::json doc;
  explicit ChairCopy(const std::string& tag) {
    dir = teamgrasp::test::make_temp_dir(tag);
    fs::create_directories(dir + "/robots/youbot");
    fs::create_directories(dir + "/chair");
    urdf = dir + "/robots/youbot/youbot.urdf";
    fs::copy_file(teamgrasp::test::source_path("examples/robots/youbot/youbot.urdf"), urdf);
    doc = teamgrasp::test::read_json(teamgrasp::test::source_path("examples/chair/problem.json"));
    problem = dir + "/chair/problem.json";
    save();
  }
  void save() const { teamgrasp::test::write_text(problem, doc.dump(2)); }
  ~ChairCopy() { fs::remove_all(dir); }
  // precompute at the coarse resolution; extra options appended.
  teamgrasp::test::CliResult precompute(const std::string& out, const std::string& extra = "") const {
    return run_cli("precompute " + problem + " -o " + out + " --resolution coarse --threads 2 " + extra);
  }
};

bool no_temporaries(const std::string& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) return false;
  return true;
}

}  // namespace

TEST(Shards, MergeIsByteIdenticalAtAnyShardCount) {
  ChairCopy c("shards");
  const std::string whole = c.dir + "/whole.tgc";
  ASSERT_EQ(c.precompute(whole).exit_code, 0);
  for (const int K : {1, 2, 3, 5}) {
    std::string parts;
    for (int i = K - 1; i >= 0; --i) {  // merged in reverse order: the order of the arguments does not matter
      const std::string p = c.dir + "/part" + std::to_string(i) + "of" + std::to_string(K);
      const auto r = c.precompute(p, "--shard " + std::to_string(i) + "/" + std::to_string(K));
      ASSERT_EQ(r.exit_code, 0) << r.output;
      EXPECT_NE(r.output.find("shard      " + p), std::string::npos) << r.output;
      parts += " " + p;
    }
    const std::string merged = c.dir + "/merged" + std::to_string(K) + ".tgc";
    const auto m = run_cli("merge" + parts + " -o " + merged);
    ASSERT_EQ(m.exit_code, 0) << m.output;
    EXPECT_EQ(slurp(merged), slurp(whole)) << "K = " << K;
    // The merged cache plans like any other.
    const auto p = run_cli("plan " + merged + " -o " + c.dir + "/plan" + std::to_string(K) + ".json --algorithm exact");
    EXPECT_EQ(p.exit_code, 0) << p.output;
  }
  EXPECT_TRUE(no_temporaries(c.dir));
}

TEST(Shards, MergeRefusesMissingRepeatedForeignAndCorruptShards) {
  ChairCopy c("shardbad");
  const std::string s0 = c.dir + "/s0", s1 = c.dir + "/s1", s2 = c.dir + "/s2", out = c.dir + "/out.tgc";
  ASSERT_EQ(c.precompute(s0, "--shard 0/3").exit_code, 0);
  ASSERT_EQ(c.precompute(s1, "--shard 1/3").exit_code, 0);
  ASSERT_EQ(c.precompute(s2, "--shard 2/3").exit_code, 0);
  auto refused = [&](const std::string& args, const std::string& why) {
    const auto r = run_cli("merge " + args + " -o " + out);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(why), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << args;
    EXPECT_TRUE(no_temporaries(c.dir)) << args;
  };
  refused(s0 + " " + s2, "shard 1 of 3 is missing");
  refused(s0 + " " + s1 + " " + s1 + " " + s2, "given twice");
  // A shard of another seed (other inputs: another input hash).
  const std::string other = c.dir + "/s1seed2";
  ASSERT_EQ(c.precompute(other, "--shard 1/3 --seed 2").exit_code, 0);
  refused(s0 + " " + other + " " + s2, "made from other inputs, seed or parameters");
  // A shard of another count.
  const std::string half = c.dir + "/h1";
  ASSERT_EQ(c.precompute(half, "--shard 1/2").exit_code, 0);
  refused(s0 + " " + half + " " + s2, "shards of one cache have one count");
  // Damaged bytes: the checksum catches them.
  auto bytes = slurp(s1);
  bytes[bytes.size() / 2] ^= 0x40;
  const std::string bad = c.dir + "/bad";
  teamgrasp::test::write_text(bad, bytes);
  refused(s0 + " " + bad + " " + s2, "shard checksum mismatch");
  refused(s0 + " " + c.problem + " " + s2, "not a teamgrasp shard");
  const std::string cut = c.dir + "/cut";
  teamgrasp::test::write_text(cut, slurp(s1).substr(0, slurp(s1).size() - 100));
  refused(s0 + " " + cut + " " + s2, "truncated or padded shard");
  const std::string fifo = c.dir + "/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  refused(s0 + " " + fifo + " " + s2, "not a regular file");
  fs::remove(fifo);
  // A cache is not a shard, a shard is not a cache.
  const auto p = run_cli("plan " + s0 + " -o " + c.dir + "/p.json");
  EXPECT_EQ(p.exit_code, 2) << p.output;
  // Bad --shard values are refused before any work.
  for (const std::string s : {"3/3", "-1/2", "1", "a/b", "0/0", "1/2/3"}) {
    const auto r = c.precompute(c.dir + "/x", "--shard " + s);
    EXPECT_EQ(r.exit_code, 2) << s << "\n" << r.output;
  }
}

// Shards are files users copy between machines too: a shard whose checksums
// are consistent and whose contents are not must give exit 2 (or, when the
// change stays in range, a cache that plan reads), never a crash or exit 3.
TEST(Shards, ConsistentChecksumsInconsistentContents) {
  ChairCopy c("shardfuzz");
  const std::string s0 = c.dir + "/s0", s1 = c.dir + "/s1", out = c.dir + "/out.tgc";
  ASSERT_EQ(c.precompute(s0, "--shard 0/2").exit_code, 0);
  ASSERT_EQ(c.precompute(s1, "--shard 1/2").exit_code, 0);
  const std::string good = slurp(s1);
  std::uint64_t frame_bytes = 0;
  std::memcpy(&frame_bytes, good.data() + 32, 8);
  std::mt19937_64 rng(7);
  int refused = 0, merged = 0;
  for (int k = 0; k < 120; ++k) {
    std::string b = good;
    // Mostly the units (values, tables, graphs), some the frame: 1 to 4 bytes each.
    const std::size_t lo = k % 4 == 0 ? 64 : 64 + frame_bytes;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int f = 0; f < flips; ++f) {
      const std::size_t at = lo + rng() % (b.size() - lo);
      b[at] = static_cast<char>(k % 3 == 0 ? 0xFF : (rng() & 0xFF));
    }
    // Consistent checksums: the payload's, then the header's.
    const std::uint64_t sum = teamgrasp::formats::cache::checksum(b.data() + 64, b.size() - 64);
    std::memcpy(&b[48], &sum, 8);
    std::memset(&b[56], 0, 8);
    const std::uint64_t hsum = teamgrasp::formats::cache::checksum(b.data(), 64);
    std::memcpy(&b[56], &hsum, 8);
    const std::string bad = c.dir + "/bad";
    teamgrasp::test::write_text(bad, b);
    const auto r = run_cli("merge " + s0 + " " + bad + " -o " + out);
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 2) << "mutation " << k << ": exit " << r.exit_code << "\n" << r.output;
    if (r.exit_code == 2) {
      ++refused;
      EXPECT_FALSE(fs::exists(out)) << k;
      EXPECT_NE(r.output.find(c.dir), std::string::npos) << "names the file: " << r.output;
    } else {
      ++merged;
      const auto p = run_cli("plan " + out + " -o " + c.dir + "/p.json --time-limit 5");
      EXPECT_TRUE(p.exit_code == 0 || p.exit_code == 1) << "mutation " << k << ": plan exit " << p.exit_code << "\n" << p.output;
      fs::remove(out);
    }
    EXPECT_TRUE(no_temporaries(c.dir)) << k;
  }
  std::printf("shard mutations: %d refused (exit 2), %d merged into a cache that plan reads\n", refused, merged);
  EXPECT_GT(refused, 0);
}

TEST(Reuse, OneChangedOperationRecomputesOnlyItsSections) {
  ChairCopy c("reuse");
  const std::string old = c.dir + "/old.tgc";
  ASSERT_EQ(c.precompute(old).exit_code, 0);
  // Turn seat_to_A1 (operation 1) about z: its station stays, so the workspace does too.
  c.doc["operations"][1]["pose"] = {1.6, 0.0, 0.1, 0, 0, 0.3};
  c.save();
  const std::string full = c.dir + "/full.tgc", reused = c.dir + "/reused.tgc";
  ASSERT_EQ(c.precompute(full).exit_code, 0);
  const auto r = c.precompute(reused, "--reuse " + old);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(slurp(reused), slurp(full));
  EXPECT_NE(slurp(full), slurp(old));
  // From the report: operation 1's 3 value sets and 3 tables recomputed, and
  // right_side_to_A2/A2 with its 3 tables (operation 1 produces A2, whose
  // grasps are checked at operation 1's pose: formats/README.md, "Grasp
  // wrench"); the 6 and 6 others copied; both graphs read operation 1's values
  // (the one it consumes, the one it produces), so both are rebuilt.
  EXPECT_NE(r.output.find("reused 6 of 10 value sets, 6 of 12 pair tables, 0 of 2 regrasp graphs"), std::string::npos)
      << r.output;
  for (const std::string v : {"seat_to_A1/A1", "seat_to_A1/seat", "seat_to_A1/screw_2", "right_side_to_A2/A2"})
    EXPECT_EQ(r.output.find(v + std::string(28 - v.size(), ' ') + "  reused"), std::string::npos) << v << "\n" << r.output;
  for (const std::string v : {"back_to_left_side/back", "right_side_to_A2/right_side", "right_side_to_A2/screw_4"})
    EXPECT_NE(r.output.find(v + std::string(28 - v.size(), ' ') + "  reused"), std::string::npos) << v << "\n" << r.output;
  const std::regex table_line(R"((\S+)\s+x\s+(\S+)\s+\d+\s+x\s+\d+\s+\d+ compatible(, reused)?)");
  int tables = 0;
  for (std::sregex_iterator it(r.output.begin(), r.output.end(), table_line), end; it != end; ++it, ++tables) {
    const bool op1 = (*it)[1].str().rfind("seat_to_A1/", 0) == 0 || (*it)[1].str() == "right_side_to_A2/A2";
    EXPECT_EQ((*it)[3].matched, !op1) << (*it)[0];
  }
  EXPECT_EQ(tables, 12);

  // In place: -o names the cache it reuses; nothing changed, everything reused.
  fs::copy_file(full, c.dir + "/inplace.tgc");
  const auto again = c.precompute(c.dir + "/inplace.tgc", "--reuse " + c.dir + "/inplace.tgc");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("reused 10 of 10 value sets, 12 of 12 pair tables, 2 of 2 regrasp graphs"), std::string::npos)
      << again.output;
  EXPECT_EQ(slurp(c.dir + "/inplace.tgc"), slurp(full));
  EXPECT_TRUE(no_temporaries(c.dir));
}

TEST(Reuse, AChangedRobotModelReusesNothing) {
  ChairCopy c("reusemodel");
  const std::string old = c.dir + "/old.tgc";
  ASSERT_EQ(c.precompute(old).exit_code, 0);
  // Narrow one arm joint's range a little.
  std::string urdf = slurp(c.urdf);
  const std::regex lim(R"re(<limit([^>]*?)upper="([-0-9.]+)")re");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(urdf, m, lim));
  const double upper = std::stod(m[2].str());
  urdf.replace(m.position(2), m.length(2), std::to_string(upper - 0.01));
  teamgrasp::test::write_text(c.urdf, urdf);
  const std::string full = c.dir + "/full.tgc", reused = c.dir + "/reused.tgc";
  ASSERT_EQ(c.precompute(full).exit_code, 0);
  const auto r = c.precompute(reused, "--reuse " + old);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("reused 0 of 10 value sets, 0 of 12 pair tables, 0 of 2 regrasp graphs"), std::string::npos)
      << r.output;
  EXPECT_EQ(slurp(reused), slurp(full));
}

TEST(Reuse, RefusesWhatIsNotAUsableCache) {
  ChairCopy c("reusebad");
  const std::string out = c.dir + "/out.tgc";
  for (const std::string& bad : {c.problem, c.dir + "/missing.tgc", c.dir}) {
    const auto r = c.precompute(out, "--reuse " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.output;
    EXPECT_NE(r.output.find("cannot reuse this cache"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
  const auto both = c.precompute(out, "--reuse " + c.problem + " --shard 0/2");
  EXPECT_EQ(both.exit_code, 2) << both.output;
}
