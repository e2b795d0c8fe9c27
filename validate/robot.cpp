#include "validate/robot.hpp"

#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <array>
#include <map>
#include <optional>
#include <set>

#include "formats/error.hpp"
#include "validate/fcl_shapes.hpp"

namespace teamgrasp::validate {

using Eigen::Vector3d;
using formats::Pose;

struct UrdfRobot::Kdl {
  KDL::Tree tree;
  std::unique_ptr<KDL::TreeFkSolverPos_recursive> fk;
  std::string root;                 // the URDF's root link (KDL's root segment)
  std::vector<std::string> segment;  // per link: the KDL segment name
  unsigned nq = 0;
  std::vector<int> arm_q;           // declared arm joint k -> q index
  std::vector<int> finger_q;        // declared finger joint -> q index
  std::vector<double> finger_lower;
  std::vector<double> rest;         // every q at 0 clamped into its limits
  double opening_min = 0;

  /// The joint tree of `model` (read from `file`), its solver, root and rest
  /// values; returns the q index of each movable joint by name.
  std::map<std::string, int> load(const urdf::ModelInterface& model, const std::string& file);
  /// The declared arm and finger joints' q indices and the fingers' lower limits.
  void declare_joints(const formats::RobotModel& declared, const urdf::ModelInterface& model,
                      const std::map<std::string, int>& q_of, const std::string& file);
};

namespace {

Pose pose_of(const urdf::Pose& p) {
  Pose out = Pose::Identity();
  out.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  out.translation() = Vector3d(p.position.x, p.position.y, p.position.z);
  return out;
}

Pose pose_of(const KDL::Frame& f) {
  Pose out = Pose::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = f.M(r, c);
    out.translation()[r] = f.p[r];
  }
  return out;
}

int q_index(const std::map<std::string, int>& q_of, const std::string& joint, const std::string& file) {
  auto it = q_of.find(joint);
  if (it == q_of.end()) throw formats::InputError(file, "", "validate: joint \"" + joint + "\" is not a movable joint of the URDF");
  return it->second;
}

std::set<std::string> joint_names(const formats::RobotModel& declared, const std::vector<int>& joints) {
  std::set<std::string> names;
  for (int j : joints) names.insert(declared.joints[j].name);
  return names;
}

// The base's subtree, breadth first from the base link (parents before children).
struct Subtree {
  std::vector<std::string> links;
  std::map<std::string, int> index;   // link name -> index in links
  std::vector<std::string> body;      // per link: the last arm or finger joint above it ("" = the base's body)
  std::vector<char> finger_link;
  std::vector<Vector3d> closing_link;
  std::vector<int> parent_link;
};

Subtree base_subtree(const urdf::ModelInterface& model, const std::string& base, const std::set<std::string>& arm_names,
                     const std::set<std::string>& finger_names) {
  Subtree t;
  std::deque<std::string> todo{base};
  while (!todo.empty()) {
    const std::string name = todo.front();
    todo.pop_front();
    const auto link = model.getLink(name);
    const int l = static_cast<int>(t.links.size());
    t.index[name] = l;
    t.links.push_back(name);
    std::string b;
    char f = 0;
    Vector3d d = Vector3d::Zero();
    int parent = -1;
    if (l > 0) {
      const auto& pj = link->parent_joint;
      parent = t.index.at(pj->parent_link_name);
      const bool is_arm = arm_names.count(pj->name) > 0, is_finger = finger_names.count(pj->name) > 0;
      b = is_arm || is_finger ? pj->name : t.body[parent];
      f = is_finger || t.finger_link[parent];
      if (is_finger) {
        d = -Vector3d(pj->axis.x, pj->axis.y, pj->axis.z).normalized();
      } else if (t.closing_link[parent].squaredNorm() > 0) {
        d = pose_of(pj->parent_to_joint_origin_transform).linear().transpose() * t.closing_link[parent];
      }
    }
    t.body.push_back(b);
    t.finger_link.push_back(f);
    t.closing_link.push_back(d);
    t.parent_link.push_back(parent);
    for (const auto& child : link->child_links) todo.push_back(child->name);
  }
  return t;
}

// The shape of one <collision> element in its link frame (meshes resolved
// against the URDF's folder `dir`); none for a geometry of another kind.
std::optional<formats::Shape> collision_shape(const urdf::Collision& c, const std::string& dir,
                                              const formats::RobotModel& declared, const std::string& file) {
  formats::Shape s;
  const Pose origin = pose_of(c.origin);
  switch (c.geometry->type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(*c.geometry);
      s = formats::Shape::box({b.dim.x, b.dim.y, b.dim.z}, origin);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cy = static_cast<const urdf::Cylinder&>(*c.geometry);
      s = formats::Shape::cylinder(cy.radius, cy.length, origin);
      break;
    }
    case urdf::Geometry::SPHERE:
      s = formats::Shape::sphere(static_cast<const urdf::Sphere&>(*c.geometry).radius, origin);
      break;
    case urdf::Geometry::MESH: {
      const auto& me = static_cast<const urdf::Mesh&>(*c.geometry);
      const std::string path = formats::resolve_mesh_uri(me.filename, dir, declared.package_path);
      if (path.empty()) throw formats::InputError(file, "", "validate: mesh \"" + me.filename + "\" not found");
      s.kind = formats::Shape::Kind::Mesh;
      s.mesh = formats::load_mesh(path, {me.scale.x, me.scale.y, me.scale.z});
      s.pose = origin;
      break;
    }
    default: return std::nullopt;
  }
  return s;
}

