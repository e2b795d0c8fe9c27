// teamgrasp-bench hard: the hard synthetic instances (bench/instances, known
// optima > 0, every transfer imposed infeasible), each algorithm capped, and
// the brute-force oracle on the small ones: the shape of the seed's Table I.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <regex>

#include <filesystem>

#include "bench.hpp"
#include "cells.hpp"
#include "formats/cache.hpp"
#include "hard.hpp"
#include "oracle.hpp"
#include "planner/csp.hpp"
#include "planner/solver.hpp"

namespace teamgrasp::bench {

namespace {

using Clock = std::chrono::steady_clock;

// One row: a generated instance (optimum known, plans checked against its
// predicates) or a cache (optimum: the exact search's proof, plans checked
// by check_plan on the cache's tables). `all_agree` is cleared by any plan
// that contradicts the optimum or fails its check.
class HardRow {
 public:
  HardRow(const HardArgs& a, const planner::Csp& csp, const instances::Instance* inst, bool& all_agree)
      : a(a), csp(csp), inst(inst), all_agree(all_agree) {}

  nlohmann::json run(const std::string& name, const std::string& family, const std::string& description, nlohmann::json row) {
    const int variables = csp.variable_count(), K = static_cast<int>(csp.transfer_targets().size());
    optimum = inst ? inst->optimum : -1;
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
    const std::string oracle_text = oracle(row);
    std::map<std::string, Cell> cells;
    for (const std::string alg : {"exact", "naive", "anytime", "portfolio"}) {
      cells[alg] = algorithm(alg);
      row[alg] = cell_json(cells[alg], a.cap);
    }
    const std::string ratio = naive_over_alg1(cells["naive"], cells["anytime"], row);
    std::printf("%-30s %4d %3d %3d | %-8s | %-26s | %-30s | %-36s | %-26s | %9s\n", name.c_str(), variables, K, optimum,
                oracle_text.c_str(), proven_text(cells["exact"]).c_str(), proven_text(cells["naive"]).c_str(),
                anytime_text(cells["anytime"]).c_str(), proven_text(cells["portfolio"]).c_str(), ratio.c_str());
    std::fflush(stdout);
    return row;
  }

 private:
  // The brute-force oracle on a small instance (its time as text, "-" otherwise).
  std::string oracle(nlohmann::json& row) {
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
    return oracle_text;
  }

  // One algorithm, seeds 1..runs, every run under the cap.
  Cell algorithm(const std::string& alg) {
    Cell c;
    for (int s = 1; s <= a.runs; ++s) {
      const bool proven = one_run(alg, s, c);
      // A naive run that hits the cap would hit it again (its order hardly
      // depends on the seed): its other seeds are skipped, and said so.
      if (alg == "naive" && !proven) break;
    }
    return c;
  }

  // Run `s` of `alg`, added to `c`; whether it proved the optimum.
  bool one_run(const std::string& alg, int s, Cell& c) {
    planner::PlanOptions opt;
    opt.seed = static_cast<std::uint64_t>(s);
    opt.time_limit = a.cap;
    const auto r = planner::plan(csp, alg, opt);
    const bool has = r.time_to_first >= 0;
    const int regr = has ? r.plan.regrasps : -1;
    std::string why;
    std::vector<std::pair<int, int>> tr;
    for (const auto& t : r.plan.transfers) tr.emplace_back(t.source, t.consumer);
    const bool valid = !has || (inst ? instances::check(*inst, r.plan.values, tr, r.plan.regrasps, &why)
                                     : planner::check_plan(csp, r.plan, &why));
    const bool proven = r.status == planner::PlanStatus::Optimal;
    record_run(c, r, s, optimum, valid, why);
    if (valid && has && regr < optimum) all_agree = false;              // below a proven lower bound
    if (proven && regr != optimum) all_agree = false;                   // a wrong "optimal"
    if (!valid) all_agree = false;
    return proven;
  }

