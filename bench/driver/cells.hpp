#pragma once
// Internal to teamgrasp-bench: one algorithm's runs on one instance (a
// "cell" of hard's and scaling's tables), all under the same cap: times to
// the proof, to the optimum, to the first plan and to termination, and how
// the table and the JSON show them.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "planner/search.hpp"

namespace teamgrasp::bench {

struct Cell {
  std::vector<double> proven;      // runs that proved the optimum: the whole run
  std::vector<double> to_optimum;  // runs that reached the optimum: the time of that plan
  std::vector<double> to_first;    // runs with a plan: the first plan (Alg. 1: its all-regrasps plan)
  std::vector<double> to_end;      // every run: to termination (the cap at most)
  std::vector<int> regrasps;       // per run: final plan's regrasps, -1 without a plan
  int capped = 0, optimal = 0, reached = 0, invalid = 0, runs = 0;
  nlohmann::json detail = nlohmann::json::array();
};

/// Adds run `seed` of an algorithm to `c`: `optimum` is the instance's
/// (known or proven; -1 when unknown), `valid` and `why` the independent
/// check of its plan. Returns the run's detail (in `c.detail` too), for the
/// caller to add to.
nlohmann::json& record_run(Cell& c, const planner::PlanResult& r, int seed, int optimum, bool valid, const std::string& why);

/// "median (min..max)" of seconds.
std::string median_text(const std::vector<double>& v);
/// exact, naive, portfolio: the time to the proven optimum, or ">= cap, no
/// proof (capped/runs)".
std::string proven_text(const Cell& c);
/// "2" or "2..5": the range of regrasps of a cell's runs (sorted here).
std::string regrasps_range(std::vector<int> r);
/// Alg. 1: the time to the optimum where reached, its rate and its final
/// plans' regrasps.
std::string anytime_text(const Cell& c);
/// The cell in the JSON, with the cap it ran under.
nlohmann::json cell_json(const Cell& c, double cap);

}  // namespace teamgrasp::bench
