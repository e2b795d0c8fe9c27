// `teamgrasp plan CACHE.tgc -o PLAN.json`: the online planner.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "formats/cache.hpp"
#include "formats/atomic_write.hpp"
#include "formats/error.hpp"
#include "formats/plan.hpp"
#include "planner/csp.hpp"
#include "planner/regrasp_path.hpp"
#include "planner/solver.hpp"

namespace teamgrasp::cli {

namespace {

struct PlanArgs {
  std::string cache, output, algorithm = "portfolio", trace;
  double time_limit = 60;
  std::uint64_t seed = 1;
  int threads = 2;
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

}  // namespace

/// The plan file of a planner result (formats/README.md, "Plan file").
formats::PlanFile make_plan_file(const formats::CacheReader& r, const planner::Csp& csp, const planner::PlanResult& res,
                                 const std::string& algorithm, std::uint64_t seed, std::string& error) {
  using namespace formats::cache;
  const auto parts = split(r.meta("part_names"));
  const auto joints = split(r.meta("joint_names"));
  const auto outputs = split(r.meta("output_names"));
  const int dof = static_cast<int>(joints.size());
  const auto vars = r.array<VariableRecord>(Section::Variables);
  const auto vpart = r.array<std::uint32_t>(Section::ValuePart);
  const auto vgrasp = r.array<std::uint32_t>(Section::ValueGrasp);
  const auto base = r.array<double>(Section::ValueBase);
  const auto vjoints = r.array<double>(Section::ValueJoints);
  const auto vopen = r.array<double>(Section::ValueOpening);
  const auto gpose = r.array<double>(Section::GraspPose);
  const auto gwidth = r.array<double>(Section::GraspWidth);
  const std::size_t N = vpart.size();
  const int robots = std::stoi(r.meta("robot_count").empty() ? "0" : r.meta("robot_count"));
  auto pose12 = [](const double* P) {
    formats::Pose p = formats::Pose::Identity();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) p.linear()(i, j) = P[3 * i + j];
    p.translation() = Eigen::Vector3d(P[9], P[10], P[11]);
    return p;
  };

