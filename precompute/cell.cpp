#include "precompute/cell.hpp"

#include <algorithm>
#include <stdexcept>

#include "formats/mesh.hpp"
#include "precompute/obb.hpp"

namespace teamgrasp::precompute {

namespace {

formats::cell::Pose12 pose12(const formats::Pose& p) {
  formats::cell::Pose12 out{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[3 * i + j] = p.linear()(i, j);
  for (int k = 0; k < 3; ++k) out[9 + k] = p.translation()[k];
  return out;
}

}  // namespace

formats::cell::Geometry make_cell_geometry(const formats::Problem& pb) {
  formats::cell::Geometry g;
  for (const auto& type : pb.types) {
    const formats::RobotModel& m = type.model;
    formats::cell::TypeGeometry t;
    t.links = static_cast<std::uint32_t>(m.links.size());
    for (std::size_t ji = 0; ji < m.joints.size(); ++ji) {
      const formats::Joint& j = m.joints[ji];
      formats::cell::Joint J;
      J.parent_link = j.parent_link;
      J.child_link = j.child_link;
      J.motion = j.type == formats::JointType::Fixed ? 0 : j.type == formats::JointType::Prismatic ? 2 : 1;
      // RobotModel::joint_values: arm joints from q, fingers from the opening, the rest at 0 clamped.
      const auto arm = std::find(m.arm_joints.begin(), m.arm_joints.end(), static_cast<int>(ji));
      const bool finger = std::find(m.finger_joints.begin(), m.finger_joints.end(), static_cast<int>(ji)) != m.finger_joints.end();
      if (arm != m.arm_joints.end()) {
        J.arm_index = static_cast<std::int32_t>(arm - m.arm_joints.begin());
      } else if (finger) {
        J.constant = j.lower - 0.5 * m.opening_min;
        J.opening_gain = 0.5;
      } else if (j.type != formats::JointType::Fixed) {
        J.constant = std::clamp(0.0, j.lower, j.upper);
      }
      J.origin = pose12(j.origin);
      J.axis = {j.axis.x(), j.axis.y(), j.axis.z()};
      t.joints.push_back(J);
    }
    if (t.joints.size() + 1 != t.links)
      throw std::logic_error("make_cell_geometry: " + m.name + " has " + std::to_string(m.links.size()) + " links and " +
                             std::to_string(m.joints.size()) + " joints");
    for (std::size_t l = 0; l < m.links.size(); ++l)
      for (const auto& s : m.links[l].collisions) {
        const formats::TriangleMesh enclosing = tessellate(s);
        std::vector<Eigen::Vector3d> pts = enclosing.vertices;
        if (pts.size() > 8) {
          const auto hull = formats::convex_hull_mesh(pts);
          if (hull && !hull->vertices.empty()) pts = hull->vertices;
        }
        formats::cell::Hull h;
        h.link = static_cast<std::uint32_t>(l);
        for (const auto& p : pts) h.vertices.insert(h.vertices.end(), {p.x(), p.y(), p.z()});
        if (!pts.empty()) t.hulls.push_back(std::move(h));
      }
    g.types.push_back(std::move(t));
  }
  // Each part's triangles once, in its frame; each variable's parts as
  // placements of them at the operation.
  for (const auto& part : pb.parts) {
    std::vector<double> tri;
    for (const auto& s : part.shapes) {
      const formats::TriangleMesh m = tessellate(s);
      for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d& p = m.vertices[t[k]];
          tri.insert(tri.end(), {p.x(), p.y(), p.z()});
        }
    }
    g.part_triangles.push_back(std::move(tri));
  }
  for (const auto& var : pb.variables) {
    const auto& op = pb.operations[var.operation];
    auto& list = g.placements.emplace_back();
    for (const auto& placed : pb.input_parts(var.operation, var.input))
      list.push_back({static_cast<std::uint32_t>(placed.part), pose12(op.pose * placed.pose)});
  }
  return g;
}

PartGeometryCounts part_geometry_counts(const formats::Problem& pb) {
  PartGeometryCounts c;
  for (const auto& part : pb.parts)
    for (const auto& s : part.shapes) c.triangles += tessellate(s).triangles.size();
  for (const auto& var : pb.variables) c.placements += pb.input_parts(var.operation, var.input).size();
  return c;
}

std::vector<float> value_boxes(const formats::cell::Geometry& g, const std::vector<VariableValues>& values, std::uint32_t dof) {
  std::vector<float> out;
  std::vector<formats::cell::Pose12> poses;
  for (const auto& v : values)
    for (std::size_t i = 0; i < v.size(); ++i) {
      const auto& type = g.types.at(v.type[i]);
      formats::cell::link_poses(type, v.joints.data() + i * dof, dof, v.opening[i], v.x[i], v.y[i], v.yaw[i], poses);
      const auto b = formats::cell::value_box(type, poses);
      out.insert(out.end(), b.begin(), b.end());
    }
  return out;
}

}  // namespace teamgrasp::precompute
