// validate --motions: the motions file re-checked with validate's own models
// (validate/motions.hpp).
#include "validate/motions.hpp"

#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "validate/robot.hpp"
#include "validate/scene.hpp"

namespace teamgrasp::validate {

namespace {

using formats::Pose;

// Per type: validate's URDF robot, the finger shapes' pad-forbidden parts,
// which shapes are rigid with the tool (the tip link and below), and a bound
// on the distance of any of its points from the base origin.
struct TypeModel {
  const formats::RobotModel* model = nullptr;
  std::unique_ptr<UrdfRobot> urdf;
  std::vector<std::shared_ptr<fcl::CollisionGeometryd>> forbidden;
  std::vector<char> rigid_with_tool;
  double reach = 0;
};

double shape_extent(const formats::Shape& s) {
  double r = 0;
  switch (s.kind) {
    case formats::Shape::Kind::Box: r = 0.5 * s.size.norm(); break;
    case formats::Shape::Kind::Cylinder: r = std::hypot(s.radius, 0.5 * s.length); break;
    case formats::Shape::Kind::Sphere: r = s.radius; break;
    case formats::Shape::Kind::Mesh:
      for (const auto& v : s.mesh->vertices) r = std::max(r, v.norm());
      return s.pose.translation().norm() + r;
  }
  return s.pose.translation().norm() + r;
}

TypeModel make_type(const formats::RobotModel& m, double pad_tolerance) {
  TypeModel t;
  t.model = &m;
  t.urdf = std::make_unique<UrdfRobot>(m);
  const auto& u = *t.urdf;
  double chain = m.tool_frame.translation().norm(), extent = 0;
  for (const auto& j : m.joints) chain += j.origin.translation().norm();  // every joint: a bound on any link's offset
  for (std::size_t i = 0; i < u.shapes().size(); ++i) {
    const auto& [l, s] = u.shapes()[i];
    std::shared_ptr<fcl::CollisionGeometryd> g;
    if (u.is_finger()[i] && u.closing()[i].squaredNorm() > 0) {
      const auto mesh = pad_forbidden_mesh(s, u.closing()[i], pad_tolerance);
      if (!mesh.triangles.empty()) g = fcl_mesh(mesh);
    }
    t.forbidden.push_back(std::move(g));
    t.rigid_with_tool.push_back(m.below_tip(m.find_link(u.link_names()[l])));
    extent = std::max(extent, shape_extent(s));
  }
  t.reach = chain + extent;
  return t;
}

struct State {
  double base[3] = {0, 0, 0};
  std::vector<double> q;
  double opening = 0;
};

State state_of(const formats::MotionWaypoint& w) {
  State s;
  for (int k = 0; k < 3; ++k) s.base[k] = w.base[k];
  s.q = w.joints;
  s.opening = w.opening;
  return s;
}

State lerp(const State& a, const State& b, double s) {
  State c;
  c.base[0] = a.base[0] + s * (b.base[0] - a.base[0]);
  c.base[1] = a.base[1] + s * (b.base[1] - a.base[1]);
  c.base[2] = a.base[2] + s * std::remainder(b.base[2] - a.base[2], 2 * M_PI);
  c.q.resize(a.q.size());
  for (std::size_t k = 0; k < a.q.size(); ++k) c.q[k] = a.q[k] + s * (b.q[k] - a.q[k]);
  c.opening = a.opening + s * (b.opening - a.opening);
  return c;
}

bool same(const State& a, const State& b, double tol) {
  if (std::abs(a.base[0] - b.base[0]) > tol || std::abs(a.base[1] - b.base[1]) > tol ||
      std::abs(std::remainder(a.base[2] - b.base[2], 2 * M_PI)) > tol || std::abs(a.opening - b.opening) > tol || a.q.size() != b.q.size())
    return false;
  for (std::size_t k = 0; k < a.q.size(); ++k)
    if (std::abs(a.q[k] - b.q[k]) > tol) return false;
  return true;
}

// A part in the world: where it is, and who holds it.
struct PartAt {
  bool seen = false;       // handed over, or made by an operation
  int holder = -1;         // robot index, -1 when it rests
  Pose attach = Pose::Identity();  // part frame in the holder's tool frame
  Pose world = Pose::Identity();   // when it rests
};

struct Robot {
  std::string name;
  int type = -1;
  const formats::PlanRobot* plan = nullptr;
  State at;
  std::string carries;
  std::set<int> released;  // parts it let go of last (the finger exemptions)
};

// The objects of a robot at a state (shapes in link order) and its tool.
struct Placed {
  std::vector<Obj> shapes;
  Pose tool = Pose::Identity();
  std::vector<Pose> links;
};

// AABB gap (0 when they overlap): a cheap bound before FCL.
double aabb_gap(const fcl::AABBd& a, const fcl::AABBd& b) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double g = std::max({0.0, a.min_[k] - b.max_[k], b.min_[k] - a.max_[k]});
    d2 += g * g;
  }
  return std::sqrt(d2);
}

