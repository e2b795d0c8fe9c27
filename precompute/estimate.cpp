#include "precompute/estimate.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "formats/error.hpp"
#include "formats/cell_geometry.hpp"
#include "precompute/cell.hpp"
#include "precompute/ik.hpp"

namespace teamgrasp::precompute {

namespace {

// Per-unit costs on one thread of this project's reference machine (2
// cores), measured on the bundled chair at the default resolution
// (bench/README.md, "estimate"): seconds per grasp candidate (ray casts and
// gripper boxes), per base pose tried (reachability, IK, the collision
// filters), per pair-table cell (one value pair, one orientation) and per
// (value pair, transfer) of a regrasp graph; and the base poses tried per
// value kept (the chair's 10.8 million for 20,000 values). The number of
// base poses tried depends on how often they succeed, which nothing knows
// before trying: the time is a guide, not a bound.
constexpr double kSecondsPerCandidate = 1.0e-6;
constexpr double kSecondsPerBaseTry = 6.7e-7;
constexpr double kSecondsPerCell = 2.4e-8;
constexpr double kSecondsPerGraphPair = 5.1e-7;
constexpr double kTriesPerValue = 540;
// What a process of the project takes before any problem data (code,
// libraries, models; the chair at the coarse resolution peaks at 40 MB).
constexpr double kBaseBytes = 40e6;

double padded_bits(double n) { return std::ceil(n / 512) * 512; }

std::string bytes_text(double b) {
  char buf[32];
  if (b >= 1e9) std::snprintf(buf, sizeof buf, "%.1f GB", b / 1e9);
  else if (b >= 1e6) std::snprintf(buf, sizeof buf, "%.0f MB", b / 1e6);
  else std::snprintf(buf, sizeof buf, "%.0f kB", b / 1e3);
  return buf;
}

std::string count_text(double n) {
  char buf[32];
  if (n >= 1e6) std::snprintf(buf, sizeof buf, "%.2g", n);
  else std::snprintf(buf, sizeof buf, "%.0f", n);
  return buf;
}

}  // namespace

WorkEstimate estimate_work(const formats::Problem& pb, const PrecomputeOptions& opt) {
  WorkEstimate e;
  const EffectiveSampling es = effective_sampling(pb, opt);
  e.threads = opt.threads > 0 ? opt.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const double T = static_cast<double>(pb.types.size());
  const double approaches = std::max(1.0, std::round(360.0 / es.approach_step_deg));
  const double cell = es.grasp_spacing * es.grasp_spacing;
  const double grasp_bytes = sizeof(Grasp);
  // Grasps: every (type, part) samples the part's surface at every approach.
  double largest_part = 0;
  for (const auto& part : pb.parts) {
    const double samples = formats::surface_area(part) / cell;
    largest_part = std::max(largest_part, samples);
    e.grasp_samples += T * samples;
  }
  e.grasp_candidates = e.grasp_samples * approaches;
  // Base poses per grasp, from each type's reach.
  const double yaw_step = es.base_yaw_step_deg * M_PI / 180.0;
  for (const auto& t : pb.types) {
    const WholeBodyIk ik(t.model, IkOptions{opt.position_tolerance, opt.rotation_tolerance, 50, 8, 4});
    e.base_candidates = std::max(e.base_candidates, static_cast<double>(ik.base_candidate_bound(es.base_spacing, yaw_step)));
  }
  // Values and tables.
  const double cap = es.cap_per_variable;
  const double V = static_cast<double>(pb.variables.size());
  e.values = V * cap;
  const double stride = joint_stride(pb);
  const double value_bytes = 12 + 8 * (5 + stride);  // part, grasp, type; x, y, yaw, opening, quality; joints
  double largest_op_cells = 0;
  for (const auto& op : pb.operations) {
    const double k = static_cast<double>(op.inputs.size());
    const double cells = k * (k - 1) * cap * padded_bits(cap);
    e.table_cells += cells;
    e.tables += k * (k - 1) / 2;
    largest_op_cells = std::max(largest_op_cells, cells);
  }
  // Memory: the grasps (and the frame's copy, below) stay from their stage
  // to the end; the largest of the grasp stage's transient (one part's
  // samples and candidates),
  // the value stage's (the values, each thread's base poses and found
  // values) and the table stage's (one operation's tables and the placed
  // shapes of its values) and the encoded frame comes on top.
  // A sample's grasps grow by doubling (up to 2x their size, 1.5x as a
  // rule), then are gathered into a vector of the part's exact size.
  const double kept_grasps = e.grasp_candidates * grasp_bytes;
  const double grasp_stage = largest_part * (approaches * grasp_bytes * 3 + 96);
  const double bases = e.threads * std::max(e.base_candidates, 1.0) * 24;
  const double value_stage = e.values * value_bytes + e.threads * 4 * cap * value_bytes + bases;
  std::size_t shapes = 0;
  for (const auto& t : pb.types) {
    std::size_t n = 0;
    for (const auto& l : t.model.links) n += l.collisions.size();
    shapes = std::max(shapes, n);
  }
  double widest = 0;
  for (const auto& op : pb.operations) widest = std::max(widest, static_cast<double>(op.inputs.size()));
  const double table_stage = largest_op_cells / 8 + widest * cap * (static_cast<double>(shapes) + 8) * 160 + e.values * value_bytes;
  // The grasps as the cache holds them (about 120 bytes each): in the
  // database's frame from the grasp stage on, and once more as its encoded
  // bytes while the cache is written.
  const double frame = e.grasp_candidates * 120;
  e.terms = {
      {"grasps (" + count_text(e.grasp_candidates) + " candidates)", "larger /sampling/grasp_spacing or /sampling/approach_step_deg",
       kept_grasps + frame + std::max(grasp_stage, frame)},
      {"base poses (" + count_text(e.base_candidates) + " per grasp, " + std::to_string(e.threads) + " threads)",
       "larger /sampling/base_spacing or /sampling/base_yaw_step_deg", bases},
      {"values (" + count_text(e.values) + ")", "smaller --cap", value_stage - bases},
      {"pair tables (" + count_text(e.tables) + ", the largest operation's at once)", "smaller --cap", table_stage},
  };
  e.memory_bytes = kBaseBytes + kept_grasps + frame + std::max({grasp_stage, value_stage, table_stage, frame});
  std::sort(e.terms.begin(), e.terms.end(), [](const auto& a, const auto& b) { return a.bytes > b.bytes; });
  const auto counts = part_geometry_counts(pb);
  e.part_triangles = counts.triangles;
  e.part_placements = counts.placements;
  e.cache_bytes = static_cast<double>(counts.triangles) * 72 + static_cast<double>(counts.placements) * 104 + e.table_cells / 8 + e.values * value_bytes + e.grasp_candidates * 120;
  const double tries = e.values * kTriesPerValue;
  const double graph_pairs = static_cast<double>(pb.transfers.size()) * cap * cap;
  e.seconds = (e.grasp_candidates * kSecondsPerCandidate + tries * kSecondsPerBaseTry + e.table_cells * kSecondsPerCell +
               graph_pairs * kSecondsPerGraphPair) /
              e.threads;
  return e;
}

std::string describe(const WorkEstimate& e) {
  std::string s = "about " + bytes_text(e.memory_bytes) + " of memory at most (" + e.terms.front().what + " " +
                  bytes_text(e.terms.front().bytes) + "), a cache of at most " + bytes_text(e.cache_bytes) + ", " +
                  count_text(e.grasp_candidates) + " grasp candidates, " + count_text(e.base_candidates) +
                  " base poses per grasp, " + count_text(e.values) + " values";
  char buf[64];
  std::snprintf(buf, sizeof buf, ", roughly %.0f s on %d threads", e.seconds, e.threads);
  return s + buf;
}

std::uint64_t memory_limit(std::uint64_t max_memory, int threads) {
  if (max_memory) return max_memory;
  std::uint64_t limit = UINT64_MAX;
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::uint64_t kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") limit = kb * 1024;
  // An address-space limit counts what the process maps beyond its data:
  // the libraries and each thread's malloc arena and stack (the chair at the
  // coarse resolution, 40 MB resident, needs between 300 and 400 MB of
  // address space on 2 threads).
  const std::uint64_t mapped = (300ull + 64ull * static_cast<std::uint64_t>(std::max(threads, 1))) << 20;
  rlimit rl{};
  if (::getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY)
    limit = std::min<std::uint64_t>(limit, rl.rlim_cur > mapped ? rl.rlim_cur - mapped : 0);
  if (::getrlimit(RLIMIT_DATA, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) limit = std::min<std::uint64_t>(limit, rl.rlim_cur);
  return limit;
}

std::uint64_t parse_bytes(const std::string& s) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    throw std::invalid_argument("\"" + s + "\" is not a size (a number with K, M, G or T, such as 4G)");
  }
  std::string unit = s.substr(used);
  if (!unit.empty() && (unit.back() == 'B' || unit.back() == 'b')) unit.pop_back();
  if (!unit.empty() && unit.back() == 'i') unit.pop_back();
  double f = 1;
  if (unit == "K" || unit == "k") f = 1024.0;
  else if (unit == "M" || unit == "m") f = 1024.0 * 1024;
  else if (unit == "G" || unit == "g") f = 1024.0 * 1024 * 1024;
  else if (unit == "T" || unit == "t") f = 1024.0 * 1024 * 1024 * 1024;
  else if (!unit.empty()) throw std::invalid_argument("\"" + s + "\": unknown unit \"" + unit + "\" (use K, M, G or T)");
  if (!(v > 0) || !std::isfinite(v * f) || v * f >= 1.8e19) throw std::invalid_argument("\"" + s + "\" is not a positive size");
  return static_cast<std::uint64_t>(v * f);
}

