#pragma once
/// \file What a precompute will take, said before it starts: the work
/// (grasp samples and candidates, base poses per grasp, values, pair-table
/// cells) and the memory, as upper bounds from the problem and the sampling,
/// so that `check` and `precompute` refuse a problem that cannot fit
/// (formats/README.md, "Limits") instead of failing hours in.
#include <cstdint>
#include <string>
#include <vector>

#include "formats/problem.hpp"
#include "precompute/pipeline.hpp"

namespace teamgrasp::precompute {

struct WorkEstimate {
  /// One memory term: what it is, its bytes, and the problem field or
  /// option that sets it (a JSON pointer or an option name).
  struct Term {
    std::string what, parameter;
    double bytes = 0;
  };
  // Counts, upper bounds.
  double grasp_samples = 0;     ///< surface samples over every (robot type, part)
  double grasp_candidates = 0;  ///< samples x approach directions: grasps before the antipodal test
  double base_candidates = 0;   ///< base poses generated per grasp, the most over the types
  double values = 0;            ///< variables x the cap per variable
  double table_cells = 0;       ///< value pairs of the pair tables, both orientations
  double tables = 0;
  // Bytes.
  double cache_bytes = 0;   ///< the cache file, at most
  double memory_bytes = 0;  ///< the process's peak, at most (the largest stage plus what stays)
  std::vector<Term> terms;  ///< memory by term, largest first
  /// Seconds on this kind of machine, from the per-unit costs measured on
  /// the bundled chair (precompute/estimate.cpp): a rough guide, not a bound.
  double seconds = 0;
  int threads = 1;
  /// The parts' triangles and placements of the cache's geometry section,
  /// which has limits of its own (formats/cell_geometry.hpp).
  std::uint64_t part_triangles = 0, part_placements = 0;
};

/// The estimate of `teamgrasp precompute` of `pb` with `opt` (resolution,
/// cap, threads). Builds each robot type's IK model (as the precompute does)
/// for the base grid; no sampling is done.
WorkEstimate estimate_work(const formats::Problem& pb, const PrecomputeOptions& opt);

/// "about 1.2 GB of memory at most (grasps 900 MB), a cache of at most
/// 40 MB, 2.1e6 grasp candidates, 3,700 base poses per grasp, about 35 s".
std::string describe(const WorkEstimate& e);

/// The memory a precompute on `threads` threads may take: `max_memory` when
/// non-zero, else the least of the memory available now (MemAvailable), this
/// process's data limit (ulimit -d) and its address-space limit (ulimit -v)
/// less what the process maps beyond its data (libraries, per-thread arenas).
std::uint64_t memory_limit(std::uint64_t max_memory, int threads);

/// Parses "800M", "4G", "4GiB", "1.5G", "123456" (bytes; K, M, G, T are
/// powers of 1024). Throws std::invalid_argument.
std::uint64_t parse_bytes(const std::string& s);

/// Throws formats::InputError naming the problem file, the parameter of the
/// largest memory term and both figures when the estimate exceeds `limit`
/// (`from_option`: the limit came from --max-memory), or naming /parts when
/// the parts' geometry exceeds the cache's limits.
void check_memory(const formats::Problem& pb, const WorkEstimate& e, std::uint64_t limit, bool from_option);

}  // namespace teamgrasp::precompute
