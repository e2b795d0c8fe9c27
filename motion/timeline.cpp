// The team's timeline: the schedule of moves (built in order, from the plan
// alone), each move planned on its own (in parallel), then the moves timed
// one after another.
#include "motion/timeline.hpp"

#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <optional>
#include <cmath>
#include <map>
#include <memory>

#include "formats/cache.hpp"
#include "formats/cache_view.hpp"
#include "formats/error.hpp"
#include "motion/move.hpp"
#include "precompute/obb.hpp"

namespace teamgrasp::motion {

using formats::Pose;

namespace {

// splitmix64: each move's stream from the seed and the move's index.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// One robot as the schedule sees it.
struct Member {
  std::string name;
  int type = 0;
  Config at, home;
  std::string where = "home";  // what its state is, for the next move's "from"
  std::string home_from;
  std::shared_ptr<Load> load;  // what it holds, null when empty-handed
};

// A move of the schedule, before it is planned.
struct Spec {
  int robot = 0;
  std::string kind, from, to, transition;
  MoveRequest request;
  std::shared_ptr<Load> load;
};

[[noreturn]] void mismatch(const formats::PlanFile& plan, const std::string& what) {
  throw formats::InputError(plan.path, "", what + " (was the plan made for this problem?)");
}

Config plan_config(const formats::Problem& pb, const formats::PlanFile& plan, const formats::PlanInput& in, int type) {
  const auto& m = pb.types[type].model;
  Config c;
  c.x = in.base[0];
  c.y = in.base[1];
  c.yaw = in.base[2];
  c.opening = in.opening;
  for (const int j : m.arm_joints) {
    const auto it = std::find_if(in.joints.begin(), in.joints.end(), [&](const auto& p) { return p.first == m.joints[j].name; });
    if (it == in.joints.end()) mismatch(plan, in.variable + ": no value for joint \"" + m.joints[j].name + "\"");
    c.q.push_back(it->second);
  }
  return c;
}

// The arm at home: every joint at 0, clamped into its limits; the gripper open.
Config home_config(const formats::RobotModel& m, double x, double y, double yaw) {
  Config c;
  c.x = x;
  c.y = y;
  c.yaw = yaw;
  for (const int j : m.arm_joints) c.q.push_back(std::clamp(0.0, m.joints[j].lower, m.joints[j].upper));
  c.opening = m.opening_max;
  return c;
}

double largest_reach(const formats::Problem& pb) {
  double r = 0;
  for (const auto& t : pb.types) {
    double chain = 0;
    for (const int j : t.model.chain_joints) chain += t.model.joints[j].origin.translation().norm();
    r = std::max(r, chain + t.model.tool_frame.translation().norm());
  }
  return r;
}

// Where the stage plans: the stations' box, grown by the reach and 1.5 m.
void stations_box(const formats::Problem& pb, Eigen::Vector2d& lo, Eigen::Vector2d& hi) {
  lo = Eigen::Vector2d::Constant(1e300);
  hi = -lo;
  for (const auto& o : pb.operations) {
    lo = lo.cwiseMin(o.pose.translation().head<2>());
    hi = hi.cwiseMax(o.pose.translation().head<2>());
  }
}

// Derived homes: a row along x, 1.5 m beyond the reach below the stations'
// box, 1 m or the reach apart, facing +y (formats/README.md, "Motions file").
std::vector<Member> make_team(const formats::Problem& pb, const formats::PlanFile& plan, Eigen::Vector2d& lo, Eigen::Vector2d& hi) {
  stations_box(pb, lo, hi);
  const double reach = largest_reach(pb);
  const int n = static_cast<int>(plan.robots.size());
  const double y = lo.y() - reach - 1.5, cx = 0.5 * (lo.x() + hi.x());
  const double spacing = std::max(1.0, reach);  // long arms holding their parts stand farther apart
  std::vector<Member> team;
  for (int k = 0; k < n; ++k) {
    const auto& r = plan.robots[k];
    const int type = pb.find_type(r.type);
    if (type < 0) mismatch(plan, "robot " + r.name + " is of type \"" + r.type + "\", which the problem does not have");
    Member m;
    m.name = r.name;
    m.type = type;
    const auto& rt = pb.types[type];
    const int j = r.index >= 0 ? r.index : k - rt.first_index;
    if (!rt.home.empty() && j >= 0 && j < static_cast<int>(rt.home.size())) {
      m.home = home_config(rt.model, rt.home[j][0], rt.home[j][1], rt.home[j][2]);
      m.home_from = rt.pointer == "/" ? "/robots/home" : rt.pointer + "/home";
    } else {
      m.home = home_config(rt.model, cx + spacing * (k - 0.5 * (n - 1)), y, M_PI / 2);
      m.home_from = "derived";
    }
    m.at = m.home;
    team.push_back(std::move(m));
    lo = lo.cwiseMin(Eigen::Vector2d(team.back().home.x, team.back().home.y));
    hi = hi.cwiseMax(Eigen::Vector2d(team.back().home.x, team.back().home.y));
  }
  const double margin = reach + 1.0;
  lo -= Eigen::Vector2d::Constant(margin);
  hi += Eigen::Vector2d::Constant(margin);
  return team;
}

// The arm at home: every joint at 0 clamped into its limits, unless that
// state touches the environment or itself (a torso at its lowest, say); then
// the arm of the robot's first configuration in the plan, which the
// precompute found free at its operation.
void stow_arms(const formats::Problem& pb, const formats::PlanFile& plan, const World& world, std::vector<Member>& team) {
  for (std::size_t k = 0; k < team.size(); ++k) {
    Member& m = team[k];
    if (world.free(m.type, m.home, nullptr, {}, {}, nullptr)) continue;
    for (const auto& op : plan.operations) {
      const auto it = std::find_if(op.inputs.begin(), op.inputs.end(),
                                   [&](const formats::PlanInput& in) { return in.robot == plan.robots[k].robot; });
      if (it == op.inputs.end()) continue;
      Config c = m.home;
      c.q = plan_config(pb, plan, *it, m.type).q;
      if (world.free(m.type, c, nullptr, {}, {}, nullptr)) m.home = m.at = c;
      break;
    }
  }
}

class Scheduler {
 public:
  Scheduler(const formats::Problem& pb, const formats::PlanFile& plan, const MotionOptions& opt, const World& w,
            std::vector<Member>& team, const formats::CacheView* view)
      : pb_(pb), plan_(plan), opt_(opt), w_(w), team_(team), view_(view) {}

