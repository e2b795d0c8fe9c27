#include "validate/validate.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <tuple>

#include "formats/error.hpp"
#include "formats/input_file.hpp"
#include "formats/input_hash.hpp"
#include "validate/fcl_shapes.hpp"
#include "validate/robot.hpp"
#include "validate/scene.hpp"
#include "validate/wrench.hpp"

namespace teamgrasp::validate {

namespace {

using formats::Pose;

Obj object(const formats::Shape& s, const Pose& world) { return fcl_object(s, world); }

bool collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) { return fcl_collide(a, b); }

std::string fmt_pose(const Pose& p) {
  const auto v = formats::xyzrpy_from_pose(p);
  std::ostringstream os;
  os.precision(17);
  os << "[" << v[0] << ", " << v[1] << ", " << v[2] << ", " << v[3] << ", " << v[4] << ", " << v[5] << "]";
  return os.str();
}

// Per robot type: its kinematics, shapes and self-collision pairs from the
// URDF (validate/robot.hpp), and each finger shape's pad-forbidden part.
struct TypeGeometry {
  const formats::RobotModel* robot = nullptr;
  std::unique_ptr<UrdfRobot> urdf;
  std::vector<std::shared_ptr<fcl::CollisionGeometryd>> forbidden;  ///< per shape; null off the fingers or when empty
  std::vector<formats::TriangleMesh> forbidden_mesh;                ///< the same, as triangles (link frame)
  formats::GripperMeasure pads;  ///< the pads' size, for the torsion lever
};

std::string vec3(const Eigen::Vector3d& v) {
  std::ostringstream os;
  os.precision(4);
  os << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return os.str();
}

// The grasp-wrench check of one grasp holding `mass` kg (centre of mass
// com_world) with the tool at tool_world; "" when it holds or is not checked.
std::string wrench_violation(const formats::Problem& pb, const formats::RobotType& rt, const TypeGeometry& geo,
                             const formats::Part& part, const Pose& grasp_in_part, const Pose& tool_world, double width,
                             double mass, const Eigen::Vector3d& com_world) {
  if (!rt.grip_force || !(mass > 0)) return "";
  const double e = formats::torsion_lever(part, grasp_in_part, width, geo.pads);
  const WrenchVerdict v = check_wrench(tool_world, mass, com_world, width, pb.sampling.friction_coefficient, e, *rt.grip_force);
  if (v.holds) return "";
  std::ostringstream os;
  os.precision(4);
  os << "cannot hold its " << mass << " kg load with " << *rt.grip_force << " N per pad: the pads must supply "
     << vec3(v.force) << " N and " << vec3(v.torque) << " N m about the tool point (tool frame); it needs " << v.needed
     << " N per pad (margin " << *rt.grip_force - v.needed << " N)";
  return os.str();
}

// One input of a plan's operation under check: where it is, the plan's
// entry, and what its first checks found (robot type, grasped part).
struct InputAt {
  std::size_t o = 0, k = 0;         ///< operation, input
  const formats::PlanInput* in = nullptr;
  std::string where;                ///< "operation/input", for messages
  int type = -1, part = -1;
  Pose part_world = Pose::Identity();  ///< the grasped part in the world
};

// The checks of validate_plan on a plan that holds an assignment, in the
// order run() lists them; each violation named in the report, each check counted.
class Checker {
 public:
  Checker(const formats::Problem& pb, const formats::PlanFile& plan, const Options& a, Report& rep)
      : pb_(pb), plan_(plan), a_(a), rep_(rep) {}

  void run() {
    check_input_hash();
    // The plan's team is the problem's.
    check_unavailable_robots();
    check_team_size_and_use();
    check_excluded_values();
    check_team_robots();
    load_type_geometry();
    check_operation_count();
    load_environment();
    check_parts_clear_of_obstacles();
    check_operations();
    check_transfers();
    check_carrying();
    check_regrasp_steps();
    check_regrasp_count();
  }

 private:
  // (robot, assembly, from, to, through): a robot that keeps its grasp on an assembly.
  using Carry = std::tuple<int, std::string, std::string, std::string, std::vector<std::string>>;

  void violate(const std::string& s) { rep_.violations.push_back(s); }

  std::string team_name(int r) const {
    for (const auto& t : pb_.types)
      if (r >= t.first_index && r < t.first_index + t.count) return t.name + "_" + std::to_string(r - t.first_index);
    return "robot " + std::to_string(r);
  }

