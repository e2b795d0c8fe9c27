#include "validate/validate.hpp"

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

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
#include "validate/wrench.hpp"

namespace teamgrasp::validate {

namespace {

using formats::Pose;
using Obj = std::unique_ptr<fcl::CollisionObjectd>;

Obj object(const formats::Shape& s, const Pose& world) { return fcl_object(s, world); }

bool collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) { return fcl_collide(a, b); }

// Whether p lies inside the closed mesh (ray parity along a fixed, oblique direction).
bool inside_mesh(const Eigen::Vector3d& p, const formats::TriangleMesh& m) {
  const Eigen::Vector3d d = Eigen::Vector3d(0.5773, 0.5774, 0.5775).normalized();
  int crossings = 0;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d& a = m.vertices[t[0]];
    const Eigen::Vector3d e1 = m.vertices[t[1]] - a, e2 = m.vertices[t[2]] - a;
    const Eigen::Vector3d h = d.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-18) continue;
    const Eigen::Vector3d s = p - a;
    const double u = s.dot(h) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    if (e2.dot(q) / det > 0) ++crossings;
  }
  return crossings % 2 == 1;
}

// The OctoMap file, read again (checked first as the problem loader checks it).
std::unique_ptr<octomap::OcTree> read_octree(const std::string& path) {
  formats::check_octomap_file(path);
  if (path.size() > 3 && path.substr(path.size() - 3) == ".bt") {
    auto tree = std::make_unique<octomap::OcTree>(0.1);
    if (!tree->readBinary(path)) throw formats::InputError(path, "", "cannot read OctoMap binary file");
    return tree;
  }
  std::unique_ptr<octomap::AbstractOcTree> t(octomap::AbstractOcTree::read(path));
  auto* ot = dynamic_cast<octomap::OcTree*>(t.get());
  if (!ot) throw formats::InputError(path, "", "not an OcTree OctoMap file");
  t.release();
  return std::unique_ptr<octomap::OcTree>(ot);
}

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

}  // namespace

