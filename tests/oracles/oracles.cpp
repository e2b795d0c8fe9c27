#include "oracles.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <urdf_parser/urdf_parser.h>

#include "precompute/collision.hpp"
#include "precompute/obb.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

namespace teamgrasp::oracles {

KDL::Chain kdl_chain(const std::string& urdf_file, const std::string& base, const std::string& tip,
                     const formats::Pose* tool) {
  auto model = urdf::parseURDFFile(urdf_file);
  if (!model) throw std::runtime_error("urdfdom cannot parse " + urdf_file);
  std::vector<urdf::JointConstSharedPtr> up;
  for (auto link = model->getLink(tip); link && link->name != base; link = link->getParent()) up.push_back(link->parent_joint);
  std::reverse(up.begin(), up.end());
  KDL::Chain chain;
  for (const auto& j : up) {
    const auto& o = j->parent_to_joint_origin_transform;
    const KDL::Frame F(KDL::Rotation::Quaternion(o.rotation.x, o.rotation.y, o.rotation.z, o.rotation.w),
                       KDL::Vector(o.position.x, o.position.y, o.position.z));
    const KDL::Vector axis = F.M * KDL::Vector(j->axis.x, j->axis.y, j->axis.z);
    KDL::Joint kj(j->name, KDL::Joint::None);
    if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS)
      kj = KDL::Joint(j->name, F.p, axis, KDL::Joint::RotAxis);
    else if (j->type == urdf::Joint::PRISMATIC)
      kj = KDL::Joint(j->name, F.p, axis, KDL::Joint::TransAxis);
    chain.addSegment(KDL::Segment(j->child_link_name, kj, F));
  }
  if (tool) {
    KDL::Rotation R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = tool->linear()(r, c);
    const auto& t = tool->translation();
    chain.addSegment(KDL::Segment("tool", KDL::Joint(KDL::Joint::None), KDL::Frame(R, KDL::Vector(t.x(), t.y(), t.z()))));
  }
  return chain;
}

KDL::Chain kdl_chain_with_tool(const formats::RobotModel& robot) {
  return kdl_chain(robot.urdf_path, robot.links[0].name, robot.links[robot.tip_link].name, &robot.tool_frame);
}

KDL::Frame to_kdl(const formats::Pose& p) {
  KDL::Frame F;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) F.M(r, c) = p.linear()(r, c);
  F.p = KDL::Vector(p.translation().x(), p.translation().y(), p.translation().z());
  return F;
}

formats::Pose from_kdl(const KDL::Frame& f) {
  formats::Pose p = formats::Pose::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) p.linear()(r, c) = f.M(r, c);
  p.translation() = Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z());
  return p;
}

KdlFk::KdlFk(KDL::Chain chain) : chain_(std::move(chain)), solver_(chain_), q_(chain_.getNrOfJoints()) {}

formats::Pose KdlFk::operator()(const double* q) {
  for (int k = 0; k < dof(); ++k) q_(k) = q[k];
  KDL::Frame F;
  if (solver_.JntToCart(q_, F) < 0) throw std::runtime_error("KDL FK failed");
  return from_kdl(F);
}

bool wrap_into_limits(const formats::RobotModel& robot, double* q) {
  bool ok = true;
  for (int k = 0; k < robot.dof(); ++k) {
    const auto& j = robot.joints[robot.arm_joints[k]];
    const double lo = j.lower - 1e-12, hi = j.upper + 1e-12;
    if (q[k] >= lo && q[k] <= hi) continue;
    if (j.type == formats::JointType::Revolute || j.type == formats::JointType::Continuous)
      for (double t : {2 * M_PI, -2 * M_PI, 4 * M_PI, -4 * M_PI})
        if (q[k] + t >= lo && q[k] + t <= hi) {
          q[k] += t;
          break;
        }
    ok = ok && q[k] >= lo && q[k] <= hi;
  }
  return ok;
}

namespace {
Eigen::Matrix<double, 6, 1> lma_weights() {
  Eigen::Matrix<double, 6, 1> L;
  L << 1, 1, 1, 0.1, 0.1, 0.1;
  return L;
}
}  // namespace

KdlRestartIk::KdlRestartIk(const formats::RobotModel& robot, double ptol, double rtol)
    : robot_(robot),
      chain_(kdl_chain_with_tool(robot)),
      lma_(chain_, lma_weights(), 1e-5, 500, 1e-15),
      fk_(chain_),
      ptol_(ptol),
      rtol_(rtol) {
  if (static_cast<int>(chain_.getNrOfJoints()) != robot.dof())
    throw std::runtime_error("the KDL chain has " + std::to_string(chain_.getNrOfJoints()) + " joints, the model " +
                             std::to_string(robot.dof()));
}

