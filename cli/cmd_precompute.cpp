// `teamgrasp precompute PROBLEM.json -o CACHE.tgc`: the offline stage.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "formats/cache.hpp"
#include "formats/input_hash.hpp"
#include "formats/output_path.hpp"
#include "formats/problem.hpp"
#include "precompute/pairs.hpp"
#include "precompute/pipeline.hpp"
#include "precompute/regrasp.hpp"

namespace teamgrasp::cli {

namespace {

struct PrecomputeArgs {
  std::string problem, output, resolution = "default";
  int threads = 0;
  std::uint64_t seed = 1;
  int cap = -1;
  double pair_margin = 0;
  bool skip_regrasp = false;
  std::vector<std::string> package_path;
};

template <class T>
std::vector<std::uint8_t> bytes_of(const std::vector<T>& v) {
  std::vector<std::uint8_t> b(v.size() * sizeof(T));
  if (!b.empty()) std::memcpy(b.data(), v.data(), b.size());
  return b;
}

std::string fmt(double v, int prec = 6) {
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}

}  // namespace

/// Builds the cache sections for a problem and its precompute result.
void write_cache(const formats::Problem& pb, const precompute::PrecomputeResult& res,
                 const std::vector<precompute::PairTable>& tables, const std::vector<precompute::RegraspGraph>& graphs,
                 const precompute::PrecomputeOptions& opt, double pair_margin, const std::string& path,
                 std::uint64_t hash, const std::string& hash_parameters) {
  using namespace formats::cache;
  formats::CacheWriter w;
  const auto& es = res.sampling;
  std::ostringstream meta;
  meta << "format=teamgrasp-cache\nprogram_version=0.1.0\n";
  meta << "problem=" << pb.path << "\nunits=" << pb.units << "\nrobot_count=" << pb.robot_count
       << "\ntype_count=" << pb.types.size() << "\njoint_stride=" << res.dof << "\n";
  // Names in meta are for people reading the file: percent-escaped ('%', ',',
  // CR and LF). Programs read them from the length-prefixed Names section.
  auto esc = [](const std::string& n) {
    std::string o;
    for (const char c : n) {
      if (c == '%') o += "%25";
      else if (c == ',') o += "%2C";
      else if (c == '\n') o += "%0A";
      else if (c == '\r') o += "%0D";
      else o += c;
    }
    return o;
  };
  formats::cache::Names names;
  for (std::size_t t = 0; t < pb.types.size(); ++t) {
    const auto& rt = pb.types[t];
    const std::string k = "type." + std::to_string(t) + ".";
    names.types.push_back(rt.name);
    names.joints.emplace_back();
    meta << k << "name=" << esc(rt.name) << "\n" << k << "count=" << rt.count << "\n" << k << "first_index=" << rt.first_index
         << "\n" << k << "dof=" << rt.model.dof() << "\n" << k << "joint_names=";
    for (int j = 0; j < rt.model.dof(); ++j) {
      const std::string& jn = rt.model.joints[rt.model.arm_joints[j]].name;
      names.joints.back().push_back(jn);
      meta << (j ? "," : "") << esc(jn);
    }
    meta << "\n" << k << "model=" << rt.model.urdf_path << "\n" << k << "payload=";
    if (rt.payload) meta << fmt(*rt.payload, 17);
    meta << "\n";
  }
  meta << "part_names=";
  for (std::size_t p = 0; p < pb.parts.size(); ++p) {
    meta << (p ? "," : "") << esc(pb.parts[p].name);
    names.parts.push_back(pb.parts[p].name);
  }
  meta << "\noperation_names=";
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    meta << (o ? "," : "") << esc(pb.operations[o].name);
    names.operations.push_back(pb.operations[o].name);
  }
  meta << "\noutput_names=";
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    meta << (o ? "," : "") << esc(pb.operations[o].output);
    names.outputs.push_back(pb.operations[o].output);
  }
  meta << "\n";
  for (std::size_t v = 0; v < pb.variables.size(); ++v) {
    meta << "variable." << v << "=" << esc(pb.variables[v].name) << "\n";
    names.variables.push_back(pb.variables[v].name);
  }
  meta << "seed=" << opt.seed << "\nresolution=" << precompute::to_string(opt.resolution)
       << "\ngrasp_spacing=" << fmt(es.grasp_spacing, 17) << "\napproach_step_deg=" << fmt(es.approach_step_deg, 17)
       << "\nbase_spacing=" << fmt(es.base_spacing, 17) << "\nbase_yaw_step_deg=" << fmt(es.base_yaw_step_deg, 17)
       << "\nfriction_coefficient=" << fmt(es.friction, 17) << "\ncap_per_variable=" << es.cap_per_variable
       << "\nenv_resolution=" << fmt(es.env_resolution, 17) << "\nposition_tolerance=" << fmt(opt.position_tolerance, 17)
       << "\nrotation_tolerance=" << fmt(opt.rotation_tolerance, 17) << "\npad_tolerance=" << fmt(opt.pad_tolerance, 17)
       << "\npair_margin=" << fmt(pair_margin, 17) << "\ninput_hash=" << hex64(hash)
       << "\nhash_parameters=" << hash_parameters << "\n";
  w.add_text(Section::Meta, meta.str());
  w.add(Section::Names, encode_names(names));

  std::vector<OperationRecord> ops(pb.operations.size());
  std::vector<VariableRecord> vars;
  std::uint64_t first = 0;
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    ops[o] = {static_cast<std::uint32_t>(vars.size()), static_cast<std::uint32_t>(pb.operations[o].inputs.size()), -1, -1};
    for (std::size_t k = 0; k < pb.operations[o].inputs.size(); ++k) {
      const std::size_t vi = vars.size();
      const auto n = res.values[vi].size();
      vars.push_back({static_cast<std::uint32_t>(o), static_cast<std::uint32_t>(k), first, n,
                      pb.operations[o].input_operation[k], 0});
      first += n;
    }
  }
  for (const auto& t : pb.transfers) {
    ops[t.producer].consumer_operation = t.consumer;
    ops[t.producer].consumer_input = t.consumer_input;
  }
  w.add(Section::Operations, bytes_of(ops));
  w.add(Section::Variables, bytes_of(vars));

  std::vector<std::uint32_t> gpart, gtype;
  std::vector<double> gpose, gwidth, gquality;
  for (std::size_t sl = 0; sl < res.grasps.size(); ++sl)
    for (const auto& g : res.grasps[sl]) {
      gpart.push_back(static_cast<std::uint32_t>(sl % res.part_count));
      gtype.push_back(static_cast<std::uint32_t>(sl / res.part_count));
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) gpose.push_back(g.pose.linear()(r, c));
      for (int k = 0; k < 3; ++k) gpose.push_back(g.pose.translation()[k]);
      gwidth.push_back(g.width);
      gquality.push_back(g.quality);
    }
  w.add(Section::GraspPart, bytes_of(gpart));
  w.add(Section::GraspPose, bytes_of(gpose));
  w.add(Section::GraspWidth, bytes_of(gwidth));
  w.add(Section::GraspQuality, bytes_of(gquality));
  w.add(Section::GraspType, bytes_of(gtype));

  std::vector<std::uint32_t> vpart, vgrasp;
  std::vector<double> vx, vy, vyaw, vjoints, vopen, vqual;
  for (const auto& v : res.values) {
    vpart.insert(vpart.end(), v.part.begin(), v.part.end());
    vgrasp.insert(vgrasp.end(), v.grasp.begin(), v.grasp.end());
    vx.insert(vx.end(), v.x.begin(), v.x.end());
    vy.insert(vy.end(), v.y.begin(), v.y.end());
    vyaw.insert(vyaw.end(), v.yaw.begin(), v.yaw.end());
    vjoints.insert(vjoints.end(), v.joints.begin(), v.joints.end());
    vopen.insert(vopen.end(), v.opening.begin(), v.opening.end());
    vqual.insert(vqual.end(), v.quality.begin(), v.quality.end());
  }
  std::vector<double> base = vx;
  base.insert(base.end(), vy.begin(), vy.end());
  base.insert(base.end(), vyaw.begin(), vyaw.end());
  w.add(Section::ValuePart, bytes_of(vpart));
  w.add(Section::ValueGrasp, bytes_of(vgrasp));
  w.add(Section::ValueBase, bytes_of(base));
  w.add(Section::ValueJoints, bytes_of(vjoints));
  w.add(Section::ValueOpening, bytes_of(vopen));
  w.add(Section::ValueQuality, bytes_of(vqual));

  // Pair tables.
  {
    formats::SectionBuilder sb;
    PairTablesHeader h{};
    h.table_count = static_cast<std::uint32_t>(tables.size());
    sb.append(&h, sizeof h);
    std::vector<PairTableRecord> recs(tables.size());
    const auto rec_at = sb.append(recs);
    for (std::size_t i = 0; i < tables.size(); ++i) {
      const auto& t = tables[i];
      recs[i] = PairTableRecord{static_cast<std::uint32_t>(t.operation), static_cast<std::uint32_t>(t.var_a),
                                static_cast<std::uint32_t>(t.var_b), t.rows, t.cols, t.row_words, t.col_words, 0,
                                sb.append(t.ab), sb.append(t.ba), t.compatible, 0};
    }
    sb.patch(rec_at, recs.data(), recs.size() * sizeof(PairTableRecord));
    w.add(Section::PairTables, sb.take());
  }
  // Transfer keys: per variable, its distinct grasp ids and their value
  // ranges; per transfer and producer variable, each value's matching range
  // in the consumer variable.
  {
    formats::SectionBuilder sb;
    std::vector<TransferLinkRecord> links;
    for (const auto& t : pb.transfers) {
      std::uint32_t consumer = 0;
      for (std::size_t v = 0; v < pb.variables.size(); ++v)
        if (pb.variables[v].operation == t.consumer && pb.variables[v].input == t.consumer_input)
          consumer = static_cast<std::uint32_t>(v);
      for (std::size_t v = 0; v < pb.variables.size(); ++v)
        if (pb.variables[v].operation == t.producer) links.push_back({static_cast<std::uint32_t>(v), consumer, 0, 0, 0});
    }
    TransferKeysHeader h{};
    h.variable_count = static_cast<std::uint32_t>(pb.variables.size());
    h.link_count = static_cast<std::uint32_t>(links.size());
    sb.append(&h, sizeof h);
    std::vector<KeyIndexRecord> idx(pb.variables.size());
    const auto idx_at = sb.append(idx);
    const auto links_at = sb.append(links);
    for (std::size_t v = 0; v < pb.variables.size(); ++v) {
      const auto& g = res.values[v].grasp;  // sorted by grasp id
      std::vector<std::uint32_t> keys, ranges;
      for (std::size_t i = 0; i < g.size(); ++i)
        if (i == 0 || g[i] != g[i - 1]) {
          keys.push_back(g[i]);
          ranges.push_back(static_cast<std::uint32_t>(i));
        }
      ranges.push_back(static_cast<std::uint32_t>(g.size()));
      idx[v] = {sb.append(keys), sb.append(ranges), static_cast<std::uint32_t>(keys.size()), 0, 0};
    }
    for (auto& l : links) {
      const auto& pg = res.values[l.producer_variable].grasp;
      const auto& cg = res.values[l.consumer_variable].grasp;
      std::vector<std::uint32_t> first(pg.size()), count(pg.size());
      for (std::size_t i = 0; i < pg.size(); ++i) {
        const auto range = std::equal_range(cg.begin(), cg.end(), pg[i]);
        first[i] = static_cast<std::uint32_t>(range.first - cg.begin());
        count[i] = static_cast<std::uint32_t>(range.second - range.first);
      }
      l.first_offset = sb.append(first);
      l.count_offset = sb.append(count);
    }
    sb.patch(idx_at, idx.data(), idx.size() * sizeof(KeyIndexRecord));
    sb.patch(links_at, links.data(), links.size() * sizeof(TransferLinkRecord));
    w.add(Section::TransferKeys, sb.take());
  }
  // Regrasp graphs.
  {
    formats::SectionBuilder sb;
    RegraspHeader h{};
    h.graph_count = static_cast<std::uint32_t>(graphs.size());
    h.dof = static_cast<std::uint32_t>(res.dof);  // the joint stride
    sb.append(&h, sizeof h);
    std::vector<RegraspGraphRecord> recs(graphs.size());
    const auto rec_at = sb.append(recs);
    for (std::size_t i = 0; i < graphs.size(); ++i) {
      const auto& g = graphs[i];
      std::vector<double> pl;
      for (const auto& P : g.placements) {
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) pl.push_back(P.pose.linear()(r, c));
        for (int k = 0; k < 3; ++k) pl.push_back(P.pose.translation()[k]);
        pl.push_back(P.stability);
      }
      RegraspGraphRecord& r = recs[i];
      r.producer_operation = static_cast<std::uint32_t>(g.producer);
      r.nodes = static_cast<std::uint32_t>(g.node_grasp.size());
      r.placements = static_cast<std::uint32_t>(g.placements.size());
      r.components = g.components;
      r.unreachable = g.unreachable;
      r.incidences = static_cast<std::uint32_t>(g.inc_placement.size());
      r.edges = g.edges;
      r.placements_offset = sb.append(pl);
      r.node_grasp_offset = sb.append(g.node_grasp);
      r.node_first_offset = sb.append(g.node_first);
      r.inc_placement_offset = sb.append(g.inc_placement);
      r.inc_witness_offset = sb.append(g.inc_witness);
      r.component_offset = sb.append(g.component);
    }
    sb.patch(rec_at, recs.data(), recs.size() * sizeof(RegraspGraphRecord));
    w.add(Section::RegraspGraphs, sb.take());
  }
  w.write(path, hash);
}

