// teamgrasp-bench csp: our exact optimum against MiniZinc + Gecode on the same
// CSPs (the model of planner/minizinc.hpp), timed on both sides at the same
// two levels:
//
//  - ours: CacheReader::open + Csp::from_cache + plan_exact ("with loading";
//    for an in-memory instance, Csp::from_spec + plan_exact), plan_exact
//    alone, and for a cache the CLI end to end (`teamgrasp plan --algorithm
//    exact`: process start, load, solve, plan file);
//  - MiniZinc: `minizinc --solver gecode` end to end (process start,
//    flattening, Gecode's solve), the flattening alone (`minizinc -c`), then
//    `fzn-gecode` on the flattened model (process start, FlatZinc parse and
//    solve) and Gecode's own solveTime from its statistics (the search only).
//
// The objective read back is the LAST solution printed before `==========`
// (the mark of a proven optimum), never the first one. Every MiniZinc and
// Gecode run is capped at --cap seconds; a run that reaches the cap is
// reported as such (with the best objective it printed), not timed as a
// solve; a run longer than 60 s is not repeated. Cases: the chair's coarse and default caches, and every instance of
// bench/instances/hard.hpp (known optima > 0).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <optional>
#include <regex>

#include "bench.hpp"
#include "formats/cache.hpp"
#include "planner/csp.hpp"
#include "planner/minizinc.hpp"
#include "planner/solver.hpp"

#include "bench/instances/hard.hpp"

