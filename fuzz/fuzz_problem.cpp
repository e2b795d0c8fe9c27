// libFuzzer target: the problem loader (formats::load_problem) on hostile
// problem files and robot descriptions.
//
// The first byte picks the mode, the rest is the file's text:
//   even: the bytes are a problem file (problem.json) in a folder next to a
//         copy of examples/robots/youbot/ (youbot.urdf, youbot_standard.urdf;
//         as the examples see it: ../robots/youbot/youbot.urdf);
//   odd:  the bytes are that youbot.urdf, read through a fixed problem (a copy
//         of examples/chair/problem.json).
// Files live in a private folder under /dev/shm (or $TMPDIR, /tmp).
//
// A bad input must end in formats::InputError (or CacheError); any other
// exception is a finding (the command-line tool would exit 3), as are the
// sanitizers' reports, crashes, hangs (-timeout) and running out of memory.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <typeinfo>

#include "formats/cache.hpp"
#include "formats/error.hpp"
#include "formats/problem.hpp"

namespace fs = std::filesystem;

namespace {

std::string g_dir, g_problem, g_urdf, g_chair, g_youbot;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "fuzz_problem: cannot read %s\n", path.c_str());
    std::abort();
  }
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void put(const std::string& path, const char* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data, static_cast<std::streamsize>(size));
  if (!out) {
    std::fprintf(stderr, "fuzz_problem: cannot write %s\n", path.c_str());
    std::abort();
  }
}

void cleanup() {
  std::error_code ec;
  if (!g_dir.empty()) fs::remove_all(g_dir, ec);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* tmp = std::getenv("TMPDIR");
  std::string base = fs::is_directory("/dev/shm") ? "/dev/shm" : (tmp && *tmp ? tmp : "/tmp");
  g_dir = base + "/teamgrasp-fuzz-problem." + std::to_string(::getpid());
  fs::create_directories(g_dir + "/robots/youbot");
  fs::create_directories(g_dir + "/p");
  g_problem = g_dir + "/p/problem.json";
  g_urdf = g_dir + "/robots/youbot/youbot.urdf";
  const std::string src = TEAMGRASP_SOURCE_DIR;
  g_chair = slurp(src + "/examples/chair/problem.json");
  g_youbot = slurp(src + "/examples/robots/youbot/youbot.urdf");
  put(g_urdf, g_youbot.data(), g_youbot.size());
  const std::string standard = slurp(src + "/examples/robots/youbot/youbot_standard.urdf");  // examples/chair_mixed
  put(g_dir + "/robots/youbot/youbot_standard.urdf", standard.data(), standard.size());
  std::atexit(cleanup);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool urdf_mode = data[0] & 1;
  const char* text = reinterpret_cast<const char*>(data + 1);
  const std::size_t n = size - 1;
  if (urdf_mode) {
    put(g_urdf, text, n);
    put(g_problem, g_chair.data(), g_chair.size());
  } else {
    put(g_urdf, g_youbot.data(), g_youbot.size());
    put(g_problem, text, n);
  }
  try {
    (void)teamgrasp::formats::load_problem(g_problem);
  } catch (const teamgrasp::formats::InputError&) {
  } catch (const teamgrasp::formats::CacheError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_problem: %s mode: unexpected exception (exit 3 in the tool): %s: %s\n",
                 urdf_mode ? "urdf" : "problem", typeid(e).name(), e.what());
    std::abort();
  }
  return 0;
}
