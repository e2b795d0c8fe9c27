// The cache file: round trip, corruption of every section, truncation, wrong
// magic and version; determinism of precompute at 1 and 2 threads; a clear
// failure for an input no robot can grasp.
#include <gtest/gtest.h>

#include <filesystem>
#include <cstring>
#include <fstream>
#include <tuple>
#include <iterator>
#include <nlohmann/json.hpp>

#include "formats/cache.hpp"
#include "precompute/chair_cache.hpp"
#include "testutil.hpp"

namespace fs = std::filesystem;
using namespace teamgrasp::formats;
using teamgrasp::test::run_cli;

namespace {

std::vector<char> slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void spit(const std::string& p, const std::vector<char>& b) {
  std::ofstream out(p, std::ios::binary);
  out.write(b.data(), static_cast<std::streamsize>(b.size()));
}

TEST(Cache, WriteReadEqual) {
  const std::string dir = teamgrasp::test::make_temp_dir("rt");
  CacheWriter w;
  std::vector<double> d = {1.5, 2.25, 3e-300};  // one width (0-10 m) per grasp of grasp_part
  std::vector<std::uint32_t> u = {7, 8, 9};
  w.add_text(cache::Section::Meta, "a=1\nb=two\n");
  w.add_array(cache::Section::GraspWidth, d);
  w.add_array(cache::Section::GraspPart, u);
  w.add(cache::Section::ValueQuality, {});
  w.write(dir + "/x.tgc", 0x1234);
  const auto r = CacheReader::open(dir + "/x.tgc");
  EXPECT_EQ(r.header().input_hash, 0x1234u);
  EXPECT_EQ(r.meta("b"), "two");
  EXPECT_EQ(r.meta("c"), "");
  const auto dd = r.array<double>(cache::Section::GraspWidth);
  EXPECT_EQ(std::vector<double>(dd.begin(), dd.end()), d);
  const auto uu = r.array<std::uint32_t>(cache::Section::GraspPart);
  EXPECT_EQ(std::vector<std::uint32_t>(uu.begin(), uu.end()), u);
  EXPECT_EQ(r.array<double>(cache::Section::ValueQuality).size(), 0u);
  for (const auto& s : r.sections()) EXPECT_EQ(s.offset % 64, 0u);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(dd.data()) % 64, 0u);
  EXPECT_THROW(r.section(cache::Section::ValueJoints), CacheError);
  EXPECT_THROW(r.array<double>(cache::Section::GraspPart), CacheError);  // 12 bytes, not a multiple of 8
  // No temporary file is left behind.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

// The writer zero-fills each 4 MB window before its first write (large page
// cache folios); nothing may run past the end: caches whose last write is the
// header, the section table or a section ending on a window's edge have
// exactly the size the header says, and read back.
TEST(Cache, ZeroFilledWindowsNeverPadTheFile) {
  const std::string dir = teamgrasp::test::make_temp_dir("windows");
  struct Case {
    std::size_t sections, bytes;  // empty sections, or one section of `bytes`
  };
  for (const Case c : {Case{0, 0}, Case{2, 0}, Case{1, 0}, Case{1, (std::size_t{4} << 20) - 128},
                       Case{1, (std::size_t{4} << 20) - 64}, Case{1, (std::size_t{4} << 20) + 1}}) {
    CacheWriter w;
    if (c.bytes) w.add(cache::Section::ValueQuality, std::vector<std::uint8_t>(c.bytes, 0x5a));
    else if (c.sections >= 1) w.add(cache::Section::ValueQuality, {});
    if (c.sections == 2) w.add(cache::Section::ValueOpening, {});
    const std::string path = dir + "/w.tgc";
    w.write(path, 7);
    const auto want_sections = c.bytes ? 1 : c.sections;
    std::uint64_t end = 64 + 32 * want_sections;
    end = (end + 63) / 64 * 64;
    if (c.bytes) end = (end + c.bytes + 63) / 64 * 64;
    EXPECT_EQ(fs::file_size(path), end) << c.sections << " sections, " << c.bytes << " bytes";
    EXPECT_NO_THROW(CacheReader::open(path, false)) << c.sections << " sections, " << c.bytes << " bytes";
  }
  fs::remove_all(dir);
}

TEST(Cache, CorruptionOfEverySectionIsNamed) {
  const std::string& good = teamgrasp::test::coarse_chair_cache();
  ASSERT_TRUE(fs::exists(good));
  const auto ok = run_cli("inspect --verify " + good);
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const auto r = CacheReader::open(good);
  ASSERT_GE(r.sections().size(), 13u);
  const std::string dir = teamgrasp::test::make_temp_dir("corrupt");
  const auto bytes = slurp(good);
  for (const auto& s : r.sections()) {
    if (s.size == 0) continue;
    auto bad = bytes;
    bad[s.offset + s.size / 2] ^= 0x5a;
    const std::string p = dir + "/bad.tgc";
    spit(p, bad);
    const auto out = run_cli("inspect --verify " + p);
    EXPECT_EQ(out.exit_code, 2) << cache::to_string(s.kind);
    EXPECT_NE(out.output.find(std::string("checksum mismatch in section(s) ") + cache::to_string(s.kind)),
              std::string::npos)
        << out.output;
    EXPECT_THROW(CacheReader::open(p), CacheError);
    EXPECT_THROW(CacheReader::check_file(p), CacheError);
  }
  fs::remove_all(dir);
}

TEST(Cache, TruncatedWrongMagicWrongVersion) {
  const std::string& good = teamgrasp::test::coarse_chair_cache();
  const auto bytes = slurp(good);
  const std::string dir = teamgrasp::test::make_temp_dir("refuse");
  const std::string p = dir + "/c.tgc";
  auto expect_refused = [&](const std::vector<char>& b, const std::string& why) {
    spit(p, b);
    try {
      CacheReader::open(p);
      ADD_FAILURE() << "accepted: " << why;
    } catch (const CacheError& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
    EXPECT_THROW(CacheReader::check_file(p), CacheError) << why;
    const auto out = run_cli("inspect " + p);
    EXPECT_EQ(out.exit_code, 2) << out.output;
  };
  expect_refused(std::vector<char>(bytes.begin(), bytes.end() - 100), "truncated");
  expect_refused(std::vector<char>(bytes.begin(), bytes.begin() + 10), "shorter than the header");
  auto magic = bytes;
  magic[0] = 'X';
  expect_refused(magic, "wrong magic");
  auto version = bytes;
  version[8] = 99;
  expect_refused(version, "format version 99");
  // A cache from before robot types (format version 1) asks for a new precompute.
  auto v1 = bytes;
  v1[8] = 1;
  expect_refused(v1, "cache format version 1 is older than this program's (version 8");
  auto v2 = bytes;  // before length-prefixed names
  v2[8] = 2;
  expect_refused(v2, "cache format version 2 is older than this program's (version 8");
  auto v3 = bytes;  // before the header checksum
  v3[8] = 3;
  expect_refused(v3, "cache format version 3 is older than this program's (version 8: the parts' geometry");
  expect_refused(v3, "make a new cache: run teamgrasp precompute again");
  auto v4 = bytes;  // before XXH3 checksums
  v4[8] = 4;
  expect_refused(v4, "cache format version 4 is older than this program's (version 8: the parts' geometry stored once per part, placed per variable, for long sequences); make a new cache: run teamgrasp precompute again");
  auto v5 = bytes;  // before the dependency keys of --reuse and the streamed layout
  v5[8] = 5;
  expect_refused(v5, "cache format version 5 is older than this program's (version 8: the parts' geometry stored once per part, placed per variable, for long sequences); make a new cache: run teamgrasp precompute again");
  auto v6 = bytes;  // before the geometry for obstacle boxes
  v6[8] = 6;
  expect_refused(v6, "cache format version 6 is older than this program's (version 8: the parts' geometry stored once per part, placed per variable, for long sequences); make a new cache: run teamgrasp precompute again");
  auto v7 = bytes;  // the parts' triangles once per variable, in the world
  v7[8] = 7;
  expect_refused(v7, "cache format version 7 is older than this program's (version 8: the parts' geometry stored once per part");
  auto hash = bytes;  // the input hash is covered by the header checksum
  hash[16] ^= 1;
  expect_refused(hash, "header checksum mismatch");
  expect_refused(v2, "make a new cache: run teamgrasp precompute again");
  expect_refused(v1, "make a new cache: run teamgrasp precompute again");
  auto table = bytes;
  table[64 + 8] ^= 1;  // first section's offset
  expect_refused(table, "section table checksum mismatch");
  fs::remove_all(dir);
}

TEST(Precompute, SameBytesAtOneAndTwoThreads) {
  const std::string dir = teamgrasp::test::make_temp_dir("det");
  const std::string problem = teamgrasp::test::source_path("examples/chair/problem.json");
  const auto a = run_cli("precompute " + problem + " -o " + dir + "/one.tgc --resolution coarse --threads 1 --seed 7");
  const auto b = run_cli("precompute " + problem + " -o " + dir + "/two.tgc --resolution coarse --threads 2 --seed 7");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_EQ(slurp(dir + "/one.tgc"), slurp(dir + "/two.tgc"));
  // Another seed gives another cache.
  EXPECT_NE(slurp(dir + "/one.tgc"), slurp(teamgrasp::test::coarse_chair_cache()));
  fs::remove_all(dir);
}

TEST(Precompute, MixedTeamSameBytesAtOneAndTwoThreads) {
  const std::string dir = teamgrasp::test::make_temp_dir("detmixed");
  const std::string problem = teamgrasp::test::source_path("examples/chair_mixed/problem.json");
  const auto a = run_cli("precompute " + problem + " -o " + dir + "/one.tgc --resolution coarse --threads 1 --seed 1");
  const auto b = run_cli("precompute " + problem + " -o " + dir + "/two.tgc --resolution coarse --threads 2 --seed 1");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_EQ(slurp(dir + "/one.tgc"), slurp(dir + "/two.tgc"));
  // The per-stage counts say which type a payload excludes.
  EXPECT_NE(a.output.find("values  seat_to_A1/A1: type youbot_std skipped: payload 0.5 kg < input mass 0.66 kg"),
            std::string::npos) << a.output;
  const auto v = run_cli("inspect --verify " + dir + "/one.tgc");
  EXPECT_EQ(v.exit_code, 0) << v.output;
  fs::remove_all(dir);
}

// The input hash covers every type: another payload, count or model of the
// second type gives another hash.
TEST(Precompute, InputHashCoversEveryType) {
  const std::string dir = teamgrasp::test::make_temp_dir("hashtypes");
  auto doc = teamgrasp::test::read_json(teamgrasp::test::source_path("examples/chair_mixed/problem.json"));
  for (auto& t : doc["robots"]) t["model"] = teamgrasp::test::source_path("examples/robots/youbot/" + std::string(
                                    t["name"] == "youbot_std" ? "youbot_standard.urdf" : "youbot.urdf"));
  auto hash_of = [&](const nlohmann::json& d) {
    teamgrasp::test::write_text(dir + "/p.json", d.dump());
    const auto r = run_cli("precompute " + dir + "/p.json -o " + dir + "/x.tgc --resolution coarse --cap 8 --skip-regrasp");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return CacheReader::open(dir + "/x.tgc").header().input_hash;
  };
  const auto h0 = hash_of(doc);
  auto d1 = doc;
  d1["robots"][1]["payload"] = 0.6;
  auto d2 = doc;
  d2["robots"][1]["count"] = 3;
  EXPECT_NE(hash_of(d1), h0);
  EXPECT_NE(hash_of(d2), h0);
  EXPECT_EQ(hash_of(doc), h0);
  fs::remove_all(dir);
}

TEST(Precompute, InspectJsonListsVariables) {
  const auto out = run_cli("inspect --verify --json " + teamgrasp::test::coarse_chair_cache());
  ASSERT_EQ(out.exit_code, 0) << out.output;
  const auto j = nlohmann::json::parse(out.output);
  ASSERT_EQ(j["variables"].size(), 10u);
  EXPECT_EQ(j["variables"][3]["operation"], "seat_to_A1");
  EXPECT_EQ(j["variables"][3]["input"], "A1");
  for (const auto& v : j["variables"]) EXPECT_GT(v["values"].get<int>(), 0);
  EXPECT_GE(j["sections"].size(), 13u);
  EXPECT_EQ(j["verified"], true);
  EXPECT_EQ(j["meta"]["resolution"], "coarse");
}

TEST(Precompute, UnreachableInputFailsNamingTheStage) {
  const std::string dir = teamgrasp::test::make_temp_dir("unreach");
  fs::create_directories(dir + "/robots/youbot");
  fs::create_directories(dir + "/chair");
  fs::copy_file(teamgrasp::test::source_path("examples/robots/youbot/youbot.urdf"), dir + "/robots/youbot/youbot.urdf");
  auto doc = teamgrasp::test::read_json(teamgrasp::test::source_path("examples/chair/problem.json"));
  doc["operations"][1]["pose"] = {1.6, 0, 3.0, 0, 0, 0};  // 3 m up: out of reach
  teamgrasp::test::write_text(dir + "/chair/problem.json", doc.dump());
  const auto out = run_cli("precompute " + dir + "/chair/problem.json -o " + dir + "/x.tgc --resolution coarse");
  EXPECT_EQ(out.exit_code, 1) << out.output;
  EXPECT_NE(out.output.find("operation \"seat_to_A1\", input \"A1\": no value: no reachable base pose"), std::string::npos)
      << out.output;
  EXPECT_FALSE(fs::exists(dir + "/x.tgc"));
  fs::remove_all(dir);
}

TEST(Precompute, BadArguments) {
  const auto r = run_cli("precompute " + teamgrasp::test::source_path("examples/chair/problem.json") +
                         " -o /tmp/x.tgc --resolution medium");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  const auto h = run_cli("precompute --help");
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_NE(h.output.find("--resolution"), std::string::npos);
  const auto missing = run_cli("inspect /nonexistent.tgc");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.output.find("/nonexistent.tgc: cannot open cache file"), std::string::npos) << missing.output;
}

TEST(Cache, NamesRoundTripAnyUtf8) {
  cache::Names n;
  n.parts = {"leg, left", "a=b", "two\nlines", "", "caf\xc3\xa9 \xe6\xa4\x85\xe5\xad\x90", "%2C"};
  n.operations = {"op,1", "op=2"};
  n.outputs = {"out\r\n", "x"};
  n.variables = {"op,1/leg, left", "op=2/a=b"};
  n.types = {"you,bot=1", "std"};
  n.joints = {{"j,1", "j=2"}, {}};
  const auto bytes = cache::encode_names(n);
  const auto d = cache::decode_names(bytes.data(), bytes.size(), "x.tgc");
  EXPECT_EQ(d.parts, n.parts);
  EXPECT_EQ(d.operations, n.operations);
  EXPECT_EQ(d.outputs, n.outputs);
  EXPECT_EQ(d.variables, n.variables);
  EXPECT_EQ(d.types, n.types);
  EXPECT_EQ(d.joints, n.joints);
  // Every truncation is refused, never read past the end.
  for (std::size_t k = 0; k < bytes.size(); ++k)
    EXPECT_THROW(cache::decode_names(bytes.data(), k, "x.tgc"), CacheError) << k;
  auto longer = bytes;
  longer.push_back(0);
  EXPECT_THROW(cache::decode_names(longer.data(), longer.size(), "x.tgc"), CacheError);
}

// Writes `bytes` with one u32 of section `kind` replaced at `at`, the section
// and table checksums recomputed, so that only the reader's own checks stand.
std::vector<char> patch_u32(const std::vector<char>& bytes, cache::Section kind, std::size_t at, std::uint32_t v) {
  auto b = bytes;
  cache::Header h;
  std::memcpy(&h, b.data(), sizeof h);
  auto* table = reinterpret_cast<cache::SectionEntry*>(b.data() + sizeof h);
  for (std::uint32_t i = 0; i < h.section_count; ++i) {
    if (table[i].kind != static_cast<std::uint32_t>(kind)) continue;
    std::memcpy(b.data() + table[i].offset + at, &v, 4);
    table[i].checksum = cache::checksum(b.data() + table[i].offset, table[i].size);
  }
  h.table_checksum = cache::checksum(table, h.section_count * sizeof(cache::SectionEntry));
  h.header_checksum = cache::header_checksum(h);
  std::memcpy(b.data(), &h, sizeof h);
  return b;
}

TEST(Cache, HostileNameLengthsAreRefused) {
  const std::string& good = teamgrasp::test::coarse_chair_cache();
  const auto bytes = slurp(good);
  ASSERT_EQ(CacheReader::open(good).names().parts.at(0), "left_side");
  const std::string dir = teamgrasp::test::make_temp_dir("hostile");
  const std::string p = dir + "/h.tgc";
  // u32 lists, u32 part count, then the first part's length: far past the end.
  for (const auto& [at, v, why] : {std::tuple<std::size_t, std::uint32_t, std::string>{8, 0xFFFFFF00u, "a name of 4294967040 bytes"},
                                   {4, 0x7FFFFFFFu, "a list of 2147483647 names"},
                                   {0, 4u, "expected at least 5"}}) {
    spit(p, patch_u32(bytes, cache::Section::Names, at, v));
    // Checksums agree: open() refuses the contents; the container alone opens.
    EXPECT_THROW(CacheReader::open(p), CacheError);
    const auto r = CacheReader::open(p, false);
    try {
      (void)r.names();
      ADD_FAILURE() << "accepted " << why;
    } catch (const CacheError& e) {
      EXPECT_NE(std::string(e.what()).find("section names: " ), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
    const auto out = run_cli("inspect --verify " + p);
    EXPECT_EQ(out.exit_code, 2) << out.output;
    EXPECT_NE(out.output.find("section names: "), std::string::npos) << out.output;
    const auto plan = run_cli("plan " + p + " -o " + dir + "/plan.json --time-limit 2");
    EXPECT_EQ(plan.exit_code, 2) << plan.output;
    EXPECT_NE(plan.output.find(p + ": section names: "), std::string::npos) << plan.output;
    EXPECT_EQ(plan.output.find("internal error"), std::string::npos) << plan.output;
  }
  fs::remove_all(dir);
}

// Names with commas, '=' and a newline go through precompute, plan and
// validate, and come back as they were.
TEST(Precompute, NamesWithCommasAndEqualsRoundTrip) {
  const std::string dir = teamgrasp::test::make_temp_dir("names");
  auto doc = teamgrasp::test::read_json(teamgrasp::test::source_path("examples/chair/problem.json"));
  doc["robots"]["model"] = teamgrasp::test::source_path("examples/robots/youbot/youbot.urdf");
  doc["robots"]["name"] = "you,bot=1\nlong";
  const std::string leg = "leg, left", op = "a=b", out1 = "A1, \"with\" = and\nnewline";
  for (auto& part : doc["parts"])
    if (part["name"] == "left_side") part["name"] = leg;
  auto& o0 = doc["operations"][0];
  o0["name"] = op;
  for (auto& in : o0["inputs"])
    if (in == "left_side") in = leg;
  o0["part_poses"][leg] = o0["part_poses"]["left_side"];
  o0["part_poses"].erase("left_side");
  o0["output"] = out1;
  auto& o1 = doc["operations"][1];
  for (auto& in : o1["inputs"])
    if (in == "A1") in = out1;
  o1["part_poses"][out1] = o1["part_poses"]["A1"];
  o1["part_poses"].erase("A1");
  teamgrasp::test::write_text(dir + "/p.json", doc.dump());
  const auto pre = run_cli("precompute " + dir + "/p.json -o " + dir + "/c.tgc --resolution coarse");
  ASSERT_EQ(pre.exit_code, 0) << pre.output;
  const auto r = CacheReader::open(dir + "/c.tgc");
  const auto n = r.names();
  EXPECT_EQ(n.parts.at(0), leg);
  EXPECT_EQ(n.operations.at(0), op);
  EXPECT_EQ(n.outputs.at(0), out1);
  EXPECT_EQ(n.variables.at(0), op + "/" + leg);
  EXPECT_EQ(n.variables.at(3), "seat_to_A1/" + out1);
  EXPECT_EQ(n.types.at(0), "you,bot=1\nlong");
  ASSERT_EQ(n.joints.size(), 1u);
  EXPECT_EQ(n.joints[0].size(), 5u);
  EXPECT_EQ(r.meta("part_names").substr(0, 11), "leg%2C left");  // escaped for people, one line
  const auto ins = run_cli("inspect --verify --json " + dir + "/c.tgc");
  ASSERT_EQ(ins.exit_code, 0) << ins.output;
  const auto ij = nlohmann::json::parse(ins.output);
  EXPECT_EQ(ij["variables"][0]["operation"], op);
  EXPECT_EQ(ij["variables"][0]["input"], leg);
  EXPECT_EQ(ij["variables"][3]["input"], out1);
  EXPECT_EQ(ij["types"][0]["name"], "you,bot=1\nlong");
  const auto plan = run_cli("plan " + dir + "/c.tgc -o " + dir + "/plan.json --time-limit 10");
  ASSERT_EQ(plan.exit_code, 0) << plan.output;
  const auto pj = teamgrasp::test::read_json(dir + "/plan.json");
  EXPECT_EQ(pj["operations"][0]["name"], op);
  EXPECT_EQ(pj["operations"][0]["output"], out1);
  bool found = false;
  for (const auto& in : pj["operations"][0]["inputs"])
    if (in["input"] == leg) {
      found = true;
      EXPECT_EQ(in["part"], leg);
      EXPECT_EQ(in["variable"], op + "/" + leg);
      EXPECT_EQ(in["robot_type"], "you,bot=1\nlong");
    }
  EXPECT_TRUE(found) << pj["operations"][0].dump();
  const auto val = run_cli("validate " + dir + "/p.json " + dir + "/plan.json");
  EXPECT_EQ(val.exit_code, 0) << val.output;
  fs::remove_all(dir);
}

}  // namespace