namespace teamgrasp::bench {

using Clock = std::chrono::steady_clock;

namespace {
// A MiniZinc or Gecode run longer than this is not repeated (the chair's
// default cache takes minutes to flatten): its row has fewer runs.
constexpr double kRepeatBelow = 60;

double secs(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string quote(const std::string& s) { return "'" + s + "'"; }

// fzn-gecode prints the output variables of each solution (`t = array1d(1..K,
// [...]);`), `----------` after each and `==========` once the last is proven
// optimal: the regrasps of the last solution are the zeros of its t.
planner::MiniZincOutcome parse_fzn_output(const std::string& out) {
  const std::regex t_line(R"(^t = array1d\([^,]*, \[([^\]]*)\]\);)");
  // A model without transfers prints no t: no regrasps.
  return planner::parse_solutions(out, [&t_line](const std::string& line, int& zeros) {
    std::smatch m;
    if (!std::regex_search(line, m, t_line)) return false;
    zeros = 0;
    const std::string list = m[1];
    for (std::size_t p = 0; p < list.size();) {
      std::size_t q = list.find(',', p);
      if (q == std::string::npos) q = list.size();
      if (std::stoi(list.substr(p, q - p)) == 0) ++zeros;
      p = q + 1;
    }
    return true;
  }, 0);
}

// Gecode's own statistics line `%%%mzn-stat: solveTime=S` (or -1).
double stat_seconds(const std::string& out, const std::string& key) {
  std::smatch m;
  if (std::regex_search(out, m, std::regex("%%%mzn-stat: " + key + "=([0-9.eE+-]+)"))) return std::stod(m[1]);
  return -1;
}

struct Case {
  std::string name;
  std::string cache;                      ///< a cache file, or empty for an in-memory CSP
  std::function<planner::Csp()> make;     ///< the in-memory CSP
  int known = -1;                         ///< optimum known by construction (-1: none)
};

struct Side {
  std::vector<double> times;
  int optimum = -1;     ///< the objective of the last repetition that finished
  bool capped = false;  ///< some run reached the cap
  bool disagree = false;  ///< repetitions found different objectives
  void add(double t, int opt, bool proven) {
    if (!proven) {
      capped = true;
      if (optimum < 0) optimum = opt;
      return;
    }
    if (optimum >= 0 && optimum != opt && !capped) disagree = true;
    optimum = opt;
    times.push_back(t);
  }
};

nlohmann::json side_json(const Side& s) {
  nlohmann::json j{{"runs_proven", s.times.size()}, {"capped", s.capped}, {"objective", s.optimum}};
  if (!s.times.empty()) j["seconds"] = to_json(summarize(s.times));
  return j;
}

std::string show_side(const Side& s, double cap) {
  char buf[64];
  std::string t = s.times.empty() ? std::string("-") : show(summarize(s.times));
  if (s.capped) {
    std::snprintf(buf, sizeof buf, " [cap %.0f s reached, best %d]", cap, s.optimum);
    t += buf;
  }
  return t;
}

double median_or(const Side& s, double none) { return s.times.empty() ? none : summarize(s.times).median; }

// MiniZinc's WebAssembly build (npm package `minizinc`, pinned in
// bench/minizinc_wasm/package-lock.json) run in Node by
// bench/minizinc_wasm/run_wasm.mjs: set up once in OUT/minizinc_wasm with
// `npm ci`. Returns the folder, or "" with `why` when it cannot run here.
std::string setup_wasm(const std::string& out, std::string& why) {
  if (run_command("command -v node > /dev/null && command -v npm > /dev/null") != 0) {
    why = "node or npm is not installed";
    return "";
  }
  const std::string dir = out + "/minizinc_wasm", src = TEAMGRASP_SOURCE_DIR "/bench/minizinc_wasm";
  std::filesystem::create_directories(dir);
  for (const char* f : {"package.json", "package-lock.json", "run_wasm.mjs"})
    std::filesystem::copy_file(src + "/" + f, dir + "/" + f, std::filesystem::copy_options::overwrite_existing);
  std::string log;
  if (!std::filesystem::exists(dir + "/node_modules/minizinc/dist/minizinc.wasm") &&
      run_command("npm ci --no-audit --no-fund --prefix " + quote(dir) + " 2>&1", &log) != 0) {
    why = "npm ci failed: " + log.substr(log.size() > 300 ? log.size() - 300 : 0);
    return "";
  }
  return dir;
}

// One run of a WebAssembly solver: its summary line (bench/minizinc_wasm/run_wasm.mjs).
struct WasmRun {
  bool finished = false, optimal = false;
  int objective = -1;
  double wall = -1, solve = -1, flat = -1, init = -1, memory_mib = -1;
  std::string error;
};

WasmRun run_wasm(const std::string& wasm, const std::string& solver, const std::string& dir, double cap) {
  const std::string ms = std::to_string(static_cast<long long>(cap * 1000));
  // No ulimit -v here: V8 reserves address space for WebAssembly memory far beyond what it uses.
  const std::string cmd = "timeout -k 5 " + std::to_string(static_cast<int>(cap + 60)) + " node " + quote(wasm + "/run_wasm.mjs") +
                          " --solver " + solver + " " + quote(dir + "/teamgrasp.mzn") + " " + quote(dir + "/teamgrasp.dzn") +
                          " --time-limit " + ms + " -- --output-objective 2>&1";
  std::string out;
  run_command(cmd, &out);
  WasmRun w;
  const auto at = out.rfind("{\"type\":\"summary\"");
  if (at == std::string::npos) {
    w.error = "no summary (killed?): " + out.substr(out.size() > 300 ? out.size() - 300 : 0);
    return w;
  }
  const auto j = nlohmann::json::parse(out.substr(at, out.find('\n', at) - at), nullptr, false);
  if (j.is_discarded()) {
    w.error = "unreadable summary";
    return w;
  }
  w.finished = j.value("exitCode", -1) == 0;
  w.optimal = w.finished && j.value("status", "") == "OPTIMAL_SOLUTION";
  w.wall = j.value("wallMs", -1.0) / 1000;
  w.init = j.value("initMs", -1.0) / 1000;
  w.memory_mib = j.value("wasmMemMiB", -1.0);
  const auto& st = j.contains("statistics") ? j["statistics"] : nlohmann::json::object();
  w.flat = st.value("flatTime", -1.0);
  // COIN-BC's solveTime counts from the module's start, and Gecode's build gives none: only Chuffed's and HiGHS's.
  if (solver == "chuffed" || solver == "highs") w.solve = st.value("solveTime", -1.0);
  if (j.contains("solution") && j["solution"].contains("_objective")) w.objective = j["solution"]["_objective"].get<int>();
  if (j.contains("error")) w.error = j["error"].get<std::string>();
  return w;
}

}  // namespace

namespace {

// Everything measured on one case.
struct CaseRun {
  std::string dir;
  std::optional<formats::CacheReader> reader;
  std::optional<planner::Csp> csp;
  Side ours_load, ours_solve, ours_cli;
  std::string our_status;
  planner::MiniZincStats stats;
  double export_s = 0;
  Side e2e, flatten, fzn, gecode_solve, gecode_init, fzn_free, free_solve;
  std::string note;
  bool fzn_ok = false;
  nlohmann::json wasm_rows = nlohmann::json::object();
  std::map<std::string, Side> wasm_e2e, wasm_solve;
  bool wasm_agree = true;
  bool agree = false;
};

// What every case shares: the options, the tools and their versions; and
// the steps of one case.
struct CspBench {
  explicit CspBench(const BlockArgs& args) : a(args), cap(args.cap) {}
  const BlockArgs& a;
  double cap = 0;
  std::string ms, guard, wasm, wasm_versions, mzn_version, gecode_version;