  std::vector<Spec> run(std::vector<formats::MotionFailure>& failures) {
    if (plan_.operations.size() != pb_.operations.size())
      mismatch(plan_, "the plan has " + std::to_string(plan_.operations.size()) + " operations, the problem " +
                          std::to_string(pb_.operations.size()));
    for (std::size_t o = 0; o < pb_.operations.size(); ++o) {
      const std::string trans = (o == 0 ? std::string("start") : pb_.operations[o - 1].name) + " -> " + pb_.operations[o].name;
      arrivals(static_cast<int>(o), trans, failures);
      departures(static_cast<int>(o), failures);
    }
    return std::move(specs_);
  }

 private:
  // The plan names robots by their team-wide index (PlanRobot::robot); the
  // schedule's team is the plan's robot list, which leaves out robots made
  // unavailable: an index of the team, or -1.
  int member(int robot) const {
    for (std::size_t k = 0; k < team_.size(); ++k)
      if (plan_.robots[k].robot == robot) return static_cast<int>(k);
    return -1;
  }
  int robot_of(const formats::PlanInput& in) const {
    const int k = member(in.robot);
    if (k < 0) mismatch(plan_, in.variable + ": robot " + std::to_string(in.robot) + " is not in the plan's team");
    return k;
  }

  // Everything but robot r, as it stands now: the other robots, what they
  // hold, and the assemblies resting where operations left them.
  std::vector<Static> statics(int r) const {
    std::vector<Static> out;
    for (std::size_t k = 0; k < team_.size(); ++k) {
      if (static_cast<int>(k) == r) continue;
      const Member& m = team_[k];
      out.push_back(w_.robot_static(m.type, m.at, m.name));
      if (m.load)
        for (const auto& p : World::place(*m.load, w_.tool(m.type, m.at))) out.push_back({p.part, m.name, true, p.boxes});
    }
    for (const auto& [name, rest] : resting_)
      for (const auto& p : rest) out.push_back({p.part, "", true, p.boxes});
    for (std::size_t k = 0; k < plan_.changes.obstacles.size(); ++k) {  // boxes put into the cell online (plan --obstacle)
      const auto& b = plan_.changes.obstacles[k];
      const formats::Shape box = formats::Shape::box({b.size[0], b.size[1], b.size[2]}, formats::pose_from_xyzrpy(b.pose));
      out.push_back({"obstacle box " + std::to_string(k) + " of the plan's changes", "", false, {precompute::obb_of_shape(box)}});
    }
    return out;
  }