// Self-collision pairs: the model's definition (formats::self_collision_pairs,
// the same for the precompute), mapped onto the shapes of `links`.
std::vector<std::pair<int, int>> self_collision_shape_pairs(const formats::RobotModel& declared,
                                                            const std::vector<std::string>& links,
                                                            const std::vector<std::pair<int, formats::Shape>>& shapes,
                                                            const std::string& file) {
  std::map<std::pair<int, int>, int> shape_of;  // (declared link, collision index) -> shape
  {
    std::map<int, int> seen;  // per link of ours: shapes so far
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      const int l = shapes[i].first;
      shape_of[{declared.find_link(links[l]), seen[l]++}] = static_cast<int>(i);
    }
  }
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [a, b] : formats::self_collision_pairs(declared)) {
    const auto ia = shape_of.find({a.link, a.index}), ib = shape_of.find({b.link, b.index});
    if (ia == shape_of.end() || ib == shape_of.end())
      throw formats::InputError(file, "", "validate: the URDF's collision shapes do not match the loaded model's");
    pairs.emplace_back(ia->second, ib->second);
  }
  return pairs;
}

}  // namespace

std::map<std::string, int> UrdfRobot::Kdl::load(const urdf::ModelInterface& model, const std::string& file) {
  if (!kdl_parser::treeFromUrdfModel(model, tree))
    throw formats::InputError(file, "", "validate: kdl_parser cannot build the joint tree");
  fk = std::make_unique<KDL::TreeFkSolverPos_recursive>(tree);
  root = model.getRoot()->name;
  nq = tree.getNrOfJoints();
  rest.assign(nq, 0.0);
  std::map<std::string, int> q_of;  // joint name -> q index
  for (const auto& [name, el] : tree.getSegments()) {
    const KDL::Segment& seg = GetTreeElementSegment(el);
    if (seg.getJoint().getType() == KDL::Joint::None) continue;
    q_of[seg.getJoint().getName()] = static_cast<int>(GetTreeElementQNr(el));
  }
  for (const auto& [name, joint] : model.joints_) {
    auto it = q_of.find(name);
    if (it == q_of.end() || !joint->limits || joint->type == urdf::Joint::CONTINUOUS) continue;
    rest[it->second] = std::clamp(0.0, joint->limits->lower, joint->limits->upper);
  }
  return q_of;
}

void UrdfRobot::Kdl::declare_joints(const formats::RobotModel& declared, const urdf::ModelInterface& model,
                                    const std::map<std::string, int>& q_of, const std::string& file) {
  for (int j : declared.arm_joints) arm_q.push_back(q_index(q_of, declared.joints[j].name, file));
  for (int j : declared.finger_joints) {
    const std::string& name = declared.joints[j].name;
    finger_q.push_back(q_index(q_of, name, file));
    const auto uj = model.getJoint(name);
    finger_lower.push_back(uj && uj->limits ? uj->limits->lower : 0.0);
  }
  opening_min = declared.opening_min;
}