  // Our side: with and without loading, and as a process for a cache.
  void ours(const Case& c, CaseRun& run) const {
    for (int rep = 0; rep < a.repetitions; ++rep) {
      planner::PlanOptions opt;
      opt.seed = a.seed + rep;
      opt.time_limit = cap;
      auto t0 = Clock::now();
      {
        std::optional<formats::CacheReader> r2;
        std::optional<planner::Csp> c2;
        if (!c.cache.empty()) {
          r2.emplace(formats::CacheReader::open(c.cache));
          c2.emplace(planner::Csp::from_cache(*r2));
        } else {
          c2.emplace(c.make());
        }
        const auto r = planner::plan_exact(*c2, opt);
        run.ours_load.add(secs(t0), r.plan.regrasps, r.status == planner::PlanStatus::Optimal);
      }
      t0 = Clock::now();
      const auto r = planner::plan_exact(*run.csp, opt);
      run.ours_solve.add(secs(t0), r.plan.regrasps, r.status == planner::PlanStatus::Optimal);
      run.our_status = r.termination;
      if (!c.cache.empty()) {
        std::string log;
        t0 = Clock::now();
        const int rc = run_command(teamgrasp_exe() + " plan " + quote(c.cache) + " -o " + quote(run.dir + "/plan.json") +
                                       " --algorithm exact --time-limit " + std::to_string(static_cast<int>(cap)),
                                   &log);
        const double t = secs(t0);
        std::smatch m;
        const bool ok = rc == 0 && log.find("optimal") != std::string::npos;
        int rg = -1;
        if (std::regex_search(log, m, std::regex("(\\d+) regrasps?"))) rg = std::stoi(m[1]);
        run.ours_cli.add(t, rg >= 0 ? rg : run.ours_solve.optimum, ok);
      }
    }
  }