  void add(int r, const std::string& kind, const std::string& to, const std::string& trans, const Config& goal,
           const Exemption& ex = {}) {
    Member& m = team_[r];
    Spec s;
    s.robot = r;
    s.kind = kind;
    s.from = m.where;
    s.to = to;
    s.transition = trans;
    s.load = m.load;
    s.request.type = m.type;
    s.request.start = m.at;
    s.request.goal = goal;
    s.request.statics = statics(r);
    s.request.exemption = ex;
    s.request.seed = mix(opt_.seed ^ mix(specs_.size()));
    s.request.max_iterations = opt_.max_iterations;
    s.request.step = opt_.step;
    specs_.push_back(std::move(s));
    m.at = goal;
    m.where = to;
  }

  // The parts of the operation's inputs other than `input`: what its load may touch on arrival.
  std::vector<std::string> other_inputs_parts(int o, int input) const {
    std::vector<std::string> out;
    for (std::size_t k = 0; k < pb_.operations[o].inputs.size(); ++k)
      if (static_cast<int>(k) != input)
        for (const auto& pp : pb_.input_parts(o, static_cast<int>(k))) out.push_back(pb_.parts[pp.part].name);
    return out;
  }

  // Each robot of operation o comes to its configuration: first those that
  // carry an assembly on, then the others, in input order.
  void arrivals(int o, const std::string& trans, std::vector<formats::MotionFailure>& failures) {
    const auto& po = plan_.operations[o];
    if (po.inputs.size() != pb_.operations[o].inputs.size()) mismatch(plan_, "operation " + po.name + ": the inputs differ");
    std::vector<int> order;
    for (int pass = 0; pass < 2; ++pass)
      for (std::size_t i = 0; i < po.inputs.size(); ++i) {
        const Member& m = team_[robot_of(po.inputs[i])];
        const bool carried = m.load && m.load->name == pb_.operations[o].inputs[i];
        if (carried == (pass == 0)) order.push_back(static_cast<int>(i));
      }
    for (const int i : order) arrive(o, i, trans, failures);
    arrival_order_ = order;
  }

  void arrive(int o, int i, const std::string& trans, std::vector<formats::MotionFailure>& failures) {
    const auto& in = plan_.operations[o].inputs[i];
    const int r = robot_of(in);
    Member& m = team_[r];
    const Config goal = plan_config(pb_, plan_, in, m.type);
    const std::string input = pb_.operations[o].inputs[i];
    const std::string where = pb_.operations[o].name + "/" + input;
    if (m.load && m.load->name == input) {  // carried on from its producer
      m.load = std::make_shared<Load>(*m.load);
      m.load->may_touch = other_inputs_parts(o, i);
      add(r, "carry", where, trans, goal);
      return;
    }
    if (pb_.operations[o].input_part[i] < 0 && pending_.count(input) && pick_up(r, input, trans, failures)) {
      m.load->may_touch = other_inputs_parts(o, i);
      add(r, "carry", where, trans, goal);
      return;
    }
    if (pb_.operations[o].input_part[i] < 0) {
      // An assembly without a transfer whose regrasp could not be scheduled (said in failures): put where it is needed.
      if (!pending_.count(input))
        failures.push_back({m.name, "pick_up", "placement of " + input, where, trans,
                            "the regrasp of " + input + " has no set-down to pick it up from (" + regrasp_why_[input] + ")", 0});
      m.at = goal;
      m.where = where;
      m.load = load_at(m, pb_.input_parts(o, i), pb_.operations[o].pose, input);
      resting_.erase(input);
      return;
    }
    // A fresh part, handed over at home: the arm takes the grasp's pose there, then the base brings it.
    if (m.load) mismatch(plan_, where + ": robot " + m.name + " still holds " + m.load->name);
    Config ready = m.home;
    ready.q = goal.q;
    ready.opening = goal.opening;
    add(r, "prepare", "home, ready for " + input, trans, ready);
    auto load = std::make_shared<Load>();
    load->name = input;
    const auto& part = pb_.parts[pb_.operations[o].input_part[i]];
    const Pose part_in_tool = in.grasp_pose.inverse();
    load->parts.push_back({part.name, {}});
    for (const auto& s : part.shapes) load->parts.back().boxes.push_back(precompute::obb_of_shape(s).transformed(part_in_tool));
    load->may_touch = other_inputs_parts(o, i);
    m.load = load;
    add(r, "approach", where, trans, goal);
  }

