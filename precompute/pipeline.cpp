#include "precompute/pipeline.hpp"

#include "precompute/progress.hpp"
#include "precompute/wrench.hpp"

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

#include "precompute/collision.hpp"
#include "precompute/ik.hpp"
#include "precompute/kinematics.hpp"
#include "precompute/reach.hpp"

namespace teamgrasp::precompute {

using Clock = std::chrono::steady_clock;
using formats::Pose;

Resolution parse_resolution(const std::string& s) {
  if (s == "coarse") return Resolution::Coarse;
  if (s == "default") return Resolution::Default;
  if (s == "fine") return Resolution::Fine;
  throw std::invalid_argument("resolution must be coarse, default or fine, got \"" + s + "\"");
}

const char* to_string(Resolution r) {
  switch (r) {
    case Resolution::Coarse: return "coarse";
    case Resolution::Default: return "default";
    case Resolution::Fine: return "fine";
  }
  return "?";
}

EffectiveSampling effective_sampling(const formats::Problem& pb, const PrecomputeOptions& opt) {
  const auto& s = pb.sampling;
  EffectiveSampling e{s.grasp_spacing, s.approach_step_deg, s.base_spacing, s.base_yaw_step_deg,
                      s.friction_coefficient, 2000, 0.02};
  switch (opt.resolution) {
    case Resolution::Coarse:
      e.grasp_spacing *= 2.5;
      e.approach_step_deg *= 2;
      e.base_spacing *= 2;
      e.base_yaw_step_deg *= 2;
      e.cap_per_variable = 120;
      e.env_resolution = 0.04;
      break;
    case Resolution::Default: break;
    case Resolution::Fine:
      e.grasp_spacing *= 0.5;
      e.approach_step_deg *= 0.5;
      e.base_spacing *= 0.5;
      e.base_yaw_step_deg *= 0.5;
      e.cap_per_variable = 6000;
      e.env_resolution = 0.01;
      break;
  }
  if (opt.cap_per_variable > 0) e.cap_per_variable = opt.cap_per_variable;
  if (opt.env_resolution > 0) e.env_resolution = opt.env_resolution;
  return e;
}

namespace {

// SplitMix64: a stateless hash for per-item seeds (independent of thread count).
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
std::uint64_t seed_of(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0) { return mix(mix(mix(a) ^ b) ^ c); }

// Base poses tried per grasp at most (a vertical approach has a 3-D family).
constexpr std::size_t kMaxAttempts = 1024;

struct GraspRef {
  int part;          // problem part index
  int local;         // index in that part's grasp list
  Pose part_world;   // world pose of the part during the operation
};

struct GraspOutcome {
  std::vector<FoundValue> values;
  VariableStats counts;  // only the per-stage counters
};

}  // namespace

static double in_mass_of(const formats::Problem& pb, std::size_t v) {
  return pb.input_mass(pb.variables[v].operation, pb.variables[v].input);
}

static bool wrench_load_exists(const formats::Problem& pb, std::size_t v) {
  const auto& var = pb.variables[v];
  const int producer = pb.operations[var.operation].input_operation[var.input];
  return in_mass_of(pb, v) > 0 || (producer >= 0 && pb.output_mass(producer) > 0);
}

GripLoad grip_load(const formats::Problem& pb, std::size_t v) {
  const auto& var = pb.variables[v];
  const auto& op = pb.operations[var.operation];
  GripLoad out;
  auto add = [&](double mass, const Eigen::Vector3d& com, const formats::Pose& at, const std::vector<formats::PlacedPart>& parts) {
    GripLoad::Load l;
    l.mass = mass;
    l.com = com;
    for (const auto& pp : parts) l.parts.emplace_back(pp.part, at * pp.pose);
    std::stable_sort(l.parts.begin(), l.parts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    out.loads.push_back(std::move(l));
  };
  // The input at this operation.
  add(pb.input_mass(var.operation, var.input), op.pose * pb.input_center_of_mass(var.operation, var.input), op.pose,
      pb.input_parts(var.operation, var.input));
  // An assembly input: the producer's output at the producer's pose, where a
  // carrier holds it alone after the fastening.
  if (const int p = op.input_operation[var.input]; p >= 0)
    add(pb.output_mass(p), pb.operations[p].pose * pb.output_center_of_mass(p), pb.operations[p].pose, pb.output_parts(p));
  return out;
}

namespace {

// The least squeeze for a grasp whose torsion lever is e; with a finite
// `bound`, a grasp that cannot hold some load at `bound` (the force needed
// only grows with the load) returns infinity without the search.
double needed_with_lever(const GripLoad& load, int part, const Grasp& grasp, double e, double mu,
                         double bound = std::numeric_limits<double>::infinity()) {
  std::vector<GraspLoad> loads;
  for (const auto& l : load.loads) {
    auto it = std::lower_bound(l.parts.begin(), l.parts.end(), part, [](const auto& a, int p) { return a.first < p; });
    for (; it != l.parts.end() && it->first == part; ++it) {
      loads.push_back(gravity_load(it->second * grasp.pose, l.mass, l.com));
      if (std::isfinite(bound) && !grasp_holds(loads.back(), grasp.width, mu, e, bound))
        return std::numeric_limits<double>::infinity();
    }
  }
  double need = 0;
  for (const auto& g : loads) need = std::max(need, least_grip_force(g, grasp.width, mu, e));
  return need;
}

}  // namespace

double needed_grip_force(const formats::Problem& pb, const GripLoad& load, int part, const Grasp& grasp,
                         const formats::GripperMeasure& pads, double mu) {
  return needed_with_lever(load, part, grasp, formats::torsion_lever(pb.parts[part], grasp.pose, grasp.width, pads), mu);
}

double needed_grip_force(const formats::Problem& pb, std::size_t v, int part, const Grasp& grasp,
                         const formats::GripperMeasure& pads, double mu) {
  return needed_grip_force(pb, grip_load(pb, v), part, grasp, pads, mu);
}

std::vector<std::vector<double>> least_grip_forces(const formats::Problem& pb, const PrecomputeResult& res) {
  const std::size_t P = pb.parts.size();
  std::vector<std::vector<double>> out(pb.variables.size(),
                                       std::vector<double>(pb.types.size(), std::numeric_limits<double>::infinity()));
  for (std::size_t t = 0; t < pb.types.size(); ++t) {
    const auto pads = formats::measure_gripper(pb.types[t].model);
    // Each grasp's torsion lever once (a part is an input of many variables
    // in a long sequence), then each variable's loads, in parallel.
    std::vector<std::vector<double>> lever(P);
    tbb::parallel_for(std::size_t{0}, P, [&](std::size_t p) {
      for (const auto& g : res.grasps[t * P + p])
        lever[p].push_back(formats::torsion_lever(pb.parts[p], g.pose, g.width, pads));
    });
    tbb::parallel_for(std::size_t{0}, pb.variables.size(), [&](std::size_t v) {
      const GripLoad load = grip_load(pb, v);
      for (const auto& pp : pb.input_parts(pb.variables[v].operation, pb.variables[v].input)) {
        const auto& grasps = res.grasps[t * P + pp.part];
        for (std::size_t g = 0; g < grasps.size(); ++g)
          out[v][t] = std::min(out[v][t],
                               needed_with_lever(load, pp.part, grasps[g], lever[pp.part][g], res.sampling.friction, out[v][t]));
      }
    });
  }
  return out;
}

void workspace_bounds(const formats::Problem& pb, double reach, double margin, Eigen::Vector2d& lo,
                      Eigen::Vector2d& hi) {
  lo = Eigen::Vector2d(1e300, 1e300);
  hi = Eigen::Vector2d(-1e300, -1e300);
  for (const auto& op : pb.operations) {
    lo = lo.cwiseMin(op.pose.translation().head<2>());
    hi = hi.cwiseMax(op.pose.translation().head<2>());
  }
  const double m = reach + 0.5 + margin;
  lo -= Eigen::Vector2d::Constant(m);
  hi += Eigen::Vector2d::Constant(m);
}

std::size_t PrecomputeResult::grasp_slot(std::uint32_t gid) const {
  return static_cast<std::size_t>(std::upper_bound(grasp_offset.begin(), grasp_offset.end(), gid) -
                                  grasp_offset.begin()) - 1;
}

int joint_stride(const formats::Problem& pb) {
  int d = 0;
  for (const auto& t : pb.types) d = std::max(d, t.model.dof());
  return d;
}

namespace {

std::string kg(double v) {
  std::ostringstream os;
  os << std::setprecision(4) << v;
  return os.str();
}

// Everything one robot type's search reads.
struct TypeGeometry {
  GripperModel gripper;
  std::unique_ptr<WholeBodyIk> ik;
  RobotShapes shapes;
};

// Shares `cap` among types that found `available[t]` values: evenly, the
// unused share of a type that found fewer going to the others (in type order).
std::vector<std::size_t> share_cap(std::size_t cap, const std::vector<std::size_t>& available) {
  std::vector<std::size_t> alloc(available.size(), 0);
  std::size_t left = cap;
  while (left > 0) {
    std::vector<std::size_t> open;
    for (std::size_t t = 0; t < available.size(); ++t)
      if (alloc[t] < available[t]) open.push_back(t);
    if (open.empty()) break;
    const std::size_t each = left / open.size(), extra = left % open.size();
    std::size_t given = 0;
    for (std::size_t k = 0; k < open.size(); ++k) {
      const std::size_t t = open[k];
      const std::size_t want = each + (k < extra ? 1 : 0);
      const std::size_t g = std::min(want, available[t] - alloc[t]);
      alloc[t] += g;
      given += g;
    }
    left -= given;
    if (given == 0) break;
  }
  return alloc;
}

}  // namespace

PrecomputeResult run_grasp_stage(const formats::Problem& pb, const PrecomputeOptions& opt) {
  std::unique_ptr<tbb::global_control> limit;
  if (opt.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
  auto say = [&](const std::string& s) {
    if (opt.progress) opt.progress(s);
  };

  PrecomputeResult res;
  res.sampling = effective_sampling(pb, opt);
  const auto& es = res.sampling;
  const int T = static_cast<int>(pb.types.size());
  const std::size_t P = pb.parts.size();
  res.type_count = T;
  res.part_count = P;
  res.dof = joint_stride(pb);

  // ---- grasps per (type, part) -------------------------------------------
  auto t0 = Clock::now();
  if (opt.meter)
    opt.meter->stage("grasps", static_cast<double>(T * P),
                     std::to_string(P) + " parts" + (T > 1 ? " x " + std::to_string(T) + " robot types" : std::string()));
  std::vector<TypeGeometry> tg(T);
  res.grasp_offset.push_back(0);
  for (int t = 0; t < T; ++t) {
    const auto& robot = pb.types[t].model;
    tg[t].gripper = make_gripper_model(robot, opt.pad_tolerance);
    GraspOptions go;
    go.spacing = es.grasp_spacing;
    go.approach_step_deg = es.approach_step_deg;
    go.friction = es.friction;
    go.opening_min = robot.opening_min;
    go.opening_max = robot.opening_max;
    for (const auto& part : pb.parts) {
      GraspStats gs;
      res.grasps.push_back(find_grasps(part, tg[t].gripper, go, &gs));
      res.grasp_stats.push_back(gs);
      res.grasp_offset.push_back(res.grasp_offset.back() + static_cast<std::uint32_t>(res.grasps.back().size()));
      std::ostringstream os;
      os << "grasps  " << (T > 1 ? pb.types[t].name + " " : std::string()) << part.name << ": " << gs.samples
         << " samples, " << gs.antipodal << " antipodal, " << gs.kept << " grasps";
      say(os.str());
      if (opt.meter) opt.meter->add(1);
    }
  }
  res.grasp_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  const std::size_t V = pb.variables.size();
  res.values.assign(V, VariableValues{});
  res.stats.assign(V, VariableStats{});
  res.type_stats.assign(V, std::vector<VariableStats>(T));
  res.type_eligible.assign(V, std::vector<char>(T, 0));
  return res;
}

namespace {

// The per-stage counters of `from` added to `to` (the least force: the smaller).
void add_stage_counts(VariableStats& to, const VariableStats& from) {
  to.wrench_rejected += from.wrench_rejected;
  to.least_force = std::min(to.least_force, from.least_force);
  to.gripper_blocked += from.gripper_blocked;
  to.base_candidates += from.base_candidates;
  to.ik_solves += from.ik_solves;
  to.ik_skipped += from.ik_skipped;
  to.ik_solutions += from.ik_solutions;
  to.after_workspace += from.after_workspace;
  to.after_self += from.after_self;
  to.after_parts += from.after_parts;
  to.after_environment += from.after_environment;
  to.refined += from.refined;
}

// Why a variable has no value: the first stage that left none.
std::string no_value_stage(const VariableStats& vs) {
  if (vs.grasps == 0) return "no grasp (no antipodal grasp fits the gripper on the input's parts)";
  if (vs.wrench_rejected == vs.grasps_tried && vs.wrench_checked) {
    std::ostringstream os;
    os << "no grasp holds the input's weight with the declared gripper force (the least force of any grasp: "
       << std::setprecision(4) << vs.least_force << " N per pad; formats/README.md, \"Grasp wrench\")";
    return os.str();
  }
  if (vs.ik_solutions == 0) return "no reachable base pose (no IK solution for any grasp)";
  if (vs.after_workspace == 0) return "every base pose outside the workspace";
  if (vs.after_self == 0) return "all filtered by self-collision";
  if (vs.after_parts == 0) return "all filtered by parts (every configuration touches a part)";
  if (vs.after_environment == 0) return "all filtered by environment";
  return "no configuration within the IK tolerance after refinement";
}

// One type's search for one variable's values.
struct TypeSearch {
  std::vector<GraspRef> refs;
  std::vector<GraspOutcome> outcomes;
  int max_rank = 0;
  std::size_t available = 0;
};

// One variable being given its values: which types may hold it, each type's
// search, and the values kept.
struct VariableWork {
  std::size_t vi;
  const formats::Variable& var;
  const formats::Operation& op;
  std::vector<VariableStats> per_type;
  std::vector<char> eligible;
  std::vector<int> elig;     // the eligible types
  std::vector<int> sharing;  // the eligible types with some grasp on the input
  std::vector<TypeSearch> searches;
};

// The value stage (run_value_stage): what every variable shares (the types'
// IK, shapes and grippers, the environment, the grasps' priority order) and
// the stage's steps for one variable.
class ValueStage {
 public:
  ValueStage(const formats::Problem& pb, const PrecomputeOptions& opt, PrecomputeResult& res)
      : pb_(pb), opt_(opt), res_(res), es_(res.sampling), T_(static_cast<int>(pb.types.size())), P_(pb.parts.size()) {
    shared_geometry();
    grasp_order();
  }

  Clock::time_point started() const { return started_; }

  void run(const std::vector<char>& which) {
    std::size_t to_do = 0, done_vars = 0;
    for (std::size_t vi = 0; vi < pb_.variables.size(); ++vi) to_do += vi < which.size() && which[vi];
    if (opt_.meter) opt_.meter->stage("values", 1000.0 * static_cast<double>(to_do), std::to_string(to_do) + " variables");
    for (std::size_t vi = 0; vi < pb_.variables.size(); ++vi) {
      if (vi >= which.size() || !which[vi]) continue;
      if (opt_.meter) opt_.meter->set_done(1000.0 * static_cast<double>(done_vars));
      ++done_vars;
      variable(vi, done_vars);
    }
  }

 private:
  void say(const std::string& s) const {
    if (opt_.progress) opt_.progress(s);
  }

  void shared_geometry() {
    tg_.resize(T_);
    for (int t = 0; t < T_; ++t) tg_[t].gripper = make_gripper_model(pb_.types[t].model, opt_.pad_tolerance);
    pads_.resize(T_);
    for (int t = 0; t < T_; ++t) pads_[t] = formats::measure_gripper(pb_.types[t].model);
    started_ = Clock::now();  // the stage's time: from the shared geometry on
    double reach = 0;
    for (int t = 0; t < T_; ++t) {
      tg_[t].ik = std::make_unique<WholeBodyIk>(pb_.types[t].model,
                                                IkOptions{opt_.position_tolerance, opt_.rotation_tolerance, 50, 8, 4});
      tg_[t].shapes = make_robot_shapes(pb_.types[t].model);
      reach = std::max(reach, tg_[t].ik->reach());
    }
    workspace_bounds(pb_, reach, opt_.workspace_margin, lo_, hi_);
    env_ = std::make_unique<EnvironmentMap>(pb_, es_.env_resolution, lo_, hi_);
    const double yaw_step = es_.base_yaw_step_deg * M_PI / 180.0;
    for (int t = 0; t < T_; ++t)
      ctxs_.push_back(std::make_unique<ReachContext>(ReachContext{pb_.types[t].model, *tg_[t].ik, tg_[t].shapes,
                                                                  tg_[t].gripper, *env_, lo_, hi_, es_.base_spacing,
                                                                  yaw_step, opt_.pad_tolerance}));
  }

  // A fixed priority order of the grasps of each (type, part), shared by
  // every operation, so that the grasps tried for a transfer's two ends coincide.
  void grasp_order() {
    order_.resize(res_.grasps.size());
    for (std::size_t sl = 0; sl < res_.grasps.size(); ++sl) {
      order_[sl].resize(res_.grasps[sl].size());
      std::iota(order_[sl].begin(), order_[sl].end(), 0);
      std::mt19937_64 rng(seed_of(opt_.seed, 0x9a5b, sl));
      std::shuffle(order_[sl].begin(), order_[sl].end(), rng);
    }
  }

  // The parts of one operation at a time: variables come in operation order,
  // so each operation's scene is built once and freed when the next begins
  // (a long sequence's assemblies grow with it: all scenes at once would take
  // memory quadratic in the operations).
  const PartsScene& scene_of(int operation) {
    if (scene_op_ != operation) {
      scene_.reset();
      scene_ = std::make_unique<PartsScene>(pb_, operation);
      scene_op_ = operation;
    }
    return *scene_;
  }

  void variable(std::size_t vi, std::size_t done_vars) {
    const auto tv = Clock::now();
    const auto& var = pb_.variables[vi];
    VariableWork w{vi, var, pb_.operations[var.operation], std::vector<VariableStats>(T_), std::vector<char>(T_, 0), {}, {},
                   std::vector<TypeSearch>(T_)};
    eligible_types(w);
    const PartsScene& scene = scene_of(var.operation);
    sharing_types(w);
    for (std::size_t ei = 0; ei < w.elig.size(); ++ei) search_type(w, ei, scene, done_vars);
    VariableStats vs = sum_types(w.per_type);
    report_wrench(w);
    if (vs.refined == 0)
      throw NoValuesError("operation \"" + w.op.name + "\", input \"" + w.op.inputs[var.input] + "\": no value: " +
                          no_value_stage(vs));
    VariableValues vals = pick_values(w);
    vs.kept = vals.size();
    vs.seconds = std::chrono::duration<double>(Clock::now() - tv).count();
    res_.values[vi] = std::move(vals);
    res_.stats[vi] = vs;
    res_.type_stats[vi] = std::move(w.per_type);
    res_.type_eligible[vi] = std::move(w.eligible);
  }

  // The types whose payload takes the input's mass; none is an error.
  void eligible_types(VariableWork& w) const {
    const double mass = pb_.input_mass(w.var.operation, w.var.input);
    for (int t = 0; t < T_; ++t) {
      w.eligible[t] = pb_.type_can_hold(t, w.var.operation, w.var.input);
      if (w.eligible[t]) w.elig.push_back(t);
      else {
        const std::string line = "values  " + w.var.name + ": type " + pb_.types[t].name + " skipped: payload " +
                                 kg(*pb_.types[t].payload) + " kg < input mass " + kg(mass) + " kg";
        say(line);
      }
    }
    if (w.elig.empty())
      throw NoValuesError("operation \"" + w.op.name + "\", input \"" + w.op.inputs[w.var.input] +
                          "\": no value: no robot type can hold it (input mass " + kg(mass) +
                          " kg exceeds every type's payload)");
  }

  // The types that share the cap: eligible ones with some grasp on the
  // input (a gripper that fits none of its parts takes no share).
  void sharing_types(VariableWork& w) const {
    const auto placed_parts = pb_.input_parts(w.var.operation, w.var.input);
    for (int t : w.elig) {
      std::size_t n = 0;
      for (const auto& pp : placed_parts) n += res_.grasps[static_cast<std::size_t>(t) * P_ + pp.part].size();
      if (n > 0) w.sharing.push_back(t);
    }
    if (w.sharing.empty()) w.sharing = w.elig;
  }

  // Grasps of every part of the input, parts interleaved round-robin.
  void interleaved_grasps(const VariableWork& w, std::size_t base_slot, std::vector<GraspRef>& refs) const {
    const auto placed = pb_.input_parts(w.var.operation, w.var.input);
    std::size_t longest = 0;
    for (const auto& pp : placed) longest = std::max(longest, order_[base_slot + pp.part].size());
    for (std::size_t k = 0; k < longest; ++k)
      for (const auto& pp : placed)
        if (k < order_[base_slot + pp.part].size())
          refs.push_back({pp.part, order_[base_slot + pp.part][k], w.op.pose * pp.pose});
  }

  void search_type(VariableWork& w, std::size_t ei, const PartsScene& scene, std::size_t done_vars) {
    const int t = w.elig[ei];
    const std::size_t si = static_cast<std::size_t>(std::find(w.sharing.begin(), w.sharing.end(), t) - w.sharing.begin());
    if (si == w.sharing.size()) return;  // no grasp: nothing to search
    const int cap = es_.cap_per_variable;
    TypeSearch& ts = w.searches[t];
    VariableStats& ps = w.per_type[t];
    // This type's share of the cap (evenly; see share_cap for the final split).
    const int tcap = std::max(1, static_cast<int>(cap / w.sharing.size() + (si < cap % w.sharing.size() ? 1 : 0)));
    const std::size_t base_slot = static_cast<std::size_t>(t) * P_;
    interleaved_grasps(w, base_slot, ts.refs);
    ps.grasps = ts.refs.size();
    // Few grasps (screws): more configurations per grasp, so that the variable
    // still reaches its cap; many grasps: a few each, for diversity.
    const int quota = std::clamp(static_cast<int>(std::ceil(3.0 * tcap / std::max<std::size_t>(ts.refs.size(), 1))), 2, 64);
    // The grasp-wrench check (formats/README.md, "Grasp wrench").
    const auto& grip = pb_.types[t].grip_force;
    ps.wrench_checked = grip && wrench_load_exists(pb_, w.vi);
    const GripLoad load = ps.wrench_checked ? grip_load(pb_, w.vi) : GripLoad{};
    const GraspTrial trial{*this, w, t, base_slot, scene, load};
    const std::string label = w.var.name + (T_ > 1 ? " [" + pb_.types[t].name + "]" : std::string());
    first_pass(trial, ts, tcap, quota, label, w, ei, done_vars);
    second_pass(trial, ts, tcap, quota, label);
    for (const auto& g : ts.outcomes) {
      ts.max_rank = std::max(ts.max_rank, static_cast<int>(g.values.size()));
      ts.available += g.values.size();
      ps.grasps_tried += 1;
      add_stage_counts(ps, g.counts);
    }
  }

  // One grasp: try its base poses in a seeded order until `quota` values.
  struct GraspTrial {
    const ValueStage& st;
    const VariableWork& w;
    int t;
    std::size_t base_slot;
    const PartsScene& scene;
    const GripLoad& load;

    void operator()(std::size_t gi, int quota, std::size_t max_attempts, GraspOutcome& g) const {
      g = GraspOutcome{};
      const GraspRef& ref = w.searches[t].refs[gi];
      const Grasp& grasp = st.res_.grasps[base_slot + ref.part][ref.local];
      const Pose tool_world = ref.part_world * grasp.pose;
      const std::uint32_t gid = st.res_.grasp_offset[base_slot + ref.part] + static_cast<std::uint32_t>(ref.local);
      const auto& grip = st.pb_.types[t].grip_force;
      if (w.per_type[t].wrench_checked) {
        const double need = needed_grip_force(st.pb_, load, ref.part, grasp, st.pads_[t], st.es_.friction);
        g.counts.least_force = need;
        if (need > *grip) {
          g.counts.wrench_rejected = 1;
          return;
        }
      }
      // The gripper alone must be free of the operation's parts (a cheap
      // subset of the full check): otherwise no configuration is.
      const ReachContext& ctx = *st.ctxs_[t];
      if (gripper_blocked(ctx, scene, ref.part, grasp.width, tool_world)) {
        g.counts.gripper_blocked = 1;
        return;
      }
      reach_grasp(ctx, scene, ref.part, grasp.width, tool_world, quota, max_attempts,
                  seed_of(st.opt_.seed, w.vi + 1, gid), g.counts, g.values);
    }
  };

  // Pass 1: blocks of grasps in priority order until `tcap` grasps are usable.
  void first_pass(const GraspTrial& trial, TypeSearch& ts, int tcap, int quota, const std::string& label,
                  const VariableWork& w, std::size_t ei, std::size_t done_vars) const {
    std::vector<GraspOutcome>& outcomes = ts.outcomes;
    std::size_t productive = 0;
    const std::size_t block = 256;
    for (std::size_t begin = 0; begin < ts.refs.size() && productive < static_cast<std::size_t>(tcap); begin += block) {
      const std::size_t end = std::min(ts.refs.size(), begin + block);
      outcomes.resize(end);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, 4), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t gi = r.begin(); gi != r.end(); ++gi) trial(gi, quota, kMaxAttempts, outcomes[gi]);
      });
      for (std::size_t gi = begin; gi < end; ++gi) productive += !outcomes[gi].values.empty();
      if (opt_.meter) {  // this variable's share: the larger of the grasps gone through and the usable ones found
        const double f = std::max(static_cast<double>(end) / static_cast<double>(ts.refs.size()),
                                  static_cast<double>(productive) / std::max(1, tcap));
        const double per_type = 1000.0 / static_cast<double>(w.elig.size());
        opt_.meter->set_done(1000.0 * static_cast<double>(done_vars - 1) + per_type * (static_cast<double>(ei) + std::min(1.0, f)));
      }
      say("values  " + label + ": " + std::to_string(end) + "/" + std::to_string(ts.refs.size()) + " grasps, " +
          std::to_string(productive) + " usable");
    }
  }