  // Native MiniZinc and Gecode: end to end, flattening, fzn-gecode with the
  // model's annotation.
  void native(CaseRun& run) const {
    auto t0 = Clock::now();
    run.stats = planner::write_minizinc(*run.csp, run.dir);
    run.export_s = secs(t0);
    const std::string model = quote(run.dir + "/teamgrasp.mzn") + " " + quote(run.dir + "/teamgrasp.dzn");
    for (int rep = 0; rep < a.repetitions; ++rep) {
      std::string out;
      t0 = Clock::now();
      const int rc = run_command(guard + "minizinc --solver gecode --time-limit " + ms + " " + model, &out);
      const double t = secs(t0);
      const auto got = planner::parse_minizinc_output(out);
      run.e2e.add(t, got.regrasps, rc == 0 && got.optimal);
      if (!(rc == 0 && got.optimal)) {
        if (run.note.empty()) run.note = "minizinc rc " + std::to_string(rc) + ": " + out.substr(out.size() > 300 ? out.size() - 300 : 0);
        break;  // a capped run is not repeated
      }
      if (t > kRepeatBelow) break;
    }
    for (int rep = 0; rep < a.repetitions; ++rep) {
      std::string out;
      t0 = Clock::now();
      const int rc = run_command(guard + "minizinc -c --solver gecode --time-limit " + ms + " " + model + " -o " +
                                     quote(run.dir + "/teamgrasp.fzn") + " --output-ozn-to-file " + quote(run.dir + "/teamgrasp.ozn"),
                                 &out);
      const double t = secs(t0);
      run.fzn_ok = rc == 0 && std::filesystem::exists(run.dir + "/teamgrasp.fzn");
      run.flatten.add(t, -1, run.fzn_ok);
      if (!run.fzn_ok) {
        if (run.note.empty()) run.note = "flattening rc " + std::to_string(rc) + ": " + out.substr(out.size() > 300 ? out.size() - 300 : 0);
        break;
      }
      if (t > kRepeatBelow) break;
    }
    for (int rep = 0; run.fzn_ok && rep < a.repetitions; ++rep) {
      std::string out;
      t0 = Clock::now();
      const int rc = run_command(guard + "fzn-gecode -s -time " + ms + " " + quote(run.dir + "/teamgrasp.fzn"), &out);
      const double t = secs(t0);
      const auto got = parse_fzn_output(out);
      const bool proven = rc == 0 && got.optimal;
      run.fzn.add(t, got.regrasps, proven);
      run.gecode_solve.add(stat_seconds(out, "solveTime"), got.regrasps, proven && stat_seconds(out, "solveTime") >= 0);
      run.gecode_init.add(stat_seconds(out, "initTime"), got.regrasps, proven && stat_seconds(out, "initTime") >= 0);
      if (!proven || t > kRepeatBelow) break;
    }
  }

  // Gecode's own search on the same .fzn: free search (-f, the model's
  // annotation ignored) with Luby restarts, branch and bound across them.
  void gecode_free(CaseRun& run) const {
    Clock::time_point t0;
    for (int rep = 0; run.fzn_ok && rep < a.repetitions; ++rep) {
      std::string out;
      t0 = Clock::now();
      const int rc = run_command(guard + "fzn-gecode -s -f -restart luby -restart-scale 250 -time " + ms + " " +
                                     quote(run.dir + "/teamgrasp.fzn"),
                                 &out);
      const double t = secs(t0);
      const auto got = parse_fzn_output(out);
      const bool proven = rc == 0 && got.optimal;
      run.fzn_free.add(t, got.regrasps, proven);
      run.free_solve.add(stat_seconds(out, "solveTime"), got.regrasps, proven && stat_seconds(out, "solveTime") >= 0);
      if (!proven || t > kRepeatBelow) break;
    }
  }

  void wasm_solvers(CaseRun& run) const {
    // MiniZinc 2.10's WebAssembly build: each solver end to end (module start,
    // flattening, solve), and its own solveTime where it reports one.
    for (const std::string solver : {"chuffed", "highs", "coin-bc", "gecode"}) {
      if (wasm.empty()) break;
      Side& e = run.wasm_e2e[solver];
      Side& so = run.wasm_solve[solver];
      nlohmann::json runs = nlohmann::json::array();
      for (int rep = 0; rep < a.repetitions; ++rep) {
        const WasmRun w = run_wasm(wasm, solver, run.dir, cap);
        e.add(w.wall, w.objective, w.optimal);
        so.add(w.solve, w.objective, w.optimal && w.solve >= 0);
        runs.push_back({{"finished", w.finished}, {"optimal", w.optimal}, {"objective", w.objective}, {"wall_s", w.wall},
                        {"module_start_s", w.init}, {"flat_s", w.flat}, {"solve_s", w.solve},
                        {"wasm_memory_mib", w.memory_mib}, {"error", w.error}});
        if (w.optimal && w.objective != run.ours_solve.optimum) run.wasm_agree = false;
        if (!w.optimal && w.objective >= 0 && w.objective < run.ours_solve.optimum) run.wasm_agree = false;
        if (!w.optimal || w.wall > kRepeatBelow) break;
      }
      run.wasm_rows[solver] = {{"end_to_end", side_json(e)}, {"solve_time", side_json(so)}, {"runs", runs}};
    }
  }

