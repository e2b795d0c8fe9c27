// `teamgrasp precompute PROBLEM.json -o CACHE.tgc` (also --shard I/K and
// --reuse OLD.tgc) and `teamgrasp merge`: the offline stage. The work is in
// precompute/database.hpp; this file parses and prints.
#include <CLI/CLI.hpp>
#include <sys/resource.h>
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "cli/precompute_cli.hpp"
#include "formats/cache.hpp"
#include "formats/error.hpp"
#include "formats/input_hash.hpp"
#include "formats/output_path.hpp"
#include "formats/problem.hpp"
#include "precompute/database.hpp"
#include "precompute/estimate.hpp"
#include "precompute/progress.hpp"

namespace teamgrasp::cli {

void add_precompute_options(CLI::App& cmd, PrecomputeArgs& a) {
  cmd.add_option("problem", a.problem, "problem file (JSON)")->required();
  cmd.add_option("-o,--output", a.output, "cache file to write (written to a temporary file, then renamed)")->required();
  cmd.add_option("--threads", a.threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);
  cmd.add_option("--seed", a.seed, "random seed (same seed, same cache bytes at any thread count)");
  cmd.add_option("--resolution", a.resolution, "sampling preset")->check(CLI::IsMember({"coarse", "default", "fine"}));
  cmd.add_option("--cap", a.cap, "values kept per variable (default: the preset's)")->check(CLI::PositiveNumber);
  cmd.add_option("--pair-margin", a.pair_margin, "safety margin (m) between robots in the pair tables")
      ->check(CLI::NonNegativeNumber);
  cmd.add_flag("--skip-regrasp", a.skip_regrasp, "do not build the regrasp graphs (planning does not need them)");
  cmd.add_option("--package-path", a.package_path, "directory searched for package:// URIs (repeatable)");
  cmd.add_flag("-q,--quiet", a.quiet, "no progress display on stderr (the report on stdout stays)");
  cmd.add_option("--max-memory", a.max_memory,
                 "refuse up front when the memory estimate is above SIZE (800M, 4G; default: the memory available "
                 "and the process's ulimit)");
  cmd.add_option("--progress-interval", a.progress_interval,
                 "seconds between progress lines when stderr is not a terminal (a log), default 5")
      ->check(CLI::Range(0.05, 3600.0));
}

void check_estimate(const PrecomputeArgs& a, const formats::Problem& pb, const precompute::DatabaseOptions& opt) {
  std::uint64_t max = 0;
  if (!a.max_memory.empty()) {
    try {
      max = precompute::parse_bytes(a.max_memory);
    } catch (const std::invalid_argument& e) {
      throw formats::InputError("--max-memory", "", e.what());
    }
  }
  const auto e = precompute::estimate_work(pb, opt.pre);
  if (!a.quiet) std::cerr << "estimate   " << precompute::describe(e) << "\n";
  precompute::check_memory(pb, e, precompute::memory_limit(max, e.threads), max != 0);
}

formats::Problem load_for_precompute(const PrecomputeArgs& a, const std::vector<std::string>& also_inputs) {
  formats::LoadOptions lo;
  lo.package_path = a.package_path;
  formats::Problem pb = formats::load_problem(a.problem, lo);
  // The output must be none of the inputs, in a folder that exists: checked before any work.
  const auto files = formats::input_files(pb);
  std::vector<std::string> inputs(files.begin(), files.end());
  inputs.push_back(a.problem);
  inputs.insert(inputs.end(), also_inputs.begin(), also_inputs.end());
  formats::check_output_path(a.output, inputs);
  print_mesh_repairs(pb);
  return pb;
}

std::string team_problem(const formats::Problem& pb) {
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    const std::string why = team_shortfall(pb, static_cast<int>(o));
    if (!why.empty()) return "teamgrasp: no solution: " + pb.path + ": " + why;
  }
  return "";
}

long peak_resident_mb() {
  struct rusage ru;
  ::getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024;  // kB on Linux
}

precompute::DatabaseOptions database_options(const PrecomputeArgs& a) {
  precompute::DatabaseOptions d;
  d.pre.seed = a.seed;
  d.pre.threads = a.threads;
  d.pre.resolution = precompute::parse_resolution(a.resolution);
  d.pre.cap_per_variable = a.cap;
  d.pair_margin = a.pair_margin;
  d.skip_regrasp = a.skip_regrasp;
  return d;
}

