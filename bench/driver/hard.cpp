// teamgrasp-bench hard: the hard synthetic instances (bench/instances, known
// optima > 0, every transfer imposed infeasible), each algorithm capped, and
// the brute-force oracle on the small ones: the shape of the seed's Table I.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>

#include <filesystem>

#include "bench.hpp"
#include "formats/cache.hpp"
#include "hard.hpp"
#include "oracle.hpp"
#include "planner/csp.hpp"
#include "planner/solver.hpp"

namespace teamgrasp::bench {

namespace {

using Clock = std::chrono::steady_clock;

struct Cell {
  std::vector<double> seconds;  // per run: time to proven optimum (or to Alg. 1's final plan)
  std::vector<int> regrasps;    // per run: final plan's regrasps, -1 without a plan
  int capped = 0, optimal = 0, reached = 0, invalid = 0, runs = 0;
  nlohmann::json detail = nlohmann::json::array();
};

std::string cell_text(const Cell& c, int optimum) {
  if (c.runs == 0) return "-";
  char buf[160];
  if (c.capped == c.runs) {
    std::snprintf(buf, sizeof buf, ">= cap (%d/%d capped)", c.capped, c.runs);
    return buf;
  }
  const Summary s = summarize(c.seconds);
  std::snprintf(buf, sizeof buf, "%.3g (%.3g..%.3g)%s%s", s.median, s.min, s.max, c.capped ? " capped" : "",
                c.reached < c.runs ? (" " + std::to_string(c.reached) + "/" + std::to_string(c.runs) + " opt").c_str() : "");
  (void)optimum;
  return buf;
}

}  // namespace

int run_hard(const HardArgs& a) {
  using instances::Instance;
  std::vector<Instance> list;
  {
    // The first small instance of each family (the oracle's size), then the larger ones.
    std::map<std::string, int> seen;
    for (auto& in : instances::small_instances())
      if (seen[in.family + std::to_string(in.variable_count())]++ == 0) list.push_back(std::move(in));
    for (auto& in : instances::bench_instances()) list.push_back(std::move(in));
  }
  nlohmann::json j{{"bench", "hard"}, {"context", context()}, {"cap_s", a.cap}, {"anytime_cap_s", a.anytime_cap},
                   {"runs", a.runs},
                   {"seed_paper_table_1", {{"alg1_mean_s", 0.86}, {"naive_mean_s", 255.36}, {"ratio_naive_over_alg1", 255.36 / 0.86}}}};
  std::printf("%-30s %4s %3s %3s | %-8s | %-26s | %-26s | %-30s | %-26s | %9s\n", "instance", "vars", "K", "opt", "oracle s",
              "exact: proven s", "naive: proven s", "Alg. 1: final plan s (regr)", "portfolio: proven s", "naive/A1");
  bool all_agree = true;
  // One row: a generated instance (optimum known, plans checked against its
  // predicates) or a cache (optimum: the exact search's proof, plans checked
  // by check_plan on the cache's tables).
  auto run_case = [&](const std::string& name, const std::string& family, const std::string& description,
                      const planner::Csp& csp, const Instance* inst, nlohmann::json row) {
    const int variables = csp.variable_count(), K = static_cast<int>(csp.transfer_targets().size());
    int optimum = inst ? inst->optimum : -1;
    if (!inst) {
      planner::PlanOptions opt;
      opt.time_limit = a.cap;
      const auto r = planner::plan_exact(csp, opt);
      if (r.status == planner::PlanStatus::Optimal) optimum = r.plan.regrasps;
    }
    row["name"] = name;
    row["family"] = family;
    row["description"] = description;
    row["variables"] = variables;
    row["transfers"] = K;
    row["known_optimum"] = optimum;
    row["optimum_from"] = inst ? "construction" : "the exact search's proof";
    row["fully_coupled_infeasible"] = optimum > 0;
    std::string oracle_text = "-";
    if (inst && inst->small) {
      const auto& in = *inst;
      const auto t0 = Clock::now();
      const auto r = instances::brute_force(in);
      const double s = std::chrono::duration<double>(Clock::now() - t0).count();
      row["oracle"] = {{"optimum", r.optimum}, {"finished", r.finished}, {"seconds", s}, {"nodes", r.nodes}};
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.3g", s);
      oracle_text = buf;
      all_agree = all_agree && r.finished && r.optimum == optimum;
    }
    std::map<std::string, Cell> cells;
    for (const std::string alg : {"exact", "naive", "anytime", "portfolio"}) {
      Cell& c = cells[alg];
      const double cap = alg == "anytime" ? a.anytime_cap : a.cap;
      for (int s = 1; s <= a.runs; ++s) {
        planner::PlanOptions opt;
        opt.seed = static_cast<std::uint64_t>(s);
        opt.time_limit = cap;
        const auto r = planner::plan(csp, alg, opt);
        ++c.runs;
        const bool has = r.time_to_first >= 0;
        const int regr = has ? r.plan.regrasps : -1;
        std::string why;
        std::vector<std::pair<int, int>> tr;
        for (const auto& t : r.plan.transfers) tr.emplace_back(t.source, t.consumer);
        const bool valid = !has || (inst ? instances::check(*inst, r.plan.values, tr, r.plan.regrasps, &why)
                                         : planner::check_plan(csp, r.plan, &why));
        c.invalid += !valid;
        const bool proven = r.status == planner::PlanStatus::Optimal;
        // Alg. 1 is anytime: its time is when its final plan appeared; the
        // others' is when they proved the optimum (the whole run).
        double t = alg == "anytime" ? r.time_to_best : r.total;
        double t_opt = -1;
        for (const auto& imp : r.trace)
          if (imp.regrasps == optimum) {
            t_opt = imp.seconds;
            break;
          }
        const bool capped = alg == "anytime" ? !has : !proven;
        c.capped += capped;
        c.optimal += proven;
        c.reached += regr == optimum;
        if (!capped) c.seconds.push_back(t);
        c.regrasps.push_back(regr);
        c.detail.push_back({{"seed", s},
                            {"status", planner::to_string(r.status)},
                            {"termination", r.termination},
                            {"regrasps", regr},
                            {"valid", valid},
                            {"why_invalid", why},
                            {"time_to_first_s", r.time_to_first},
                            {"time_to_best_s", r.time_to_best},
                            {"time_to_optimum_s", t_opt},
                            {"total_s", r.total},
                            {"nodes", r.stats.nodes},
                            {"steps", r.stats.steps},
                            {"searches", r.stats.searches}});
        if (valid && has && regr < optimum) all_agree = false;              // below a proven lower bound
        if (proven && regr != optimum) all_agree = false;                   // a wrong "optimal"
        if (!valid) all_agree = false;
        // A naive run that hits the cap would hit it again: skip its other seeds.
        if (alg == "naive" && capped) break;
      }
      nlohmann::json cj{{"runs", c.runs},     {"capped", c.capped},     {"proven_optimal", c.optimal},
                        {"reached_optimum", c.reached}, {"invalid", c.invalid}, {"regrasps", c.regrasps},
                        {"detail", c.detail}};
      if (!c.seconds.empty()) cj[alg == "anytime" ? "time_to_final_plan_s" : "time_to_proven_optimum_s"] = to_json(summarize(c.seconds));
      row[alg] = cj;
    }
    const auto& nv = cells["naive"];
    const auto& an = cells["anytime"];
    const auto& ex = cells["exact"];
    std::string ratio = "-";
    if (!an.seconds.empty()) {
      const double alg1 = std::max(summarize(an.seconds).median, 1e-7);
      char buf[48];
      if (nv.capped == 0 && !nv.seconds.empty()) {
        const double r = summarize(nv.seconds).median / alg1;
        row["ratio_naive_over_alg1"] = r;
        std::snprintf(buf, sizeof buf, "%.3g", r);
      } else {
        const double r = a.cap / alg1;
        row["ratio_naive_over_alg1_at_least"] = r;
        std::snprintf(buf, sizeof buf, ">= %.3g", r);
      }
      ratio = buf;
    }
    if (!ex.seconds.empty() && nv.capped == 0 && !nv.seconds.empty())
      row["ratio_naive_over_exact"] = summarize(nv.seconds).median / std::max(summarize(ex.seconds).median, 1e-7);
    std::string a1 = cell_text(an, optimum);
    {
      std::vector<int> r = an.regrasps;
      std::sort(r.begin(), r.end());
      if (!r.empty()) a1 += " [" + std::to_string(r.front()) + (r.front() != r.back() ? ".." + std::to_string(r.back()) : "") + "]";
    }
    std::printf("%-30s %4d %3d %3d | %-8s | %-26s | %-26s | %-30s | %-26s | %9s\n", name.c_str(), variables, K, optimum, oracle_text.c_str(), cell_text(ex, optimum).c_str(),
                cell_text(nv, optimum).c_str(), a1.c_str(), cell_text(cells["portfolio"], optimum).c_str(), ratio.c_str());
    std::fflush(stdout);
    j["instances"].push_back(row);
    j["all_agree"] = all_agree;
    write_json(a.out + "/hard.json", j);
  };
  for (const auto& in : list) {
    const auto csp = in.csp();
    run_case(in.name, in.family, in.description, csp, &in,
             {{"team", in.team},
              {"certificates", {{"collision", in.certificates_collision}, {"team", in.certificates_team}}}});
  }
  // The geometric instance: the chair with walls (examples/cluttered_chair),
  // precomputed here at the coarse resolution.
  if (a.geometry) {
    const std::string problem = TEAMGRASP_SOURCE_DIR "/examples/cluttered_chair/problem.json";
    const std::string cache = a.out + "/hard/cluttered_chair.tgc";
    std::filesystem::create_directories(a.out + "/hard");
    std::string log;
    const auto t0 = Clock::now();
    const int rc = run_command(teamgrasp_exe() + " precompute '" + problem + "' -o '" + cache + "' --resolution coarse --seed 1", &log);
    const double pre = std::chrono::duration<double>(Clock::now() - t0).count();
    if (rc != 0) {
      std::printf("cluttered_chair: precompute failed (exit %d)\n%s\n", rc, log.c_str());
      all_agree = false;
    } else {
      const auto reader = formats::CacheReader::open(cache);
      const auto csp = planner::Csp::from_cache(reader);
      run_case("cluttered_chair (geometry)", "geometric",
               "examples/cluttered_chair: the chair with walls at its first two stations, coarse cache, seed 1", csp, nullptr,
               {{"problem", problem}, {"cache", cache}, {"precompute_s", pre}});
    }
  }
  std::printf("agreement with the known optima (oracle, proven optima, no plan below the bound, every plan valid): %s\n",
              all_agree ? "yes" : "NO");
  std::printf("wrote %s/hard.json\n", a.out.c_str());
  return all_agree ? 0 : 1;
}

}  // namespace teamgrasp::bench