  void verdict_and_print(const Case& c, CaseRun& run) const {
    const bool known_ok = c.known < 0 || run.ours_solve.optimum == c.known;
    run.agree = (!run.e2e.capped ? run.e2e.optimum == run.ours_solve.optimum : run.e2e.optimum < 0 || run.e2e.optimum >= run.ours_solve.optimum) &&
                       (!run.fzn.capped ? !run.fzn_ok || run.fzn.optimum == run.ours_solve.optimum : true) &&
                       (!run.fzn_free.capped ? !run.fzn_ok || run.fzn_free.optimum == run.ours_solve.optimum : true) && !run.ours_solve.capped &&
                       known_ok && run.wasm_agree;
    std::printf("%s: %d variables, %d operations, %llu allowed pairs, %d transfer options (%llu transfer tuples); "
                "ours %d regrasps (%s)%s, MiniZinc %d%s%s\n",
                c.name.c_str(), run.csp->variable_count(), run.csp->operation_count(),
                static_cast<unsigned long long>(run.stats.collision_tuples), run.stats.transfer_options,
                static_cast<unsigned long long>(run.stats.transfer_tuples), run.ours_solve.optimum, run.our_status.c_str(),
                c.known >= 0 ? (" (known optimum " + std::to_string(c.known) + ")").c_str() : "", run.e2e.optimum,
                run.e2e.capped ? " (capped, not proven)" : " (proven)", run.agree ? "; optima agree" : "; DIFFER");
    if (!c.cache.empty()) {
      std::printf("  ours, teamgrasp plan (process + load + solve + plan file): %s\n", show_side(run.ours_cli, cap).c_str());
      std::printf("  ours, load + plan_exact (CacheReader::open + from_cache):  %s\n", show_side(run.ours_load, cap).c_str());
    } else {
      std::printf("  ours, Csp::from_spec + plan_exact:                         %s\n", show_side(run.ours_load, cap).c_str());
    }
    std::printf("  ours, plan_exact alone:                                    %s\n", show_side(run.ours_solve, cap).c_str());
    std::printf("  MiniZinc end to end (process + flattening + Gecode):       %s\n", show_side(run.e2e, cap).c_str());
    std::printf("  MiniZinc flattening alone (minizinc -c):                   %s\n", show_side(run.flatten, cap).c_str());
    std::printf("  fzn-gecode on the .fzn (process + parse + solve):          %s\n", show_side(run.fzn, cap).c_str());
    std::printf("  Gecode solveTime (its statistics, search only):            %s\n", show_side(run.gecode_solve, cap).c_str());
    std::printf("  Gecode initTime (its statistics, posting the model):       %s\n", show_side(run.gecode_init, cap).c_str());
    std::printf("  fzn-gecode free search, Luby restarts (process + solve):   %s\n", show_side(run.fzn_free, cap).c_str());
    std::printf("  Gecode solveTime, free search with restarts:               %s\n", show_side(run.free_solve, cap).c_str());
    for (const auto& [solver, e] : run.wasm_e2e) {
      std::printf("  WebAssembly %-8s end to end (module, flattening, solve): %s", solver.c_str(), show_side(e, cap).c_str());
      if (!run.wasm_solve[solver].times.empty()) std::printf("; solveTime %s", show_side(run.wasm_solve[solver], cap).c_str());
      const auto& runs = run.wasm_rows[solver]["runs"];
      if (!runs.empty() && !runs.back()["error"].get<std::string>().empty())
        std::printf("; %s", runs.back()["error"].get<std::string>().substr(0, 160).c_str());
      std::printf("\n");
    }
    if (run.wasm_e2e.count("gecode") && !run.wasm_e2e["gecode"].times.empty() && median_or(run.e2e, -1) > 0)
      std::printf("  WebAssembly penalty: Gecode of the WebAssembly build (versions above) / native %s in MiniZinc %s, end "
                  "to end %.2f\n",
                  gecode_version.c_str(), mzn_version.c_str(), median_or(run.wasm_e2e["gecode"], -1) / median_or(run.e2e, -1));
    const double os = median_or(run.ours_solve, -1), ol = median_or(run.ours_load, -1), oc = median_or(run.ours_cli, -1);
    const double me = median_or(run.e2e, -1), gs = median_or(run.gecode_solve, -1), fg = median_or(run.fzn, -1);
    if (os > 0 && ol > 0 && me > 0 && gs > 0 && fg > 0) {
      std::printf("  ratios: MiniZinc end to end / ours with loading %.0f", me / ol);
      if (oc > 0) std::printf(", / teamgrasp plan %.1f", me / oc);
      std::printf("; fzn-gecode / ours with loading %.0f; Gecode solveTime / plan_exact alone %.0f\n", fg / ol, gs / os);
    }
    if (!run.note.empty()) std::printf("  note: %s\n", std::regex_replace(run.note, std::regex("\\s+"), " ").c_str());
  }