Report validate_plan(const formats::Problem& pb, const formats::PlanFile& plan, const Options& a) {
  Report rep;
  std::vector<std::string>& violations = rep.violations;
  std::size_t& checks = rep.checks;
  auto violate = [&](const std::string& s) { violations.push_back(s); };
  auto team_name = [&](int r) -> std::string {
    for (const auto& t : pb.types)
      if (r >= t.first_index && r < t.first_index + t.count) return t.name + "_" + std::to_string(r - t.first_index);
    return "robot " + std::to_string(r);
  };
  auto type_of = [&](int r) {
    for (std::size_t t = 0; t < pb.types.size(); ++t)
      if (r >= pb.types[t].first_index && r < pb.types[t].first_index + pb.types[t].count) return static_cast<int>(t);
    return -1;
  };

  if (!plan.has_plan) {
    violate("the plan holds no assignment (status " + plan.status + ")");
  } else {
    // The plan must come from this problem.
    const std::string hash = formats::hex64(formats::input_hash(pb, plan.hash_parameters));
    ++checks;
    if (hash != plan.input_hash)
      violate("input hash " + plan.input_hash + " of the plan does not match the problem's " + hash +
              " (the problem, robot or meshes changed since the cache was made)");
    // The plan's team is the problem's.
    // Robots the plan's changes made unavailable: problem robots, none used.
    std::set<std::string> unavailable;
    for (const auto& u : plan.changes.unavailable) {
      ++checks;
      bool known = false;
      for (int r = 0; r < pb.robot_count; ++r) known = known || team_name(r) == u;
      if (!known) violate("changes: unavailable robot \"" + u + "\" is not in the problem's team");
      if (!unavailable.insert(u).second) violate("changes: robot \"" + u + "\" is unavailable twice");
    }
    ++checks;
    if (static_cast<int>(plan.robots.size()) != pb.robot_count - static_cast<int>(unavailable.size()))
      violate("the plan's team has " + std::to_string(plan.robots.size()) + " robots, the problem's " +
              std::to_string(pb.robot_count) + (unavailable.empty() ? "" : " less " + std::to_string(unavailable.size()) + " unavailable"));
    for (const auto& r : plan.robots)
      if (unavailable.count(r.name)) violate("robot " + r.name + " is unavailable (changes) but in the plan's team");
    for (const auto& c : plan.carrying)
      if (unavailable.count(team_name(c.robot))) violate("carrying: " + team_name(c.robot) + " is unavailable (changes)");
    // Values the changes exclude.
    std::set<std::pair<std::string, std::int64_t>> excluded(plan.changes.excluded.begin(), plan.changes.excluded.end());
    for (const auto& o : plan.operations)
      for (const auto& in : o.inputs) {
        ++checks;
        if (excluded.count({in.variable, in.value}))
          violate(in.variable + ": value " + std::to_string(in.value) + " is excluded (changes)");
        if (unavailable.count(team_name(in.robot))) violate(in.variable + ": robot " + team_name(in.robot) + " is unavailable (changes)");
      }
    for (const auto& r : plan.robots) {
      ++checks;
      const int t = type_of(r.robot);
      if (t < 0 || pb.types[t].name != r.type || r.name != team_name(r.robot))
        violate("robot " + std::to_string(r.robot) + " (\"" + r.name + "\", type \"" + r.type +
                "\") is not that robot of the problem's team (" + (t < 0 ? std::string("outside the team") : team_name(r.robot)) + ")");
    }
    std::vector<TypeGeometry> geo(pb.types.size());
    for (std::size_t t = 0; t < pb.types.size(); ++t) {
      geo[t].robot = &pb.types[t].model;
      geo[t].urdf = std::make_unique<UrdfRobot>(pb.types[t].model);
      geo[t].pads = formats::measure_gripper(pb.types[t].model);
      const auto& u = *geo[t].urdf;
      for (std::size_t i = 0; i < u.shapes().size(); ++i) {
        std::shared_ptr<fcl::CollisionGeometryd> g;
        formats::TriangleMesh m;
        if (u.is_finger()[i] && u.closing()[i].squaredNorm() > 0) {
          m = pad_forbidden_mesh(u.shapes()[i].second, u.closing()[i], a.pad_tolerance);
          if (!m.triangles.empty()) g = fcl_mesh(m);
        }
        geo[t].forbidden.push_back(std::move(g));
        geo[t].forbidden_mesh.push_back(std::move(m));
      }
    }
    if (plan.operations.size() != pb.operations.size())
      violate("the plan has " + std::to_string(plan.operations.size()) + " operations, the problem " +
              std::to_string(pb.operations.size()));
    const formats::Shape floor = formats::Shape::box({1e3, 1e3, 1}, formats::pose_from_xyzrpy({0, 0, -0.5, 0, 0, 0}));
    const Obj floor_obj = object(floor, Pose::Identity());
    std::vector<Obj> env_objs;
    for (const auto& b : pb.environment.boxes) env_objs.push_back(object(b, Pose::Identity()));
    // The obstacle boxes of the plan's changes: the environment for the
    // robots, and none may touch an input's parts at its operation.
    std::vector<Obj> obstacle_objs;
    for (const auto& b : plan.changes.obstacles) {
      const formats::Shape box = formats::Shape::box({b.size[0], b.size[1], b.size[2]}, formats::pose_from_xyzrpy(b.pose));
      env_objs.push_back(object(box, Pose::Identity()));
      obstacle_objs.push_back(object(box, Pose::Identity()));
    }
    for (std::size_t k = 0; k < obstacle_objs.size(); ++k)
      for (const auto& var : pb.variables)
        for (const auto& placed : pb.input_parts(var.operation, var.input))
          for (const auto& shape : pb.parts[placed.part].shapes) {
            ++checks;
            if (collide(*object(shape, pb.operations[var.operation].pose * placed.pose), *obstacle_objs[k]))
              violate(var.name + ": part \"" + pb.parts[placed.part].name + "\" touches obstacle box " + std::to_string(k) + " (changes)");
          }
    // The OctoMap file's occupied voxels, tested as FCL boxes (the file is
    // read again; the precompute's occupancy tree is not used).
    std::unique_ptr<octomap::OcTree> octree;
    if (!pb.environment.octomap_path.empty()) octree = read_octree(pb.environment.octomap_path);
    auto hits_octree = [&](fcl::CollisionObjectd& obj) {
      if (!octree) return false;
      obj.computeAABB();
      const auto& box = obj.getAABB();
      const octomap::point3d lo(box.min_.x(), box.min_.y(), box.min_.z()), hi(box.max_.x(), box.max_.y(), box.max_.z());
      for (auto it = octree->begin_leafs_bbx(lo, hi), end = octree->end_leafs_bbx(); it != end; ++it) {
        if (!octree->isNodeOccupied(*it)) continue;
        const double s = it.getSize();
        const auto c = it.getCoordinate();
        const Obj voxel = object(formats::Shape::box({s, s, s}, formats::pose_from_xyzrpy({c.x(), c.y(), c.z(), 0, 0, 0})),
                                 Pose::Identity());
        if (collide(obj, *voxel)) return true;
      }
      return false;
    };
    // (robot, part, grasp) per variable, for the transfer checks; the robots
    // of each operation.
    std::map<std::string, std::tuple<int, std::string, long long>> held;
    std::map<std::string, std::pair<Pose, double>> held_grasp;  // grasp pose in the part, width
    std::map<std::string, int> op_index;
    std::vector<std::map<int, std::string>> robots_at(pb.operations.size());
    for (std::size_t o = 0; o < pb.operations.size(); ++o) op_index[pb.operations[o].name] = static_cast<int>(o);
    for (std::size_t o = 0; o < pb.operations.size() && o < plan.operations.size(); ++o) {
      const auto& op = pb.operations[o];
      const auto& inputs = plan.operations[o].inputs;
      ++checks;
      if (plan.operations[o].name != op.name) violate("operation " + std::to_string(o) + " of the plan is \"" +
                                                      plan.operations[o].name + "\", the problem's is \"" + op.name + "\"");
      if (inputs.size() != op.inputs.size()) {
        violate(op.name + ": the plan has " + std::to_string(inputs.size()) + " inputs, the problem " +
                std::to_string(op.inputs.size()));
        continue;
      }
      std::vector<std::vector<Obj>> robot_objs(inputs.size());
      std::vector<int> input_type(inputs.size(), -1);
      for (std::size_t k = 0; k < inputs.size(); ++k) {
        const auto& in = inputs[k];
        const std::string where = op.name + "/" + op.inputs[k];
        ++checks;
        const int type = type_of(in.robot);
        if (type < 0) {
          violate(where + ": robot index " + std::to_string(in.robot) + " outside the team");
          continue;
        }
        ++checks;
        if (robots_at[o].count(in.robot))
          violate(op.name + ": robot " + team_name(in.robot) + " holds two inputs (" + robots_at[o][in.robot] + " and " +
                  op.inputs[k] + ")");
        robots_at[o][in.robot] = op.inputs[k];
        ++checks;
        if (in.robot_type != pb.types[type].name || (!in.robot_name.empty() && in.robot_name != team_name(in.robot)))
          violate(where + ": the plan says robot \"" + in.robot_name + "\" of type \"" + in.robot_type +
                  "\", but team index " + std::to_string(in.robot) + " is " + team_name(in.robot) + " of type \"" +
                  pb.types[type].name + "\"");
        ++checks;
        if (!pb.type_can_hold(type, static_cast<int>(o), static_cast<int>(k))) {
          std::ostringstream os;
          os << where << ": the input weighs " << pb.input_mass(static_cast<int>(o), static_cast<int>(k))
             << " kg, over the payload of " << team_name(in.robot) << " (type \"" << pb.types[type].name << "\", "
             << *pb.types[type].payload << " kg)";
          violate(os.str());
        }
        input_type[k] = type;
        const auto& robot = *geo[type].robot;
        const UrdfRobot& urdf = *geo[type].urdf;
        const auto& rshape = urdf.shapes();
        const auto& names = urdf.link_names();
        const int part = pb.find_part(in.part);
        Pose part_world = Pose::Identity();
        bool in_input = false;
        for (const auto& pp : pb.input_parts(static_cast<int>(o), static_cast<int>(k)))
          if (pp.part == part) {
            part_world = op.pose * pp.pose;
            in_input = true;
          }
        ++checks;
        if (!in_input) {
          violate(where + ": grasps part \"" + in.part + "\", which is not part of this input");
          continue;
        }
        ++checks;
        if (in.variable != where)
          violate(where + ": the plan names this input's variable \"" + in.variable + "\"");
        held[where] = {in.robot, in.part, in.grasp};
        held_grasp[where] = {in.grasp_pose, in.width};
        std::vector<double> q(robot.dof());
        bool joints_ok = true;
        for (int d = 0; d < robot.dof(); ++d) {
          const auto& name = robot.joints[robot.arm_joints[d]].name;
          auto it = std::find_if(in.joints.begin(), in.joints.end(), [&](const auto& j) { return j.first == name; });
          if (it == in.joints.end()) {
            violate(where + ": no value for joint \"" + name + "\" of type \"" + pb.types[type].name + "\"");
            joints_ok = false;
          } else {
            q[d] = it->second;
          }
        }
        // Every joint named is an arm joint of the type, once (a finger
        // joint comes from the opening, not from the joints).
        {
          std::set<std::string> seen;
          for (const auto& [name, value] : in.joints) {
            ++checks;
            if (!seen.insert(name).second) violate(where + ": joint \"" + name + "\" is given twice");
            bool arm = false;
            for (int d = 0; d < robot.dof(); ++d) arm = arm || robot.joints[robot.arm_joints[d]].name == name;
            if (arm) continue;
            bool finger = false;
            for (int f : robot.finger_joints) finger = finger || robot.joints[f].name == name;
            violate(where + ": joint \"" + name + "\" is " +
                    (finger ? std::string("a finger joint (set by the opening)") : robot.find_joint(name) >= 0 ? "not an arm joint" : "not a joint") +
                    " of type \"" + pb.types[type].name + "\"");
          }
        }
        // The opening is the grasp's jaw width (formats/README.md, "Plan file").
        ++checks;
        if (std::abs(in.width - in.opening) > 1e-9)
          violate(where + ": width " + std::to_string(in.width) + " and opening " + std::to_string(in.opening) +
                  " differ (the opening is the grasp's jaw width)");
        ++checks;
        if (in.input != op.inputs[k])
          violate(where + ": the plan's input " + std::to_string(k) + " of " + op.name + " is labelled \"" + in.input + "\"");
        // The grasp holds what it carries here (formats/README.md, "Grasp wrench").
        {
          ++checks;
          const std::string w = wrench_violation(pb, pb.types[type], geo[type], pb.parts[part], in.grasp_pose,
                                                 part_world * in.grasp_pose, in.width, pb.input_mass(static_cast<int>(o), static_cast<int>(k)),
                                                 op.pose * pb.input_center_of_mass(static_cast<int>(o), static_cast<int>(k)));
          if (!w.empty()) violate(where + ": the grasp on \"" + in.part + "\" " + w);
        }
        if (!joints_ok) continue;
        const double x = in.base[0], y = in.base[1], yaw = in.base[2];
        // Reaches the grasp.
        const auto T = urdf.link_poses(x, y, yaw, q.data(), in.opening);
        const Pose target = part_world * in.grasp_pose, got = urdf.tool(T);
        const double pe = (target.translation() - got.translation()).norm();
        const double re = Eigen::AngleAxisd(target.linear().transpose() * got.linear()).angle();
        ++checks;
        if (pe > a.position_tolerance || re > a.rotation_tolerance)
          violate(where + ": the tool is " + std::to_string(pe) + " m / " + std::to_string(re) + " rad from its grasp; target " +
                  fmt_pose(target) + ", reached " + fmt_pose(got));
        ++checks;
        if (!robot.within_limits(q.data(), 1e-9)) violate(where + ": joints outside their limits");
        ++checks;
        if (in.opening < robot.opening_min - 1e-9 || in.opening > robot.opening_max + 1e-9)
          violate(where + ": gripper opening " + std::to_string(in.opening) + " outside the range of type \"" +
                  pb.types[type].name + "\"");
        // Geometry of this robot.
        for (const auto& [l, s] : rshape) robot_objs[k].push_back(object(s, T[l]));
        // Self-collision (the pairs of UrdfRobot::self_pairs).
        for (const auto& [i, j] : urdf.self_pairs()) {
          ++checks;
          if (collide(*robot_objs[k][i], *robot_objs[k][j]))
            violate(where + ": self-collision between " + names[rshape[i].first] + " and " + names[rshape[j].first]);
        }
        // Parts of the operation; against the grasped part a finger counts
        // only beyond pad_tolerance behind its inner face (the pad rule).
        for (const auto& pp : pb.output_parts(static_cast<int>(o)))
          for (const auto& s : pb.parts[pp.part].shapes) {
            const Obj po = object(s, op.pose * pp.pose);
            for (std::size_t i = 0; i < rshape.size(); ++i) {
              ++checks;
              const bool finger = urdf.is_finger()[i] && pp.part == part;
              bool hit = false;
              if (!finger) {
                hit = collide(*robot_objs[k][i], *po);
              } else if (const auto& g = geo[type].forbidden[i]) {
                const Pose link = T[rshape[i].first];
                const fcl::CollisionObjectd fo(g, fcl::Transform3d(link.matrix()));
                hit = collide(fo, *po);
                // Mesh against mesh, FCL finds crossing surfaces only: one
                // wholly inside the other is found by a point of it.
                const auto& fm = geo[type].forbidden_mesh[i];
                if (!hit && s.kind == formats::Shape::Kind::Mesh && !fm.vertices.empty()) {
                  const Pose part_pose = op.pose * pp.pose * s.pose;
                  hit = inside_mesh(part_pose.inverse() * (link * fm.vertices[0]), *s.mesh) ||
                        inside_mesh(link.inverse() * (part_pose * s.mesh->vertices.at(0)), fm);
                }
              }
              if (hit)
                violate(where + ": " + names[rshape[i].first] + " collides with part \"" + pb.parts[pp.part].name + "\"" +
                        (finger ? " beyond the finger pads" : ""));
            }
          }
        // Environment: the floor (links not rigid with the base) and boxes.
        for (std::size_t i = 0; i < rshape.size(); ++i) {
          ++checks;
          if (pb.environment.floor && !urdf.on_base()[i] && collide(*robot_objs[k][i], *floor_obj))
            violate(where + ": " + names[rshape[i].first] + " touches the floor");
          for (const auto& e : env_objs)
            if (collide(*robot_objs[k][i], *e)) violate(where + ": " + names[rshape[i].first] + " hits an obstacle");
          if (hits_octree(*robot_objs[k][i]))
            violate(where + ": " + names[rshape[i].first] + " hits an obstacle of the OctoMap");
        }
      }
      // Robot against robot.
      for (std::size_t k1 = 0; k1 < inputs.size(); ++k1)
        for (std::size_t k2 = k1 + 1; k2 < inputs.size(); ++k2) {
          if (input_type[k1] < 0 || input_type[k2] < 0) continue;
          const auto& g1 = geo[input_type[k1]];
          const auto& g2 = geo[input_type[k2]];
          bool hit = false;
          for (std::size_t i = 0; i < robot_objs[k1].size() && !hit; ++i)
            for (std::size_t j = 0; j < robot_objs[k2].size() && !hit; ++j) {
              ++checks;
              hit = collide(*robot_objs[k1][i], *robot_objs[k2][j]);
              if (hit)
                violate(op.name + ": the robots of " + op.inputs[k1] + " and " + op.inputs[k2] + " collide (" +
                        g1.urdf->link_names()[g1.urdf->shapes()[i].first] + " / " +
                        g2.urdf->link_names()[g2.urdf->shapes()[j].first] + ")");
            }
        }
    }
    // Transfers keep part, grasp, robot and type; a carrying robot takes part
    // in no operation between its producer and its consumer.
    using Carry = std::tuple<int, std::string, std::string, std::string, std::vector<std::string>>;  // robot, assembly, from, to, through
    std::vector<Carry> carries;  // what the transfers imply
    std::set<std::string> consumers;
    for (const auto& t : plan.transfers) {
      ++checks;
      if (!consumers.insert(t.consumer).second) {
        violate("transfer into " + t.consumer + " listed twice (at most one robot keeps its grasp into an input)");
        continue;
      }
      if (!held.count(t.source) || !held.count(t.consumer)) {
        violate("transfer " + t.source + " -> " + t.consumer + ": unknown variable");
        continue;
      }
      const auto& [r1, p1, g1] = held[t.source];
      const auto& [r2, p2, g2] = held[t.consumer];
      if (p1 != p2 || g1 != g2)
        violate("transfer " + t.source + " -> " + t.consumer + ": the grasp changes (" + p1 + "#" + std::to_string(g1) +
                " vs " + p2 + "#" + std::to_string(g2) + ")");
      if (r1 != r2)
        violate("transfer " + t.source + " -> " + t.consumer + ": the robot changes (" + team_name(r1) + " vs " +
                team_name(r2) + ")");
      if (type_of(r1) != type_of(r2))
        violate("transfer " + t.source + " -> " + t.consumer + ": the robot type changes");
      ++checks;
      if (t.robot != r1 || t.robot_name != team_name(r1) || t.part != p1 || t.grasp != g1)
        violate("transfer " + t.source + " -> " + t.consumer + ": its robot, part or grasp fields (" + t.robot_name + ", " +
                t.part + "#" + std::to_string(t.grasp) + ") are not those of its source input (" + team_name(r1) + ", " +
                p1 + "#" + std::to_string(g1) + ")");
      const auto fo = op_index.find(t.from_operation), to = op_index.find(t.to_operation);
      // Variables are named "operation/input"; operation names may hold '/'.
      const bool src_ok = t.source.rfind(t.from_operation + "/", 0) == 0, dst_ok = t.consumer.rfind(t.to_operation + "/", 0) == 0;
      ++checks;
      if (fo == op_index.end() || to == op_index.end() || !src_ok || !dst_ok) {
        violate("transfer " + t.source + " -> " + t.consumer + ": from/to operations do not match its variables");
        continue;
      }
      ++checks;
      if (t.assembly != pb.operations[fo->second].output)
        violate("transfer " + t.source + " -> " + t.consumer + ": the assembly is " + pb.operations[fo->second].output +
                ", not " + t.assembly);
      // The consumer must consume the producer's output.
      bool feeds = false;
      for (const auto& tr : pb.transfers)
        feeds = feeds || (tr.producer == fo->second && tr.consumer == to->second &&
                          pb.operations[tr.consumer].name + "/" + pb.operations[tr.consumer].inputs[tr.consumer_input] == t.consumer);
      ++checks;
      if (!feeds) violate("transfer " + t.source + " -> " + t.consumer + ": that input is not the output of " + t.from_operation);
      std::vector<std::string> through;
      for (int o = fo->second + 1; o < to->second; ++o) {
        through.push_back(pb.operations[o].name);
        ++checks;
        auto it = robots_at[o].find(r1);
        if (it != robots_at[o].end())
          violate("robot " + team_name(r1) + " carries " + t.assembly + " from " + t.from_operation + " to " +
                  t.to_operation + " but holds " + it->second + " in " + pb.operations[o].name + " between them");
      }
      carries.emplace_back(r1, pb.operations[fo->second].output, t.from_operation, t.to_operation, through);
      // The carrier holds the output alone at the producer's pose after the fastening.
      if (const int ty = type_of(r1); ty >= 0) {
        const int p = fo->second, part = pb.find_part(p1);
        for (const auto& pp : pb.output_parts(p))
          if (pp.part == part) {
            ++checks;
            const auto& [grasp, width] = held_grasp.at(t.source);
            const std::string w =
                wrench_violation(pb, pb.types[ty], geo[ty], pb.parts[part], grasp, pb.operations[p].pose * pp.pose * grasp, width,
                                 pb.output_mass(p), pb.operations[p].pose * pb.output_center_of_mass(p));
            if (!w.empty())
              violate("transfer " + t.source + " -> " + t.consumer + ": the carrier's grasp on \"" + p1 + "\", holding " +
                      t.assembly + " alone at " + t.from_operation + ", " + w);
          }
      }
    }
    // The carrying list states exactly what the transfers imply.
    std::vector<Carry> listed;
    for (const auto& c : plan.carrying) {
      const Carry k{c.robot, c.assembly, c.from_operation, c.to_operation, c.through};
      ++checks;
      if (std::find(listed.begin(), listed.end(), k) != listed.end()) violate("carrying: " + c.robot_name + " listed twice");
      listed.push_back(k);
      if (c.robot_name != team_name(c.robot))
        violate("carrying: robot " + std::to_string(c.robot) + " is " + team_name(c.robot) + ", not " + c.robot_name);
      if (std::find(carries.begin(), carries.end(), k) == carries.end())
        violate("carrying: " + team_name(c.robot) + " holding " + c.assembly + " from " + c.from_operation + " to " +
                c.to_operation + " (through " + std::to_string(c.through.size()) +
                " operations) is not what a transfer of the plan implies");
    }
    for (const auto& c : carries) {
      ++checks;
      if (std::find(listed.begin(), listed.end(), c) == listed.end())
        violate("carrying: the plan does not say that " + team_name(std::get<0>(c)) + " holds its assembly from " +
                std::get<2>(c) + " to " + std::get<3>(c));
    }
    // The regrasp steps: one entry per consumed output that no transfer
    // keeps, none for one that a transfer keeps; a feasible sequence goes
    // from the producer's grasp to the consumer's, each pick the next release.
    {
      std::map<std::tuple<std::string, std::string, std::string>, int> expected;  // assembly, from, to -> entries seen
      for (const auto& t : pb.transfers) {
        const auto& cons = pb.operations[t.consumer];
        const std::string consumer = cons.name + "/" + cons.inputs[t.consumer_input];
        if (!consumers.count(consumer)) expected[{pb.operations[t.producer].output, pb.operations[t.producer].name, cons.name}] = 0;
      }
      for (const auto& rg : plan.regrasp_steps) {
        ++checks;
        const auto key = std::make_tuple(rg.assembly, rg.from_operation, rg.to_operation);
        const auto it = expected.find(key);
        if (it == expected.end()) {
          violate("regrasp_steps: " + rg.assembly + " from " + rg.from_operation + " to " + rg.to_operation +
                  " is no regrasp of this plan (a transfer keeps it, or no such output)");
          continue;
        }
        if (++it->second > 1) violate("regrasp_steps: " + rg.assembly + " from " + rg.from_operation + " listed twice");
        if (!rg.feasible) continue;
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
      for (const auto& [key, n] : expected) {
        ++checks;
        if (n == 0)
          violate("regrasp_steps: no entry for " + std::get<0>(key) + " from " + std::get<1>(key) + " to " + std::get<2>(key) +
                  ", which no transfer keeps");
      }
    }
    ++checks;
    if (plan.regrasps != static_cast<int>(pb.transfers.size() - consumers.size()))
      violate("the plan counts " + std::to_string(plan.regrasps) + " regrasps, its transfers leave " +
              std::to_string(pb.transfers.size() - consumers.size()));
  }
  std::size_t real = 0;
  for (const auto& v : violations) real += v.rfind("note:", 0) != 0;
  rep.valid = real == 0;
  return rep;
}

}  // namespace teamgrasp::validate