  // The load of parts placed in an assembly frame at `world`, held by m's tool where it stands.
  std::shared_ptr<Load> load_at(const Member& m, const std::vector<formats::PlacedPart>& parts, const Pose& world,
                                const std::string& name) const {
    auto load = std::make_shared<Load>();
    load->name = name;
    load->parts = World::place(Load{name, w_.part_boxes(parts, world), {}}, w_.tool(m.type, m.at).inverse());
    return load;
  }

  // ---- regrasps: the set-down after the producer, the pick-up before the consumer ----

  // The plan's feasible regrasp of `assembly` made by `op` whose set-downs the
  // cache's regrasp graph can place (witnesses for every step); null otherwise,
  // with the reason kept for the pick-up's failure.
  const formats::PlanRegrasp* regrasp_from(const std::string& op, const std::string& assembly) {
    for (const auto& rg : plan_.regrasp_steps) {
      if (rg.from_operation != op || rg.assembly != assembly) continue;
      std::string why;
      if (!rg.feasible) why = "the plan finds no regrasp sequence: " + rg.reason;
      else if (!view_) why = "no cache to read the regrasp graph's witnesses from (plan's cache: " + plan_.cache + "; --cache)";
      else if (rg.steps.empty()) why = "the regrasp has no set-down";
      else if (member(rg.robot_before) < 0 || member(rg.robot_after) < 0)
        why = "the regrasp names a robot that is not in the plan's team";
      if (why.empty()) return &rg;
      regrasp_why_[assembly] = why;
    }
    return nullptr;
  }

  // The cache's witness of grasp g with the assembly of `producer` resting in
  // placement p: the robot's state (opening: the grasp's width), or false.
  bool witness(int producer, std::int64_t g, std::uint32_t p, int type, Config& out) const {
    const auto* graph = view_->graph(static_cast<std::uint32_t>(producer));
    if (!graph || g < 0 || static_cast<std::uint64_t>(g) >= view_->grasp_count() ||
        static_cast<int>(view_->grasp_type(static_cast<std::uint64_t>(g))) != type)
      return false;
    const auto* rec = graph->record;
    const auto* end = graph->node_grasp + rec->nodes;
    const auto* it = std::lower_bound(graph->node_grasp, end, static_cast<std::uint32_t>(g));
    if (it == end || *it != static_cast<std::uint32_t>(g)) return false;
    const std::uint32_t n = static_cast<std::uint32_t>(it - graph->node_grasp);
    const std::uint32_t stride = 3 + view_->joint_stride();
    for (std::uint32_t k = graph->node_first[n]; k < graph->node_first[n + 1]; ++k) {
      if (graph->inc_placement[k] != p) continue;
      const double* w = graph->witness + static_cast<std::size_t>(k) * stride;
      out.x = w[0];
      out.y = w[1];
      out.yaw = w[2];
      out.q.assign(w + 3, w + 3 + pb_.types[type].model.dof());
      out.opening = view_->grasp_width(static_cast<std::uint64_t>(g));
      return true;
    }
    return false;
  }

  std::string part_name(std::int64_t g) const {
    const std::uint32_t p = view_->grasp_part(static_cast<std::uint64_t>(g));
    return p < pb_.parts.size() ? pb_.parts[p].name : std::string();
  }

  Pose placement_pose(int producer, std::uint32_t p) const {
    const double* v = view_->graph(static_cast<std::uint32_t>(producer))->placements + 13 * p;
    Pose out = Pose::Identity();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) out.linear()(i, j) = v[3 * i + j];
    out.translation() = Eigen::Vector3d(v[9], v[10], v[11]);
    return out;
  }