  int type_of(int r) const {
    for (std::size_t t = 0; t < pb_.types.size(); ++t)
      if (r >= pb_.types[t].first_index && r < pb_.types[t].first_index + pb_.types[t].count) return static_cast<int>(t);
    return -1;
  }

  // ---- the problem, the team and the changes -----------------------------------

  // The plan must come from this problem.
  void check_input_hash() {
    const std::string hash = formats::hex64(formats::input_hash(pb_, plan_.hash_parameters));
    ++rep_.checks;
    if (hash != plan_.input_hash)
      violate("input hash " + plan_.input_hash + " of the plan does not match the problem's " + hash +
              " (the problem, robot or meshes changed since the cache was made)");
  }

  // Robots the plan's changes made unavailable: problem robots, none used.
  void check_unavailable_robots() {
    for (const auto& u : plan_.changes.unavailable) {
      ++rep_.checks;
      bool known = false;
      for (int r = 0; r < pb_.robot_count; ++r) known = known || team_name(r) == u;
      if (!known) violate("changes: unavailable robot \"" + u + "\" is not in the problem's team");
      if (!unavailable_.insert(u).second) violate("changes: robot \"" + u + "\" is unavailable twice");
    }
  }

  void check_team_size_and_use() {
    ++rep_.checks;
    if (static_cast<int>(plan_.robots.size()) != pb_.robot_count - static_cast<int>(unavailable_.size()))
      violate("the plan's team has " + std::to_string(plan_.robots.size()) + " robots, the problem's " +
              std::to_string(pb_.robot_count) + (unavailable_.empty() ? "" : " less " + std::to_string(unavailable_.size()) + " unavailable"));
    for (const auto& r : plan_.robots)
      if (unavailable_.count(r.name)) violate("robot " + r.name + " is unavailable (changes) but in the plan's team");
    for (const auto& c : plan_.carrying)
      if (unavailable_.count(team_name(c.robot))) violate("carrying: " + team_name(c.robot) + " is unavailable (changes)");
  }

  // Values the changes exclude.
  void check_excluded_values() {
    std::set<std::pair<std::string, std::int64_t>> excluded(plan_.changes.excluded.begin(), plan_.changes.excluded.end());
    for (const auto& o : plan_.operations)
      for (const auto& in : o.inputs) {
        ++rep_.checks;
        if (excluded.count({in.variable, in.value}))
          violate(in.variable + ": value " + std::to_string(in.value) + " is excluded (changes)");
        if (unavailable_.count(team_name(in.robot))) violate(in.variable + ": robot " + team_name(in.robot) + " is unavailable (changes)");
      }
  }

  void check_team_robots() {
    for (const auto& r : plan_.robots) {
      ++rep_.checks;
      const int t = type_of(r.robot);
      if (t < 0 || pb_.types[t].name != r.type || r.name != team_name(r.robot))
        violate("robot " + std::to_string(r.robot) + " (\"" + r.name + "\", type \"" + r.type +
                "\") is not that robot of the problem's team (" + (t < 0 ? std::string("outside the team") : team_name(r.robot)) + ")");
    }
  }

  void check_operation_count() {
    if (plan_.operations.size() != pb_.operations.size())
      violate("the plan has " + std::to_string(plan_.operations.size()) + " operations, the problem " +
              std::to_string(pb_.operations.size()));
  }

  // ---- geometry ----------------------------------------------------------------

  // Per robot type: its URDF robot, pad size and each finger shape's pad-forbidden part.
  void load_type_geometry() {
    geo_.resize(pb_.types.size());
    for (std::size_t t = 0; t < pb_.types.size(); ++t) {
      geo_[t].robot = &pb_.types[t].model;
      geo_[t].urdf = std::make_unique<UrdfRobot>(pb_.types[t].model);
      geo_[t].pads = formats::measure_gripper(pb_.types[t].model);
      const auto& u = *geo_[t].urdf;
      for (std::size_t i = 0; i < u.shapes().size(); ++i) {
        std::shared_ptr<fcl::CollisionGeometryd> g;
        formats::TriangleMesh m;
        if (u.is_finger()[i] && u.closing()[i].squaredNorm() > 0) {
          m = pad_forbidden_mesh(u.shapes()[i].second, u.closing()[i], a_.pad_tolerance);
          if (!m.triangles.empty()) g = fcl_mesh(m);
        }
        geo_[t].forbidden.push_back(std::move(g));
        geo_[t].forbidden_mesh.push_back(std::move(m));
      }
    }
  }

