// bench_online --cache C [--runs 10] [--out DIR]: the online path on one cache.
// In process, each stage of `teamgrasp plan` on its own (CacheReader::open with
// every checksum and the content checks, Csp::from_cache, the exact search to
// a proven optimum, the portfolio at 2 threads, the plan file built and
// written), then `teamgrasp plan` end to end as a process (fork, exec, load,
// plan, write, exit; spawned, not forked), and the same command through teamgrasp-offline (the
// executable with every subcommand's libraries) for the ratio, with
// --algorithm exact and with --sync, all interleaved run by run. Then cold
// against warm: the cache file evicted from the page cache before each cold
// run (bench/online/page_cache.hpp), CacheReader::open in process and
// `teamgrasp plan` as a process, each plan to a fresh output path; with
// --drop-caches (root) a third arm runs `teamgrasp plan` after `sync` and
// `echo 1 > /proc/sys/vm/drop_caches`, which empties the page cache of every
// file no process maps, the executable's and its own libraries' pages too. Medians (min..max) of
// --runs after one untimed warm-up; DIR/online.json.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "formats/cache.hpp"
#include "formats/plan.hpp"
#include "planner/csp.hpp"
#include "planner/plan_file.hpp"
#include "planner/solver.hpp"
#include "page_cache.hpp"
#include "report.hpp"

extern char** environ;