  // After the producer: robot_before carries the output to the first
  // placement, sets it down, lets go and goes home; the output rests there.
  void set_down(int o, const formats::PlanRegrasp& rg, const std::string& trans, std::vector<formats::MotionFailure>& failures) {
    const auto& op = pb_.operations[o];
    const int r = member(rg.robot_before);
    Member& m = team_[r];
    const auto& st = rg.steps.front();
    Config goal;
    if (!witness(o, st.release_grasp, st.placement, m.type, goal)) {
      regrasp_why_[op.output] = "the cache's regrasp graph has no witness of grasp " + std::to_string(st.release_grasp) +
                                " in placement " + std::to_string(st.placement) + " for " + m.name;
      failures.push_back({m.name, "set_down", m.where, "placement " + std::to_string(st.placement) + " of " + op.output, trans,
                          regrasp_why_[op.output], 0});
      release_and_go(r, op.name, trans, "");
      resting_[op.output] = w_.part_boxes(pb_.output_parts(o), op.pose);
      return;
    }
    goal.opening = m.at.opening;
    add(r, "set_down", "placement " + std::to_string(st.placement) + " of " + op.output, trans, goal);
    m.load.reset();
    resting_[op.output] = w_.part_boxes(pb_.output_parts(o), placement_pose(o, st.placement));
    pending_[op.output] = Pending{&rg, o};
    release_and_go(r, op.name, trans, part_name(st.release_grasp));
  }

  void release_and_go(int r, const std::string& op, const std::string& trans, const std::string& part) {
    Member& m = team_[r];
    m.load.reset();
    Config open = m.at;
    open.opening = pb_.types[m.type].model.opening_max;
    add(r, "open", m.where + ", open", trans, open, Exemption{"", part});
    add(r, "retreat", "home", trans, m.home, Exemption{part, ""});
    (void)op;
  }

  // Before the consumer: robot r comes to the set-down assembly open-handed,
  // closes on it (the pads only may touch it), and, for a sequence of
  // set-downs, sets it down and picks it up again at each placement; then it
  // holds the assembly (the caller carries it on). False when a witness is missing.
  bool pick_up(int r, const std::string& assembly, const std::string& trans, std::vector<formats::MotionFailure>& failures) {
    const Pending pd = pending_.at(assembly);
    const auto& rg = *pd.rg;
    Member& m = team_[r];
    const double open = pb_.types[m.type].model.opening_max;
    for (std::size_t k = 0; k < rg.steps.size(); ++k) {
      const auto& st = rg.steps[k];
      const std::string where = "placement " + std::to_string(st.placement) + " of " + assembly;
      Config grip, close_on;
      const std::string part = part_name(st.pick_grasp);
      if (r != member(rg.robot_after) || !witness(pd.producer, st.pick_grasp, st.placement, m.type, grip)) {
        failures.push_back({m.name, "pick_up", where, where, trans,
                            "the cache's regrasp graph has no witness of grasp " + std::to_string(st.pick_grasp) +
                                " in placement " + std::to_string(st.placement) + " for " + m.name, 0});
        pending_.erase(assembly);
        return false;
      }
      if (k > 0) {  // set it down again, at this step's placement, and let go
        Config down;
        if (!witness(pd.producer, st.release_grasp, st.placement, m.type, down)) {
          failures.push_back({m.name, "set_down", m.where, where, trans, "no witness for the set-down of step " + std::to_string(k), 0});
          pending_.erase(assembly);
          return false;
        }
        down.opening = m.at.opening;
        add(r, "set_down", where, trans, down);
        m.load.reset();
        resting_[assembly] = w_.part_boxes(pb_.output_parts(pd.producer), placement_pose(pd.producer, st.placement));
        Config opened = m.at;
        opened.opening = open;
        add(r, "open", where + ", open", trans, opened, Exemption{"", part_name(st.release_grasp)});
      }
      close_on = grip;
      grip.opening = open;
      add(r, "pick_up", where + ", open", trans, grip, Exemption{part, ""});
      add(r, "close", where, trans, close_on, Exemption{part, ""});
      m.load = load_at(m, pb_.output_parts(pd.producer), placement_pose(pd.producer, st.placement), assembly);
      resting_.erase(assembly);
    }
    pending_.erase(assembly);
    return true;
  }