  // The floor, the problem's boxes and OctoMap, and the obstacle boxes of the
  // plan's changes: the environment for the robots, and none of the changes'
  // boxes may touch an input's parts at its operation.
  void load_environment() { env_ = std::make_unique<Environment>(pb_, plan_.changes); }

  void check_parts_clear_of_obstacles() {
    for (std::size_t k = 0; k < env_->obstacles().size(); ++k)
      for (const auto& var : pb_.variables)
        for (const auto& placed : pb_.input_parts(var.operation, var.input))
          for (const auto& shape : pb_.parts[placed.part].shapes) {
            ++rep_.checks;
            if (collide(*object(shape, pb_.operations[var.operation].pose * placed.pose), *env_->obstacles()[k]))
              violate(var.name + ": part \"" + pb_.parts[placed.part].name + "\" touches obstacle box " + std::to_string(k) + " (changes)");
          }
  }

  // ---- the operations ----------------------------------------------------------

  // The operations both the plan and the problem have, in order; they record
  // (robot, part, grasp) per variable, for the transfer checks, and the
  // robots of each operation.
  void check_operations() {
    robots_at_.resize(pb_.operations.size());
    for (std::size_t o = 0; o < pb_.operations.size(); ++o) op_index_[pb_.operations[o].name] = static_cast<int>(o);
    for (std::size_t o = 0; o < pb_.operations.size() && o < plan_.operations.size(); ++o) check_operation(o);
  }

  void check_operation(std::size_t o) {
    const auto& op = pb_.operations[o];
    const auto& inputs = plan_.operations[o].inputs;
    ++rep_.checks;
    if (plan_.operations[o].name != op.name) violate("operation " + std::to_string(o) + " of the plan is \"" +
                                                     plan_.operations[o].name + "\", the problem's is \"" + op.name + "\"");
    if (inputs.size() != op.inputs.size()) {
      violate(op.name + ": the plan has " + std::to_string(inputs.size()) + " inputs, the problem " +
              std::to_string(op.inputs.size()));
      return;
    }
    std::vector<std::vector<Obj>> robot_objs(inputs.size());
    std::vector<int> input_type(inputs.size(), -1);
    for (std::size_t k = 0; k < inputs.size(); ++k) {
      InputAt at;
      at.o = o;
      at.k = k;
      at.in = &inputs[k];
      at.where = op.name + "/" + op.inputs[k];
      check_input(at, robot_objs[k], input_type[k]);
    }
    check_robots_apart(o, robot_objs, input_type);
  }

  // One input: its robot and grasp, and when its joints are all given, the
  // robot there; its shapes' collision objects go into robot_objs.
  void check_input(InputAt& at, std::vector<Obj>& robot_objs, int& input_type) {
    const auto& in = *at.in;
    at.type = check_input_robot(at);
    if (at.type < 0) return;
    input_type = at.type;
    if (!find_grasped_part(at)) return;
    ++rep_.checks;
    if (in.variable != at.where)
      violate(at.where + ": the plan names this input's variable \"" + in.variable + "\"");
    held_[at.where] = {in.robot, in.part, in.grasp};
    held_grasp_[at.where] = {in.grasp_pose, in.width};
    std::vector<double> q(geo_[at.type].robot->dof());
    const bool joints_ok = arm_joint_values(at, q);
    check_named_joints(at);
    check_opening_and_label(at);
    check_input_wrench(at);
    if (!joints_ok) return;
    check_robot_pose(at, q, robot_objs);
  }

  // The input's robot: in the team, in no other input of the operation, of
  // the type and name the plan says, able to hold the input's mass. Its type, or -1.
  int check_input_robot(const InputAt& at) {
    const auto& in = *at.in;
    const auto& op = pb_.operations[at.o];
    ++rep_.checks;
    const int type = type_of(in.robot);
    if (type < 0) {
      violate(at.where + ": robot index " + std::to_string(in.robot) + " outside the team");
      return -1;
    }
    auto& robots = robots_at_[at.o];
    ++rep_.checks;
    if (robots.count(in.robot))
      violate(op.name + ": robot " + team_name(in.robot) + " holds two inputs (" + robots[in.robot] + " and " +
              op.inputs[at.k] + ")");
    robots[in.robot] = op.inputs[at.k];
    ++rep_.checks;
    if (in.robot_type != pb_.types[type].name || (!in.robot_name.empty() && in.robot_name != team_name(in.robot)))
      violate(at.where + ": the plan says robot \"" + in.robot_name + "\" of type \"" + in.robot_type +
              "\", but team index " + std::to_string(in.robot) + " is " + team_name(in.robot) + " of type \"" +
              pb_.types[type].name + "\"");
    ++rep_.checks;
    const int o = static_cast<int>(at.o), k = static_cast<int>(at.k);
    if (!pb_.type_can_hold(type, o, k)) {
      std::ostringstream os;
      os << at.where << ": the input weighs " << pb_.input_mass(o, k) << " kg, over the payload of " << team_name(in.robot)
         << " (type \"" << pb_.types[type].name << "\", " << *pb_.types[type].payload << " kg)";
      violate(os.str());
    }
    return type;
  }