  nlohmann::json row(const Case& c, const CaseRun& run) const {
    return nlohmann::json({{"case", c.name}, {"cache", c.cache}, {"variables", run.csp->variable_count()},
                    {"operations", run.csp->operation_count()}, {"known_optimum", c.known},
                    {"collision_tuples", run.stats.collision_tuples}, {"transfer_options", run.stats.transfer_options},
                    {"transfer_tuples", run.stats.transfer_tuples}, {"export_s", run.export_s},
                    {"ours_cli", side_json(run.ours_cli)}, {"ours_with_loading", side_json(run.ours_load)},
                    {"ours_solve", side_json(run.ours_solve)}, {"minizinc_end_to_end", side_json(run.e2e)},
                    {"minizinc_flatten", side_json(run.flatten)}, {"fzn_gecode", side_json(run.fzn)},
                    {"gecode_solve_time", side_json(run.gecode_solve)}, {"gecode_init_time", side_json(run.gecode_init)},
                    {"fzn_gecode_free_restarts", side_json(run.fzn_free)},
                    {"gecode_free_restarts_solve_time", side_json(run.free_solve)},
                    {"gecode_free_restarts_flags", "-f -restart luby -restart-scale 250"}, {"wasm", run.wasm_rows}, {"agree", run.agree},
                    {"note", run.note}});
  }