struct PrecomputeProgress::Impl {
  precompute::ProgressMeter meter;
  std::unique_ptr<precompute::ProgressLog> log;
  bool tty = false;
};

PrecomputeProgress::PrecomputeProgress(const PrecomputeArgs& a, precompute::DatabaseOptions& opt, bool enabled)
    : impl_(std::make_unique<Impl>()) {
  opt.pre.progress = nullptr;
  opt.pre.meter = nullptr;
  if (!enabled || a.quiet) return;
  if (stderr_is_tty()) {
    impl_->tty = true;
    opt.pre.progress = [](const std::string& s) { std::cerr << "\r\033[K" << s << std::flush; };
    return;
  }
  opt.pre.meter = &impl_->meter;
  impl_->log = std::make_unique<precompute::ProgressLog>(impl_->meter, a.progress_interval, [](const std::string& s) {
    std::cerr << ("progress   " + s + "\n") << std::flush;  // one write: a warning cannot split the line
  });
}

PrecomputeProgress::~PrecomputeProgress() = default;

void PrecomputeProgress::clear() {
  if (impl_->tty) std::cerr << "\r\033[K" << std::flush;
  impl_->log.reset();  // no line after the report
}

namespace {

void print_grasps_report(const formats::Problem& pb, const precompute::PrecomputeResult& res) {
  const auto& es = res.sampling;
  std::cout << "grasps     spacing " << es.grasp_spacing << " m, approach step " << es.approach_step_deg << " deg, "
            << std::fixed << std::setprecision(2) << res.grasp_seconds << " s\n";
  std::cout.unsetf(std::ios::fixed);
  for (std::size_t sl = 0; sl < res.grasp_stats.size(); ++sl) {
    const auto& g = res.grasp_stats[sl];
    const std::size_t p = sl % res.part_count;
    if (pb.types.size() > 1 && p == 0) std::cout << "           type " << pb.types[sl / res.part_count].name << "\n";
    std::cout << "           " << std::left << std::setw(12) << pb.parts[p].name << std::right << std::setw(6)
              << g.samples << " samples " << std::setw(6) << g.antipodal << " antipodal " << std::setw(7) << g.kept
              << " grasps\n";
  }
}

void print_values_row(const std::string& name, const precompute::VariableStats& s) {
  std::cout << "           " << std::left << std::setw(28) << name << std::right << std::setw(8) << s.grasps << std::setw(7)
            << s.grasps_tried << std::setw(8) << s.gripper_blocked << std::setw(9) << s.base_candidates << std::setw(9)
            << s.ik_solutions << std::setw(8) << s.after_workspace << std::setw(8) << s.after_self << std::setw(7)
            << s.after_parts << std::setw(7) << s.after_environment << std::setw(9) << s.refined << std::setw(7) << s.kept
            << "\n";
}

void print_values_report(const formats::Problem& pb, const precompute::DatabaseReport& rep) {
  const auto& res = rep.res;
  const auto& es = res.sampling;
  std::cout << "values     base spacing " << es.base_spacing << " m, yaw step " << es.base_yaw_step_deg << " deg, cap "
            << es.cap_per_variable << ", " << std::fixed << std::setprecision(2) << res.values_seconds << " s\n";
  std::cout.unsetf(std::ios::fixed);
  std::cout << "           variable                      grasps  tried blocked    bases       IK   wkspc    self  parts    env  refined   kept\n";
  for (std::size_t v = 0; v < pb.variables.size(); ++v) {
    if (rep.value_reused.size() > v && rep.value_reused[v]) {
      std::cout << "           " << std::left << std::setw(28) << pb.variables[v].name << std::right << "  reused from "
                << rep.reused_from << std::setw(7) << res.values[v].size() << " kept\n";
      continue;
    }
    if (res.values[v].size() == 0) {
      std::cout << "           " << std::left << std::setw(28) << pb.variables[v].name << "  (another shard's)\n";
      continue;
    }
    print_values_row(pb.variables[v].name, res.stats[v]);
    if (pb.types.size() > 1)
      for (std::size_t t = 0; t < pb.types.size(); ++t)
        if (res.type_eligible[v][t]) print_values_row("  " + pb.types[t].name, res.type_stats[v][t]);
  }
  for (const auto& line : res.skipped) std::cout << line << "\n";
}

// IK solves made and skipped by the reachability map (non-analytic chains),
// and what the grasp-wrench filter (formats/README.md, "Grasp wrench")
// removed, per variable and type.
void print_ik_and_wrench_report(const formats::Problem& pb, const precompute::PrecomputeResult& res) {
  std::size_t solves = 0, skipped = 0;
  for (std::size_t v = 0; v < res.stats.size(); ++v) solves += res.stats[v].ik_solves, skipped += res.stats[v].ik_skipped;
  if (solves + skipped > 0)
    std::cout << "ik         " << solves << " arm solves made, " << skipped
              << " base poses skipped without a solve (reachability map)\n";
  for (std::size_t v = 0; v < pb.variables.size() && v < res.type_stats.size(); ++v)
    for (std::size_t t = 0; t < pb.types.size() && t < res.type_stats[v].size(); ++t) {
      const auto& s = res.type_stats[v][t];
      if (!s.wrench_checked || s.grasps_tried == 0) continue;
      std::ostringstream os;
      os << "wrench     " << pb.variables[v].name << (pb.types.size() > 1 ? " [" + pb.types[t].name + "]" : std::string())
         << ": " << s.wrench_rejected << " of " << s.grasps_tried << " grasps tried cannot hold the load with "
         << *pb.types[t].grip_force << " N per pad; least force of any: " << std::setprecision(4) << s.least_force << " N";
      std::cout << os.str() << "\n";
    }
}

void print_pairs_report(const formats::Problem& pb, const precompute::DatabaseReport& rep) {
  std::uint64_t pairs = 0, culled = 0, compatible = 0, narrow = 0;
  for (const auto& t : rep.tables) {
    if (t.reused) continue;  // only the tables computed here
    pairs += t.counters.pairs;
    culled += t.counters.culled_robot;
    compatible += t.compatible;
    narrow += t.counters.narrow_tests;
  }
  std::cout << "pairs      " << rep.tables.size() << " tables (" << rep.tables_reused << " reused), " << pairs
            << " pairs tested, " << std::fixed << std::setprecision(1) << (pairs ? 100.0 * culled / pairs : 0.0)
            << " % culled by the broad phase, " << narrow << " box tests, " << (pairs ? 100.0 * compatible / pairs : 0.0)
            << " % compatible, " << std::setprecision(2) << rep.pair_seconds << " s (" << std::setprecision(1)
            << pairs / std::max(rep.pair_seconds, 1e-9) / 1e6 << " M pairs/s)\n";
  std::cout.unsetf(std::ios::fixed);
  for (const auto& t : rep.tables)
    std::cout << "           " << std::left << std::setw(28) << pb.variables[t.var_a].name << " x " << std::setw(28)
              << pb.variables[t.var_b].name << std::right << std::setw(5) << t.rows << " x " << std::setw(5) << t.cols
              << std::setw(10) << t.compatible << " compatible" << (t.reused ? ", reused" : "") << "\n";
}

void print_regrasp_report(const formats::Problem& pb, const precompute::DatabaseReport& rep) {
  std::cout << "regrasp    " << rep.graphs.size() << " graphs, " << std::fixed << std::setprecision(2) << rep.regrasp_seconds
            << " s\n";
  std::cout.unsetf(std::ios::fixed);
  for (const auto& g : rep.graphs)
    std::cout << "           " << std::left << std::setw(12) << pb.operations[g.producer].output << std::right << std::setw(3)
              << g.placements << " placements " << std::setw(6) << g.nodes << " grasps " << std::setw(10) << g.edges
              << " edges " << std::setw(4) << g.components << " components " << std::setw(6) << g.unreachable
              << " unreachable" << (g.reused ? ", reused" : "") << "\n";
  if (!rep.reused_from.empty())
    std::cout << "reuse      " << rep.reused_from << ": reused " << rep.values_reused << " of " << pb.variables.size()
              << " value sets, " << rep.tables_reused << " of " << rep.tables.size() << " pair tables, "
              << rep.graphs_reused << " of " << rep.graphs.size() << " regrasp graphs\n";
}

}  // namespace