class MotionChecker {
 public:
  MotionChecker(const formats::Problem& pb, const formats::PlanFile& plan, const formats::MotionsFile& m,
                const MotionCheckOptions& o, MotionReport& rep,
                std::vector<std::vector<formats::MotionPartPose>>* replay = nullptr)
      : pb_(pb), plan_(plan), m_(m), o_(o), rep_(rep), env_(pb, plan.changes), replay_(replay) {
    // A carried load may rest on the floor (a set-down), never sink into it by more than this.
    sunk_floor_ = fcl_object(formats::Shape::box({1e3, 1e3, 1}, formats::pose_from_xyzrpy({0, 0, -0.5 - kFloorTolerance, 0, 0, 0})),
                             Pose::Identity());
  }

  void run() {
    if (m_.status != "complete")
      violate("the motions are incomplete: " + std::to_string(m_.failures.size()) + " move(s) have no path");
    for (const auto& t : pb_.types) types_.push_back(make_type(t.model, o_.pad_tolerance));
    if (!match_robots()) return;
    double last_end = 0;
    for (const auto& seg : m_.segments) {
      if (seg.t_start < last_end - 1e-9)
        violate(where(seg) + ": starts at t = " + num(seg.t_start) + " s, before the previous segment ends (" + num(last_end) +
                " s): two robots would move at once");
      last_end = std::max(last_end, seg.t_end);
      check_segment(seg);
    }
    for (const auto& r : robots_)
      if (!same(r.at, home_[&r - robots_.data()], 1e-6)) violate("robot " + r.name + " does not end at its home");
  }

 private:
  void violate(const std::string& v) { rep_.violations.push_back(v); }
  static std::string num(double v) {
    std::ostringstream os;
    os.precision(4);
    os << v;
    return os.str();
  }
  static std::string where(const formats::MotionSegment& s) {
    return "segment " + std::to_string(s.index) + " (" + s.robot + " " + s.kind + ", " + s.transition + ")";
  }

  // The file's robots are the plan's, with their types' arm joints in order.
  bool match_robots() {
    if (m_.robots.size() != plan_.robots.size()) {
      violate("the motions have " + std::to_string(m_.robots.size()) + " robots, the plan " + std::to_string(plan_.robots.size()));
      return false;
    }
    for (std::size_t k = 0; k < m_.robots.size(); ++k) {
      const auto& mr = m_.robots[k];
      Robot r;
      r.name = mr.name;
      r.type = pb_.find_type(mr.type);
      for (const auto& pr : plan_.robots)
        if (pr.name == mr.name) r.plan = &pr;
      if (r.type < 0 || !r.plan || r.plan->type != mr.type) {
        violate("robot " + mr.name + " (type " + mr.type + ") is not a robot of the plan with that type");
        return false;
      }
      const auto& model = pb_.types[r.type].model;
      std::vector<std::string> names;
      for (const int j : model.arm_joints) names.push_back(model.joints[j].name);
      if (names != mr.joint_names) {
        violate("robot " + mr.name + ": joint_names are not the arm joints of type " + mr.type + " in chain order");
        return false;
      }
      r.at.base[0] = mr.home[0];
      r.at.base[1] = mr.home[1];
      r.at.base[2] = mr.home[2];
      r.at.q = mr.home_joints;
      r.at.opening = model.opening_max;
      home_.push_back(r.at);
      robots_.push_back(std::move(r));
    }
    parts_.assign(pb_.parts.size(), PartAt{});
    return true;
  }

