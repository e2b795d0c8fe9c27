#pragma once
// Internal to teamgrasp-bench: the subcommands.
#include <cstdint>
#include <map>
#include <vector>
#include <string>

#include "report.hpp"

namespace teamgrasp::bench {

struct PaperArgs {
  std::string out, cache;
  int runs = 10;
  double time_limit = 300;
};
struct BlockArgs {
  std::string out;
  int repetitions = 5;
  std::uint64_t seed = 1;
  double cap = 60;  ///< csp: seconds per MiniZinc, Gecode and plan_exact run
  bool protocol_only = false;  ///< ik: only TRAC-IK's protocol (the table of record), not the LMA extras
  int ik_poses = 10000;        ///< ik: targets per model (TRAC-IK's protocol: 10,000)
  std::string only;            ///< csp: only the cases whose name matches this regular expression
  bool wasm = true;            ///< csp: also MiniZinc's WebAssembly build (Chuffed, COIN-BC, HiGHS, Gecode)
};
struct ScalingArgs {
  std::string out;
  std::vector<int> sizes{3, 5, 10, 20, 50, 100};
  double cap = 60;
  int repetitions = 5;  ///< seeds 1..repetitions for every algorithm, in a shuffled order
  bool trees = true, chains = true;
  std::string resolution = "coarse";  // of the precompute: coarse (60 values per variable) or default (2,000)
};

struct RegraspArgs {
  std::string out;
  std::vector<int> triangles{1000, 10000, 100000};
  int repetitions = 5;
  std::string resolution = "coarse";
};

struct RenderArgs {
  std::string out;
  int repetitions = 15;
  std::string size = "1280x960";
  std::vector<int> threads{1, 2};
};

struct HardArgs {
  std::string out;
  double cap = 3;        ///< seconds per run, the same for every algorithm (Table I: like for like)
  int runs = 10;         ///< seeds 1..runs, for every algorithm (Alg. 1's rate of reaching the optimum)
  bool geometry = true;  ///< also the cluttered chair (precomputed with teamgrasp)
  std::string only;      ///< only the rows whose name matches this regular expression (all when empty)
};

struct MotionBenchArgs {
  std::string out;
  int repetitions = 5;               ///< seeds 1..repetitions
  int threads = 1;                   ///< moves planned side by side
  std::string resolution = "coarse";  ///< of the caches the plans come from
};

struct OnlineArgs {
  std::string out;
  int runs = 10;           ///< bench_online's timed runs per measurement
  int requests = 1000;     ///< bench_planner's requests per latency measurement
  bool drop_caches = true;  ///< the drop_caches arm, where this process may write /proc/sys/vm/drop_caches
  std::string chair_resolution = "default";  ///< of the chair's cache (coarse for a smoke test)
};

int run_online(const OnlineArgs& a);
int run_motion(const MotionBenchArgs& a);
int run_paper(const PaperArgs& a);
int run_hard(const HardArgs& a);
int run_ik(const BlockArgs& a);
int run_collision(const BlockArgs& a);
int run_csp(const BlockArgs& a);
int run_precompute(const BlockArgs& a);
int run_scaling(const ScalingArgs& a);
int run_regrasp(const RegraspArgs& a);
int run_render(const RenderArgs& a);

/// The chair's cache at `resolution`, made in `out` unless `cache` is given.
std::string ensure_chair_cache(const std::string& out, const std::string& cache, const std::string& resolution);

}  // namespace teamgrasp::bench