  // Pass 2: too few values and grasps that met their quota: ask those for
  // more configurations (more base poses per grasp), from scratch.
  void second_pass(const GraspTrial& trial, TypeSearch& ts, int tcap, int quota, const std::string& label) const {
    std::vector<GraspOutcome>& outcomes = ts.outcomes;
    std::size_t total_values = 0, saturated = 0;
    for (const auto& g : outcomes) {
      total_values += g.values.size();
      saturated += static_cast<int>(g.values.size()) >= quota;
    }
    if (total_values >= static_cast<std::size_t>(tcap) || saturated == 0) return;
    const int quota2 = std::clamp(static_cast<int>(std::ceil(2.0 * (tcap - total_values) / saturated)) + quota, quota, 512);
    std::vector<std::size_t> again;
    for (std::size_t gi = 0; gi < outcomes.size(); ++gi)
      if (static_cast<int>(outcomes[gi].values.size()) >= quota) again.push_back(gi);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, again.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t k = r.begin(); k != r.end(); ++k) trial(again[k], quota2, 8 * kMaxAttempts, outcomes[again[k]]);
    });
    say("values  " + label + ": second pass over " + std::to_string(again.size()) + " grasps");
  }

  VariableStats sum_types(const std::vector<VariableStats>& per_type) const {
    VariableStats vs;
    for (int t = 0; t < T_; ++t) {
      const auto& ps = per_type[t];
      vs.grasps += ps.grasps;
      vs.grasps_tried += ps.grasps_tried;
      vs.wrench_checked = vs.wrench_checked || ps.wrench_checked;
      add_stage_counts(vs, ps);
    }
    return vs;
  }

  void report_wrench(const VariableWork& w) const {
    for (int t = 0; t < T_; ++t) {
      const auto& ps = w.per_type[t];
      if (!ps.wrench_checked || ps.wrench_rejected == 0) continue;
      std::ostringstream os;
      os << "values  " << w.var.name << (T_ > 1 ? " [" + pb_.types[t].name + "]" : std::string()) << ": "
         << ps.wrench_rejected << " of " << ps.grasps_tried << " grasps cannot hold the " << kg(in_mass_of(pb_, w.vi))
         << " kg load with " << *pb_.types[t].grip_force << " N per pad; the least force of any grasp: "
         << std::setprecision(4) << ps.least_force << " N";
      say(os.str());
    }
  }

  // The cap shared among the types; per type a stratified cap: the first
  // value of every grasp in priority order, then the second, ... until its
  // share; stored sorted by (grasp id, rank), so type-major.
  struct Pick {
    std::uint32_t gid;
    int rank;
    int type;
    std::size_t outcome;
  };
  std::vector<Pick> picks_of(VariableWork& w) const {
    std::vector<std::size_t> available(T_, 0);
    for (int t : w.elig) available[t] = w.searches[t].available;
    const std::vector<std::size_t> share = share_cap(static_cast<std::size_t>(es_.cap_per_variable), available);
    std::vector<Pick> picks;
    for (int t : w.elig) {
      const TypeSearch& ts = w.searches[t];
      const std::size_t base_slot = static_cast<std::size_t>(t) * P_;
      std::size_t taken = 0;
      for (int rank = 0; rank < ts.max_rank && taken < share[t]; ++rank)
        for (std::size_t k = 0; k < ts.outcomes.size() && taken < share[t]; ++k)
          if (rank < static_cast<int>(ts.outcomes[k].values.size())) {
            const GraspRef& ref = ts.refs[k];
            picks.push_back({res_.grasp_offset[base_slot + ref.part] + static_cast<std::uint32_t>(ref.local), rank, t, k});
            ++taken;
          }
      w.per_type[t].kept = taken;
    }
    std::sort(picks.begin(), picks.end(),
              [](const Pick& a, const Pick& b) { return a.gid != b.gid ? a.gid < b.gid : a.rank < b.rank; });
    return picks;
  }

  VariableValues pick_values(VariableWork& w) const {
    VariableValues vals;
    for (const auto& pk : picks_of(w)) {
      const TypeSearch& ts = w.searches[pk.type];
      const GraspRef& ref = ts.refs[pk.outcome];
      const Grasp& grasp = res_.grasps[static_cast<std::size_t>(pk.type) * P_ + ref.part][ref.local];
      const FoundValue& fv = ts.outcomes[pk.outcome].values[pk.rank];
      const int dof = pb_.types[pk.type].model.dof();
      vals.part.push_back(static_cast<std::uint32_t>(ref.part));
      vals.grasp.push_back(pk.gid);
      vals.type.push_back(static_cast<std::uint32_t>(pk.type));
      vals.x.push_back(fv.base.x);
      vals.y.push_back(fv.base.y);
      vals.yaw.push_back(fv.base.yaw);
      for (int k = 0; k < res_.dof; ++k) vals.joints.push_back(k < dof ? fv.q[k] : 0.0);
      vals.opening.push_back(grasp.width);
      vals.quality.push_back(grasp.quality);
    }
    return vals;
  }

  const formats::Problem& pb_;
  const PrecomputeOptions& opt_;
  PrecomputeResult& res_;
  const EffectiveSampling& es_;
  const int T_;
  const std::size_t P_;
  std::vector<TypeGeometry> tg_;
  std::vector<formats::GripperMeasure> pads_;
  Eigen::Vector2d lo_, hi_;
  std::unique_ptr<EnvironmentMap> env_;
  std::vector<std::unique_ptr<ReachContext>> ctxs_;
  std::vector<std::vector<int>> order_;
  std::unique_ptr<PartsScene> scene_;
  int scene_op_ = -1;
  Clock::time_point started_;
};

}  // namespace