  // The grasped part is a part of the input; sets at.part and at.part_world.
  bool find_grasped_part(InputAt& at) {
    at.part = pb_.find_part(at.in->part);
    bool in_input = false;
    for (const auto& pp : pb_.input_parts(static_cast<int>(at.o), static_cast<int>(at.k)))
      if (pp.part == at.part) {
        at.part_world = pb_.operations[at.o].pose * pp.pose;
        in_input = true;
      }
    ++rep_.checks;
    if (!in_input) violate(at.where + ": grasps part \"" + at.in->part + "\", which is not part of this input");
    return in_input;
  }

  // The arm joints' values into q (the declared arm order); false when one is missing.
  bool arm_joint_values(const InputAt& at, std::vector<double>& q) {
    const auto& robot = *geo_[at.type].robot;
    const auto& joints = at.in->joints;
    bool joints_ok = true;
    for (int d = 0; d < robot.dof(); ++d) {
      const auto& name = robot.joints[robot.arm_joints[d]].name;
      auto it = std::find_if(joints.begin(), joints.end(), [&](const auto& j) { return j.first == name; });
      if (it == joints.end()) {
        violate(at.where + ": no value for joint \"" + name + "\" of type \"" + pb_.types[at.type].name + "\"");
        joints_ok = false;
      } else {
        q[d] = it->second;
      }
    }
    return joints_ok;
  }

  // Every joint named is an arm joint of the type, once (a finger joint
  // comes from the opening, not from the joints).
  void check_named_joints(const InputAt& at) {
    const auto& robot = *geo_[at.type].robot;
    std::set<std::string> seen;
    for (const auto& [name, value] : at.in->joints) {
      ++rep_.checks;
      if (!seen.insert(name).second) violate(at.where + ": joint \"" + name + "\" is given twice");
      bool arm = false;
      for (int d = 0; d < robot.dof(); ++d) arm = arm || robot.joints[robot.arm_joints[d]].name == name;
      if (arm) continue;
      bool finger = false;
      for (int f : robot.finger_joints) finger = finger || robot.joints[f].name == name;
      violate(at.where + ": joint \"" + name + "\" is " +
              (finger ? std::string("a finger joint (set by the opening)") : robot.find_joint(name) >= 0 ? "not an arm joint" : "not a joint") +
              " of type \"" + pb_.types[at.type].name + "\"");
    }
  }

  void check_opening_and_label(const InputAt& at) {
    const auto& in = *at.in;
    const auto& op = pb_.operations[at.o];
    // The opening is the grasp's jaw width (formats/README.md, "Plan file").
    ++rep_.checks;
    if (std::abs(in.width - in.opening) > 1e-9)
      violate(at.where + ": width " + std::to_string(in.width) + " and opening " + std::to_string(in.opening) +
              " differ (the opening is the grasp's jaw width)");
    ++rep_.checks;
    if (in.input != op.inputs[at.k])
      violate(at.where + ": the plan's input " + std::to_string(at.k) + " of " + op.name + " is labelled \"" + in.input + "\"");
  }

  // The grasp holds what it carries here (formats/README.md, "Grasp wrench").
  void check_input_wrench(const InputAt& at) {
    const auto& in = *at.in;
    const int o = static_cast<int>(at.o), k = static_cast<int>(at.k);
    ++rep_.checks;
    const std::string w = wrench_violation(pb_, pb_.types[at.type], geo_[at.type], pb_.parts[at.part], in.grasp_pose,
                                           at.part_world * in.grasp_pose, in.width, pb_.input_mass(o, k),
                                           pb_.operations[at.o].pose * pb_.input_center_of_mass(o, k));
    if (!w.empty()) violate(at.where + ": the grasp on \"" + in.part + "\" " + w);
  }

