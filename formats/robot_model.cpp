#include "formats/robot_model.hpp"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "formats/error.hpp"

namespace fs = std::filesystem;

namespace teamgrasp::formats {

const char* to_string(JointType t) {
  switch (t) {
    case JointType::Fixed: return "fixed";
    case JointType::Revolute: return "revolute";
    case JointType::Continuous: return "continuous";
    case JointType::Prismatic: return "prismatic";
  }
  return "?";
}

int RobotModel::find_link(const std::string& n) const {
  for (std::size_t i = 0; i < links.size(); ++i)
    if (links[i].name == n) return static_cast<int>(i);
  return -1;
}

int RobotModel::find_joint(const std::string& n) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == n) return static_cast<int>(i);
  return -1;
}

std::vector<double> RobotModel::joint_values(const double* q, double opening) const {
  std::vector<double> v(joints.size(), 0.0);
  for (std::size_t j = 0; j < joints.size(); ++j)
    if (joints[j].type != JointType::Fixed) v[j] = std::clamp(0.0, joints[j].lower, joints[j].upper);
  for (std::size_t k = 0; k < arm_joints.size(); ++k) v[arm_joints[k]] = q[k];
  for (int f : finger_joints) v[f] = joints[f].lower + 0.5 * (opening - opening_min);
  return v;
}

bool RobotModel::within_limits(const double* q, double tol) const {
  for (std::size_t k = 0; k < arm_joints.size(); ++k) {
    const Joint& j = joints[arm_joints[k]];
    if (j.type == JointType::Continuous) continue;
    if (q[k] < j.lower - tol || q[k] > j.upper + tol) return false;
  }
  return true;
}

std::string resolve_mesh_uri(const std::string& uri, const std::string& urdf_dir,
                             const std::vector<std::string>& package_path) {
  auto exists = [](const fs::path& p) { return fs::is_regular_file(p); };
  const std::string pkg = "package://", file = "file://";
  if (uri.rfind(pkg, 0) == 0) {
    const std::string rest = uri.substr(pkg.size());
    const auto slash = rest.find('/');
    const std::string name = rest.substr(0, slash);
    const std::string rel = slash == std::string::npos ? "" : rest.substr(slash + 1);
    for (const auto& dir : package_path) {
      // Either DIR holds the package folder, or DIR is the package folder.
      if (exists(fs::path(dir) / name / rel)) return (fs::path(dir) / name / rel).string();
      if (fs::path(dir).filename() == name && exists(fs::path(dir) / rel))
        return (fs::path(dir) / rel).string();
    }
    return "";
  }
  std::string p = uri;
  if (p.rfind(file, 0) == 0) p = p.substr(file.size());
  fs::path path(p);
  if (path.is_relative()) path = fs::path(urdf_dir) / path;
  return exists(path) ? path.string() : "";
}

namespace {

Pose to_pose(const urdf::Pose& p) {
  Pose out = Pose::Identity();
  out.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                     .normalized()
                     .toRotationMatrix();
  out.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return out;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open robot description");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A URDF geometry as a Shape placed at `origin` in its link's frame.
Shape read_shape(const urdf::Geometry& g, const Pose& origin, const std::string& link, const char* what,
                 const std::string& urdf_file, const std::string& urdf_dir, const RobotSpec& spec) {
  switch (g.type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(g);
      return Shape::box({b.dim.x, b.dim.y, b.dim.z}, origin);
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cy = static_cast<const urdf::Cylinder&>(g);
      return Shape::cylinder(cy.radius, cy.length, origin);
    }
    case urdf::Geometry::SPHERE: return Shape::sphere(static_cast<const urdf::Sphere&>(g).radius, origin);
    case urdf::Geometry::MESH: break;
  }
  const auto& me = static_cast<const urdf::Mesh&>(g);
  const std::string path = resolve_mesh_uri(me.filename, urdf_dir, spec.package_path);
  if (path.empty())
    throw InputError(urdf_file, "",
                     "link \"" + link + "\": " + what + " mesh \"" + me.filename +
                         "\" not found (package:// URIs are searched in --package-path "
                         "and TEAMGRASP_PACKAGE_PATH)");
  Shape s;
  s.kind = Shape::Kind::Mesh;
  s.pose = origin;
  try {
    s.mesh = load_mesh(path, {me.scale.x, me.scale.y, me.scale.z});
  } catch (const std::exception& e) {
    throw InputError(urdf_file, "", "link \"" + link + "\": cannot load " + what + " mesh \"" + path + "\": " + e.what());
  }
  return s;
}

}  // namespace

