#pragma once
/// \file FCL objects for validate's true shapes (validate's own; the
/// precompute's collision models are not used).
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>

#include <memory>

#include "formats/geometry.hpp"

namespace teamgrasp::validate {

/// A triangle mesh as an FCL model (in its own frame).
inline std::shared_ptr<fcl::CollisionGeometryd> fcl_mesh(const formats::TriangleMesh& m) {
  auto g = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  g->beginModel();
  for (const auto& t : m.triangles) g->addTriangle(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
  g->endModel();
  return g;
}

/// A shape's FCL geometry in its own frame (shape.pose not applied).
inline std::shared_ptr<fcl::CollisionGeometryd> fcl_geometry(const formats::Shape& s) {
  switch (s.kind) {
    case formats::Shape::Kind::Box: return std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z());
    case formats::Shape::Kind::Cylinder: return std::make_shared<fcl::Cylinderd>(s.radius, s.length);
    case formats::Shape::Kind::Sphere: return std::make_shared<fcl::Sphered>(s.radius);
    case formats::Shape::Kind::Mesh: return fcl_mesh(*s.mesh);
  }
  return nullptr;
}

/// The shape placed by its owner's world pose.
inline std::unique_ptr<fcl::CollisionObjectd> fcl_object(const formats::Shape& s, const formats::Pose& owner) {
  return std::make_unique<fcl::CollisionObjectd>(fcl_geometry(s), fcl::Transform3d((owner * s.pose).matrix()));
}

inline bool fcl_collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  fcl::collide(&a, &b, req, res);
  return res.isCollision();
}

}  // namespace teamgrasp::validate