void print_precompute_report(const formats::Problem& pb, const PrecomputeArgs& a, const precompute::DatabaseReport& rep,
                             double total_seconds, const std::string& what) {
  std::cout << what << " " << pb.path << " (" << a.resolution << ", seed " << a.seed << ")\n";
  print_grasps_report(pb, rep.res);
  print_values_report(pb, rep);
  print_ik_and_wrench_report(pb, rep.res);
  print_pairs_report(pb, rep);
  print_regrasp_report(pb, rep);
  std::cout << (a.shard.empty() ? "cache      " : "shard      ") << a.output << ", input hash " << hex64(rep.input_hash)
            << ", " << rep.file_size << " bytes\n";
  std::cout << "memory     peak resident " << peak_resident_mb() << " MB\n";
  std::cout << "total      " << std::fixed << std::setprecision(2) << total_seconds << " s\n";
}

namespace {

// "I/K" -> (I, K); throws InputError.
std::pair<int, int> parse_shard(const std::string& s) {
  const auto slash = s.find('/');
  int i = -1, k = 0;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    std::size_t n1 = 0, n2 = 0;
    i = std::stoi(s.substr(0, slash), &n1);
    k = std::stoi(s.substr(slash + 1), &n2);
    if (n1 != slash || n2 != s.size() - slash - 1) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw std::invalid_argument("\"" + s + "\" is not I/K (for example 0/4)");
  }
  if (k < 1 || k > 4096 || i < 0 || i >= k)
    throw std::invalid_argument(s + ": need 0 <= I < K <= 4096");
  return {i, k};
}

}  // namespace

