// teamgrasp-bench paper: the seed's experiment on the chair.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "bench.hpp"
#include "formats/cache.hpp"
#include "planner/csp.hpp"
#include "planner/solver.hpp"

namespace teamgrasp::bench {

std::string ensure_chair_cache(const std::string& out, const std::string& cache, const std::string& resolution) {
  if (!cache.empty()) return cache;
  const std::string path = out + "/chair-" + resolution + ".tgc";
  if (std::filesystem::exists(path)) return path;
  std::string log;
  const int rc = run_command(teamgrasp_exe() + " precompute " TEAMGRASP_SOURCE_DIR "/examples/chair/problem.json -o '" +
                                 path + "' --resolution " + resolution,
                             &log);
  if (rc != 0) throw std::runtime_error("precompute failed:\n" + log);
  return path;
}

namespace {

nlohmann::json paper_json(const PaperArgs& a, const std::string& cache) {
  nlohmann::json j;
  j["bench"] = "paper";
  j["context"] = context();
  j["cache"] = cache;
  j["runs"] = a.runs;
  j["time_limit_s"] = a.time_limit;
  j["seed_paper"] = {{"alg1_mean_s", 0.86}, {"alg1_std_s", 0.19}, {"naive_mean_s", 255.36}, {"naive_std_s", 282.01},
                     {"alg1_optimal_runs", 9}, {"all_regrasps_mean_s", 0.7}};
  return j;
}

// Every algorithm's results over the runs.
struct PaperResults {
  std::map<std::string, Summary> totals;
  std::map<std::string, int> optimal_runs;
  std::map<std::string, std::vector<std::vector<double>>> reach;  // alg -> per regrasp level: times
};

// One run of alg with seed s: its total time and time to the all-regrasps
// plan into total and first, its times to each regrasp level into res; returns its JSON.
nlohmann::json paper_run(const planner::Csp& csp, const std::string& alg, const PaperArgs& a, int s, int K,
                         PaperResults& res, std::vector<double>& total, std::vector<double>& first) {
  planner::PlanOptions opt;
  opt.seed = static_cast<std::uint64_t>(s);
  opt.time_limit = a.time_limit;
  const auto r = planner::plan(csp, alg, opt);
  const bool capped = r.status == planner::PlanStatus::NoPlan ||
                      (r.status == planner::PlanStatus::BestFound && r.total >= a.time_limit * 0.99);
  total.push_back(r.total);
  if (r.time_to_first >= 0) first.push_back(r.time_to_first);
  nlohmann::json imp = nlohmann::json::array();
  for (const auto& i : r.trace) imp.push_back({{"t", i.seconds}, {"regrasps", i.regrasps}, {"by", i.algorithm}});
  // Time to a plan with at most L regrasps, for every level reached.
  for (int L = K; L >= 0; --L)
    for (const auto& i : r.trace)
      if (i.regrasps <= L) {
        res.reach[alg][L].push_back(i.seconds);
        break;
      }
  const int final_regrasps = r.time_to_first >= 0 ? r.plan.regrasps : -1;
  res.optimal_runs[alg] += final_regrasps == 0;
  return {{"seed", s},
          {"status", planner::to_string(r.status)},
          {"capped", capped},
          {"time_to_all_regrasps_s", r.time_to_first},
          {"time_to_best_s", r.time_to_best},
          {"total_s", r.total},
          {"final_regrasps", final_regrasps},
          {"improvements", imp}};
}

// Every run of alg (seeds 1..runs), summarised into j["algorithms"][alg].
void paper_algorithm(const planner::Csp& csp, const std::string& alg, const PaperArgs& a, int K, PaperResults& res,
                     nlohmann::json& j) {
  std::vector<double> total, first;
  res.reach[alg].assign(K + 1, {});
  nlohmann::json runs = nlohmann::json::array();
  for (int s = 1; s <= a.runs; ++s) runs.push_back(paper_run(csp, alg, a, s, K, res, total, first));
  res.totals[alg] = summarize(total);
  j["algorithms"][alg] = {{"runs", runs},
                          {"total_s", to_json(res.totals[alg])},
                          {"time_to_all_regrasps_s", to_json(summarize(first))},
                          {"runs_with_zero_regrasps", res.optimal_runs[alg]}};
  for (int L = K; L >= 0; --L) j["algorithms"][alg]["time_to_at_most"][std::to_string(L)] = to_json(summarize(res.reach[alg][L]));
}

// Table I and the rest, as a table.
void print_table(const PaperArgs& a, const std::string& cache, PaperResults& res, double ratio) {
  std::printf("Table I (chair, %d runs, seeds 1-%d, %s)\n", a.runs, a.runs, cache.c_str());
  std::printf("  %-22s %-22s %-22s %-10s\n", "", "mean (std) s", "median (min..max) s", "0-regrasp runs");
  std::printf("  %-22s %-22s %-22s %-10s\n", "seed paper: Alg. 1", "0.86 (0.19)", "", "9/10");
  std::printf("  %-22s %-22s %-22s %-10s\n", "seed paper: naive", "255.36 (282.01)", "", "");
  for (const std::string alg : {"anytime", "naive", "exact", "portfolio"}) {
    char ms[64];
    std::snprintf(ms, sizeof ms, "%.4f (%.4f)", res.totals[alg].mean, res.totals[alg].stddev);
    std::printf("  %-22s %-22s %-22s %d/%d\n", ("ours: " + alg).c_str(), ms, show(res.totals[alg]).c_str(),
                res.optimal_runs[alg], a.runs);
  }
  std::printf("  ratio naive / Alg. 1 (means): ours %.3g, seed paper %.3g\n", ratio, 255.36 / 0.86);
}

// Fig. 2: time to plans with decreasing numbers of regrasps.
void write_figure(const PaperArgs& a, PaperResults& res, int K) {
  std::vector<Series> series;
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
  int c = 0;
  for (const std::string alg : {"anytime", "exact", "portfolio", "naive"}) {
    Series s;
    s.name = alg == "anytime" ? "Alg. 1 (anytime)" : alg;
    s.colour = colours[c++];
    for (int L = K; L >= 0; --L) {
      const Summary t = summarize(res.reach[alg][L]);
      if (t.n == 0) continue;
      s.x.push_back(t.mean);
      s.y.push_back(L);
      s.xerr.push_back(t.stddev);
    }
    series.push_back(s);
  }
  write_text(a.out + "/paper.svg",
             svg_chart("Time to plans with decreasing numbers of regrasps (chair, mean and std of " +
                           std::to_string(a.runs) + " runs)",
                       "time (s, log scale)", "regrasps in the plan", series, true, false));
}

}  // namespace

int run_paper(const PaperArgs& a) {
  const std::string cache = ensure_chair_cache(a.out, a.cache, "default");
  const auto reader = formats::CacheReader::open(cache);
  const auto csp = planner::Csp::from_cache(reader);
  const int K = static_cast<int>(csp.transfer_targets().size());
  nlohmann::json j = paper_json(a, cache);
  PaperResults res;
  for (const std::string alg : {"anytime", "naive", "exact", "portfolio"}) paper_algorithm(csp, alg, a, K, res, j);
  const double ratio = res.totals["naive"].mean / std::max(res.totals["anytime"].mean, 1e-12);
  j["ratio_naive_over_alg1_mean"] = ratio;
  write_json(a.out + "/paper.json", j);
  print_table(a, cache, res, ratio);
  write_figure(a, res, K);
  const bool png = svg_to_png(a.out + "/paper.svg", a.out + "/paper.png");
  std::printf("wrote %s/paper.json, paper.svg%s\n", a.out.c_str(), png ? ", paper.png" : " (no rsvg-convert: no PNG)");
  return 0;
}

}  // namespace teamgrasp::bench