UrdfRobot::UrdfRobot(const formats::RobotModel& declared) : kdl_(std::make_unique<Kdl>()) {
  const std::string& file = declared.urdf_path;
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(file);
  if (!model) throw formats::InputError(file, "", "validate: urdfdom cannot read the URDF again");
  // KDL has no place for the root link's inertia (kdl_parser warns about it); it is not needed here.
  for (auto& [name, link] : model->links_) link->inertial.reset();
  const std::map<std::string, int> q_of = kdl_->load(*model, file);
  kdl_->declare_joints(declared, *model, q_of, file);
  tool_frame_ = declared.tool_frame;
  base_height_ = declared.base_height;

  // The base's subtree, breadth first from the declared base link.
  const std::string base = declared.links.at(0).name;
  if (!model->getLink(base)) throw formats::InputError(file, "", "validate: no link \"" + base + "\"");
  Subtree sub = base_subtree(*model, base, joint_names(declared, declared.arm_joints), joint_names(declared, declared.finger_joints));
  links_ = std::move(sub.links);
  kdl_->segment = links_;
  const std::string& tip = declared.links.at(declared.tip_link).name;
  tip_ = sub.index.count(tip) ? sub.index[tip] : -1;
  if (tip_ < 0) throw formats::InputError(file, "", "validate: the tip link is not below the base");

  // Collision geometry from the URDF's own <collision> elements.
  const std::string dir = std::filesystem::path(file).parent_path().string();
  for (std::size_t l = 0; l < links_.size(); ++l) {
    const auto link = model->getLink(links_[l]);
    for (const auto& c : link->collision_array) {
      if (!c || !c->geometry) continue;
      const std::optional<formats::Shape> s = collision_shape(*c, dir, declared, file);
      if (!s) continue;
      shapes_.emplace_back(static_cast<int>(l), *s);
      is_finger_.push_back(sub.finger_link[l]);
      on_base_.push_back(sub.body[l].empty());
      closing_.push_back(sub.finger_link[l] ? sub.closing_link[l] : Vector3d::Zero());
    }
  }

  self_pairs_ = self_collision_shape_pairs(declared, links_, shapes_, file);
}

UrdfRobot::~UrdfRobot() = default;
UrdfRobot::UrdfRobot(UrdfRobot&&) noexcept = default;
UrdfRobot& UrdfRobot::operator=(UrdfRobot&&) noexcept = default;

std::vector<Pose> UrdfRobot::link_poses(double x, double y, double yaw, const double* arm, double opening) const {
  KDL::JntArray q(kdl_->nq);
  for (unsigned i = 0; i < kdl_->nq; ++i) q(i) = kdl_->rest[i];
  for (std::size_t k = 0; k < kdl_->arm_q.size(); ++k) q(kdl_->arm_q[k]) = arm[k];
  for (std::size_t k = 0; k < kdl_->finger_q.size(); ++k)
    q(kdl_->finger_q[k]) = kdl_->finger_lower[k] + 0.5 * (opening - kdl_->opening_min);
  // The base link's frame: the planar pose, raised by the declared base height.
  Pose world = Pose::Identity();
  world.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  world.translation() = Vector3d(x, y, base_height_);
  KDL::Frame base_in_root = KDL::Frame::Identity();
  if (links_[0] != kdl_->root) kdl_->fk->JntToCart(q, base_in_root, kdl_->segment[0]);
  const Pose root_in_world = world * pose_of(base_in_root).inverse();
  std::vector<Pose> out(links_.size());
  for (std::size_t l = 0; l < links_.size(); ++l) {
    KDL::Frame f = KDL::Frame::Identity();
    if (links_[l] != kdl_->root) kdl_->fk->JntToCart(q, f, kdl_->segment[l]);
    out[l] = root_in_world * pose_of(f);
  }
  return out;
}

Pose UrdfRobot::tool(const std::vector<Pose>& T) const { return T[tip_] * tool_frame_; }

// ---- triangles and the pad rule ------------------------------------------------