  // After operation o: robots that let go open and go home, the last to come first; a robot that
  // keeps its grasp holds the output, and waits at home when its consumer is
  // not the next operation; an output nobody holds rests at the station.
  void departures(int o, std::vector<formats::MotionFailure>& failures) {
    const auto& op = pb_.operations[o];
    const std::string trans = op.name + " -> " + (o + 1 < static_cast<int>(pb_.operations.size()) ? pb_.operations[o + 1].name : "end");
    const auto& po = plan_.operations[o];
    int carrier = -1;
    std::string consumer;
    for (const auto& c : plan_.carrying)
      if (c.from_operation == op.name) {
        carrier = member(c.robot);
        if (carrier < 0) mismatch(plan_, "carrying: robot " + std::to_string(c.robot) + " is not in the plan's team");
        consumer = c.to_operation;
      }
    const auto out_parts = pb_.output_parts(o);
    const formats::PlanRegrasp* rg = carrier < 0 ? regrasp_from(op.name, op.output) : nullptr;
    const int setter = rg ? member(rg->robot_before) : -1;
    if (carrier >= 0) {
      team_[carrier].load = load_at(team_[carrier], out_parts, op.pose, op.output);
    } else if (setter >= 0) {  // it holds the output while the others let go, then sets it down
      team_[setter].load = load_at(team_[setter], out_parts, op.pose, op.output);
    } else {
      resting_[op.output] = w_.part_boxes(out_parts, op.pose);
    }
    // Last in, first out: the robot that came last stands outermost.
    for (auto k = arrival_order_.rbegin(); k != arrival_order_.rend(); ++k) {
      const auto& in = po.inputs[*k];
      const int r = robot_of(in);
      if (r == carrier || r == setter) continue;
      Member& m = team_[r];
      m.load.reset();
      Config open = m.at;
      open.opening = pb_.types[m.type].model.opening_max;
      add(r, "open", m.where + ", open", trans, open, Exemption{"", in.part});
      add(r, "retreat", "home", trans, m.home, Exemption{in.part, ""});
    }
    if (rg) set_down(o, *rg, trans, failures);
    const bool next = o + 1 < static_cast<int>(pb_.operations.size()) && consumer == pb_.operations[o + 1].name;
    if (carrier >= 0 && !next) {
      Member& m = team_[carrier];
      Config wait = m.at;
      wait.x = m.home.x;
      wait.y = m.home.y;
      wait.yaw = m.home.yaw;
      add(carrier, "wait", "home, holding " + op.output + " until " + consumer, trans, wait);
    }
    (void)failures;
  }

  const formats::Problem& pb_;
  const formats::PlanFile& plan_;
  const MotionOptions& opt_;
  const World& w_;
  std::vector<Member>& team_;
  std::vector<Spec> specs_;
  std::map<std::string, std::vector<PartBoxes>> resting_;  // assemblies nobody holds, by name
  std::vector<int> arrival_order_;                           // the inputs of the operation under way, as they came
  const formats::CacheView* view_;                           // the regrasp graphs' witnesses (null without a cache)
  struct Pending {
    const formats::PlanRegrasp* rg = nullptr;
    int producer = -1;
  };
  std::map<std::string, Pending> pending_;                   // assemblies set down, waiting for their pick-up
  std::map<std::string, std::string> regrasp_why_;           // why an assembly's regrasp is not planned
};

// Seconds from a to b at the velocity limits: the slowest of the base's
// travel and turn, each arm joint and the fingers.
double duration(const formats::RobotModel& m, const MotionOptions& opt, const Config& a, const Config& b) {
  double t = std::max(std::hypot(b.x - a.x, b.y - a.y) / opt.base_speed,
                      std::abs(std::remainder(b.yaw - a.yaw, 2 * M_PI)) / opt.base_turn_speed);
  for (std::size_t k = 0; k < a.q.size(); ++k) {
    const double v = m.joints[m.arm_joints[k]].velocity;
    t = std::max(t, std::abs(b.q[k] - a.q[k]) / (v > 0 ? v : opt.joint_speed));
  }
  // Each finger moves half the change of the opening.
  double vf = -1;  // the slowest finger's limit; the default without one
  for (const int j : m.finger_joints)
    if (m.joints[j].velocity > 0) vf = vf < 0 ? m.joints[j].velocity : std::min(vf, m.joints[j].velocity);
  if (vf < 0) vf = opt.joint_speed;
  return std::max(t, 0.5 * std::abs(b.opening - a.opening) / vf);
}

formats::MotionWaypoint waypoint(double t, const Config& c, const std::string& carries) {
  formats::MotionWaypoint w;
  w.t = t;
  w.base[0] = c.x;
  w.base[1] = c.y;
  w.base[2] = c.yaw;
  w.joints = c.q;
  w.opening = c.opening;
  w.carries = carries;
  return w;
}

}  // namespace