std::string KdlRestartIk::describe() {
  return "KDL ChainIkSolverPos_LMA (weights 1 1 1 0.1 0.1 0.1, eps 1e-5, 500 iterations, eps_joints 1e-15); "
         "seeds: zero, then uniform within the joint limits; revolute joints wrapped into the limits by +-2 pi; "
         "success = KDL FK within 1e-4 m and 1e-3 rad of the target and every joint within its limits";
}

bool KdlRestartIk::valid(const formats::Pose& target, const double* q) {
  const formats::Pose got = fk_(q);
  const double pe = (got.translation() - target.translation()).norm();
  const double re = Eigen::AngleAxisd(target.linear().transpose() * got.linear()).angle();
  return pe <= ptol_ && re <= rtol_ && robot_.within_limits(q, 1e-12);
}

KdlRestartIk::Result KdlRestartIk::solve(const formats::Pose& target, int max_seeds, double budget_s,
                                         std::uint64_t seed) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const int n = robot_.dof();
  const KDL::Frame F = to_kdl(target);
  KDL::JntArray q0(n), qk(n);
  std::mt19937_64 rng(seed);
  Result r;
  for (int s = 0;; ++s) {
    if (s > 0 && max_seeds > 0 && s >= max_seeds) break;
    if (s > 0 && budget_s > 0 && std::chrono::duration<double>(Clock::now() - t0).count() >= budget_s) break;
    for (int k = 0; k < n; ++k) {
      const auto& j = robot_.joints[robot_.arm_joints[k]];
      q0(k) = s == 0 ? 0.0 : std::uniform_real_distribution<>(j.lower, j.upper)(rng);
    }
    lma_.CartToJnt(q0, F, qk);
    ++r.seeds;
    for (int k = 0; k < n; ++k) r.q[k] = qk(k);
    wrap_into_limits(robot_, r.q.data());
    if (valid(target, r.q.data())) {
      r.success = true;
      break;
    }
  }
  return r;
}

std::shared_ptr<fcl::CollisionGeometryd> fcl_geometry(const formats::Shape& s, double shrink) {
  switch (s.kind) {
    case formats::Shape::Kind::Box:
      return std::make_shared<fcl::Boxd>(s.size.x() - 2 * shrink, s.size.y() - 2 * shrink, s.size.z() - 2 * shrink);
    case formats::Shape::Kind::Cylinder: return std::make_shared<fcl::Cylinderd>(s.radius - shrink, s.length - 2 * shrink);
    case formats::Shape::Kind::Sphere: return std::make_shared<fcl::Sphered>(s.radius - shrink);
    case formats::Shape::Kind::Mesh: {
      auto m = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      m->beginModel();
      for (const auto& t : s.mesh->triangles) m->addTriangle(s.mesh->vertices[t[0]], s.mesh->vertices[t[1]], s.mesh->vertices[t[2]]);
      m->endModel();
      return m;
    }
  }
  return nullptr;
}

std::unique_ptr<fcl::CollisionObjectd> fcl_object(const formats::Shape& s, const formats::Pose& world, double shrink) {
  return std::make_unique<fcl::CollisionObjectd>(fcl_geometry(s, shrink), fcl::Transform3d((world * s.pose).matrix()));
}

bool fcl_collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  fcl::collide(&a, &b, req, res);
  return res.isCollision();
}

namespace {
bool any_collision(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* found = static_cast<bool*>(data);
  if (fcl_collide(*a, *b)) *found = true;
  return *found;  // true stops the traversal
}
}  // namespace

bool FclRobot::collides(const FclRobot& other) const {
  bool found = false;
  manager->collide(other.manager.get(), &found, any_collision);
  return found;
}

FclRobot fcl_robot(const formats::RobotModel& robot, const std::vector<formats::Pose>& T) {
  FclRobot r;
  r.manager = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
  for (std::size_t l = 0; l < robot.links.size(); ++l)
    for (const auto& s : robot.links[l].collisions) {
      r.objects.push_back(fcl_object(s, T[l]));
      r.manager->registerObject(r.objects.back().get());
    }
  r.manager->setup();
  return r;
}

const char* to_string(FclShapes s) { return s == FclShapes::OurBoxes ? "our boxes" : "true shapes"; }