  int robot_index(const std::string& name) const {
    for (std::size_t k = 0; k < robots_.size(); ++k)
      if (robots_[k].name == name) return static_cast<int>(k);
    return -1;
  }

  Placed place(int r, const State& s) const {
    const auto& t = types_[robots_[r].type];
    Placed p;
    p.links = t.urdf->link_poses(s.base[0], s.base[1], s.base[2], s.q.data(), s.opening);
    p.tool = t.urdf->tool(p.links);
    for (const auto& [l, shape] : t.urdf->shapes()) p.shapes.push_back(fcl_object(shape, p.links[l]));
    return p;
  }

  Pose part_world(int part, const std::vector<Pose>& tools) const {
    const PartAt& pa = parts_[part];
    return pa.holder >= 0 ? tools[pa.holder] * pa.attach : pa.world;
  }

  std::vector<Pose> tools() const {
    std::vector<Pose> out;
    for (std::size_t k = 0; k < robots_.size(); ++k) out.push_back(place(static_cast<int>(k), robots_[k].at).tool);
    return out;
  }

  // ---- what a robot takes and lets go of -------------------------------------

  // The operation whose output is `name`, -1 for none.
  int producer_of(const std::string& name) const {
    for (std::size_t o = 0; o < pb_.operations.size(); ++o)
      if (pb_.operations[o].output == name) return static_cast<int>(o);
    return -1;
  }
  // The operation that takes `name` as an input (and which input), -1 for none.
  int consumer_of(const std::string& name, int* input = nullptr) const {
    for (std::size_t o = 0; o < pb_.operations.size(); ++o)
      for (std::size_t k = 0; k < pb_.operations[o].inputs.size(); ++k)
        if (pb_.operations[o].inputs[k] == name) {
          if (input) *input = static_cast<int>(k);
          return static_cast<int>(o);
        }
    return -1;
  }

  // Parts of `name` (a part or an assembly) and their poses in the frame of the operation that consumes it... or makes it.
  std::vector<formats::PlacedPart> parts_of(const std::string& name, Pose& world) const {
    int k = 0;
    const int c = consumer_of(name, &k);
    if (c >= 0) {
      world = pb_.operations[c].pose;
      return pb_.input_parts(c, k);
    }
    const int p = producer_of(name);
    if (p >= 0) {
      world = pb_.operations[p].pose;
      return pb_.output_parts(p);
    }
    return {};
  }