void check_memory(const formats::Problem& pb, const WorkEstimate& e, std::uint64_t limit, bool from_option) {
  if (e.part_triangles > formats::cell::kMaxTriangles || e.part_placements > formats::cell::kMaxPlacements)
    throw formats::InputError(pb.path, "/parts",
                              "the parts' shapes make " + std::to_string(e.part_triangles) + " triangles and the operations " +
                                  std::to_string(e.part_placements) + " part placements; a cache holds at most " +
                                  std::to_string(formats::cell::kMaxTriangles) + " and " +
                                  std::to_string(formats::cell::kMaxPlacements) +
                                  " (formats/README.md, \"Geometry\"): give fewer or simpler shapes");
  if (e.memory_bytes <= static_cast<double>(limit)) return;
  const auto& top = e.terms.front();
  const auto slash = top.parameter.find('/');
  const std::string pointer = slash == std::string::npos ? "" : top.parameter.substr(slash, top.parameter.find(' ', slash) - slash);
  throw formats::InputError(pb.path, pointer,
                            "the precompute would take " + describe(e) + ", over the " + bytes_text(static_cast<double>(limit)) +
                                (from_option ? " of --max-memory" : " this process may take (available memory, ulimit)") +
                                "; give a " + top.parameter + ", --resolution coarse, or more --max-memory");
}

}  // namespace teamgrasp::precompute