  // The robot at its base pose with arm joints q: the grasp, the limits,
  // the opening, then its geometry (its collision objects into robot_objs).
  void check_robot_pose(const InputAt& at, const std::vector<double>& q, std::vector<Obj>& robot_objs) {
    const auto& in = *at.in;
    const auto& robot = *geo_[at.type].robot;
    const UrdfRobot& urdf = *geo_[at.type].urdf;
    const double x = in.base[0], y = in.base[1], yaw = in.base[2];
    // Reaches the grasp.
    const auto T = urdf.link_poses(x, y, yaw, q.data(), in.opening);
    const Pose target = at.part_world * in.grasp_pose, got = urdf.tool(T);
    const double pe = (target.translation() - got.translation()).norm();
    const double re = Eigen::AngleAxisd(target.linear().transpose() * got.linear()).angle();
    ++rep_.checks;
    if (pe > a_.position_tolerance || re > a_.rotation_tolerance)
      violate(at.where + ": the tool is " + std::to_string(pe) + " m / " + std::to_string(re) + " rad from its grasp; target " +
              fmt_pose(target) + ", reached " + fmt_pose(got));
    ++rep_.checks;
    if (!robot.within_limits(q.data(), 1e-9)) violate(at.where + ": joints outside their limits");
    ++rep_.checks;
    if (in.opening < robot.opening_min - 1e-9 || in.opening > robot.opening_max + 1e-9)
      violate(at.where + ": gripper opening " + std::to_string(in.opening) + " outside the range of type \"" +
              pb_.types[at.type].name + "\"");
    // Geometry of this robot.
    for (const auto& [l, s] : urdf.shapes()) robot_objs.push_back(object(s, T[l]));
    check_self_collision(at, robot_objs);
    check_robot_clear_of_parts(at, T, robot_objs);
    check_robot_clear_of_environment(at, robot_objs);
  }

  // Self-collision (the pairs of UrdfRobot::self_pairs).
  void check_self_collision(const InputAt& at, const std::vector<Obj>& robot_objs) {
    const UrdfRobot& urdf = *geo_[at.type].urdf;
    const auto& rshape = urdf.shapes();
    const auto& names = urdf.link_names();
    for (const auto& [i, j] : urdf.self_pairs()) {
      ++rep_.checks;
      if (collide(*robot_objs[i], *robot_objs[j]))
        violate(at.where + ": self-collision between " + names[rshape[i].first] + " and " + names[rshape[j].first]);
    }
  }

  // Parts of the operation; against the grasped part a finger counts only
  // beyond pad_tolerance behind its inner face (the pad rule).
  void check_robot_clear_of_parts(const InputAt& at, const std::vector<Pose>& T, const std::vector<Obj>& robot_objs) {
    const auto& op = pb_.operations[at.o];
    const UrdfRobot& urdf = *geo_[at.type].urdf;
    const auto& rshape = urdf.shapes();
    const auto& names = urdf.link_names();
    for (const auto& pp : pb_.output_parts(static_cast<int>(at.o)))
      for (const auto& s : pb_.parts[pp.part].shapes) {
        const Obj po = object(s, op.pose * pp.pose);
        for (std::size_t i = 0; i < rshape.size(); ++i) {
          ++rep_.checks;
          const bool finger = urdf.is_finger()[i] && pp.part == at.part;
          const bool hit = finger ? finger_hits_part(at, i, T[rshape[i].first], pp, s, *po) : collide(*robot_objs[i], *po);
          if (hit)
            violate(at.where + ": " + names[rshape[i].first] + " collides with part \"" + pb_.parts[pp.part].name + "\"" +
                    (finger ? " beyond the finger pads" : ""));
        }
      }
  }

  // Whether the pad-forbidden part of finger shape i (its link at `link`)
  // touches shape s of placed part pp (object po).
  bool finger_hits_part(const InputAt& at, std::size_t i, const Pose& link, const formats::PlacedPart& pp,
                        const formats::Shape& s, const fcl::CollisionObjectd& po) const {
    const auto& g = geo_[at.type].forbidden[i];
    if (!g) return false;
    const fcl::CollisionObjectd fo(g, fcl::Transform3d(link.matrix()));
    bool hit = collide(fo, po);
    // Mesh against mesh, FCL finds crossing surfaces only: one wholly
    // inside the other is found by a point of it.
    const auto& fm = geo_[at.type].forbidden_mesh[i];
    if (!hit && s.kind == formats::Shape::Kind::Mesh && !fm.vertices.empty()) {
      const Pose part_pose = pb_.operations[at.o].pose * pp.pose * s.pose;
      hit = inside_mesh(part_pose.inverse() * (link * fm.vertices[0]), *s.mesh) ||
            inside_mesh(link.inverse() * (part_pose * s.mesh->vertices.at(0)), fm);
    }
    return hit;
  }