  nlohmann::json run_case(const Case& c) const {
    CaseRun run;
    run.dir = a.out + "/minizinc/" + std::regex_replace(c.name, std::regex("[^A-Za-z0-9_.-]"), "_");
    std::filesystem::create_directories(run.dir);
    if (!c.cache.empty()) {
      run.reader.emplace(formats::CacheReader::open(c.cache));
      run.csp.emplace(planner::Csp::from_cache(*run.reader));
    } else {
      run.csp.emplace(c.make());
    }
    ours(c, run);
    native(run);
    gecode_free(run);
    wasm_solvers(run);
    verdict_and_print(c, run);
    std::fflush(stdout);
    return row(c, run);
  }
};

std::vector<Case> make_cases(const BlockArgs& a) {
  std::vector<Case> cases;
  const std::regex only(a.only.empty() ? std::string(".*") : a.only);
  auto wanted = [&](const std::string& name) { return std::regex_search(name, only); };
  if (wanted("chair-coarse")) cases.push_back({"chair-coarse", ensure_chair_cache(a.out, "", "coarse"), {}, -1});
  if (wanted("chair-default")) cases.push_back({"chair-default", ensure_chair_cache(a.out, "", "default"), {}, -1});
  for (const auto& in : instances::bench_instances()) {
    if (!wanted("hard/" + in.name)) continue;
    auto shared = std::make_shared<instances::Instance>(in);
    cases.push_back({"hard/" + in.name, "", [shared] { return shared->csp(); }, in.optimum});
  }
  return cases;
}

// The solvers' versions, and MiniZinc's WebAssembly build set up (or why not).
void find_tools(CspBench& b, std::string& wasm_why) {
  b.wasm = b.a.wasm ? setup_wasm(b.a.out, wasm_why) : std::string();
  if (b.a.wasm && b.wasm.empty()) std::printf("MiniZinc's WebAssembly build skipped: %s\n", wasm_why.c_str());
  if (!b.wasm.empty()) {
    const std::string script = "node " + quote(b.wasm + "/run_wasm.mjs");
    run_command("(" + script + " --version; " + script + " --solvers) 2>&1 | grep -E 'version|^  (Chuffed|COIN|HiGHS|Gecode)'",
                &b.wasm_versions);
    std::printf("MiniZinc's WebAssembly build (npm minizinc, bench/minizinc_wasm):\n%s", b.wasm_versions.c_str());
  }
  run_command("minizinc --version | head -1", &b.mzn_version);
  run_command("minizinc --solvers | grep -m1 'org.gecode.gecode'", &b.gecode_version);
  // "MiniZinc to FlatZinc converter, version 2.6.4" -> "2.6.4"; "  Gecode 6.2.0 (org.gecode..." -> "Gecode 6.2.0"
  std::smatch m;
  if (std::regex_search(b.mzn_version, m, std::regex("version ([0-9.]+)"))) b.mzn_version = m[1];
  if (std::regex_search(b.gecode_version, m, std::regex("Gecode [0-9.]+"))) b.gecode_version = m[0];
}

}  // namespace

int run_csp(const BlockArgs& a) {
  if (run_command("command -v minizinc > /dev/null") != 0 || run_command("command -v fzn-gecode > /dev/null") != 0) {
    std::fprintf(stderr, "teamgrasp-bench csp: minizinc or fzn-gecode is not installed (bash scripts/install-deps.sh --bench)\n");
    return 2;
  }
  const std::vector<Case> cases = make_cases(a);
  CspBench b(a);
  b.ms = std::to_string(static_cast<long long>(a.cap * 1000));
  // A run past the cap by more than a margin is killed,
  // and none may take more than 12 GB of address space (the machine is shared).
  b.guard = "ulimit -v 12000000; timeout -k 5 " + std::to_string(static_cast<int>(a.cap + 30)) + " ";
  std::string wasm_why;
  find_tools(b, wasm_why);
  std::printf("exact optimum, ours (plan_exact, 1 thread) against MiniZinc %s + %s (1 thread), %d repetitions, cap %.0f s "
              "per MiniZinc/Gecode run\n",
              b.mzn_version.c_str(), b.gecode_version.c_str(), a.repetitions, a.cap);
  nlohmann::json rows = nlohmann::json::array();
  bool all_agree = true;
  for (const auto& c : cases) {
    rows.push_back(b.run_case(c));
    all_agree = all_agree && rows.back()["agree"].get<bool>();
  }
  write_json(a.out + "/csp.json", {{"bench", "csp"}, {"context", context()}, {"minizinc", b.mzn_version},
                                   {"wasm_versions", b.wasm_versions}, {"wasm_skipped_because", wasm_why},
                                   {"gecode", b.gecode_version}, {"cap_s", a.cap}, {"repetitions", a.repetitions},
                                   {"cases", rows}, {"all_agree", all_agree}});
  std::printf("%s\n", all_agree ? "all optima agree (or MiniZinc reached its cap with no better objective)" : "optima DIFFER");
  return all_agree ? 0 : 1;
}

}  // namespace teamgrasp::bench
