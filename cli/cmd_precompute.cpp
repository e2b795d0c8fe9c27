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
#include "formats/problem.hpp"
#include "precompute/pipeline.hpp"

namespace teamgrasp::cli {

namespace {

struct PrecomputeArgs {
  std::string problem, output, resolution = "default";
  int threads = 0;
  std::uint64_t seed = 1;
  int cap = -1;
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
                 const precompute::PrecomputeOptions& opt, const std::string& path, std::uint64_t hash) {
  using namespace formats::cache;
  formats::CacheWriter w;
  const auto& es = res.sampling;
  std::ostringstream meta;
  meta << "format=teamgrasp-cache\nprogram_version=0.1.0\n";
  meta << "problem=" << pb.path << "\nunits=" << pb.units << "\nrobot=" << pb.robot.name
       << "\nrobot_count=" << pb.robot_count << "\ndof=" << pb.robot.dof() << "\n";
  meta << "joint_names=";
  for (int k = 0; k < pb.robot.dof(); ++k) meta << (k ? "," : "") << pb.robot.joints[pb.robot.arm_joints[k]].name;
  meta << "\npart_names=";
  for (std::size_t p = 0; p < pb.parts.size(); ++p) meta << (p ? "," : "") << pb.parts[p].name;
  meta << "\noperation_names=";
  for (std::size_t o = 0; o < pb.operations.size(); ++o) meta << (o ? "," : "") << pb.operations[o].name;
  meta << "\n";
  for (std::size_t v = 0; v < pb.variables.size(); ++v) meta << "variable." << v << "=" << pb.variables[v].name << "\n";
  meta << "seed=" << opt.seed << "\nresolution=" << precompute::to_string(opt.resolution)
       << "\ngrasp_spacing=" << fmt(es.grasp_spacing, 17) << "\napproach_step_deg=" << fmt(es.approach_step_deg, 17)
       << "\nbase_spacing=" << fmt(es.base_spacing, 17) << "\nbase_yaw_step_deg=" << fmt(es.base_yaw_step_deg, 17)
       << "\nfriction_coefficient=" << fmt(es.friction, 17) << "\ncap_per_variable=" << es.cap_per_variable
       << "\nenv_resolution=" << fmt(es.env_resolution, 17) << "\nposition_tolerance=" << fmt(opt.position_tolerance, 17)
       << "\nrotation_tolerance=" << fmt(opt.rotation_tolerance, 17) << "\npad_tolerance=" << fmt(opt.pad_tolerance, 17)
       << "\ninput_hash=" << hex64(hash) << "\n";
  w.add_text(Section::Meta, meta.str());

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

  std::vector<std::uint32_t> gpart;
  std::vector<double> gpose, gwidth, gquality;
  for (std::size_t p = 0; p < res.grasps.size(); ++p)
    for (const auto& g : res.grasps[p]) {
      gpart.push_back(static_cast<std::uint32_t>(p));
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
  cmd->add_option("--package-path", a->package_path, "directory searched for package:// URIs (repeatable)");
  return [a]() -> int {
    formats::LoadOptions lo;
    lo.package_path = a->package_path;
    const formats::Problem pb = formats::load_problem(a->problem, lo);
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
    if (tty) std::cerr << "\r\033[K";
    const auto& es = res.sampling;
    std::ostringstream params;
    params << "resolution=" << a->resolution << ";seed=" << opt.seed << ";cap=" << es.cap_per_variable
           << ";tol=" << opt.position_tolerance << "," << opt.rotation_tolerance << ";pad=" << opt.pad_tolerance;
    const std::uint64_t hash = input_hash(pb, params.str());
    write_cache(pb, res, opt, a->output, hash);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    std::cout << "precompute " << pb.path << " (" << a->resolution << ", seed " << opt.seed << ")\n";
    std::cout << "grasps     spacing " << es.grasp_spacing << " m, approach step " << es.approach_step_deg << " deg, "
              << std::fixed << std::setprecision(2) << res.grasp_seconds << " s\n";
    std::cout.unsetf(std::ios::fixed);
    for (std::size_t p = 0; p < pb.parts.size(); ++p) {
      const auto& g = res.grasp_stats[p];
      std::cout << "           " << std::left << std::setw(12) << pb.parts[p].name << std::right << std::setw(6)
                << g.samples << " samples " << std::setw(6) << g.antipodal << " antipodal " << std::setw(7) << g.kept
                << " grasps\n";
    }
    std::cout << "values     base spacing " << es.base_spacing << " m, yaw step " << es.base_yaw_step_deg
              << " deg, cap " << es.cap_per_variable << ", " << std::fixed << std::setprecision(2) << res.values_seconds
              << " s\n";
    std::cout.unsetf(std::ios::fixed);
    std::cout << "           variable                      grasps  tried blocked    bases       IK   wkspc    self  parts    env  refined   kept\n";
    for (std::size_t v = 0; v < pb.variables.size(); ++v) {
      const auto& s = res.stats[v];
      std::cout << "           " << std::left << std::setw(28) << pb.variables[v].name << std::right << std::setw(8)
                << s.grasps << std::setw(7) << s.grasps_tried << std::setw(8) << s.gripper_blocked << std::setw(9)
                << s.base_candidates << std::setw(9) << s.ik_solutions << std::setw(8) << s.after_workspace << std::setw(8)
                << s.after_self << std::setw(7)
                << s.after_parts << std::setw(7) << s.after_environment << std::setw(9) << s.refined << std::setw(7)
                << s.kept << "\n";
    }
    std::cout << "cache      " << a->output << ", input hash " << hex64(hash) << "\n";
    std::cout << "total      " << std::fixed << std::setprecision(2) << total << " s\n";
    return kOk;
  };
}

}  // namespace teamgrasp::cli
