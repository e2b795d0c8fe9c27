// `teamgrasp validate PROBLEM.json PLAN.json`: an independent geometric
// re-check of a plan. Every constraint is derived again from the problem's
// geometry with FCL on the true shapes (boxes, cylinders, spheres, meshes);
// neither the cache's tables nor the offline collision engine is consulted.
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>

#include <octomap/OcTree.h>

#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "formats/error.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "precompute/collision.hpp"
#include "precompute/kinematics.hpp"

namespace teamgrasp::cli {

namespace {

using formats::Pose;
using Obj = std::unique_ptr<fcl::CollisionObjectd>;

struct ValidateArgs {
  std::string problem, plan;
  bool json = false;
  double position_tolerance = 1e-4, rotation_tolerance = 1e-3, pad_tolerance = 1e-3;
};

std::shared_ptr<fcl::CollisionGeometryd> geometry(const formats::Shape& s, double shrink) {
  switch (s.kind) {
    case formats::Shape::Kind::Box:
      return std::make_shared<fcl::Boxd>(std::max(1e-6, s.size.x() - 2 * shrink), std::max(1e-6, s.size.y() - 2 * shrink),
                                         std::max(1e-6, s.size.z() - 2 * shrink));
    case formats::Shape::Kind::Cylinder:
      return std::make_shared<fcl::Cylinderd>(std::max(1e-6, s.radius - shrink), std::max(1e-6, s.length - 2 * shrink));
    case formats::Shape::Kind::Sphere: return std::make_shared<fcl::Sphered>(std::max(1e-6, s.radius - shrink));
    case formats::Shape::Kind::Mesh: {
      auto m = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      m->beginModel();
      for (const auto& t : s.mesh->triangles)
        m->addTriangle(s.mesh->vertices[t[0]], s.mesh->vertices[t[1]], s.mesh->vertices[t[2]]);
      m->endModel();
      return m;
    }
  }
  return nullptr;
}

Obj object(const formats::Shape& s, const Pose& world, double shrink = 0) {
  return std::make_unique<fcl::CollisionObjectd>(geometry(s, shrink), fcl::Transform3d((world * s.pose).matrix()));
}

bool collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  fcl::collide(&a, &b, req, res);
  return res.isCollision();
}

std::string fmt_pose(const Pose& p) {
  const auto v = formats::xyzrpy_from_pose(p);
  std::ostringstream os;
  os.precision(17);
  os << "[" << v[0] << ", " << v[1] << ", " << v[2] << ", " << v[3] << ", " << v[4] << ", " << v[5] << "]";
  return os.str();
}

}  // namespace