namespace {
formats::Pose obb_pose(const precompute::Obb& b) {
  formats::Pose p = formats::Pose::Identity();
  p.linear() = b.R;
  p.translation() = b.c;
  return p;
}

// A convex polyhedron of FCL from a closed triangle mesh (every triangle a face).
std::shared_ptr<fcl::CollisionGeometryd> fcl_convex(const formats::TriangleMesh& m) {
  auto v = std::make_shared<std::vector<Eigen::Vector3d>>(m.vertices);
  auto f = std::make_shared<std::vector<int>>();
  for (const auto& t : m.triangles) f->insert(f->end(), {3, static_cast<int>(t[0]), static_cast<int>(t[1]), static_cast<int>(t[2])});
  return std::make_shared<fcl::Convexd>(v, static_cast<int>(m.triangles.size()), f);
}
}  // namespace

FclRobotGeometry fcl_robot_geometry(const formats::RobotModel& robot, const precompute::RobotShapes& shapes,
                                    FclShapes kind, double shrink) {
  FclRobotGeometry g;
  std::size_t i = 0;
  for (std::size_t l = 0; l < robot.links.size(); ++l)
    for (const auto& s : robot.links[l].collisions) {
      if (i >= shapes.boxes.size() || shapes.link_of[i] != static_cast<int>(l))
        throw std::runtime_error("fcl_robot_geometry: the shapes are not the robot's");
      if (kind == FclShapes::OurBoxes) {
        const auto& b = shapes.boxes[i];
        g.geometry.push_back(fcl_geometry(formats::Shape::box(2 * b.h, formats::Pose::Identity()), shrink));
        g.offset.push_back(obb_pose(b));
      } else {
        formats::Shape at_origin = s;
        at_origin.pose = formats::Pose::Identity();
        g.geometry.push_back(fcl_geometry(at_origin, shrink));
        g.offset.push_back(s.pose);
      }
      g.link_of.push_back(static_cast<int>(l));
      ++i;
    }
  if (i != shapes.boxes.size()) throw std::runtime_error("fcl_robot_geometry: the shapes are not the robot's");
  return g;
}

FclRobot fcl_robot(const FclRobotGeometry& geo, const std::vector<formats::Pose>& T) {
  FclRobot r;
  r.manager = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
  for (std::size_t i = 0; i < geo.geometry.size(); ++i) {
    r.objects.push_back(std::make_unique<fcl::CollisionObjectd>(
        geo.geometry[i], fcl::Transform3d((T[geo.link_of[i]] * geo.offset[i]).matrix())));
    r.manager->registerObject(r.objects.back().get());
  }
  r.manager->setup();
  return r;
}

// ---- the unary filters ----

struct FclUnary::Impl {
  struct Tag {
    int robot = -1;  // robot shape index, or -1
    int part = -1;   // problem part index of a part shape, -1 otherwise
    bool floor = false;
  };
  const precompute::RobotShapes& shapes;
  FclRobotGeometry geo, shrunk_geo;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> robot, shrunk;  // shrunk: null unless a finger
  std::vector<Tag> robot_tags;
  std::vector<char> self_pair;  // [i * n + j]
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> robot_mgr;
  struct Scene {
    std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
    std::vector<std::unique_ptr<Tag>> tags;
    std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> mgr;
  };
  std::vector<Scene> scenes;
  std::size_t n = 0;
  bool built = false;

  Impl(const precompute::RobotShapes& s) : shapes(s) {}

  struct Query {
    Impl* self;
    int grasped;
    bool found = false, floor = false, parts = false;
    bool all = false;
  };

  static bool self_cb(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
    auto* q = static_cast<Query*>(data);
    const auto* ta = static_cast<const Tag*>(a->getUserData());
    const auto* tb = static_cast<const Tag*>(b->getUserData());
    if (!q->self->self_pair[ta->robot * q->self->n + tb->robot]) return false;
    if (fcl_collide(*a, *b)) q->found = true;
    return q->found;
  }

  static bool env_cb(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
    auto* q = static_cast<Query*>(data);
    const auto* ta = static_cast<const Tag*>(a->getUserData());
    const auto* tb = static_cast<const Tag*>(b->getUserData());
    if (ta->robot < 0) {
      std::swap(a, b);
      std::swap(ta, tb);
    }
    const int i = ta->robot;
    if (tb->floor) {
      if (q->floor || q->self->shapes.on_base[i]) return false;
      if (fcl_collide(*a, *b)) q->floor = true;
    } else {
      if (q->parts) return false;
      const bool pad = q->self->shapes.is_finger[i] && tb->part == q->grasped;
      if (fcl_collide(pad ? *q->self->shrunk[i] : *a, *b)) q->parts = true;
    }
    return q->all ? (q->floor && q->parts) : (q->floor || q->parts);
  }
};