using namespace teamgrasp;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// One process run of argv, its wall time (spawn to wait); stdout/stderr to
// /dev/null. posix_spawn (vfork and exec, as
// hyperfine and a robot's executive start a command): a fork of this process,
// which holds the cache, would copy its page tables into every measurement.
double run_process(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  const auto t0 = Clock::now();
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot run " + args[0] + ": " + std::strerror(rc));
  int status = 0;
  ::waitpid(pid, &status, 0);
  const double t = since(t0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error(args[0] + " exited with " + std::to_string(WEXITSTATUS(status)));
  return t;
}

// The stages of `teamgrasp plan` in process, run 0 untimed (it warms the page
// cache and the allocator).
struct Stages {
  std::vector<double> open, csp, exact, portfolio, write;
  int optimum = -1, portfolio_regrasps = -1;
  std::uint64_t nodes = 0, searches = 0;
};

Stages time_stages(const std::string& cache, const std::string& plan_path, int runs) {
  Stages st;
  for (int r = 0; r <= runs; ++r) {
    auto t0 = Clock::now();
    const auto reader = formats::CacheReader::open(cache);
    const double a = since(t0);
    t0 = Clock::now();
    const auto csp = planner::Csp::from_cache(reader);
    const double b = since(t0);
    planner::PlanOptions opt;
    opt.seed = 1;
    opt.threads = 1;
    t0 = Clock::now();
    const auto ex = planner::plan_exact(csp, opt);
    const double c = since(t0);
    opt.threads = 2;
    t0 = Clock::now();
    const auto pf = planner::plan(csp, "portfolio", opt);
    const double d = since(t0);
    t0 = Clock::now();
    formats::PlanFile file;
    std::string error;
    if (!planner::make_plan_file(reader, csp, pf, "portfolio", 1, file, error)) throw std::runtime_error(error);
    formats::write_plan(plan_path, file, formats::Flush::Rename);  // as teamgrasp plan without --sync
    const double e = since(t0);
    if (ex.status != planner::PlanStatus::Optimal) throw std::runtime_error("the exact search proved no optimum");
    st.optimum = ex.plan.regrasps;
    st.portfolio_regrasps = pf.plan.regrasps;
    st.nodes = ex.stats.nodes;
    st.searches = ex.stats.searches;
    if (r == 0) continue;
    st.open.push_back(a);
    st.csp.push_back(b);
    st.exact.push_back(c);
    st.portfolio.push_back(d);
    st.write.push_back(e);
  }
  return st;
}

// `teamgrasp plan` as a process: lean, the offline executable, --algorithm
// exact and --sync, interleaved so that drift hits all alike (after one
// untimed run of each executable).
struct Processes {
  std::vector<double> lean, offline, exact, sync;
};

Processes time_processes(const std::string& cache, const std::string& plan_path, int runs) {
  const std::vector<std::string> lean = {TEAMGRASP_BIN, "plan", cache, "-o", plan_path};
  const std::vector<std::string> full = {TEAMGRASP_OFFLINE_BIN, "plan", cache, "-o", plan_path};
  std::vector<std::string> exact = lean, sync = lean;
  exact.insert(exact.end(), {"--algorithm", "exact"});
  sync.push_back("--sync");
  run_process(lean);
  run_process(full);
  Processes p;
  for (int r = 0; r < runs; ++r) {
    p.lean.push_back(run_process(lean));
    p.offline.push_back(run_process(full));
    p.exact.push_back(run_process(exact));
    p.sync.push_back(run_process(sync));
  }
  return p;
}

// Cold and warm, interleaved: the cache evicted (and checked evicted) before
// each cold run; each plan to a fresh output path.
struct ColdWarm {
  std::vector<double> cold_open, warm_open, cold_cli, warm_cli, dropped_cli, resident_before_cold;
};

// The kernel's whole page cache emptied (root only): dirty pages written
// first, then clean ones dropped.
void drop_caches() {
  ::sync();
  std::FILE* f = std::fopen("/proc/sys/vm/drop_caches", "w");
  if (f == nullptr) throw std::runtime_error(std::string("cannot write /proc/sys/vm/drop_caches: ") + std::strerror(errno));
  const bool ok = std::fputs("1\n", f) >= 0;
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error("writing /proc/sys/vm/drop_caches failed");
}

ColdWarm time_cold_warm(const std::string& cache, const std::string& out, int runs, bool drop) {
  ColdWarm cw;
  for (int r = 0; r < runs; ++r) {
    for (const bool cold : {true, false}) {
      if (cold) {
        bench::evict(cache);
        cw.resident_before_cold.push_back(bench::resident(cache));
      }
      auto t0 = Clock::now();
      { const auto reader = formats::CacheReader::open(cache); }
      (cold ? cw.cold_open : cw.warm_open).push_back(since(t0));
    }
    for (const bool cold : {true, false}) {
      if (cold) bench::evict(cache);
      const std::string fresh = out + "/online-fresh-" + std::to_string(r) + (cold ? "-cold" : "-warm") + ".json";
      (cold ? cw.cold_cli : cw.warm_cli).push_back(run_process({TEAMGRASP_BIN, "plan", cache, "-o", fresh}));
      std::filesystem::remove(fresh);
    }
    if (drop) {
      drop_caches();
      const std::string fresh = out + "/online-fresh-" + std::to_string(r) + "-dropped.json";
      cw.dropped_cli.push_back(run_process({TEAMGRASP_BIN, "plan", cache, "-o", fresh}));
      std::filesystem::remove(fresh);
    }
  }
  return cw;
}

void report(const std::string& cache, const std::string& out, int runs, const Stages& st, const Processes& p,
            const ColdWarm& cw) {
  using bench::show;
  using bench::summarize;
  const auto so = summarize(st.open), sc = summarize(st.csp), se = summarize(st.exact), sp = summarize(st.portfolio),
             sw = summarize(st.write), sl = summarize(p.lean), sf = summarize(p.offline), sx = summarize(p.exact),
             ss = summarize(p.sync);
  std::printf("online path on %s (%d runs, medians (min..max))\n", cache.c_str(), runs);
  std::printf("  CacheReader::open (checksums, contents) %s\n", show(so, "s").c_str());
  std::printf("  Csp::from_cache                          %s\n", show(sc, "s").c_str());
  std::printf("  plan_exact, proven optimum %d regrasps   %s (%llu nodes, %llu searches)\n", st.optimum, show(se, "s").c_str(),
              static_cast<unsigned long long>(st.nodes), static_cast<unsigned long long>(st.searches));
  std::printf("  portfolio (2 threads), %d regrasps       %s\n", st.portfolio_regrasps, show(sp, "s").c_str());
  std::printf("  make_plan_file + write_plan              %s\n", show(sw, "s").c_str());
  std::printf("  teamgrasp plan (process, end to end)     %s\n", show(sl, "s").c_str());
  std::printf("  teamgrasp plan --algorithm exact         %s\n", show(sx, "s").c_str());
  std::printf("  teamgrasp plan --sync (fsync, rename)    %s\n", show(ss, "s").c_str());
  std::printf("  teamgrasp-offline plan (all libraries)   %s\n", show(sf, "s").c_str());
  std::printf("  ratio offline / lean (medians)           %.2f\n", sf.median / sl.median);
  const auto sco = summarize(cw.cold_open), swo = summarize(cw.warm_open), scc = summarize(cw.cold_cli),
             swc = summarize(cw.warm_cli), sres = summarize(cw.resident_before_cold);
  std::printf("  cold (cache evicted, %.0f %% resident after eviction at most) against warm, fresh output paths:\n",
              100 * sres.max);
  std::printf("    CacheReader::open   cold %s, warm %s, ratio %.2f\n", show(sco, "s").c_str(), show(swo, "s").c_str(),
              sco.median / swo.median);
  std::printf("    teamgrasp plan      cold %s, warm %s, ratio %.2f\n", show(scc, "s").c_str(), show(swc, "s").c_str(),
              scc.median / swc.median);
  nlohmann::json dropped = "not run (needs --drop-caches, as root)";
  if (!cw.dropped_cli.empty()) {
    const auto sd = summarize(cw.dropped_cli);
    std::printf("    teamgrasp plan after drop_caches (the page cache emptied, the executable's pages too) %s\n", show(sd, "s").c_str());
    dropped = {{"teamgrasp_plan_s", bench::to_json(sd)}};
  }
  bench::write_json(out + "/online.json",
                    {{"bench", "online"}, {"context", bench::context()}, {"cache", cache}, {"runs", runs},
                     {"cache_bytes", std::filesystem::file_size(cache)}, {"optimum", st.optimum},
                     {"exact_nodes", st.nodes}, {"exact_searches", st.searches},
                     {"open_s", bench::to_json(so)}, {"from_cache_s", bench::to_json(sc)},
                     {"exact_s", bench::to_json(se)}, {"portfolio_s", bench::to_json(sp)},
                     {"write_s", bench::to_json(sw)}, {"teamgrasp_plan_s", bench::to_json(sl)},
                     {"teamgrasp_offline_plan_s", bench::to_json(sf)}, {"ratio_offline_over_lean", sf.median / sl.median},
                     {"teamgrasp_plan_exact_s", bench::to_json(sx)}, {"teamgrasp_plan_sync_s", bench::to_json(ss)},
                     {"cold",
                      {{"evicted_with", "posix_fadvise(POSIX_FADV_DONTNEED)"},
                       {"resident_fraction_after_eviction", bench::to_json(sres)},
                       {"open_s", bench::to_json(sco)},
                       {"teamgrasp_plan_s", bench::to_json(scc)}}},
                     {"drop_caches", dropped},
                     {"warm_fresh_output", {{"open_s", bench::to_json(swo)}, {"teamgrasp_plan_s", bench::to_json(swc)}}}});
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_online: the stages of teamgrasp plan on one cache, and the command end to end"};
  std::string cache, out = "bench-out";
  int runs = 10;
  bool drop = false;
  app.add_option("--cache", cache, "cache file (teamgrasp precompute)")->required();
  app.add_option("--runs", runs, "timed runs per measurement")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--out", out, "folder for online.json")->capture_default_str();
  app.add_flag("--drop-caches", drop,
               "also time teamgrasp plan after emptying the kernel's whole page cache (root: /proc/sys/vm/drop_caches)");
  CLI11_PARSE(app, argc, argv);
  try {
    std::filesystem::create_directories(out);
    const std::string plan_path = out + "/online-plan.json";
    const Stages st = time_stages(cache, plan_path, runs);
    const Processes p = time_processes(cache, plan_path, runs);
    const ColdWarm cw = time_cold_warm(cache, out, runs, drop);
    report(cache, out, runs, st, p, cw);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_online: error: %s\n", e.what());
    return 3;
  }
}
