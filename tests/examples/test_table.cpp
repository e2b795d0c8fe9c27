// The table example end to end: make_table_meshes writes closed meshes (the
// top over 10,000 triangles), and the problem precomputes at the coarse
// resolution with a regrasp graph, plans and validates.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "testutil.hpp"

namespace fs = std::filesystem;
using teamgrasp::test::run_cli;

namespace {

struct Stl {
  std::uint32_t triangles = 0;
  std::size_t open_edges = 0;  // directed edges without their opposite (exact float vertices)
  double volume = 0;
  std::array<float, 3> lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
};

Stl read_binary_stl(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << path;
  Stl s;
  char header[80];
  in.read(header, 80);
  in.read(reinterpret_cast<char*>(&s.triangles), 4);
  std::map<std::array<float, 3>, std::uint32_t> ids;
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  for (std::uint32_t t = 0; t < s.triangles; ++t) {
    float rec[12];
    std::uint16_t attr;
    in.read(reinterpret_cast<char*>(rec), sizeof rec);
    in.read(reinterpret_cast<char*>(&attr), 2);
    std::uint32_t v[3];
    for (int k = 0; k < 3; ++k) {
      const std::array<float, 3> p{rec[3 + 3 * k], rec[4 + 3 * k], rec[5 + 3 * k]};
      for (int a = 0; a < 3; ++a) {
        s.lo[a] = std::min(s.lo[a], p[a]);
        s.hi[a] = std::max(s.hi[a], p[a]);
      }
      v[k] = ids.emplace(p, static_cast<std::uint32_t>(ids.size())).first->second;
    }
    const double ax = rec[3], ay = rec[4], az = rec[5], bx = rec[6], by = rec[7], bz = rec[8], cx = rec[9], cy = rec[10],
                 cz = rec[11];
    s.volume += (ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)) / 6;
    for (int k = 0; k < 3; ++k) ++edges[{v[k], v[(k + 1) % 3]}];
  }
  EXPECT_TRUE(in) << path << " is truncated";
  for (const auto& [e, n] : edges) {
    const auto it = edges.find({e.second, e.first});
    if (n != 1 || it == edges.end() || it->second != 1) ++s.open_edges;
  }
  return s;
}

TEST(Table, EndToEndAtCoarseResolution) {
  const std::string dir = teamgrasp::test::make_temp_dir("table");
  // The generator sits next to teamgrasp in the build's bin folder.
  const std::string gen = (fs::path(TEAMGRASP_BIN).parent_path() / "make_table_meshes").string();
  ASSERT_EQ(std::system((gen + " " + dir + "/meshes > " + dir + "/gen.log 2>&1").c_str()), 0);

  const Stl top = read_binary_stl(dir + "/meshes/top.stl"), leg = read_binary_stl(dir + "/meshes/leg.stl");
  EXPECT_GT(top.triangles, 10000u);
  EXPECT_EQ(top.open_edges, 0u) << "top.stl is not closed";
  EXPECT_GT(top.volume, 0) << "top.stl is inside out";
  EXPECT_GE(leg.triangles, 200u);
  EXPECT_LE(leg.triangles, 1000u);
  EXPECT_EQ(leg.open_edges, 0u) << "leg.stl is not closed";
  EXPECT_GT(leg.volume, 0);
  // Graspable by the 5-65 mm gripper: the top's edge and the legs' diameter.
  EXPECT_LE(top.hi[2] - top.lo[2], 0.06f);
  EXPECT_LE(leg.hi[0] - leg.lo[0], 0.06f);

  // The shipped problem, with the robot model's path made absolute; the
  // meshes stay relative to the problem file.
  auto pb = teamgrasp::test::read_json(teamgrasp::test::source_path("examples/table/problem.json"));
  pb["robots"]["model"] = teamgrasp::test::source_path("examples/robots/youbot/youbot.urdf");
  const std::string problem = dir + "/problem.json", cache = dir + "/table.tgc", plan = dir + "/plan.json";
  teamgrasp::test::write_text(problem, pb.dump(2));

  const auto pre = run_cli("precompute " + problem + " -o " + cache + " --resolution coarse");
  ASSERT_EQ(pre.exit_code, 0) << pre.output;
  const auto ins = run_cli("inspect " + cache + " --verify --json");
  ASSERT_EQ(ins.exit_code, 0) << ins.output;
  const auto j = nlohmann::json::parse(ins.output.substr(ins.output.find('{')));
  ASSERT_TRUE(j.contains("regrasp_graphs")) << ins.output;
  ASSERT_EQ(j["regrasp_graphs"].size(), 1u);
  const auto& g = j["regrasp_graphs"][0];
  EXPECT_EQ(g["assembly"], "A");
  EXPECT_GT(g["placements"].get<int>(), 0);
  EXPECT_GT(g["nodes"].get<int>(), 0);

  const auto pl = run_cli("plan " + cache + " -o " + plan + " --time-limit 20");
  ASSERT_EQ(pl.exit_code, 0) << pl.output;
  const auto val = run_cli("validate " + problem + " " + plan);
  EXPECT_EQ(val.exit_code, 0) << val.output;
  fs::remove_all(dir);
}

}  // namespace