  void release(int r, const formats::MotionSegment& seg) {
    Robot& rb = robots_[r];
    const auto tl = tools();
    rb.released.clear();
    // Let go where its operation needs it (an input released at its consumer).
    int k = 0;
    const int c = consumer_of(rb.carries, &k);
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      if (parts_[p].holder != r) continue;
      parts_[p].world = part_world(static_cast<int>(p), tl);
      parts_[p].holder = -1;
      rb.released.insert(static_cast<int>(p));
    }
    if (c >= 0 && !rests_on_floor(rb.released)) check_at_operation(c, pb_.input_parts(c, k), where(seg) + ": " + rb.carries + " let go");
  }

  // Whether the parts, let go, rest on the floor (a set-down): their lowest
  // point within kFloorTolerance below z = 0 and 2 mm above it.
  bool rests_on_floor(const std::set<int>& parts) {
    if (!env_.has_floor() || parts.empty()) return false;
    double lo = 1e300;
    for (const int p : parts)
      for (const auto& s : pb_.parts[p].shapes) {
        Obj o = fcl_object(s, parts_[p].world);
        o->computeAABB();
        lo = std::min(lo, o->getAABB().min_.z());
        ++rep_.checks;
        if (fcl_collide(*o, *sunk_floor_)) return false;  // below the floor
      }
    return lo <= 2e-3;
  }

  void check_at_operation(int o, const std::vector<formats::PlacedPart>& pp, const std::string& what) {
    const auto tl = tools();
    for (const auto& p : pp) {
      ++rep_.checks;
      const Pose want = pb_.operations[o].pose * p.pose, got = part_world(p.part, tl);
      const double e = (want.translation() - got.translation()).norm();
      const double a = Eigen::AngleAxisd(want.linear().transpose() * got.linear()).angle();
      if (!parts_[p.part].seen || e > o_.placement_tolerance || a > 10 * o_.placement_tolerance)
        violate(what + ": part " + pb_.parts[p.part].name + " is " + num(e) + " m / " + num(a) + " rad from where " +
                pb_.operations[o].name + " needs it");
    }
  }

  void take(int r, const formats::MotionSegment& seg, bool from_hand) {
    Robot& rb = robots_[r];
    const std::string& name = seg.carries;
    const int pi = pb_.find_part(name);
    const auto tl = tools();
    if (pi >= 0 && !parts_[pi].seen) {  // a fresh part, handed over with the plan's grasp
      const formats::PlanInput* in = nullptr;
      for (const auto& op : plan_.operations)
        for (const auto& i : op.inputs)
          if (i.robot == rb.plan->robot && i.input == name) in = &i;
      if (!in) {
        violate(where(seg) + ": " + rb.name + " takes part " + name + ", which the plan does not give it");
        return;
      }
      parts_[pi] = PartAt{true, r, in->grasp_pose.inverse(), Pose::Identity()};
      return;
    }
    const int o = producer_of(name);
    if (o < 0 && pi < 0) {
      violate(where(seg) + ": carries \"" + name + "\", neither a part nor an assembly of the problem");
      return;
    }
    const auto pp = pi >= 0 ? std::vector<formats::PlacedPart>{{pi, Pose::Identity()}} : pb_.output_parts(o);
    // Kept from its operation: where the operation made it. Picked up where it rests: as it rests.
    if (o >= 0 && from_hand) check_at_operation(o, pb_.output_parts(o), where(seg) + ": " + rb.name + " takes " + name);
    if (!from_hand)
      for (const auto& p : pp)
        if (!parts_[p.part].seen || parts_[p.part].holder >= 0)
          violate(where(seg) + ": " + rb.name + " picks up " + name + ", whose part " + pb_.parts[p.part].name + " is not resting");
    for (const auto& p : pp) {
      if (!parts_[p.part].seen) continue;  // said by check_at_operation
      const Pose w = part_world(p.part, tl);
      parts_[p.part].holder = r;
      parts_[p.part].attach = tl[r].inverse() * w;
    }
  }

  // ---- the segments --------------------------------------------------------------

  void check_segment(const formats::MotionSegment& seg) {
    const int r = robot_index(seg.robot);
    if (r < 0) {  // read_motions guarantees the name
      violate(where(seg) + ": names no robot of the file");
      if (replay_) replay_->emplace_back();
      return;
    }
    Robot& rb = robots_[r];
    const State first = state_of(seg.waypoints.front());
    if (!same(first, rb.at, 1e-6)) violate(where(seg) + ": does not start where " + rb.name + " stood");
    for (const auto& w : seg.waypoints)
      if (w.carries != seg.carries) violate(where(seg) + ": a waypoint carries \"" + w.carries + "\", the segment \"" + seg.carries + "\"");
    if (seg.carries != rb.carries) {
      const bool from_hand = !rb.carries.empty();
      if (from_hand) release(r, seg);
      if (!seg.carries.empty()) take(r, seg, from_hand);
      rb.carries = seg.carries;
    }
    // Coming for a resting assembly and closing on it: its parts, under the pad rule.
    pads_ = rb.released;
    if (seg.kind == "pick_up" || seg.kind == "close")
      for (std::size_t k = static_cast<std::size_t>(&seg - m_.segments.data()) + 1; k < m_.segments.size(); ++k)
        if (m_.segments[k].robot == seg.robot && !m_.segments[k].carries.empty()) {
          Pose unused;
          for (const auto& pp : parts_of(m_.segments[k].carries, unused)) pads_.insert(pp.part);
          break;
        }
    if (!rb.carries.empty()) rb.released.clear();
    if (replay_) {  // where the parts are, then the robot at its segment's end
      record(r);
      rb.at = state_of(seg.waypoints.back());
      return;
    }
    // Only the gripper opening (its fingers moving apart): the exemption for what it let go of.
    bool opening_only = seg.waypoints.back().opening >= first.opening;
    for (const auto& w : seg.waypoints) {
      State s = state_of(w);
      s.opening = first.opening;
      opening_only = opening_only && same(s, first, 1e-12);
    }
    if (!check_limits(seg, rb)) {  // no dense check of states outside the limits
      rb.at = state_of(seg.waypoints.back());
      return;
    }
    prepare_statics(r);
    bool ok = check_state(r, first, opening_only, seg);
    for (std::size_t k = 1; k < seg.waypoints.size() && ok; ++k) {
      const State a = state_of(seg.waypoints[k - 1]), b = state_of(seg.waypoints[k]);
      const int n = steps(r, a, b);
      for (int i = 1; i <= n && ok; ++i) ok = check_state(r, lerp(a, b, static_cast<double>(i) / n), opening_only, seg);
    }
    rb.at = state_of(seg.waypoints.back());
  }

  void record(int r) {
    const auto tl = tools();
    std::vector<formats::MotionPartPose> out;
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      if (!parts_[p].seen) continue;
      if (parts_[p].holder == r)
        out.push_back({pb_.parts[p].name, true, parts_[p].attach});
      else
        out.push_back({pb_.parts[p].name, false, part_world(static_cast<int>(p), tl)});
    }
    replay_->push_back(std::move(out));
  }

  // Steps so that no point of the robot or its load moves more than `step`:
  // a point within R of the base origin moves at most |dxy| + R |dyaw| under
  // the base and 2R |dq| under a joint (its distance from the joint's axis).
  int steps(int r, const State& a, const State& b) const {
    double load = 0;
    for (std::size_t p = 0; p < parts_.size(); ++p)
      if (parts_[p].holder == r)
        for (const auto& s : pb_.parts[p].shapes) load = std::max(load, (parts_[p].attach * s.pose).translation().norm() + shape_extent(s));
    const double R = types_[robots_[r].type].reach + load;
    double turn = std::abs(std::remainder(b.base[2] - a.base[2], 2 * M_PI)) * R;
    for (std::size_t k = 0; k < a.q.size(); ++k) turn += 2 * R * std::abs(b.q[k] - a.q[k]);
    const double d = std::hypot(b.base[0] - a.base[0], b.base[1] - a.base[1]) + turn + std::abs(b.opening - a.opening);
    return static_cast<int>(std::clamp(std::ceil(d / o_.step), 1.0, static_cast<double>(kMaxSteps)));
  }

  // Whether every waypoint is within the limits (each violation named).
  bool check_limits(const formats::MotionSegment& seg, const Robot& rb) {
    const std::size_t before = rep_.violations.size();
    const auto& m = pb_.types[rb.type].model;
    for (std::size_t k = 0; k < seg.waypoints.size(); ++k) {
      const auto& w = seg.waypoints[k];
      ++rep_.checks;
      if (!m.within_limits(w.joints.data(), 1e-9)) violate(where(seg) + ", waypoint " + std::to_string(k) + ": joints outside their limits");
      if (w.opening < m.opening_min - 1e-9 || w.opening > m.opening_max + 1e-9)
        violate(where(seg) + ", waypoint " + std::to_string(k) + ": opening " + num(w.opening) + " outside the gripper's range");
      if (k == 0) continue;
      const auto& p = seg.waypoints[k - 1];
      const double dt = w.t - p.t;
      for (std::size_t j = 0; j < w.joints.size(); ++j) {
        const double v = m.joints[m.arm_joints[j]].velocity;
        ++rep_.checks;
        if (v > 0 && std::abs(w.joints[j] - p.joints[j]) > v * dt + 1e-9)
          violate(where(seg) + ", waypoints " + std::to_string(k - 1) + "-" + std::to_string(k) + ": joint " +
                  m.joints[m.arm_joints[j]].name + " moves " + num(std::abs(w.joints[j] - p.joints[j])) + " in " + num(dt) +
                  " s, faster than its " + num(v) + " limit");
      }
    }
    return rep_.violations.size() == before;
  }

  // What holds still during robot r's segment: the other robots (with what
  // they hold) and the resting parts, as FCL objects with their AABBs.
  void prepare_statics(int r) {
    others_.clear();
    other_owner_.clear();
    parts_objs_.clear();
    const auto tl = tools();
    for (std::size_t k = 0; k < robots_.size(); ++k) {
      if (static_cast<int>(k) == r) continue;
      Placed p = place(static_cast<int>(k), robots_[k].at);
      for (auto& o : p.shapes) {
        o->computeAABB();
        others_.push_back(std::move(o));
        other_owner_.push_back(robots_[k].name);
      }
    }
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      if (!parts_[p].seen || parts_[p].holder == r) continue;
      const Pose w = part_world(static_cast<int>(p), tl);
      for (const auto& s : pb_.parts[p].shapes) {
        auto o = fcl_object(s, w);
        o->computeAABB();
        parts_objs_.push_back({static_cast<int>(p), std::move(o)});
      }
    }
  }

  // Parts the robot's load may touch: the other inputs of the operation that takes it.
  std::set<int> may_touch(const std::string& load) const {
    std::set<int> out;
    int k = 0;
    const int c = consumer_of(load, &k);
    if (c < 0) return out;
    for (std::size_t i = 0; i < pb_.operations[c].inputs.size(); ++i)
      if (static_cast<int>(i) != k)
        for (const auto& pp : pb_.input_parts(c, static_cast<int>(i))) out.insert(pp.part);
    return out;
  }

  bool hits(fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
    ++rep_.checks;
    if (!a.getAABB().overlap(b.getAABB())) return false;
    return fcl_collide(a, b);
  }

  bool touches_environment(fcl::CollisionObjectd& o, bool skip_floor) {
    ++rep_.checks;
    if (env_.has_floor() && !skip_floor && fcl_collide(o, env_.floor())) return true;
    for (const auto& b : env_.boxes())
      if (fcl_collide(o, *b)) return true;
    return env_.hits_octree(o);
  }

  // One state of robot r: everything the header lists; the first contact named.
  bool check_state(int r, const State& s, bool opening_only, const formats::MotionSegment& seg) {
    ++rep_.poses;
    load_objs_.clear();
    const Robot& rb = robots_[r];
    const TypeModel& t = types_[rb.type];
    Placed p = place(r, s);
    for (auto& o : p.shapes) o->computeAABB();
    const auto& names = t.urdf->link_names();
    const auto& shapes = t.urdf->shapes();
    auto fail = [&](const std::string& what) {
      violate(where(seg) + ", at a state between its waypoints: " + what);
      return false;
    };
    for (const auto& [i, j] : t.urdf->self_pairs())
      if (hits(*p.shapes[i], *p.shapes[j]))
        return fail("self-collision between " + names[shapes[i].first] + " and " + names[shapes[j].first]);
    for (std::size_t i = 0; i < p.shapes.size(); ++i) {
      const std::string link = names[shapes[i].first];
      if (touches_environment(*p.shapes[i], t.urdf->on_base()[i] != 0)) return fail(link + " touches the environment");
      for (std::size_t k = 0; k < others_.size(); ++k)
        if (hits(*p.shapes[i], *others_[k])) return fail(link + " touches robot " + other_owner_[k]);
      for (auto& [part, obj] : parts_objs_) {
        const bool finger = t.urdf->is_finger()[i] && pads_.count(part);
        if (finger && opening_only && rb.released.count(part)) continue;  // opening away from what it let go of
        if (finger) {
          if (!t.forbidden[i]) continue;
          fcl::CollisionObjectd fo(t.forbidden[i], fcl::Transform3d(p.links[shapes[i].first].matrix()));
          fo.computeAABB();
          if (hits(fo, *obj)) return fail(link + " touches part " + pb_.parts[part].name + " beyond its pads");
        } else if (hits(*p.shapes[i], *obj)) {
          return fail(link + " touches part " + pb_.parts[part].name);
        }
      }
    }
    if (!check_load(r, p, fail)) return false;
    clearance(r, p);
    return true;
  }

  template <class Fail>
  bool check_load(int r, Placed& p, Fail& fail) {
    const Robot& rb = robots_[r];
    const TypeModel& t = types_[rb.type];
    const auto touch = may_touch(rb.carries);
    for (std::size_t part = 0; part < parts_.size(); ++part) {
      if (parts_[part].holder != r) continue;
      const Pose w = p.tool * parts_[part].attach;
      for (const auto& s : pb_.parts[part].shapes) {
        Obj o = fcl_object(s, w);
        o->computeAABB();
        const std::string name = "carried part " + pb_.parts[part].name;
        if (touches_environment(*o, true)) return fail(name + " touches the environment");
        ++rep_.checks;
        if (env_.has_floor() && fcl_collide(*o, *sunk_floor_)) return fail(name + " goes below the floor");
        for (std::size_t k = 0; k < others_.size(); ++k)
          if (hits(*o, *others_[k])) return fail(name + " touches robot " + other_owner_[k]);
        for (auto& [q, obj] : parts_objs_)
          if (!touch.count(q) && hits(*o, *obj)) return fail(name + " touches part " + pb_.parts[q].name);
        for (std::size_t i = 0; i < p.shapes.size(); ++i)
          if (!t.rigid_with_tool[i] && hits(*o, *p.shapes[i]))
            return fail(name + " touches its robot's " + t.urdf->link_names()[t.urdf->shapes()[i].first]);
        load_objs_.push_back(std::move(o));
      }
    }
    return true;
  }

  // The least distance from the moving robot (and its load) to the others.
  void clearance(int r, Placed& p) {
    double best = rep_.min_clearance < 0 ? std::numeric_limits<double>::infinity() : rep_.min_clearance;
    auto measure = [&](fcl::CollisionObjectd& a) {
      for (const auto& b : others_) {
        if (aabb_gap(a.getAABB(), b->getAABB()) >= best) continue;
        fcl::DistanceRequestd req;
        fcl::DistanceResultd res;
        fcl::distance(&a, b.get(), req, res);
        best = std::min(best, std::max(0.0, res.min_distance));
      }
    };
    for (auto& o : p.shapes) measure(*o);
    for (auto& o : load_objs_) measure(*o);
    load_objs_.clear();
    if (std::isfinite(best)) rep_.min_clearance = best;
  }

  const formats::Problem& pb_;
  const formats::PlanFile& plan_;
  const formats::MotionsFile& m_;
  const MotionCheckOptions& o_;
  MotionReport& rep_;
  Environment env_;
  std::vector<TypeModel> types_;
  std::vector<Robot> robots_;
  std::vector<State> home_;
  std::vector<PartAt> parts_;
  std::vector<Obj> others_, load_objs_;
  std::vector<std::string> other_owner_;
  std::vector<std::pair<int, Obj>> parts_objs_;
  std::vector<std::vector<formats::MotionPartPose>>* replay_;
  Obj sunk_floor_;
  std::set<int> pads_;  // parts the moving robot's fingers may touch with their pads in this segment
  static constexpr double kFloorTolerance = 1e-3;
  static constexpr int kMaxSteps = 1000000;  // states per waypoint pair (a file that moves farther is cut short)
};

}  // namespace

MotionReport validate_motions(const formats::Problem& pb, const formats::PlanFile& plan, const formats::MotionsFile& m,
                              const MotionCheckOptions& options) {
  MotionReport rep;
  if (!plan.has_plan) {
    rep.violations.push_back("the plan has no operations");
    return rep;
  }
  MotionChecker(pb, plan, m, options, rep).run();
  rep.valid = rep.violations.empty();
  return rep;
}

std::vector<std::vector<formats::MotionPartPose>> replay_parts(const formats::Problem& pb, const formats::PlanFile& plan,
                                                              const formats::MotionsFile& m) {
  std::vector<std::vector<formats::MotionPartPose>> out;
  if (!plan.has_plan) return out;
  MotionReport rep;
  const MotionCheckOptions options;
  MotionChecker(pb, plan, m, options, rep, &out).run();
  return out;
}

}  // namespace teamgrasp::validate