  // Environment: the floor (links not rigid with the base) and boxes.
  void check_robot_clear_of_environment(const InputAt& at, const std::vector<Obj>& robot_objs) {
    const UrdfRobot& urdf = *geo_[at.type].urdf;
    const auto& rshape = urdf.shapes();
    const auto& names = urdf.link_names();
    for (std::size_t i = 0; i < rshape.size(); ++i) {
      ++rep_.checks;
      if (env_->has_floor() && !urdf.on_base()[i] && collide(*robot_objs[i], env_->floor()))
        violate(at.where + ": " + names[rshape[i].first] + " touches the floor");
      for (const auto& e : env_->boxes())
        if (collide(*robot_objs[i], *e)) violate(at.where + ": " + names[rshape[i].first] + " hits an obstacle");
      if (env_->hits_octree(*robot_objs[i]))
        violate(at.where + ": " + names[rshape[i].first] + " hits an obstacle of the OctoMap");
    }
  }

  // Robot against robot.
  void check_robots_apart(std::size_t o, const std::vector<std::vector<Obj>>& robot_objs, const std::vector<int>& input_type) {
    const auto& op = pb_.operations[o];
    for (std::size_t k1 = 0; k1 < robot_objs.size(); ++k1)
      for (std::size_t k2 = k1 + 1; k2 < robot_objs.size(); ++k2) {
        if (input_type[k1] < 0 || input_type[k2] < 0) continue;
        const auto& g1 = geo_[input_type[k1]];
        const auto& g2 = geo_[input_type[k2]];
        bool hit = false;
        for (std::size_t i = 0; i < robot_objs[k1].size() && !hit; ++i)
          for (std::size_t j = 0; j < robot_objs[k2].size() && !hit; ++j) {
            ++rep_.checks;
            hit = collide(*robot_objs[k1][i], *robot_objs[k2][j]);
            if (hit)
              violate(op.name + ": the robots of " + op.inputs[k1] + " and " + op.inputs[k2] + " collide (" +
                      g1.urdf->link_names()[g1.urdf->shapes()[i].first] + " / " +
                      g2.urdf->link_names()[g2.urdf->shapes()[j].first] + ")");
          }
      }
  }

  // ---- transfers, carrying and regrasps ----------------------------------------

  // Transfers keep part, grasp, robot and type; a carrying robot takes part
  // in no operation between its producer and its consumer.
  void check_transfers() {
    for (const auto& t : plan_.transfers) check_transfer(t);
  }

  void check_transfer(const formats::PlanTransfer& t) {
    ++rep_.checks;
    if (!consumers_.insert(t.consumer).second) {
      violate("transfer into " + t.consumer + " listed twice (at most one robot keeps its grasp into an input)");
      return;
    }
    if (!held_.count(t.source) || !held_.count(t.consumer)) {
      violate("transfer " + t.source + " -> " + t.consumer + ": unknown variable");
      return;
    }
    check_transfer_keeps_hold(t);
    const auto fo = op_index_.find(t.from_operation), to = op_index_.find(t.to_operation);
    // Variables are named "operation/input"; operation names may hold '/'.
    const bool src_ok = t.source.rfind(t.from_operation + "/", 0) == 0, dst_ok = t.consumer.rfind(t.to_operation + "/", 0) == 0;
    ++rep_.checks;
    if (fo == op_index_.end() || to == op_index_.end() || !src_ok || !dst_ok) {
      violate("transfer " + t.source + " -> " + t.consumer + ": from/to operations do not match its variables");
      return;
    }
    check_transfer_feeds(t, fo->second, to->second);
    const int r1 = std::get<0>(held_.at(t.source));
    const std::vector<std::string> through = check_carrier_idle(t, r1, fo->second, to->second);
    carries_.emplace_back(r1, pb_.operations[fo->second].output, t.from_operation, t.to_operation, through);
    check_carrier_wrench(t, r1, fo->second);
  }