  formats::PlanFile f;
  f.cache = r.path();
  f.problem = r.meta("problem");
  f.input_hash = hex64(r.header().input_hash);
  f.hash_parameters = r.meta("hash_parameters");
  f.algorithm = algorithm;
  f.seed = seed;
  f.status = planner::to_string(res.status);
  f.reason = res.reason;
  f.time_to_first_s = res.time_to_first;
  f.time_to_best_s = res.time_to_best;
  f.total_s = res.total;
  f.nodes = res.stats.nodes;
  f.steps = res.stats.steps;
  for (const auto& imp : res.trace) f.improvements.push_back({imp.seconds, imp.regrasps, imp.transfers, imp.algorithm});
  if (res.time_to_first < 0) return f;
  f.has_plan = true;
  const auto& plan = res.plan;
  f.regrasps = plan.regrasps;
  // Robot indices: a transfer keeps its robot; a robot carrying an assembly to
  // a later operation is busy until then; the rest take the lowest free index.
  std::vector<int> robot_of(csp.variable_count(), -1);
  std::vector<int> busy_until(robots, -1);
  for (int o = 0; o < csp.operation_count(); ++o) {
    std::vector<char> used(robots, 0);
    for (int r2 = 0; r2 < robots; ++r2)
      if (busy_until[r2] > o) used[r2] = 1;
    const auto& op = csp.operation(o);
    for (int k = 0; k < op.variable_count; ++k) {
      const int v = op.first_variable + k;
      for (const auto& t : plan.transfers)
        if (t.consumer == v) {
          robot_of[v] = robot_of[t.source];
          used[robot_of[v]] = 1;
          busy_until[robot_of[v]] = -1;
        }
    }
    for (int k = 0; k < op.variable_count; ++k) {
      const int v = op.first_variable + k;
      if (robot_of[v] >= 0) continue;
      int free = -1;
      for (int r2 = 0; r2 < robots && free < 0; ++r2)
        if (!used[r2]) free = r2;
      if (free < 0) {
        error = "operation \"" + op.name + "\": no free robot (the team is too small for these transfers)";
        return f;
      }
      robot_of[v] = free;
      used[free] = 1;
    }
    for (const auto& t : plan.transfers)
      if (csp.variable(t.source).operation == o) busy_until[robot_of[t.source]] = csp.variable(t.consumer).operation;
  }
  for (int o = 0; o < csp.operation_count(); ++o) {
    const auto& op = csp.operation(o);
    formats::PlanOperation po{op.name, o < static_cast<int>(outputs.size()) ? outputs[o] : "", {}};
    for (int k = 0; k < op.variable_count; ++k) {
      const int v = op.first_variable + k;
      const std::size_t g = vars[v].first_value + static_cast<std::uint64_t>(plan.values[v]);
      const std::string name = csp.variable(v).name;
      formats::PlanInput in;
      in.input = name.substr(name.find('/') + 1);
      in.variable = name;
      in.robot = robot_of[v];
      in.value = plan.values[v];
      in.part = parts.at(vpart[g]);
      in.grasp = vgrasp[g];
      in.grasp_pose = pose12(&gpose[12 * vgrasp[g]]);
      in.width = gwidth[vgrasp[g]];
      in.base[0] = base[g];
      in.base[1] = base[N + g];
      in.base[2] = base[2 * N + g];
      for (int d = 0; d < dof; ++d) in.joints.emplace_back(joints[d], vjoints[g * dof + d]);
      in.opening = vopen[g];
      po.inputs.push_back(std::move(in));
    }
    f.operations.push_back(std::move(po));
  }
  for (const auto& t : plan.transfers) {
    const int p = csp.variable(t.source).operation, c = csp.variable(t.consumer).operation;
    const std::size_t g = vars[t.source].first_value + static_cast<std::uint64_t>(plan.values[t.source]);
    f.transfers.push_back({outputs.at(p), csp.operation(p).name, csp.operation(c).name, csp.variable(t.source).name,
                           csp.variable(t.consumer).name, parts.at(vpart[g]), robot_of[t.source], vgrasp[g]});
  }
  // Regrasps: the shortest sequence of set-downs in the regrasp graph from a
  // grasp of the producer's robots to the consumer's grasp.
  for (int c : csp.transfer_targets()) {
    bool transferred = false;
    for (const auto& t : plan.transfers) transferred = transferred || t.consumer == c;
    if (transferred) continue;
    const int p = csp.variable(c).producer;
    formats::PlanRegrasp rg;
    rg.assembly = outputs.at(p);
    rg.from_operation = csp.operation(p).name;
    rg.to_operation = csp.operation(csp.variable(c).operation).name;
    rg.to_grasp = vgrasp[vars[c].first_value + static_cast<std::uint64_t>(plan.values[c])];
    rg.robot_after = robot_of[c];
    const auto graph = planner::RegraspGraphView::find(r, static_cast<std::uint32_t>(p));
    std::optional<std::vector<planner::RegraspStep>> best;
    int best_src = -1;
    if (graph)
      for (int k = 0; k < csp.operation(p).variable_count; ++k) {
        const int s = csp.operation(p).first_variable + k;
        const std::uint32_t from = vgrasp[vars[s].first_value + static_cast<std::uint64_t>(plan.values[s])];
        auto path = graph->path(from, static_cast<std::uint32_t>(rg.to_grasp));
        if (path && (!best || path->size() < best->size())) {
          best = std::move(path);
          best_src = s;
        }
      }
    if (best) {
      rg.feasible = true;
      rg.robot_before = robot_of[best_src];
      rg.from_grasp = vgrasp[vars[best_src].first_value + static_cast<std::uint64_t>(plan.values[best_src])];
      for (const auto& st : *best)
        rg.steps.push_back({st.placement, pose12(graph->placement_pose(st.placement)), st.release_grasp, st.pick_grasp});
    } else {
      rg.reason = graph ? "the regrasp graph joins none of the producer's grasps to the consumer's grasp"
                        : "the cache holds no regrasp graph for this assembly";
    }
    f.regrasp_steps.push_back(std::move(rg));
  }
  return f;
}

std::function<int()> add_plan(CLI::App& app) {
  auto a = std::make_shared<PlanArgs>();
  auto* cmd = app.add_subcommand("plan", "Online planning over a cache's tables");
  cmd->add_option("cache", a->cache, "cache file (.tgc) from teamgrasp precompute")->required();
  cmd->add_option("-o,--output", a->output, "plan file to write (JSON)")->required();
  cmd->add_option("--algorithm", a->algorithm, "anytime (Alg. 1), exact, naive, portfolio or all-regrasps")
      ->check(CLI::IsMember({"anytime", "exact", "naive", "portfolio", "all-regrasps"}));
  cmd->add_option("--time-limit", a->time_limit, "seconds")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", a->seed, "random seed (value orders, local search)");
  cmd->add_option("--threads", a->threads, "portfolio threads (1 or 2)")->check(CLI::Range(1, 64));
  cmd->add_option("--trace", a->trace, "write every improvement as a JSON line (time, regrasps, transfers)");
  return [a]() -> int {
    const auto reader = formats::CacheReader::open(a->cache);
    const planner::Csp csp = planner::Csp::from_cache(reader);
    planner::PlanOptions opt;
    opt.seed = a->seed;
    opt.time_limit = a->time_limit;
    opt.threads = a->threads;
    if (stderr_is_tty())
      opt.on_improvement = [](const planner::Improvement& imp) {
        std::cerr << "  " << std::fixed << std::setprecision(4) << imp.seconds << " s  " << imp.regrasps
                  << " regrasps, " << imp.transfers << " transfers (" << imp.algorithm << ")\n";
      };
    const auto res = planner::plan(csp, a->algorithm, opt);
    std::string error;
    const auto file = make_plan_file(reader, csp, res, a->algorithm, a->seed, error);
    if (!error.empty()) {
      std::cerr << "teamgrasp: internal error: " << error << "\n";
      return kInternal;
    }
    formats::write_plan(a->output, file);
    if (!a->trace.empty()) {
      std::string lines;
      for (const auto& imp : res.trace)
        lines += nlohmann::json{{"t", imp.seconds}, {"regrasps", imp.regrasps}, {"transfers", imp.transfers},
                                {"algorithm", imp.algorithm}}
                     .dump() +
                 "\n";
      formats::write_file_atomically(a->trace, lines);
    }
    std::cout << "plan       " << a->cache << " (" << a->algorithm << ", seed " << a->seed << ")\n";
    std::cout << "status     " << planner::to_string(res.status) << (res.reason.empty() ? "" : ": " + res.reason) << "\n";
    if (res.time_to_first >= 0) {
      std::cout << "regrasps   " << res.plan.regrasps << ", transfers " << res.plan.transfers.size() << "\n";
      std::cout << std::fixed << std::setprecision(4) << "times      first " << res.time_to_first << " s, best "
                << res.time_to_best << " s, total " << res.total << " s\n";
      for (const auto& imp : res.trace)
        std::cout << "           " << imp.seconds << " s  " << imp.regrasps << " regrasps (" << imp.algorithm << ")\n";
      std::cout.unsetf(std::ios::fixed);
    }
    std::cout << "wrote      " << a->output << "\n";
    if (res.status == planner::PlanStatus::Infeasible || res.status == planner::PlanStatus::NoPlan) {
      std::cerr << "teamgrasp: no solution: " << res.reason << "\n";
      return kNoSolution;
    }
    return kOk;
  };
}

}  // namespace teamgrasp::cli