std::function<int()> add_precompute(CLI::App& app) {
  auto a = std::make_shared<PrecomputeArgs>();
  auto* cmd = app.add_subcommand("precompute", "Offline stage: grasps, whole-body IK and unary filters into a cache file");
  cmd->add_option("problem", a->problem, "problem file (JSON)")->required();
  cmd->add_option("-o,--output", a->output, "cache file to write (written to a temporary file, then renamed)")->required();
  cmd->add_option("--threads", a->threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", a->seed, "random seed (same seed, same cache bytes at any thread count)");
  cmd->add_option("--resolution", a->resolution, "sampling preset")->check(CLI::IsMember({"coarse", "default", "fine"}));
  cmd->add_option("--cap", a->cap, "values kept per variable (default: the preset's)")->check(CLI::PositiveNumber);
  cmd->add_option("--pair-margin", a->pair_margin, "safety margin (m) between robots in the pair tables")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--skip-regrasp", a->skip_regrasp, "do not build the regrasp graphs (planning does not need them)");
  cmd->add_option("--package-path", a->package_path, "directory searched for package:// URIs (repeatable)");
  return [a]() -> int {
    formats::LoadOptions lo;
    lo.package_path = a->package_path;
    const formats::Problem pb = formats::load_problem(a->problem, lo);
    {
      // The output must be none of the inputs, in a folder that exists: checked before any work.
      const auto files = formats::input_files(pb);
      std::vector<std::string> inputs(files.begin(), files.end());
      inputs.push_back(a->problem);
      formats::check_output_path(a->output, inputs);
    }
    print_mesh_repairs(pb);
    // An operation the team cannot staff has no solution: say so before any work.
    for (std::size_t o = 0; o < pb.operations.size(); ++o) {
      const std::string why = team_shortfall(pb, static_cast<int>(o));
      if (!why.empty()) {
        std::cerr << "teamgrasp: no solution: " << pb.path << ": " << why << "\n";
        return kNoSolution;
      }
    }
    precompute::PrecomputeOptions opt;
    opt.seed = a->seed;
    opt.threads = a->threads;
    opt.resolution = precompute::parse_resolution(a->resolution);
    opt.cap_per_variable = a->cap;
    const bool tty = stderr_is_tty();
    if (tty) opt.progress = [](const std::string& s) { std::cerr << "\r\033[K" << s << std::flush; };
    const auto t0 = std::chrono::steady_clock::now();
    precompute::PrecomputeResult res;
    try {
      res = precompute::run_precompute(pb, opt);
    } catch (const precompute::NoValuesError& e) {
      if (tty) std::cerr << "\r\033[K";
      std::cerr << "teamgrasp: no solution: " << pb.path << ": " << e.what() << "\n";
      return kNoSolution;
    }
    const auto tp = std::chrono::steady_clock::now();
    const auto tables = precompute::build_pair_tables(pb, res, a->pair_margin, opt.progress);
    const double pair_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - tp).count();
    const auto tr = std::chrono::steady_clock::now();
    if (opt.progress) opt.progress("regrasp graphs");
    const auto graphs = a->skip_regrasp ? std::vector<precompute::RegraspGraph>{}
                                        : precompute::build_regrasp_graphs(pb, res, opt);
    const double regrasp_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - tr).count();
    if (tty) std::cerr << "\r\033[K";
    const auto& es = res.sampling;
    std::ostringstream params;
    params << "resolution=" << a->resolution << ";seed=" << opt.seed << ";cap=" << es.cap_per_variable
           << ";tol=" << opt.position_tolerance << "," << opt.rotation_tolerance << ";pad=" << opt.pad_tolerance
           << ";pair_margin=" << a->pair_margin;
    const std::uint64_t hash = formats::input_hash(pb, params.str());
    write_cache(pb, res, tables, graphs, opt, a->pair_margin, a->output, hash, params.str());
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    std::cout << "precompute " << pb.path << " (" << a->resolution << ", seed " << opt.seed << ")\n";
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
    std::cout << "values     base spacing " << es.base_spacing << " m, yaw step " << es.base_yaw_step_deg
              << " deg, cap " << es.cap_per_variable << ", " << std::fixed << std::setprecision(2) << res.values_seconds
              << " s\n";
    std::cout.unsetf(std::ios::fixed);
    std::cout << "           variable                      grasps  tried blocked    bases       IK   wkspc    self  parts    env  refined   kept\n";
    auto row = [&](const std::string& name, const precompute::VariableStats& s) {
      std::cout << "           " << std::left << std::setw(28) << name << std::right << std::setw(8)
                << s.grasps << std::setw(7) << s.grasps_tried << std::setw(8) << s.gripper_blocked << std::setw(9)
                << s.base_candidates << std::setw(9) << s.ik_solutions << std::setw(8) << s.after_workspace << std::setw(8)
                << s.after_self << std::setw(7)
                << s.after_parts << std::setw(7) << s.after_environment << std::setw(9) << s.refined << std::setw(7)
                << s.kept << "\n";
    };
    for (std::size_t v = 0; v < pb.variables.size(); ++v) {
      row(pb.variables[v].name, res.stats[v]);
      if (pb.types.size() > 1)
        for (std::size_t t = 0; t < pb.types.size(); ++t)
          if (res.type_eligible[v][t]) row("  " + pb.types[t].name, res.type_stats[v][t]);
    }
    for (const auto& line : res.skipped) std::cout << line << "\n";
    {
      std::uint64_t pairs = 0, culled = 0, compatible = 0, narrow = 0;
      for (const auto& t : tables) {
        pairs += t.counters.pairs;
        culled += t.counters.culled_robot;
        compatible += t.compatible;
        narrow += t.counters.narrow_tests;
      }
      std::cout << "pairs      " << tables.size() << " tables, " << pairs << " pairs tested, "
                << std::fixed << std::setprecision(1) << (pairs ? 100.0 * culled / pairs : 0.0)
                << " % culled by the broad phase, " << narrow << " box tests, "
                << (pairs ? 100.0 * compatible / pairs : 0.0) << " % compatible, " << std::setprecision(2)
                << pair_seconds << " s (" << std::setprecision(1) << pairs / std::max(pair_seconds, 1e-9) / 1e6
                << " M pairs/s)\n";
      std::cout.unsetf(std::ios::fixed);
      for (const auto& t : tables)
        std::cout << "           " << std::left << std::setw(28) << pb.variables[t.var_a].name << " x " << std::setw(28)
                  << pb.variables[t.var_b].name << std::right << std::setw(5) << t.rows << " x " << std::setw(5)
                  << t.cols << std::setw(10) << t.compatible << " compatible\n";
    }
    std::cout << "regrasp    " << graphs.size() << " graphs, " << std::fixed << std::setprecision(2) << regrasp_seconds
              << " s\n";
    std::cout.unsetf(std::ios::fixed);
    for (const auto& g : graphs)
      std::cout << "           " << std::left << std::setw(12) << pb.operations[g.producer].output << std::right
                << std::setw(3) << g.placements.size() << " placements " << std::setw(6) << g.node_grasp.size()
                << " grasps " << std::setw(10) << g.edges << " edges " << std::setw(4) << g.components
                << " components " << std::setw(6) << g.unreachable << " unreachable\n";
    std::cout << "cache      " << a->output << ", input hash " << hex64(hash) << "\n";
    std::cout << "total      " << std::fixed << std::setprecision(2) << total << " s\n";
    return kOk;
  };
}

}  // namespace teamgrasp::cli