std::function<int()> add_validate(CLI::App& app) {
  auto a = std::make_shared<ValidateArgs>();
  auto* cmd = app.add_subcommand("validate", "Re-check a plan against the problem's geometry (FCL), independently of the cache");
  cmd->add_option("problem", a->problem, "problem file (JSON)")->required();
  cmd->add_option("plan", a->plan, "plan file (JSON) from teamgrasp plan")->required();
  cmd->add_flag("--json", a->json, "print the verdict as one JSON object");
  cmd->add_option("--position-tolerance", a->position_tolerance, "m");
  cmd->add_option("--rotation-tolerance", a->rotation_tolerance, "rad");
  cmd->add_option("--pad-tolerance", a->pad_tolerance, "m the fingers may sink into the grasped part");
  return [a]() -> int {
    const formats::Problem pb = formats::load_problem(a->problem);
    const formats::PlanFile plan = formats::read_plan(a->plan);
    std::vector<std::string> violations;
    std::size_t checks = 0;
    auto violate = [&](const std::string& s) { violations.push_back(s); };

    if (!plan.has_plan) {
      violate("the plan holds no assignment (status " + plan.status + ")");
    } else {
      // The plan must come from this problem.
      const std::string hash = hex64(input_hash(pb, plan.hash_parameters));
      ++checks;
      if (hash != plan.input_hash)
        violate("input hash " + plan.input_hash + " of the plan does not match the problem's " + hash +
                " (the problem, robot or meshes changed since the cache was made)");
      const auto& robot = pb.robot;
      const precompute::ArmKinematics fk(robot);
      const auto shapes = precompute::make_robot_shapes(robot);  // for the self-collision pair policy only
      if (plan.operations.size() != pb.operations.size())
        violate("the plan has " + std::to_string(plan.operations.size()) + " operations, the problem " +
                std::to_string(pb.operations.size()));
      // Robot shapes in RobotShapes order.
      std::vector<std::pair<int, const formats::Shape*>> rshape;
      for (std::size_t l = 0; l < robot.links.size(); ++l)
        for (const auto& s : robot.links[l].collisions) rshape.emplace_back(static_cast<int>(l), &s);
      const formats::Shape floor = formats::Shape::box({1e3, 1e3, 1}, formats::pose_from_xyzrpy({0, 0, -0.5, 0, 0, 0}));
      const Obj floor_obj = object(floor, Pose::Identity());
      std::vector<Obj> env_objs;
      for (const auto& b : pb.environment.boxes) env_objs.push_back(object(b, Pose::Identity()));
      // The OctoMap file's occupied voxels, tested as FCL boxes (the file is
      // read again; the precompute's occupancy tree is not used).
      std::unique_ptr<octomap::OcTree> octree;
      if (!pb.environment.octomap_path.empty()) octree = precompute::read_octomap(pb.environment.octomap_path);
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
      // (robot, part, grasp) per variable, for the transfer checks.
      std::map<std::string, std::tuple<int, std::string, long long>> held;
      for (std::size_t o = 0; o < pb.operations.size() && o < plan.operations.size(); ++o) {
        const auto& op = pb.operations[o];
        const auto& inputs = plan.operations[o].inputs;
        if (inputs.size() != op.inputs.size()) {
          violate(op.name + ": the plan has " + std::to_string(inputs.size()) + " inputs, the problem " +
                  std::to_string(op.inputs.size()));
          continue;
        }
        std::vector<std::vector<Obj>> robot_objs(inputs.size());
        std::map<int, int> robot_used;
        for (std::size_t k = 0; k < inputs.size(); ++k) {
          const auto& in = inputs[k];
          const std::string where = op.name + "/" + op.inputs[k];
          ++checks;
          if (in.robot < 0 || in.robot >= pb.robot_count) violate(where + ": robot index " + std::to_string(in.robot) + " outside the team");
          if (robot_used.count(in.robot)) violate(op.name + ": robot " + std::to_string(in.robot) + " holds two inputs");
          robot_used[in.robot] = 1;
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
          held[in.variable] = {in.robot, in.part, in.grasp};
          std::vector<double> q(robot.dof());
          bool joints_ok = true;
          for (int d = 0; d < robot.dof(); ++d) {
            const auto& name = robot.joints[robot.arm_joints[d]].name;
            auto it = std::find_if(in.joints.begin(), in.joints.end(), [&](const auto& j) { return j.first == name; });
            if (it == in.joints.end()) {
              violate(where + ": no value for joint \"" + name + "\"");
              joints_ok = false;
            } else {
              q[d] = it->second;
            }
          }
          if (!joints_ok) continue;
          const double x = in.base[0], y = in.base[1], yaw = in.base[2];
          // Reaches the grasp.
          const Pose target = part_world * in.grasp_pose, got = fk.tool_in_world(x, y, yaw, q.data());
          const double pe = (target.translation() - got.translation()).norm();
          const double re = Eigen::AngleAxisd(target.linear().transpose() * got.linear()).angle();
          ++checks;
          if (pe > a->position_tolerance || re > a->rotation_tolerance)
            violate(where + ": the tool is " + std::to_string(pe) + " m / " + std::to_string(re) + " rad from its grasp; target " +
                    fmt_pose(target) + ", reached " + fmt_pose(got));
          ++checks;
          if (!robot.within_limits(q.data(), 1e-9)) violate(where + ": joints outside their limits");
          ++checks;
          if (in.opening < robot.opening_min - 1e-9 || in.opening > robot.opening_max + 1e-9)
            violate(where + ": gripper opening " + std::to_string(in.opening) + " outside the gripper's range");
          // Geometry of this robot.
          const auto T = precompute::link_poses(robot, x, y, yaw, q.data(), in.opening);
          for (const auto& [l, s] : rshape) robot_objs[k].push_back(object(*s, T[l]));
          // Self-collision (the pairs the robot model checks).
          for (const auto& [i, j] : shapes.self_pairs) {
            ++checks;
            if (collide(*robot_objs[k][i], *robot_objs[k][j]))
              violate(where + ": self-collision between " + robot.links[rshape[i].first].name + " and " +
                      robot.links[rshape[j].first].name);
          }
          // Parts of the operation; the fingers may touch the grasped part within the pad tolerance.
          for (const auto& pp : pb.output_parts(static_cast<int>(o)))
            for (const auto& s : pb.parts[pp.part].shapes) {
              const Obj po = object(s, op.pose * pp.pose);
              for (std::size_t i = 0; i < rshape.size(); ++i) {
                ++checks;
                const bool finger = shapes.is_finger[i] && pp.part == part;
                const bool hit = finger ? collide(*object(*rshape[i].second, T[rshape[i].first], a->pad_tolerance), *po)
                                        : collide(*robot_objs[k][i], *po);
                if (hit)
                  violate(where + ": " + robot.links[rshape[i].first].name + " collides with part \"" +
                          pb.parts[pp.part].name + "\"" + (finger ? " beyond the finger pads" : ""));
              }
            }
          // Environment: the floor (links not rigid with the base) and boxes.
          for (std::size_t i = 0; i < rshape.size(); ++i) {
            ++checks;
            if (pb.environment.floor && !shapes.on_base[i] && collide(*robot_objs[k][i], *floor_obj))
              violate(where + ": " + robot.links[rshape[i].first].name + " touches the floor");
            for (const auto& e : env_objs)
              if (collide(*robot_objs[k][i], *e)) violate(where + ": " + robot.links[rshape[i].first].name + " hits an obstacle");
            if (hits_octree(*robot_objs[k][i]))
              violate(where + ": " + robot.links[rshape[i].first].name + " hits an obstacle of the OctoMap");
          }
        }
        // Robot against robot.
        for (std::size_t k1 = 0; k1 < inputs.size(); ++k1)
          for (std::size_t k2 = k1 + 1; k2 < inputs.size(); ++k2) {
            bool hit = false;
            for (std::size_t i = 0; i < robot_objs[k1].size() && !hit; ++i)
              for (std::size_t j = 0; j < robot_objs[k2].size() && !hit; ++j) {
                ++checks;
                hit = collide(*robot_objs[k1][i], *robot_objs[k2][j]);
                if (hit)
                  violate(op.name + ": the robots of " + op.inputs[k1] + " and " + op.inputs[k2] + " collide (" +
                          robot.links[rshape[i].first].name + " / " + robot.links[rshape[j].first].name + ")");
              }
          }
      }
      // Transfers keep robot, part and grasp; regrasps are counted right.
      for (const auto& t : plan.transfers) {
        ++checks;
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
          violate("transfer " + t.source + " -> " + t.consumer + ": the robot changes (" + std::to_string(r1) + " vs " +
                  std::to_string(r2) + ")");
      }
      ++checks;
      if (plan.regrasps != static_cast<int>(pb.transfers.size() - plan.transfers.size()))
        violate("the plan counts " + std::to_string(plan.regrasps) + " regrasps, its transfers leave " +
                std::to_string(pb.transfers.size() - plan.transfers.size()));
    }
    // A note is not a violation.
    std::size_t real = 0;
    for (const auto& v : violations) real += v.rfind("note:", 0) != 0;
    if (a->json) {
      std::cout << nlohmann::json{{"valid", real == 0}, {"checks", checks}, {"violations", violations}}.dump(2) << "\n";
    } else {
      std::cout << "validate   " << a->plan << " against " << a->problem << "\n";
      std::cout << "checks     " << checks << " (FCL on the problem's geometry)\n";
      for (const auto& v : violations) std::cout << "  " << v << "\n";
      std::cout << (real == 0 ? "valid" : "INVALID: " + std::to_string(real) + " violation(s)") << "\n";
    }
    return real == 0 ? kOk : kNoSolution;
  };
}

}  // namespace teamgrasp::cli
