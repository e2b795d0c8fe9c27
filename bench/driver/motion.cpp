// teamgrasp-bench motion: the motion stage (motion/timeline.hpp) on the
// chair, the tree and the cluttered chair: planning time per move, per
// transition and per plan, path length and makespan over seeds 1..R, and
// validate's re-check of the seed-1 motions (states checked, least clearance).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>

#include "bench.hpp"
#include "formats/motions.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "motion/timeline.hpp"
#include "validate/motions.hpp"

namespace teamgrasp::bench {

namespace {

using Clock = std::chrono::steady_clock;

struct Case {
  const char* name;
  const char* problem;  // under the source tree
};

const Case kCases[] = {{"chair", "examples/chair/problem.json"},
                       {"tree", "examples/tree/problem.json"},
                       {"cluttered_chair", "examples/cluttered_chair/problem.json"}};

// The case's coarse cache and exact plan, made with the real commands.
std::string make_plan(const MotionBenchArgs& a, const Case& c, std::string& log) {
  const std::string dir = a.out + "/motion/" + c.name;
  std::filesystem::create_directories(dir);
  const std::string problem = std::string(TEAMGRASP_SOURCE_DIR) + "/" + c.problem;
  if (run_command(teamgrasp_exe() + " precompute '" + problem + "' -o '" + dir + "/cache.tgc' --resolution " + a.resolution +
                      " --seed 1",
                  &log) != 0)
    return "";
  if (run_command(teamgrasp_exe() + " plan '" + dir + "/cache.tgc' -o '" + dir + "/plan.json' --algorithm exact", &log) != 0)
    return "";
  return dir + "/plan.json";
}

// Per transition of one run: planning seconds (sum over its moves) and the bases' travel.
void per_transition(const formats::MotionsFile& m, std::map<std::string, std::vector<double>>& seconds,
                    std::map<std::string, std::vector<double>>& length) {
  std::map<std::string, double> s, l;
  for (const auto& seg : m.segments) {
    s[seg.transition] += seg.planning_s;
    l[seg.transition] += seg.base_path_m;
  }
  for (const auto& [k, v] : s) seconds[k].push_back(v);
  for (const auto& [k, v] : l) length[k].push_back(v);
}

nlohmann::json run_case(const MotionBenchArgs& a, const Case& c) {
  nlohmann::json row{{"case", c.name}, {"problem", c.problem}, {"resolution", a.resolution}};
  std::string log;
  const std::string plan_path = make_plan(a, c, log);
  if (plan_path.empty()) {
    row["error"] = log.substr(log.size() > 400 ? log.size() - 400 : 0);
    std::printf("%-16s precompute or plan failed\n", c.name);
    return row;
  }
  const formats::Problem pb = formats::load_problem(std::string(TEAMGRASP_SOURCE_DIR) + "/" + c.problem);
  const formats::PlanFile plan = formats::read_plan(plan_path);
  std::vector<double> wall, moves, makespan, length, per_move;
  std::map<std::string, std::vector<double>> tr_s, tr_l;
  formats::MotionsFile first;
  for (int rep = 1; rep <= a.repetitions; ++rep) {
    motion::MotionOptions opt;
    opt.seed = static_cast<std::uint64_t>(rep);
    opt.threads = a.threads;
    const auto t0 = Clock::now();
    const auto m = motion::plan_motions(pb, plan, opt);
    wall.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    double sum = 0, len = 0;
    for (const auto& s : m.segments) {
      sum += s.planning_s;
      len += s.base_path_m;
      per_move.push_back(s.planning_s);
    }
    moves.push_back(sum);
    makespan.push_back(m.makespan_s);
    length.push_back(len);
    per_transition(m, tr_s, tr_l);
    if (rep == 1) first = m;
  }
  formats::write_motions(a.out + "/motion/" + c.name + "/motions.json", first);
  const auto t0 = Clock::now();
  const auto rep = validate::validate_motions(pb, plan, first);
  const double vs = std::chrono::duration<double>(Clock::now() - t0).count();
  row["status"] = first.status;
  row["segments"] = first.segments.size();
  row["failures"] = first.failures.size();
  if (!first.failures.empty()) row["first_failure"] = first.failures[0].reason;
  row["plan_regrasps"] = plan.regrasps;
  row["wall_s"] = to_json(summarize(wall));
  row["planning_s_sum_of_moves"] = to_json(summarize(moves));
  row["planning_s_per_move"] = to_json(summarize(per_move));
  row["makespan_s"] = to_json(summarize(makespan));
  row["base_path_m"] = to_json(summarize(length));
  nlohmann::json tr = nlohmann::json::object();
  for (const auto& [k, v] : tr_s) tr[k] = {{"planning_s", to_json(summarize(v))}, {"base_path_m", to_json(summarize(tr_l[k]))}};
  row["transitions"] = tr;
  row["validate"] = {{"valid", rep.valid}, {"poses", rep.poses}, {"checks", rep.checks}, {"min_clearance_m", rep.min_clearance},
                     {"seconds", vs}, {"violations", rep.violations}};
  std::printf("%-16s %-10s %4zu moves | plan (wall) %-26s | moves %-26s | per move %-26s | makespan %-22s | bases travel %s | validate %s, %zu poses, clearance %.4f m, %.2f s\n",
              c.name, first.status.c_str(), first.segments.size(), show(summarize(wall)).c_str(),
              show(summarize(moves)).c_str(), show(summarize(per_move)).c_str(), show(summarize(makespan)).c_str(),
              show(summarize(length), "m").c_str(), rep.valid ? "valid" : "INVALID", rep.poses, rep.min_clearance, vs);
  for (const auto& [k, v] : tr_s)
    std::printf("    %-40s planning %-28s bases travel %s\n", k.c_str(), show(summarize(v)).c_str(), show(summarize(tr_l[k]), "m").c_str());
  std::fflush(stdout);
  return row;
}

}  // namespace

int run_motion(const MotionBenchArgs& a) {
  nlohmann::json j{{"bench", "motion"}, {"context", context()}, {"repetitions", a.repetitions}, {"threads", a.threads},
                   {"resolution", a.resolution}};
  std::printf("teamgrasp motion on exact plans (%s caches), seeds 1..%d, %d thread(s); times median (min..max)\n",
              a.resolution.c_str(), a.repetitions, a.threads);
  for (const auto& c : kCases) {
    j["cases"].push_back(run_case(a, c));
    write_json(a.out + "/motion.json", j);
  }
  std::printf("wrote %s/motion.json\n", a.out.c_str());
  return 0;
}

}  // namespace teamgrasp::bench