FclUnary::FclUnary(const formats::Problem& pb, const precompute::RobotShapes& shapes, FclShapes kind,
                   double pad_tolerance, double res, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi)
    : impl_(std::make_unique<Impl>(shapes)) {
  auto& m = *impl_;
  m.geo = fcl_robot_geometry(pb.robot, shapes, kind);
  m.shrunk_geo = fcl_robot_geometry(pb.robot, shapes, kind, pad_tolerance);
  m.n = m.geo.geometry.size();
  m.robot_tags.resize(m.n);
  m.robot_mgr = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
  for (std::size_t i = 0; i < m.n; ++i) {
    m.robot_tags[i].robot = static_cast<int>(i);
    m.robot.push_back(std::make_unique<fcl::CollisionObjectd>(m.geo.geometry[i]));
    m.robot.back()->setUserData(&m.robot_tags[i]);
    m.shrunk.push_back(shapes.is_finger[i] ? std::make_unique<fcl::CollisionObjectd>(m.shrunk_geo.geometry[i]) : nullptr);
  }
  m.self_pair.assign(m.n * m.n, 0);
  for (const auto& [a, b] : shapes.self_pairs) m.self_pair[a * m.n + b] = m.self_pair[b * m.n + a] = 1;
  // The floor: the voxel layer [k r, (k + 1) r) x ... x [-r, 0) of EnvironmentMap.
  const double x0 = std::floor(lo.x() / res) * res, x1 = (std::floor(hi.x() / res) + 1) * res;
  const double y0 = std::floor(lo.y() / res) * res, y1 = (std::floor(hi.y() / res) + 1) * res;
  const formats::Shape floor = formats::Shape::box(
      {x1 - x0, y1 - y0, res}, formats::pose_from_xyzrpy({0.5 * (x0 + x1), 0.5 * (y0 + y1), -0.5 * res, 0, 0, 0}));
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    Impl::Scene sc;
    auto add = [&](std::shared_ptr<fcl::CollisionGeometryd> g, const formats::Pose& world, Impl::Tag tag) {
      sc.objects.push_back(std::make_unique<fcl::CollisionObjectd>(g, fcl::Transform3d(world.matrix())));
      sc.objects.back()->computeAABB();
      sc.tags.push_back(std::make_unique<Impl::Tag>(tag));
      sc.objects.back()->setUserData(sc.tags.back().get());
    };
    if (pb.environment.floor) add(fcl_geometry(floor), floor.pose, Impl::Tag{-1, -1, true});
    for (const auto& b : pb.environment.boxes) add(fcl_geometry(b), b.pose, Impl::Tag{-1, -1, true});
    for (const auto& pp : pb.output_parts(static_cast<int>(o)))
      for (const auto& s : pb.parts[pp.part].shapes) {
        const formats::Pose world = pb.operations[o].pose * pp.pose * s.pose;
        const Impl::Tag tag{-1, pp.part, false};
        formats::Shape local = s;
        local.pose = formats::Pose::Identity();
        if (kind == FclShapes::OurBoxes && (s.kind == formats::Shape::Kind::Cylinder || s.kind == formats::Shape::Kind::Sphere))
          add(fcl_convex(precompute::tessellate(local)), world, tag);
        else
          add(fcl_geometry(local), world, tag);
      }
    sc.mgr = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
    for (auto& ob : sc.objects) sc.mgr->registerObject(ob.get());
    sc.mgr->setup();
    m.scenes.push_back(std::move(sc));
  }
}

FclUnary::~FclUnary() = default;

FclUnary::Verdict FclUnary::collides(int op, int grasped_part, const std::vector<formats::Pose>& T, bool all) {
  auto& m = *impl_;
  for (std::size_t i = 0; i < m.n; ++i) {
    const fcl::Transform3d X((T[m.geo.link_of[i]] * m.geo.offset[i]).matrix());
    m.robot[i]->setTransform(X);
    m.robot[i]->computeAABB();
    if (m.shrunk[i]) {
      m.shrunk[i]->setTransform(X);
      m.shrunk[i]->computeAABB();
    }
  }
  if (!m.built) {
    for (auto& ob : m.robot) m.robot_mgr->registerObject(ob.get());
    m.robot_mgr->setup();
    m.built = true;
  } else {
    m.robot_mgr->update();
  }
  Verdict v;
  Impl::Query q{&m, grasped_part};
  q.all = all;
  m.robot_mgr->collide(&q, Impl::self_cb);
  v.self = q.found;
  if (v.self && !all) return v;
  m.robot_mgr->collide(m.scenes.at(op).mgr.get(), &q, Impl::env_cb);
  v.parts = q.parts;
  v.floor = q.floor;
  return v;
}

}  // namespace teamgrasp::oracles