  // The source's and the consumer's robot, part and grasp, and the transfer's own fields.
  void check_transfer_keeps_hold(const formats::PlanTransfer& t) {
    const auto& [r1, p1, g1] = held_.at(t.source);
    const auto& [r2, p2, g2] = held_.at(t.consumer);
    if (p1 != p2 || g1 != g2)
      violate("transfer " + t.source + " -> " + t.consumer + ": the grasp changes (" + p1 + "#" + std::to_string(g1) +
              " vs " + p2 + "#" + std::to_string(g2) + ")");
    if (r1 != r2)
      violate("transfer " + t.source + " -> " + t.consumer + ": the robot changes (" + team_name(r1) + " vs " +
              team_name(r2) + ")");
    if (type_of(r1) != type_of(r2))
      violate("transfer " + t.source + " -> " + t.consumer + ": the robot type changes");
    ++rep_.checks;
    if (t.robot != r1 || t.robot_name != team_name(r1) || t.part != p1 || t.grasp != g1)
      violate("transfer " + t.source + " -> " + t.consumer + ": its robot, part or grasp fields (" + t.robot_name + ", " +
              t.part + "#" + std::to_string(t.grasp) + ") are not those of its source input (" + team_name(r1) + ", " +
              p1 + "#" + std::to_string(g1) + ")");
  }

  // The assembly is the producer's output, and the consumer consumes it.
  void check_transfer_feeds(const formats::PlanTransfer& t, int from, int to) {
    ++rep_.checks;
    if (t.assembly != pb_.operations[from].output)
      violate("transfer " + t.source + " -> " + t.consumer + ": the assembly is " + pb_.operations[from].output +
              ", not " + t.assembly);
    // The consumer must consume the producer's output.
    bool feeds = false;
    for (const auto& tr : pb_.transfers)
      feeds = feeds || (tr.producer == from && tr.consumer == to &&
                        pb_.operations[tr.consumer].name + "/" + pb_.operations[tr.consumer].inputs[tr.consumer_input] == t.consumer);
    ++rep_.checks;
    if (!feeds) violate("transfer " + t.source + " -> " + t.consumer + ": that input is not the output of " + t.from_operation);
  }

  // The carrier r holds nothing else in the operations between from and to; those operations.
  std::vector<std::string> check_carrier_idle(const formats::PlanTransfer& t, int r, int from, int to) {
    std::vector<std::string> through;
    for (int o = from + 1; o < to; ++o) {
      through.push_back(pb_.operations[o].name);
      ++rep_.checks;
      auto it = robots_at_[o].find(r);
      if (it != robots_at_[o].end())
        violate("robot " + team_name(r) + " carries " + t.assembly + " from " + t.from_operation + " to " +
                t.to_operation + " but holds " + it->second + " in " + pb_.operations[o].name + " between them");
    }
    return through;
  }

  // The carrier r holds the output alone at the producer p's pose after the fastening.
  void check_carrier_wrench(const formats::PlanTransfer& t, int r, int p) {
    const int ty = type_of(r);
    if (ty < 0) return;
    const std::string& p1 = std::get<1>(held_.at(t.source));
    const int part = pb_.find_part(p1);
    for (const auto& pp : pb_.output_parts(p))
      if (pp.part == part) {
        ++rep_.checks;
        const auto& [grasp, width] = held_grasp_.at(t.source);
        const std::string w =
            wrench_violation(pb_, pb_.types[ty], geo_[ty], pb_.parts[part], grasp, pb_.operations[p].pose * pp.pose * grasp, width,
                             pb_.output_mass(p), pb_.operations[p].pose * pb_.output_center_of_mass(p));
        if (!w.empty())
          violate("transfer " + t.source + " -> " + t.consumer + ": the carrier's grasp on \"" + p1 + "\", holding " +
                  t.assembly + " alone at " + t.from_operation + ", " + w);
      }
  }

  // The carrying list states exactly what the transfers imply.
  void check_carrying() {
    std::vector<Carry> listed;
    for (const auto& c : plan_.carrying) {
      const Carry k{c.robot, c.assembly, c.from_operation, c.to_operation, c.through};
      ++rep_.checks;
      if (std::find(listed.begin(), listed.end(), k) != listed.end()) violate("carrying: " + c.robot_name + " listed twice");
      listed.push_back(k);
      if (c.robot_name != team_name(c.robot))
        violate("carrying: robot " + std::to_string(c.robot) + " is " + team_name(c.robot) + ", not " + c.robot_name);
      if (std::find(carries_.begin(), carries_.end(), k) == carries_.end())
        violate("carrying: " + team_name(c.robot) + " holding " + c.assembly + " from " + c.from_operation + " to " +
                c.to_operation + " (through " + std::to_string(c.through.size()) +
                " operations) is not what a transfer of the plan implies");
    }
    for (const auto& c : carries_) {
      ++rep_.checks;
      if (std::find(listed.begin(), listed.end(), c) == listed.end())
        violate("carrying: the plan does not say that " + team_name(std::get<0>(c)) + " holds its assembly from " +
                std::get<2>(c) + " to " + std::get<3>(c));
    }
  }