RobotModel load_robot(const RobotSpec& spec) {
  const std::string& urdf_file = spec.urdf_path;
  const std::string xml = read_text(urdf_file);
  if (xml.find("<robot") == std::string::npos)
    throw InputError(urdf_file, "", "not a URDF file: no <robot> element");
  urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf)
    throw InputError(urdf_file, "",
                     "malformed URDF: urdfdom could not parse it (check that every link "
                     "and joint is well formed and that the links form one tree)");

  RobotModel m;
  m.name = urdf->getName();
  m.urdf_path = urdf_file;
  m.tool_frame = spec.tool_frame;
  m.opening_min = spec.opening_min;
  m.opening_max = spec.opening_max;

  auto base = urdf->getLink(spec.base_link);
  if (!base)
    throw InputError(spec.problem_file, spec.base_pointer,
                     "\"" + spec.base_link + "\" is not a link of " + urdf_file);

  // Breadth-first over the subtree of the base link.
  const std::string urdf_dir = fs::path(urdf_file).parent_path().string();
  std::deque<std::pair<urdf::LinkConstSharedPtr, int>> queue;  // link, parent joint index
  queue.emplace_back(base, -1);
  while (!queue.empty()) {
    auto [ul, pj] = queue.front();
    queue.pop_front();
    Link link;
    link.name = ul->name;
    link.parent_joint = pj;
    for (const auto& c : ul->collision_array) {
      if (!c || !c->geometry) continue;
      link.collisions.push_back(read_shape(*c->geometry, to_pose(c->origin), ul->name, "collision", urdf_file, urdf_dir, spec));
    }
    if (spec.load_visuals)
      for (const auto& v : ul->visual_array) {
        if (!v || !v->geometry) continue;
        Visual vis;
        vis.shape = read_shape(*v->geometry, to_pose(v->origin), ul->name, "visual", urdf_file, urdf_dir, spec);
        vis.material = v->material_name;
        if (v->material) {
          const auto& c = v->material->color;
          // urdfdom leaves a material without <color> at (0, 0, 0, 0): no colour given.
          if (c.r != 0 || c.g != 0 || c.b != 0 || c.a != 0) {
            auto unit = [](double x) { return std::isfinite(x) ? std::clamp(x, 0.0, 1.0) : 1.0; };
            vis.has_colour = true;
            vis.rgba = Eigen::Vector4d(unit(c.r), unit(c.g), unit(c.b), unit(c.a));
          }
        }
        if (!vis.has_colour && vis.shape.kind == Shape::Kind::Mesh && vis.shape.mesh->has_colour) {
          vis.has_colour = true;
          vis.rgba = vis.shape.mesh->colour;
        }
        link.visuals.push_back(std::move(vis));
      }
    const int li = static_cast<int>(m.links.size());
    m.links.push_back(std::move(link));
    if (pj >= 0) m.joints[pj].child_link = li;
    for (const auto& uj : ul->child_joints) {
      Joint j;
      j.name = uj->name;
      j.parent_link = li;
      j.origin = to_pose(uj->parent_to_joint_origin_transform);
      Eigen::Vector3d axis(uj->axis.x, uj->axis.y, uj->axis.z);
      switch (uj->type) {
        case urdf::Joint::FIXED: j.type = JointType::Fixed; break;
        case urdf::Joint::REVOLUTE: j.type = JointType::Revolute; break;
        case urdf::Joint::CONTINUOUS: j.type = JointType::Continuous; break;
        case urdf::Joint::PRISMATIC: j.type = JointType::Prismatic; break;
        default:
          // Floating and planar joints inside the robot are held at zero.
          j.type = JointType::Fixed;
          break;
      }
      if (j.type != JointType::Fixed) {
        if (axis.norm() < 1e-12)
          throw InputError(urdf_file, "", "joint \"" + j.name + "\" has a zero axis");
        j.axis = axis.normalized();
      }
      if (j.type == JointType::Continuous) {
        j.lower = -M_PI;
        j.upper = M_PI;
      } else if (j.type != JointType::Fixed) {
        if (!uj->limits)
          throw InputError(urdf_file, "", "joint \"" + j.name + "\" (" + to_string(j.type) +
                                              ") has no <limit> element");
        j.lower = uj->limits->lower;
        j.upper = uj->limits->upper;
        if (!(j.lower <= j.upper))
          throw InputError(urdf_file, "", "joint \"" + j.name + "\" has lower limit " +
                                              std::to_string(j.lower) + " above upper limit " +
                                              std::to_string(j.upper));
      }
      const int ji = static_cast<int>(m.joints.size());
      m.joints.push_back(std::move(j));
      auto child = urdf->getLink(uj->child_link_name);
      if (!child) throw InputError(urdf_file, "", "joint \"" + uj->name + "\" has no child link");
      queue.emplace_back(child, ji);
    }
  }

  m.arm_root_link = m.find_link(spec.arm_root);
  if (m.arm_root_link < 0) {
    const bool in_urdf = static_cast<bool>(urdf->getLink(spec.arm_root));
    throw InputError(spec.problem_file, spec.root_pointer,
                     "\"" + spec.arm_root + "\" " +
                         (in_urdf ? "is not below the base link \"" + spec.base_link + "\""
                                  : "is not a link of " + urdf_file));
  }
  m.tip_link = m.find_link(spec.arm_tip);
  if (m.tip_link < 0) {
    const bool in_urdf = static_cast<bool>(urdf->getLink(spec.arm_tip));
    throw InputError(spec.problem_file, spec.tip_pointer,
                     "\"" + spec.arm_tip + "\" " +
                         (in_urdf ? "is not below the base link \"" + spec.base_link + "\""
                                  : "is not a link of " + urdf_file));
  }
  // Walk up from the tip; the root must be met on the way.
  std::vector<int> up;
  bool found_root = false;
  for (int l = m.tip_link; m.links[l].parent_joint >= 0; l = m.joints[m.links[l].parent_joint].parent_link) {
    if (l == m.arm_root_link) found_root = true;
    up.push_back(m.links[l].parent_joint);
  }
  if (m.tip_link == m.arm_root_link || (!found_root && m.arm_root_link != 0))
    throw InputError(spec.problem_file, spec.tip_pointer,
                     "\"" + spec.arm_tip + "\" is not below the arm root \"" + spec.arm_root + "\"");
  std::reverse(up.begin(), up.end());
  m.chain_joints = up;
  bool below_root = m.arm_root_link == 0;
  for (int ji : up) {
    const Joint& j = m.joints[ji];
    if (j.parent_link == m.arm_root_link) below_root = true;
    if (!below_root && j.type != JointType::Fixed)
      throw InputError(spec.problem_file, spec.root_pointer,
                       "joint \"" + j.name + "\" between the base link \"" + spec.base_link +
                           "\" and the arm root \"" + spec.arm_root +
                           "\" is not fixed; the arm root must be rigidly attached to the base");
    if (below_root && j.type != JointType::Fixed) m.arm_joints.push_back(ji);
  }
  if (m.arm_joints.empty())
    throw InputError(spec.problem_file, spec.tip_pointer,
                     "the chain from \"" + spec.arm_root + "\" to \"" + spec.arm_tip +
                         "\" has no movable joint");

  for (std::size_t k = 0; k < spec.finger_joints.size(); ++k) {
    const int ji = m.find_joint(spec.finger_joints[k]);
    const std::string ptr = spec.fingers_pointer + "/" + std::to_string(k);
    if (ji < 0)
      throw InputError(spec.problem_file, ptr, "\"" + spec.finger_joints[k] + "\" is not a joint below the base link");
    if (m.joints[ji].type != JointType::Prismatic)
      throw InputError(spec.problem_file, ptr,
                       "finger joint \"" + spec.finger_joints[k] + "\" is " +
                           to_string(m.joints[ji].type) + ", expected prismatic");
    if (std::find(m.chain_joints.begin(), m.chain_joints.end(), ji) != m.chain_joints.end())
      throw InputError(spec.problem_file, ptr,
                       "finger joint \"" + spec.finger_joints[k] + "\" lies on the arm chain");
    const Joint& j = m.joints[ji];
    const double travel = 0.5 * (spec.opening_max - spec.opening_min);
    if (travel > j.upper - j.lower + 1e-9) {
      std::ostringstream os;
      os << "opening range [" << spec.opening_min << ", " << spec.opening_max << "] needs "
         << travel << " m of travel per finger, but \"" << j.name << "\" allows only "
         << (j.upper - j.lower) << " m";
      throw InputError(spec.problem_file, spec.opening_pointer, os.str());
    }
    m.finger_joints.push_back(ji);
  }
  if (spec.base_height != 0) {
    Pose lift = Pose::Identity();
    lift.translation() = Eigen::Vector3d(0, 0, spec.base_height);
    for (auto& j : m.joints)
      if (j.parent_link == 0) j.origin = lift * j.origin;
    for (auto& s : m.links[0].collisions) s.pose = lift * s.pose;
    for (auto& v : m.links[0].visuals) v.shape.pose = lift * v.shape.pose;
    m.base_height = spec.base_height;
  }
  return m;
}

