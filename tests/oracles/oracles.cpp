#include "oracles.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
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

}  // namespace teamgrasp::oracles