formats::TriangleMesh shape_triangles(const formats::Shape& s) {
  formats::TriangleMesh m;
  auto add = [&](const Vector3d& v) {
    m.vertices.push_back(s.pose * v);
    return static_cast<std::uint32_t>(m.vertices.size() - 1);
  };
  // A prism over a convex polygon (counter-clockwise in x, y) from z0 to z1.
  auto prism = [&](const std::vector<Eigen::Vector2d>& poly, double z0, double z1) {
    const std::uint32_t n = static_cast<std::uint32_t>(poly.size()), b = static_cast<std::uint32_t>(m.vertices.size());
    for (const auto& p : poly) add({p.x(), p.y(), z0});
    for (const auto& p : poly) add({p.x(), p.y(), z1});
    for (std::uint32_t i = 1; i + 1 < n; ++i) {
      m.triangles.push_back({b, b + i + 1, b + i});
      m.triangles.push_back({b + n, b + n + i, b + n + i + 1});
    }
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t j = (i + 1) % n;
      m.triangles.push_back({b + i, b + j, b + n + j});
      m.triangles.push_back({b + i, b + n + j, b + n + i});
    }
  };
  switch (s.kind) {
    case formats::Shape::Kind::Box: {
      const Vector3d h = 0.5 * s.size;
      prism({{-h.x(), -h.y()}, {h.x(), -h.y()}, {h.x(), h.y()}, {-h.x(), h.y()}}, -h.z(), h.z());
      break;
    }
    case formats::Shape::Kind::Cylinder: {
      const int n = 32;
      const double R = s.radius / std::cos(M_PI / n);
      std::vector<Eigen::Vector2d> poly;
      for (int k = 0; k < n; ++k) poly.emplace_back(R * std::cos(2 * M_PI * k / n), R * std::sin(2 * M_PI * k / n));
      prism(poly, -0.5 * s.length, 0.5 * s.length);
      break;
    }
    case formats::Shape::Kind::Sphere: {
      // An octahedron subdivided three times, its vertices on the unit sphere,
      // scaled so that every face plane lies at least r from the centre: it
      // contains the sphere (its circumradius is under 1.05 r).
      std::vector<Vector3d> v = {Vector3d::UnitX(), -Vector3d::UnitX(), Vector3d::UnitY(),
                                 -Vector3d::UnitY(), Vector3d::UnitZ(), -Vector3d::UnitZ()};
      std::vector<std::array<std::uint32_t, 3>> f = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                                     {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
      for (int level = 0; level < 3; ++level) {
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
        auto middle = [&](std::uint32_t a, std::uint32_t b) {
          const auto key = std::minmax(a, b);
          auto it = mid.find(key);
          if (it != mid.end()) return it->second;
          v.push_back((v[a] + v[b]).normalized());
          return mid[key] = static_cast<std::uint32_t>(v.size() - 1);
        };
        std::vector<std::array<std::uint32_t, 3>> g;
        for (const auto& t : f) {
          const std::uint32_t ab = middle(t[0], t[1]), bc = middle(t[1], t[2]), ca = middle(t[2], t[0]);
          g.push_back({t[0], ab, ca});
          g.push_back({ab, t[1], bc});
          g.push_back({ca, bc, t[2]});
          g.push_back({ab, bc, ca});
        }
        f = std::move(g);
      }
      double inradius = 1;
      for (const auto& t : f) {
        const Vector3d n = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]).normalized();
        inradius = std::min(inradius, std::abs(n.dot(v[t[0]])));
      }
      const auto base = static_cast<std::uint32_t>(m.vertices.size());
      for (const auto& p : v) add(p * (s.radius / inradius));
      for (const auto& t : f) m.triangles.push_back({base + t[0], base + t[1], base + t[2]});
      break;
    }
    case formats::Shape::Kind::Mesh:
      for (const auto& v : s.mesh->vertices) add(v);
      m.triangles = s.mesh->triangles;
      break;
  }
  return m;
}

formats::TriangleMesh pad_forbidden_mesh(const formats::Shape& s, const Vector3d& closing, double pad_tolerance) {
  const formats::TriangleMesh all = shape_triangles(s);
  formats::TriangleMesh out;
  if (all.vertices.empty()) return out;
  const Vector3d d = closing.normalized();
  double top = -1e300, bottom = 1e300;
  for (const auto& v : all.vertices) {
    top = std::max(top, d.dot(v));
    bottom = std::min(bottom, d.dot(v));
  }
  const double cut = top - std::max(0.0, pad_tolerance);
  if (cut <= bottom) return out;
  // Keep d.x <= cut: clip every triangle (Sutherland-Hodgman on one plane),
  // collect the cut segments, and close the cut with a fan about their centroid.
  std::vector<std::pair<Vector3d, Vector3d>> segments;
  auto add_tri = [&](const Vector3d& a, const Vector3d& b, const Vector3d& c) {
    const auto i = static_cast<std::uint32_t>(out.vertices.size());
    out.vertices.push_back(a);
    out.vertices.push_back(b);
    out.vertices.push_back(c);
    out.triangles.push_back({i, i + 1, i + 2});
  };
  for (const auto& t : all.triangles) {
    std::vector<Vector3d> poly;
    std::vector<Vector3d> on_cut;
    for (int e = 0; e < 3; ++e) {
      const Vector3d& p = all.vertices[t[e]];
      const Vector3d& q = all.vertices[t[(e + 1) % 3]];
      const double sp = d.dot(p) - cut, sq = d.dot(q) - cut;
      if (sp <= 0) poly.push_back(p);
      if (std::abs(sp) <= 1e-12 && on_cut.size() < 2) on_cut.push_back(p);  // a vertex on the plane
      if ((sp < -1e-12 && sq > 1e-12) || (sp > 1e-12 && sq < -1e-12)) {
        const Vector3d x = p + (sp / (sp - sq)) * (q - p);
        poly.push_back(x);
        on_cut.push_back(x);
      }
    }
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) add_tri(poly[0], poly[k], poly[k + 1]);
    if (on_cut.size() == 2) segments.emplace_back(on_cut[0], on_cut[1]);
  }
  if (!segments.empty()) {
    Vector3d centre = Vector3d::Zero();
    for (const auto& [a, b] : segments) centre += a + b;
    centre /= static_cast<double>(2 * segments.size());
    for (const auto& [a, b] : segments) add_tri(centre, a, b);
  }
  return out;
}

}  // namespace teamgrasp::validate
