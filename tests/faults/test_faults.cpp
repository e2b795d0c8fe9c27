// Faults while writing: a full disk (a small tmpfs) and a read-only folder (a
// read-only tmpfs). Every command that writes exits 2 naming the path and the
// reason, and leaves nothing under the real name and no temporary file.
// Mounting needs root (developers and CI run as root); elsewhere the tests skip.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "precompute/chair_cache.hpp"
#include "testutil.hpp"

namespace fs = std::filesystem;
using teamgrasp::test::run_cli;

namespace {

/// A tmpfs at a fresh folder, unmounted when the guard goes.
struct Mount {
  std::string dir;
  bool ok = false;
  std::string why;
  Mount(const std::string& options, unsigned long flags) {
    dir = teamgrasp::test::make_temp_dir("fault") + "/mnt";
    fs::create_directories(dir);
    ok = ::mount("tmpfs", dir.c_str(), "tmpfs", flags, options.c_str()) == 0;
    if (!ok) why = std::strerror(errno);
  }
  ~Mount() {
    if (ok) ::umount(dir.c_str());
  }
  /// The folder's entries (names).
  std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
    return out;
  }
};

std::string plan_file() {
  static const std::string p = [] {
    const std::string path = teamgrasp::test::make_temp_dir("fault") + "/plan.json";
    const auto r = run_cli("plan " + teamgrasp::test::coarse_chair_cache() + " -o " + path + " --seed 1");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return path;
  }();
  return p;
}

struct Writer {
  const char* name;
  std::string args;     // with OUT where the output goes
  std::string output;   // the file (or folder) name under the mount
};

std::vector<Writer> writers() {
  const std::string problem = teamgrasp::test::source_path("examples/chair/problem.json");
  const std::string cache = teamgrasp::test::coarse_chair_cache();
  return {
      {"precompute", "precompute " + problem + " -o OUT/c.tgc --resolution coarse --threads 2 --seed 1", "c.tgc"},
      {"plan", "plan " + cache + " -o OUT/p.json --seed 1", "p.json"},
      {"plan --trace", "plan " + cache + " -o OUT/p.json --trace OUT/t.jsonl --seed 1", "t.jsonl"},
      {"export --minizinc", "export --minizinc " + cache + " OUT/mzn", "mzn"},
      {"export --gltf", "export --gltf " + problem + " " + plan_file() + " OUT/p.glb", "p.glb"},
      {"render", "render " + problem + " " + plan_file() + " -o OUT/pics --size 320x240", "pics"},
      {"view", "view " + problem + " " + plan_file() + " -o OUT/p.html", "p.html"},
  };
}

std::string with_out(std::string args, const std::string& dir) {
  for (std::size_t at; (at = args.find("OUT")) != std::string::npos;) args.replace(at, 3, dir);
  return args;
}

bool has_temporaries(const fs::path& dir) {
  if (!fs::exists(dir)) return false;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
  return false;
}

/// Regular files under the folder that are empty.
bool has_empty_files(const fs::path& dir) {
  if (!fs::exists(dir)) return false;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && fs::file_size(e.path()) == 0) return true;
  return false;
}

}  // namespace

TEST(Faults, FullDiskExitsTwoAndLeavesNothing) {
  plan_file();
  for (const auto& w : writers()) {
    // 8 KiB: the folder and a few small files fit, none of the outputs does.
    Mount m("size=8k", 0);
    if (!m.ok) GTEST_SKIP() << "cannot mount a tmpfs (" << m.why << "): needs root";
    const auto r = run_cli(with_out(w.args, m.dir));
    EXPECT_EQ(r.exit_code, 2) << w.name << "\n" << r.output;
    EXPECT_NE(r.output.find(m.dir), std::string::npos) << w.name << ": names the path\n" << r.output;
    EXPECT_NE(r.output.find("No space left on device"), std::string::npos) << w.name << ": says why\n" << r.output;
    const fs::path out = fs::path(m.dir) / w.output;
    EXPECT_FALSE(fs::is_regular_file(out)) << w.name << ": a partial output under the real name";
    EXPECT_FALSE(has_temporaries(m.dir)) << w.name << ": a temporary file is left";
    EXPECT_FALSE(has_empty_files(m.dir)) << w.name << ": an empty file is left";
  }
}

TEST(Faults, ReadOnlyFolderExitsTwoBeforeAnyWork) {
  plan_file();
  for (const auto& w : writers()) {
    Mount m("size=1m", MS_RDONLY);
    if (!m.ok) GTEST_SKIP() << "cannot mount a tmpfs (" << m.why << "): needs root";
    const auto r = run_cli(with_out(w.args, m.dir));
    EXPECT_EQ(r.exit_code, 2) << w.name << "\n" << r.output;
    EXPECT_NE(r.output.find(m.dir), std::string::npos) << w.name << ": names the path\n" << r.output;
    EXPECT_TRUE(m.entries().empty()) << w.name;
  }
}
