#include "motion/world.hpp"

#include <algorithm>
#include <cmath>

#include "precompute/collision.hpp"
#include "precompute/kinematics.hpp"

namespace teamgrasp::motion {

using formats::Pose;
using precompute::obb_overlap;

namespace {

// The pad allowance of formats/README.md, "Finger pads" (the precompute's default).
constexpr double kPadTolerance = 1e-3;
// How far below z = 0 a load's box may reach (rounding of a placement on the floor).
constexpr double kFloorTolerance = 1e-6;

double lowest_z(const Obb& b) {
  return b.c.z() - (std::abs(b.R(2, 0)) * b.h.x() + std::abs(b.R(2, 1)) * b.h.y() + std::abs(b.R(2, 2)) * b.h.z());
}

double box_reach(const Obb& b) { return b.c.norm() + b.h.norm(); }

// How far from the base axis or any arm joint a point of the robot can be:
// the chain's lengths plus the farthest box from its link's origin.
double arm_lever(const formats::RobotModel& m, const precompute::ArmKinematics& arm, const precompute::RobotShapes& s) {
  // Every joint's offset (fingers and side branches too), and at least 1 m per
  // metre of a prismatic joint's travel.
  double chain = arm.tool().translation().norm();
  for (const auto& j : m.joints) chain += j.origin.translation().norm();
  chain = std::max(chain, 1.0);
  double boxes = 0, base = 0;
  for (std::size_t i = 0; i < s.boxes.size(); ++i) {
    const double r = box_reach(s.boxes[i]);
    if (s.on_base[i])
      base = std::max(base, r);
    else
      boxes = std::max(boxes, r);
  }
  return std::max(base, chain + boxes);
}

double wrap(double a) { return std::remainder(a, 2 * M_PI); }

std::string link_name(const formats::RobotModel& m, const precompute::RobotShapes& s, std::size_t i) {
  return m.links[s.link_of[i]].name;
}

}  // namespace

World::World(const formats::Problem& pb, double env_resolution, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi)
    : pb_(pb), lo_(lo), hi_(hi), resolution_(env_resolution) {
  // The floor is laid a reach beyond where the bases may go, so that no link can leave it.
  double reach = 0;
  for (const auto& t : pb.types)
    for (const auto& j : t.model.joints) reach += j.origin.translation().norm();
  const Eigen::Vector2d grow = Eigen::Vector2d::Constant(reach + 0.5);
  env_ = std::make_unique<precompute::EnvironmentMap>(pb, env_resolution, lo - grow, hi + grow);
  for (const auto& t : pb.types) {
    shapes_.push_back(std::make_unique<precompute::RobotShapes>(precompute::make_robot_shapes(t.model)));
    arms_.push_back(std::make_unique<precompute::ArmKinematics>(t.model));
    const auto& s = *shapes_.back();
    std::vector<char> rigid(s.boxes.size());
    for (std::size_t i = 0; i < s.boxes.size(); ++i) rigid[i] = t.model.below_tip(s.link_of[i]);
    rigid_with_tool_.push_back(std::move(rigid));
    arm_lever_.push_back(arm_lever(t.model, *arms_.back(), s));
  }
}

World::~World() = default;

void World::place(int type, const Config& c, std::vector<Obb>& out) const {
  const auto poses = precompute::link_poses(pb_.types[type].model, c.x, c.y, c.yaw, c.q.data(), c.opening);
  shapes_[type]->place(poses, out);
}

Pose World::tool(int type, const Config& c) const { return arms_[type]->tool_in_world(c.x, c.y, c.yaw, c.q.data()); }

std::vector<PartBoxes> World::place(const Load& load, const Pose& tool) {
  std::vector<PartBoxes> out = load.parts;
  for (auto& p : out)
    for (auto& b : p.boxes) b = b.transformed(tool);
  return out;
}

std::vector<PartBoxes> World::part_boxes(const std::vector<formats::PlacedPart>& parts, const Pose& world) const {
  std::vector<PartBoxes> out;
  for (const auto& pp : parts) {
    PartBoxes pb{pb_.parts[pp.part].name, {}};
    for (const auto& s : pb_.parts[pp.part].shapes) pb.boxes.push_back(precompute::obb_of_shape(s).transformed(world * pp.pose));
    out.push_back(std::move(pb));
  }
  return out;
}

Static World::robot_static(int type, const Config& c, const std::string& name) const {
  Static s{name, "", false, {}};
  place(type, c, s.boxes);
  return s;
}

namespace {

// The robot's own boxes against the static objects (the pad rule for the
// fingers on the part it just let go of).
bool robot_touches(const precompute::RobotShapes& sh, const std::vector<Obb>& placed, const std::vector<Static>& statics,
                   const Exemption& ex, std::size_t& box, const Static*& hit) {
  for (const auto& s : statics)
    for (const auto& b : s.boxes)
      for (std::size_t i = 0; i < placed.size(); ++i) {
        bool touch;
        if (sh.is_finger[i] && s.is_part && !ex.release_part.empty() && s.name == ex.release_part) {
          touch = false;  // opening: the finger moves away from the part it let go of
        } else if (sh.is_finger[i] && s.is_part && !ex.pad_part.empty() && s.name == ex.pad_part) {
          Obb forbidden;  // a finger's box has its closing direction as its first axis
          touch = precompute::pad_forbidden(placed[i], placed[i].R.col(0), kPadTolerance, forbidden) &&
                  obb_overlap(forbidden, b);
        } else {
          touch = obb_overlap(placed[i], b);
        }
        if (touch) {
          box = i;
          hit = &s;
          return true;
        }
      }
  return false;
}

std::string static_name(const Static& s) {
  if (!s.is_part) return s.name.rfind("obstacle", 0) == 0 ? s.name : "robot " + s.name;
  return "part " + s.name + (s.owner.empty() ? std::string(" (resting)") : " (held by " + s.owner + ")");
}

}  // namespace

bool World::free(int type, const Config& c, const Load* load, const std::vector<Static>& statics, const Exemption& ex,
                 std::string* why) const {
  const auto& m = pb_.types[type].model;
  const auto& sh = *shapes_[type];
  std::vector<Obb> placed;
  place(type, c, placed);
  auto say = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  for (std::size_t i = 0; i < placed.size(); ++i)
    if (env_->collides(placed[i], sh.on_base[i] != 0)) return say("link " + link_name(m, sh, i) + " touches the environment");
  for (const auto& [a, b] : sh.self_pairs)
    if (obb_overlap(placed[a], placed[b]))
      return say("self-collision: links " + link_name(m, sh, a) + " and " + link_name(m, sh, b));
  std::size_t box = 0;
  const Static* hit = nullptr;
  if (robot_touches(sh, placed, statics, ex, box, hit)) return say("link " + link_name(m, sh, box) + " touches " + static_name(*hit));
  if (!load) return true;
  const auto parts = place(*load, tool(type, c));
  for (const auto& p : parts)
    for (const auto& b : p.boxes) {
      // The load may rest on the floor (set-downs, pick-ups), never sink into it.
      if (env_->collides(b, true)) return say("the load's part " + p.part + " touches the environment");
      if (pb_.environment.floor && lowest_z(b) < -kFloorTolerance) return say("the load's part " + p.part + " goes below the floor");
      for (const auto& s : statics) {
        if (s.is_part && std::find(load->may_touch.begin(), load->may_touch.end(), s.name) != load->may_touch.end()) continue;
        for (const auto& o : s.boxes)
          if (obb_overlap(b, o)) return say("the load's part " + p.part + " touches " + static_name(s));
      }
      for (std::size_t i = 0; i < placed.size(); ++i)
        if (!rigid_with_tool_[type][i] && obb_overlap(b, placed[i]))
          return say("the load's part " + p.part + " touches the robot's own link " + link_name(m, sh, i));
    }
  return true;
}

double World::lever(int type, const Load* load) const {
  double r = 0;
  if (load)
    for (const auto& p : load->parts)
      for (const auto& b : p.boxes) r = std::max(r, box_reach(b));
  return arm_lever_[type] + r;
}

double World::displacement(int type, const Config& a, const Config& b, const Load* load) const {
  double turn = std::abs(wrap(b.yaw - a.yaw));
  for (std::size_t k = 0; k < a.q.size(); ++k) turn += std::abs(b.q[k] - a.q[k]);
  return std::hypot(b.x - a.x, b.y - a.y) + lever(type, load) * turn + std::abs(b.opening - a.opening);
}

}  // namespace teamgrasp::motion