  using RegraspKey = std::tuple<std::string, std::string, std::string>;  // assembly, from, to

  // The regrasp steps: one entry per consumed output that no transfer
  // keeps, none for one that a transfer keeps; a feasible sequence goes
  // from the producer's grasp to the consumer's, each pick the next release.
  void check_regrasp_steps() {
    std::map<RegraspKey, int> expected;  // -> entries seen
    for (const auto& t : pb_.transfers) {
      const auto& cons = pb_.operations[t.consumer];
      const std::string consumer = cons.name + "/" + cons.inputs[t.consumer_input];
      if (!consumers_.count(consumer)) expected[{pb_.operations[t.producer].output, pb_.operations[t.producer].name, cons.name}] = 0;
    }
    for (const auto& rg : plan_.regrasp_steps) check_regrasp_entry(rg, expected);
    for (const auto& [key, n] : expected) {
      ++rep_.checks;
      if (n == 0)
        violate("regrasp_steps: no entry for " + std::get<0>(key) + " from " + std::get<1>(key) + " to " + std::get<2>(key) +
                ", which no transfer keeps");
    }
  }

  void check_regrasp_entry(const formats::PlanRegrasp& rg, std::map<RegraspKey, int>& expected) {
    ++rep_.checks;
    const auto key = std::make_tuple(rg.assembly, rg.from_operation, rg.to_operation);
    const auto it = expected.find(key);
    if (it == expected.end()) {
      violate("regrasp_steps: " + rg.assembly + " from " + rg.from_operation + " to " + rg.to_operation +
              " is no regrasp of this plan (a transfer keeps it, or no such output)");
      return;
    }
    if (++it->second > 1) violate("regrasp_steps: " + rg.assembly + " from " + rg.from_operation + " listed twice");
    if (!rg.feasible) return;
    std::int64_t at = rg.from_grasp;
    for (const auto& st : rg.steps) {
      if (st.release_grasp != at)
        violate("regrasp_steps: " + rg.assembly + ": a set-down releases grasp " + std::to_string(st.release_grasp) +
                ", the robot holds grasp " + std::to_string(at));
      at = st.pick_grasp;
    }
    if (at != rg.to_grasp)
      violate("regrasp_steps: " + rg.assembly + ": the set-downs end at grasp " + std::to_string(at) + ", not at " +
              std::to_string(rg.to_grasp));
    if (team_name(rg.robot_before).rfind("robot ", 0) == 0 || team_name(rg.robot_after).rfind("robot ", 0) == 0)
      violate("regrasp_steps: " + rg.assembly + ": a robot outside the team");
  }

  void check_regrasp_count() {
    ++rep_.checks;
    if (plan_.regrasps != static_cast<int>(pb_.transfers.size() - consumers_.size()))
      violate("the plan counts " + std::to_string(plan_.regrasps) + " regrasps, its transfers leave " +
              std::to_string(pb_.transfers.size() - consumers_.size()));
  }

  const formats::Problem& pb_;
  const formats::PlanFile& plan_;
  const Options& a_;
  Report& rep_;
  std::set<std::string> unavailable_;  ///< robot names (changes)
  std::vector<TypeGeometry> geo_;      ///< per robot type
  std::unique_ptr<Environment> env_;
  std::map<std::string, std::tuple<int, std::string, long long>> held_;  ///< per variable: robot, part, grasp
  std::map<std::string, std::pair<Pose, double>> held_grasp_;            ///< per variable: grasp pose in the part, width
  std::map<std::string, int> op_index_;
  std::vector<std::map<int, std::string>> robots_at_;  ///< per operation: robot -> the input it holds
  std::set<std::string> consumers_;                    ///< the inputs a transfer keeps a grasp into
  std::vector<Carry> carries_;                         ///< what the transfers imply
};

}  // namespace

Report validate_plan(const formats::Problem& pb, const formats::PlanFile& plan, const Options& a) {
  Report rep;
  if (!plan.has_plan)
    rep.violations.push_back("the plan holds no assignment (status " + plan.status + ")");
  else
    Checker(pb, plan, a, rep).run();
  std::size_t real = 0;
  for (const auto& v : rep.violations) real += v.rfind("note:", 0) != 0;
  rep.valid = real == 0;
  return rep;
}

}  // namespace teamgrasp::validate