std::vector<Pose> rest_link_poses(const RobotModel& m) {
  std::vector<double> q(m.dof(), 0.0);
  const std::vector<double> v = m.joint_values(q.data(), m.opening_min);
  std::vector<Pose> T(m.links.size(), Pose::Identity());
  for (std::size_t ji = 0; ji < m.joints.size(); ++ji) {
    const Joint& j = m.joints[ji];
    Pose motion = Pose::Identity();
    if (j.type == JointType::Prismatic) motion.translation() = j.axis * v[ji];
    else if (j.type != JointType::Fixed) motion.linear() = Eigen::AngleAxisd(v[ji], j.axis).toRotationMatrix();
    T[j.child_link] = T[j.parent_link] * j.origin * motion;
  }
  return T;
}

double lowest_z(const Shape& s, const Pose& owner) {
  const Pose P = owner * s.pose;
  const Eigen::Matrix3d R = P.linear();
  const double z = P.translation().z();
  switch (s.kind) {
    case Shape::Kind::Box:
      return z - 0.5 * (std::abs(R(2, 0)) * s.size.x() + std::abs(R(2, 1)) * s.size.y() + std::abs(R(2, 2)) * s.size.z());
    case Shape::Kind::Cylinder: {
      const double c = std::abs(R(2, 2));  // |cos| of the axis against world z
      return z - 0.5 * s.length * c - s.radius * std::sqrt(std::max(0.0, 1.0 - c * c));
    }
    case Shape::Kind::Sphere: return z - s.radius;
    case Shape::Kind::Mesh: {
      double lo = 1e300;
      for (const auto& v : s.mesh->vertices) lo = std::min(lo, (P * v).z());
      return lo;
    }
  }
  return z;
}

std::vector<BelowFloor> base_shapes_below_floor(const RobotModel& m, double tol) {
  // A link moves with the arm or the fingers when an arm or finger joint lies
  // between it and the base; joints come after their parent link's joint.
  std::vector<char> moves(m.links.size(), 0);
  for (std::size_t ji = 0; ji < m.joints.size(); ++ji) {
    const Joint& j = m.joints[ji];
    const bool own = std::find(m.arm_joints.begin(), m.arm_joints.end(), static_cast<int>(ji)) != m.arm_joints.end() ||
                     std::find(m.finger_joints.begin(), m.finger_joints.end(), static_cast<int>(ji)) != m.finger_joints.end();
    moves[j.child_link] = moves[j.parent_link] || own;
  }
  const std::vector<Pose> T = rest_link_poses(m);
  std::vector<BelowFloor> out;
  for (std::size_t l = 0; l < m.links.size(); ++l) {
    if (moves[l]) continue;
    double lo = 1e300;
    for (const auto& s : m.links[l].collisions) lo = std::min(lo, lowest_z(s, T[l]));
    if (lo < -tol) out.push_back({m.links[l].name, -lo});
  }
  return out;
}

}  // namespace teamgrasp::formats