std::function<int()> add_precompute(CLI::App& app) {
  auto a = std::make_shared<PrecomputeArgs>();
  auto* cmd = app.add_subcommand("precompute", "Offline stage: grasps, whole-body IK, unary filters, pair tables and regrasp graphs into a cache file");
  add_precompute_options(*cmd, *a);
  auto* shard = cmd->add_option("--shard", a->shard,
                  "compute shard I of K (a contiguous block of operations) into a shard file for teamgrasp merge")
      ->check([](const std::string& s) {
        try {
          parse_shard(s);
        } catch (const std::exception& e) {
          return std::string(e.what());
        }
        return std::string();
      });
  cmd->add_option("--reuse", a->reuse,
                  "an older cache: copy the values, tables and graphs whose inputs did not change (-o may name it)")
      ->excludes(shard);
  return [a]() -> int {
    const formats::Problem pb = load_for_precompute(*a);
    const std::string why = team_problem(pb);
    if (!why.empty()) {
      std::cerr << why << "\n";
      return kNoSolution;
    }
    auto opt = database_options(*a);
    check_estimate(*a, pb, opt);
    PrecomputeProgress progress(*a, opt);
    const auto t0 = std::chrono::steady_clock::now();
    precompute::DatabaseReport rep;
    try {
      if (!a->shard.empty()) {
        const auto [i, k] = parse_shard(a->shard);
        rep = precompute::precompute_shard(pb, opt, i, k, a->output);
      } else {
        rep = precompute::precompute_database(pb, opt, a->output, a->reuse);
      }
    } catch (const precompute::NoValuesError& e) {
      progress.clear();
      std::cerr << "teamgrasp: no solution: " << pb.path << ": " << e.what() << "\n";
      return kNoSolution;
    }
    progress.clear();
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    print_precompute_report(pb, *a, rep, total, a->shard.empty() ? "precompute" : "precompute shard " + a->shard + " of");
    return kOk;
  };
}

std::function<int()> add_merge(CLI::App& app) {
  struct Args {
    std::vector<std::string> shards;
    std::string output;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("merge", "Merge the shards of teamgrasp precompute --shard I/K into one cache file");
  cmd->add_option("shards", a->shards, "every shard file, in any order")->required();
  cmd->add_option("-o,--output", a->output, "cache file to write (written to a temporary file, then renamed)")->required();
  return [a]() -> int {
    formats::check_output_path(a->output, a->shards);
    const auto t0 = std::chrono::steady_clock::now();
    const auto rep = precompute::merge_shards(a->shards, a->output);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "merge      " << rep.shards << " shards: " << rep.values << " value sets, " << rep.tables
              << " pair tables, " << rep.graphs << " regrasp graphs\n";
    std::cout << "cache      " << a->output << ", input hash " << hex64(rep.input_hash) << ", " << rep.file_size
              << " bytes\n";
    std::cout << "total      " << std::fixed << std::setprecision(2) << total << " s\n";
    return kOk;
  };
}

}  // namespace teamgrasp::cli
