#pragma once
/// \file Internal: the options and the report that `teamgrasp precompute` and
/// `teamgrasp-precompute-mpi` share.
#include <memory>
#include <string>
#include <vector>

#include "formats/problem.hpp"
#include "precompute/database.hpp"

namespace CLI {
class App;
}

namespace teamgrasp::cli {

struct PrecomputeArgs {
  std::string problem, output, resolution = "default";
  int threads = 0;
  std::uint64_t seed = 1;
  int cap = -1;
  double pair_margin = 0;
  bool skip_regrasp = false;
  bool quiet = false;              // no progress display
  double progress_interval = 5;    // s between a log's progress lines
  std::vector<std::string> package_path;
  std::string shard, reuse;  // `precompute` only
  std::string max_memory;    // --max-memory, "" for the machine's (precompute::memory_limit)
};

/// Registers the options both programs take on `cmd`.
void add_precompute_options(CLI::App& cmd, PrecomputeArgs& a);
/// Loads the problem and refuses, before any work, an output that is one of
/// its inputs or in a folder that is missing or not writable; prints mesh repairs.
formats::Problem load_for_precompute(const PrecomputeArgs& a, const std::vector<std::string>& also_inputs = {});
/// "" when the team can staff every operation, else the message (exit 1).
std::string team_problem(const formats::Problem& pb);
precompute::DatabaseOptions database_options(const PrecomputeArgs& a);
/// The work and memory estimate (precompute/estimate.hpp), printed on stderr
/// unless --quiet; throws formats::InputError (exit 2) when the memory
/// estimate exceeds --max-memory or what the process may take.
void check_estimate(const PrecomputeArgs& a, const formats::Problem& pb, const precompute::DatabaseOptions& opt);

/// The progress display of one precompute, for as long as it lives: on a
/// terminal a line rewritten in place; otherwise (a log) a line when each
/// stage begins and every --progress-interval seconds a line with the stage,
/// its share done and an estimate of its time left (precompute/progress.hpp);
/// nothing with --quiet or when `enabled` is false (MPI ranks other than 0).
/// Sets opt.pre.progress and opt.pre.meter.
class PrecomputeProgress {
 public:
  PrecomputeProgress(const PrecomputeArgs& a, precompute::DatabaseOptions& opt, bool enabled = true);
  ~PrecomputeProgress();
  /// Erases the terminal line, before a report or an error is printed.
  void clear();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
/// This process's peak resident memory (MB).
long peak_resident_mb();
/// The stage-by-stage report on stdout.
void print_precompute_report(const formats::Problem& pb, const PrecomputeArgs& a, const precompute::DatabaseReport& rep,
                             double total_seconds, const std::string& what);

}  // namespace teamgrasp::cli
