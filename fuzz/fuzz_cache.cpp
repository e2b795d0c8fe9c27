// libFuzzer target: the cache reader and everything the planner reads from a
// cache. The bytes are a cache file; before it is written (to a private file
// under /dev/shm, $TMPDIR or /tmp) the harness recomputes every checksum it can
// (each section's that lies inside the file, the table's and the header's),
// so that mutations reach the contents instead of stopping at a checksum.
// Then: CacheReader::open (magic, version, header, table, checksums, contents)
// -> Csp::from_cache -> a short exact and anytime search (a few milliseconds)
// -> the plan file (robots, configurations, regrasp paths) -> every regrasp
// graph's path between its first and last node.
//
// A bad cache must end in formats::CacheError; any other exception is a
// finding (the command-line tool would exit 3), as are the sanitizers'
// reports, crashes, hangs (-timeout) and running out of memory.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <typeinfo>
#include <vector>

#include "formats/cache.hpp"
#include "formats/error.hpp"
#include "formats/plan.hpp"
#include "planner/csp.hpp"
#include "planner/obstacles.hpp"
#include "planner/plan_file.hpp"
#include "planner/regrasp_path.hpp"
#include "planner/solver.hpp"

namespace fs = std::filesystem;
namespace fc = teamgrasp::formats::cache;
using namespace teamgrasp;

namespace {

std::string g_path;

void cleanup() {
  std::error_code ec;
  if (!g_path.empty()) fs::remove(g_path, ec);
}

/// Recomputes the checksums of a cache image in place, where the table lies in it.
void fix_checksums(std::vector<std::uint8_t>& b) {
  if (b.size() < sizeof(fc::Header)) return;
  fc::Header h;
  std::memcpy(&h, b.data(), sizeof h);
  const std::uint64_t count = h.section_count;
  if (count <= 4096 && sizeof h + count * sizeof(fc::SectionEntry) <= b.size()) {
    for (std::uint64_t i = 0; i < count; ++i) {
      fc::SectionEntry e;
      std::memcpy(&e, b.data() + sizeof h + i * sizeof e, sizeof e);
      if (e.offset <= b.size() && e.size <= b.size() - e.offset) {
        e.checksum = fc::checksum(b.data() + e.offset, e.size);
        std::memcpy(b.data() + sizeof h + i * sizeof e, &e, sizeof e);
      }
    }
    h.table_checksum = fc::checksum(b.data() + sizeof h, count * sizeof(fc::SectionEntry));
  }
  h.header_checksum = fc::header_checksum(h);
  std::memcpy(b.data(), &h, sizeof h);
}

void run(const std::string& path) {
  const auto reader = formats::CacheReader::open(path);
  const planner::Csp csp = planner::Csp::from_cache(reader);
  for (const char* algorithm : {"exact", "anytime"}) {
    planner::PlanOptions opt;
    opt.time_limit = 0.005;
    opt.threads = 1;
    opt.local.max_steps = 200;
    opt.local.restarts = 1;
    const auto res = planner::plan(csp, algorithm, opt);
    if (res.time_to_first >= 0) {
      std::string why;
      if (!planner::check_plan(csp, res.plan, &why)) {
        std::fprintf(stderr, "fuzz_cache: %s returned a plan that check_plan refuses: %s\n", algorithm, why.c_str());
        std::abort();
      }
    }
    formats::PlanFile file;
    std::string error;
    (void)planner::make_plan_file(reader, csp, res, algorithm, 1, file, error);
  }
  // The obstacle masks over the file's geometry (kinematic trees, hulls,
  // triangles, value boxes) and a restricted CSP of what they leave.
  const formats::CacheView view(reader);
  if (const auto geo = planner::CellGeometry::from_cache(view, csp)) {
    planner::ObstacleBox box;
    box.size = {0.3, 0.3, 0.3};
    box.pose = {0.1, -0.2, 0.2, 0.1, 0.2, 0.3};
    const auto touching = geo->touching({box});
    std::vector<planner::Bitset> keep;
    for (const auto& t : touching) {
      planner::Bitset k(t.size(), true);
      k.and_not_with(t);
      keep.push_back(std::move(k));
    }
    const planner::Csp restricted = csp.restricted(keep, {});
    (void)restricted.variable_count();
  }
  for (int o = 0; o < csp.operation_count(); ++o) {
    const auto g = planner::RegraspGraphView::find(view, static_cast<std::uint32_t>(o));
    if (!g) continue;
    for (int k = 0; k < csp.operation(o).variable_count; ++k) {
      const auto& v = csp.variable(csp.operation(o).first_variable + k);
      if (v.size > 0) (void)g->path(v.grasp[0], v.grasp[v.size - 1]);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* tmp = std::getenv("TMPDIR");
  const std::string base = fs::is_directory("/dev/shm") ? "/dev/shm" : (tmp && *tmp ? tmp : "/tmp");
  g_path = base + "/teamgrasp-fuzz-cache." + std::to_string(::getpid()) + ".tgc";
  std::atexit(cleanup);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> b(data, data + size);
  fix_checksums(b);
  {
    std::ofstream out(g_path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
    if (!out) {
      std::fprintf(stderr, "fuzz_cache: cannot write %s\n", g_path.c_str());
      std::abort();
    }
  }
  try {
    run(g_path);
  } catch (const formats::CacheError&) {
  } catch (const formats::InputError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_cache: unexpected exception (exit 3 in the tool): %s: %s\n", typeid(e).name(), e.what());
    std::abort();
  }
  return 0;
}