formats::MotionsFile plan_motions(const formats::Problem& pb, const formats::PlanFile& plan, const MotionOptions& opt) {
  if (!plan.has_plan) throw formats::InputError(plan.path, "/status", "the plan has no operations (status " + plan.status + ")");
  const auto t0 = std::chrono::steady_clock::now();
  Eigen::Vector2d lo, hi;
  std::vector<Member> team = make_team(pb, plan, lo, hi);
  const World world(pb, opt.env_resolution, lo, hi);
  stow_arms(pb, plan, world, team);
  const std::vector<Member> homes = team;
  formats::MotionsFile out;
  out.problem = pb.path;
  out.plan = plan.path;
  out.seed = opt.seed;
  out.step_m = opt.step;
  // The regrasp graphs' witnesses come from the plan's cache (--cache to name another copy).
  std::optional<formats::CacheReader> reader;
  std::optional<formats::CacheView> view;
  if (!plan.regrasp_steps.empty()) {
    const std::string cache = opt.cache.empty() ? plan.cache : opt.cache;
    if (!opt.cache.empty() && !std::filesystem::exists(cache))
      throw formats::InputError(cache, "", "no such cache (--cache): the plan's regrasps need its regrasp graphs");
    if (!cache.empty() && std::filesystem::exists(cache)) {
      reader.emplace(formats::CacheReader::open(cache));
      if (formats::hex64(reader->header().input_hash) != plan.input_hash)
        throw formats::InputError(cache, "", "the cache's input hash " + formats::hex64(reader->header().input_hash) +
                                                 " is not the plan's " + plan.input_hash + " (the plan was made from another cache)");
      view.emplace(*reader);
    }
  }
  std::vector<Spec> specs = Scheduler(pb, plan, opt, world, team, view ? &*view : nullptr).run(out.failures);
  // The end: everyone home (they are, by the schedule); the last assembly rests at its station.
  for (auto& s : specs) s.request.load = s.load.get();
  if (opt.progress) opt.progress("motion: " + std::to_string(specs.size()) + " moves to plan");
  std::vector<MoveResult> results(specs.size());
  {
    const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
    tbb::task_arena arena(threads);
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, specs.size(), [&](std::size_t k) { results[k] = plan_move(world, specs[k].request); });
    });
  }
  for (const auto& m : homes) {
    formats::MotionRobot r;
    r.name = m.name;
    r.type = pb.types[m.type].name;
    for (const int j : pb.types[m.type].model.arm_joints) r.joint_names.push_back(pb.types[m.type].model.joints[j].name);
    r.home[0] = m.home.x;
    r.home[1] = m.home.y;
    r.home[2] = m.home.yaw;
    r.home_joints = m.home.q;
    r.home_from = m.home_from;
    out.robots.push_back(std::move(r));
  }
  double t = 0;
  for (std::size_t k = 0; k < specs.size(); ++k) {
    const Spec& s = specs[k];
    const MoveResult& res = results[k];
    const std::string carries = s.load ? s.load->name : "";
    if (!res.ok) {
      out.failures.push_back({team[s.robot].name, s.kind, s.from, s.to, s.transition, res.reason, res.iterations});
      continue;
    }
    formats::MotionSegment seg;
    seg.index = static_cast<int>(out.segments.size());
    seg.robot = team[s.robot].name;
    seg.kind = s.kind;
    seg.from = s.from;
    seg.to = s.to;
    seg.transition = s.transition;
    seg.carries = carries;
    seg.t_start = t;
    seg.planning_s = res.seconds;
    seg.iterations = res.iterations;
    for (std::size_t p = 1; p < res.path.size(); ++p) {
      const Config& a = res.path[p - 1];
      const Config& b = res.path[p];
      seg.base_path_m += std::hypot(b.x - a.x, b.y - a.y);
      for (std::size_t k = 0; k < a.q.size(); ++k) seg.joint_path_rad += std::abs(b.q[k] - a.q[k]);
    }
    const auto& model = pb.types[s.request.type].model;
    for (std::size_t p = 0; p < res.path.size(); ++p) {
      if (p > 0) t += duration(model, opt, res.path[p - 1], res.path[p]);
      seg.waypoints.push_back(waypoint(t, res.path[p], carries));
    }
    seg.t_end = t;
    out.segments.push_back(std::move(seg));
  }
  out.makespan_s = t;
  out.status = out.failures.empty() ? "complete" : "incomplete";
  out.planning_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace teamgrasp::motion
