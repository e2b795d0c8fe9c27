#pragma once
/// \file Oriented bounding boxes and exact overlap tests (separating axes).
///
/// Robot links, part primitives and environment voxels are tested as OBBs: a
/// box is exact, a cylinder or sphere is replaced by its enclosing box and a
/// mesh by the box of its vertices, so every test is conservative (it may
/// report a contact that the true shapes do not have, never the reverse).
#include <Eigen/Geometry>
#include <array>

#include "formats/geometry.hpp"

namespace teamgrasp::precompute {

struct Obb {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< columns: box axes in the world
  Eigen::Vector3d c = Eigen::Vector3d::Zero();      ///< centre
  Eigen::Vector3d h = Eigen::Vector3d::Zero();      ///< half extents along the axes

  /// This box placed by `pose` (pose * box).
  Obb transformed(const formats::Pose& pose) const;
  /// Grown (delta > 0) or shrunk (delta < 0) by delta on every side (clamped at 0).
  Obb inflated(double delta) const;
  /// Axis-aligned bounds.
  void aabb(Eigen::Vector3d& lo, Eigen::Vector3d& hi) const;
  /// Radius of the enclosing sphere.
  double radius() const { return h.norm(); }
};

/// The enclosing box of a shape in its owner's frame (exact for boxes).
Obb obb_of_shape(const formats::Shape& s);

/// How a mesh is enclosed: by the axis-aligned box of its vertices in its own
/// frame (the link frame; what version 0.1 did), or by a tight oriented box.
enum class MeshBound { LinkFrameBox, TightBox };
/// obb_of_shape with the mesh bound chosen (obb_of_shape uses TightBox).
Obb obb_of_shape(const formats::Shape& s, MeshBound bound);

/// The enclosing box of a finger shape (in its owner's frame) whose first axis
/// is `closing` (a unit vector: the direction in which the finger moves when
/// the jaw closes, towards the other finger). The box's face on the +closing
/// side lies on the finger's inner face, the shape's farthest extent along
/// `closing` (exact for every kind: boxes, cylinders and spheres by their
/// support, meshes by their vertices). The two other axes are the shape's own
/// (a box's or cylinder's axes, a mesh's tight box) made orthogonal to `closing`,
/// so a box finger whose face is normal to `closing` gets its own box back.
/// Cylinders and spheres are enclosed 1 % and 5 % larger than they are, so
/// that the box contains the circumscribed polyhedra validate tests.
Obb finger_box(const formats::Shape& s, const Eigen::Vector3d& closing, MeshBound bound = MeshBound::TightBox);
inline constexpr double kFingerCylinderScale = 1.01;  ///< >= 1 / cos(pi / 32)
inline constexpr double kFingerSphereScale = 1.05;    ///< >= the circumradius of validate's sphere polyhedron / r

/// The pad rule (formats/README.md, "Finger pads"): of a finger's box, the
/// part that may not touch the grasped part: the box with its face towards
/// `closing` (a unit vector, the inner face) pushed back by `pad_tolerance`.
/// A box with no axis along `closing` (to 1e-9) is forbidden whole
/// (conservative); finger_box makes axis 0 the closing direction. False when
/// the box is no thicker than the tolerance along it (every point may touch).
bool pad_forbidden(const Obb& finger, const Eigen::Vector3d& closing, double pad_tolerance, Obb& out);

/// A tight oriented box enclosing the points (conservative: every point is
/// inside or on it): the smallest by volume among the frame's axes, the
/// principal axes of the points, and rotations of the best so far about each
/// of its axes in 1.5-degree steps (two rounds). The points' convex hull has
/// the same box, so this is the box fitted to the hull.
Obb tight_obb(const std::vector<Eigen::Vector3d>& points);

/// Shapes closer than this (m) count as touching, and touching counts as a
/// collision, as in FCL: a configuration is free only with a positive gap.
inline constexpr double kContactMargin = 1e-7;

/// Whether the two boxes overlap or lie within `margin` of each other
/// (15-axis separating axis test). A negative margin requires a penetration deeper than -margin.
bool obb_overlap(const Obb& a, const Obb& b, double margin = kContactMargin);

/// Whether a triangle overlaps the box or lies within `margin` of it (13-axis separating axis test).
bool obb_triangle_overlap(const Obb& box, const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                          const Eigen::Vector3d& v2, double margin = kContactMargin);

/// Triangles enclosing a shape (for ray casting and triangle tests): boxes are
/// exact, cylinders and spheres are circumscribed polyhedra (they contain the
/// true shape), meshes are taken as they are. Vertices in the owner's frame.
formats::TriangleMesh tessellate(const formats::Shape& s, int segments = 24);

}  // namespace teamgrasp::precompute
