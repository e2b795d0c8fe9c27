#include "cells.hpp"

#include <algorithm>
#include <cstdio>

#include "report.hpp"

namespace teamgrasp::bench {

nlohmann::json& record_run(Cell& c, const planner::PlanResult& r, int seed, int optimum, bool valid, const std::string& why) {
  ++c.runs;
  const bool has = r.time_to_first >= 0;
  const int regr = has ? r.plan.regrasps : -1;
  const bool proven = r.status == planner::PlanStatus::Optimal;
  double t_opt = -1;  // the first plan with the optimum's regrasps
  for (const auto& imp : r.trace)
    if (imp.regrasps == optimum) {
      t_opt = imp.seconds;
      break;
    }
  c.invalid += !valid;
  c.capped += !proven && r.termination == "time limit";
  c.optimal += proven;
  c.reached += optimum >= 0 && regr == optimum;
  if (proven) c.proven.push_back(r.total);
  if (t_opt >= 0) c.to_optimum.push_back(t_opt);
  if (has) c.to_first.push_back(r.time_to_first);
  c.to_end.push_back(r.total);
  c.regrasps.push_back(regr);
  c.detail.push_back({{"seed", seed},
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
  return c.detail.back();
}

std::string median_text(const std::vector<double>& v) {
  const Summary s = summarize(v);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.3g (%.3g..%.3g)", s.median, s.min, s.max);
  return buf;
}

std::string proven_text(const Cell& c) {
  if (c.runs == 0) return "-";
  if (c.proven.empty()) return std::string(">= cap, no proof (") + std::to_string(c.capped) + "/" + std::to_string(c.runs) + ")";
  std::string t = median_text(c.proven);
  if (static_cast<int>(c.proven.size()) < c.runs) t += std::string(" ") + std::to_string(c.proven.size()) + "/" + std::to_string(c.runs);
  return t;
}

std::string regrasps_range(std::vector<int> r) {
  std::sort(r.begin(), r.end());
  std::string t;  // std::string("lit") + ..., never "lit" + std::to_string(...): a GCC 12 -Wrestrict false positive
  if (r.empty()) return t;
  t += std::to_string(r.front());
  if (r.front() != r.back()) {
    t += "..";
    t += std::to_string(r.back());
  }
  return t;
}

std::string anytime_text(const Cell& c) {
  if (c.runs == 0) return "-";
  std::string t = c.to_optimum.empty() ? std::string("never") : median_text(c.to_optimum);
  t += std::string(" ") + std::to_string(c.reached) + "/" + std::to_string(c.runs);
  if (!c.regrasps.empty()) t += std::string(" [") + regrasps_range(c.regrasps) + "]";
  return t;
}

nlohmann::json cell_json(const Cell& c, double cap) {
  nlohmann::json cj{{"cap_s", cap},
                    {"runs", c.runs},
                    {"capped", c.capped},
                    {"proven_optimal", c.optimal},
                    {"reached_optimum", c.reached},
                    {"invalid", c.invalid},
                    {"regrasps", c.regrasps},
                    {"detail", c.detail}};
  if (!c.proven.empty()) cj["time_to_proven_optimum_s"] = to_json(summarize(c.proven));
  if (!c.to_optimum.empty()) cj["time_to_optimum_s"] = to_json(summarize(c.to_optimum));
  if (!c.to_first.empty()) cj["time_to_first_plan_s"] = to_json(summarize(c.to_first));
  if (!c.to_end.empty()) cj["time_to_termination_s"] = to_json(summarize(c.to_end));
  return cj;
}

}  // namespace teamgrasp::bench