void run_value_stage(const formats::Problem& pb, const PrecomputeOptions& opt, PrecomputeResult& res,
                     const std::vector<char>& which) {
  std::unique_ptr<tbb::global_control> limit;
  if (opt.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
  ValueStage stage(pb, opt, res);
  stage.run(which);
  res.values_seconds += std::chrono::duration<double>(Clock::now() - stage.started()).count();
}

std::vector<std::string> payload_skips(const formats::Problem& pb) {
  std::vector<std::string> lines;
  for (const auto& var : pb.variables)
    for (std::size_t t = 0; t < pb.types.size(); ++t)
      if (!pb.type_can_hold(static_cast<int>(t), var.operation, var.input))
        lines.push_back("values  " + var.name + ": type " + pb.types[t].name + " skipped: payload " +
                        kg(*pb.types[t].payload) + " kg < input mass " + kg(pb.input_mass(var.operation, var.input)) +
                        " kg");
  return lines;
}

PrecomputeResult run_precompute(const formats::Problem& pb, const PrecomputeOptions& opt) {
  PrecomputeResult res = run_grasp_stage(pb, opt);
  run_value_stage(pb, opt, res, std::vector<char>(pb.variables.size(), 1));
  res.skipped = payload_skips(pb);
  return res;
}

}  // namespace teamgrasp::precompute