  // Like for like: naive's time to its proof against Alg. 1's time to the
  // optimum, only where both got there under the same cap.
  static std::string naive_over_alg1(const Cell& nv, const Cell& an, nlohmann::json& row) {
    if (nv.proven.empty() || an.to_optimum.empty()) {
      row["ratio_naive_over_alg1"] = nullptr;
      row["ratio_missing_because"] = nv.proven.empty() ? "naive proved no optimum within the cap"
                                                       : "Alg. 1 reached the optimum in no run within the cap";
      return "-";
    }
    const double r = summarize(nv.proven).median / std::max(summarize(an.to_optimum).median, 1e-7);
    row["ratio_naive_over_alg1"] = r;
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.3g", r);
    return buf;
  }

  const HardArgs& a;
  const planner::Csp& csp;
  const instances::Instance* inst;
  bool& all_agree;
  int optimum = -1;
};

std::vector<instances::Instance> hard_list() {
  // The first small instance of each family (the oracle's size), then the larger ones.
  std::vector<instances::Instance> list;
  std::map<std::string, int> seen;
  for (auto& in : instances::small_instances())
    if (seen[in.family + std::to_string(in.variable_count())]++ == 0) list.push_back(std::move(in));
  for (auto& in : instances::bench_instances()) list.push_back(std::move(in));
  return list;
}

// The geometric instance: the chair with walls (examples/cluttered_chair),
// precomputed here at the coarse resolution; its row, or null when the
// precompute failed (all_agree cleared).
nlohmann::json cluttered_chair_row(const HardArgs& a, bool& all_agree) {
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
    return nullptr;
  }
  const auto reader = formats::CacheReader::open(cache);
  const auto csp = planner::Csp::from_cache(reader);
  return HardRow(a, csp, nullptr, all_agree)
      .run("cluttered_chair (geometry)", "geometric",
           "examples/cluttered_chair: the chair with walls at its first two stations, coarse cache, seed 1",
           {{"problem", problem}, {"cache", cache}, {"precompute_s", pre}});
}

}  // namespace

int run_hard(const HardArgs& a) {
  const std::vector<instances::Instance> list = hard_list();
  nlohmann::json j{{"bench", "hard"}, {"context", context()}, {"cap_s", a.cap}, {"runs", a.runs}, {"only", a.only},
                   {"seed_paper_table_1", {{"alg1_mean_s", 0.86}, {"naive_mean_s", 255.36}, {"ratio_naive_over_alg1", 255.36 / 0.86}}}};
  std::printf("every algorithm capped at %.3g s per run, seeds 1..%d\n", a.cap, a.runs);
  std::printf("%-30s %4s %3s %3s | %-8s | %-26s | %-30s | %-36s | %-26s | %9s\n", "instance", "vars", "K", "opt", "oracle s",
              "exact: to proof s", "naive: to proof s", "Alg. 1: to optimum s, runs [regr]", "portfolio: to proof s", "naive/A1");
  bool all_agree = true;
  auto add = [&](nlohmann::json row) {
    if (row.is_null()) return;
    j["instances"].push_back(std::move(row));
    j["all_agree"] = all_agree;
    write_json(a.out + "/hard.json", j);
  };
  const std::regex only(a.only.empty() ? std::string(".*") : a.only);
  const auto wanted = [&](const std::string& name) { return std::regex_search(name, only); };
  for (const auto& in : list) {
    if (!wanted(in.name)) continue;
    const auto csp = in.csp();
    add(HardRow(a, csp, &in, all_agree)
            .run(in.name, in.family, in.description, {{"team", in.team},
                 {"certificates", {{"collision", in.certificates_collision}, {"team", in.certificates_team}}}}));
  }
  if (a.geometry && wanted("cluttered_chair (geometry)")) add(cluttered_chair_row(a, all_agree));
  std::printf("agreement with the known optima (oracle, proven optima, no plan below the bound, every plan valid): %s\n",
              all_agree ? "yes" : "NO");
  std::printf("wrote %s/hard.json\n", a.out.c_str());
  return all_agree ? 0 : 1;
}

}  // namespace teamgrasp::bench
