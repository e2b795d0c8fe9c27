#include "render/scene.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <tuple>

#include "formats/error.hpp"
#include "precompute/collision.hpp"
#include "precompute/kinematics.hpp"
#include "precompute/obb.hpp"

namespace teamgrasp::render {

using formats::InputError;
using formats::Shape;

const char* to_string(Role r) {
  switch (r) {
    case Role::Group: return "group";
    case Role::Floor: return "floor";
    case Role::Obstacle: return "obstacle";
    case Role::Voxel: return "voxel";
    case Role::Part: return "part";
    case Role::Robot: return "robot";
  }
  return "?";
}

Colour robot_colour(int i) {
  // Ten well-separated hues (sRGB values, taken as linear by the renderer).
  static const Colour palette[] = {
      {0.12f, 0.47f, 0.71f}, {1.00f, 0.50f, 0.05f}, {0.17f, 0.63f, 0.17f}, {0.84f, 0.15f, 0.16f},
      {0.58f, 0.40f, 0.74f}, {0.55f, 0.34f, 0.29f}, {0.89f, 0.47f, 0.76f}, {0.74f, 0.74f, 0.13f},
      {0.09f, 0.75f, 0.81f}, {0.30f, 0.30f, 0.30f}};
  const int n = static_cast<int>(std::size(palette));
  return palette[((i % n) + n) % n];
}

namespace {

Colour part_colour(int part, const formats::Part& p) {
  // Small parts (screws) look like steel, the rest like light wood of varying shade.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const auto& s : p.shapes) {
    Eigen::Vector3d a, b;
    formats::shape_bounds(s, a, b);
    lo = lo.cwiseMin(a);
    hi = hi.cwiseMax(b);
  }
  if ((hi - lo).maxCoeff() < 0.06) return {0.62f, 0.64f, 0.68f};
  static const Colour wood[] = {{0.87f, 0.72f, 0.50f}, {0.80f, 0.62f, 0.42f}, {0.92f, 0.80f, 0.60f},
                                {0.76f, 0.57f, 0.37f}};
  return wood[part % 4];
}

/// A display mesh from triangles in their own frame: per-corner normals
/// averaged over the faces round a vertex within 40 degrees (smooth cylinders,
/// sharp box edges), vertices split where normals differ.
Mesh make_mesh(const std::string& name, const formats::TriangleMesh& tm) {
  const std::size_t T = tm.triangles.size(), V = tm.vertices.size();
  std::vector<Eigen::Vector3d> fn(T);
  for (std::size_t t = 0; t < T; ++t) {
    const auto& tri = tm.triangles[t];
    fn[t] = (tm.vertices[tri[1]] - tm.vertices[tri[0]]).cross(tm.vertices[tri[2]] - tm.vertices[tri[0]]);
  }
  // Faces around each vertex (CSR).
  std::vector<std::uint32_t> first(V + 1, 0), faces(3 * T);
  for (const auto& tri : tm.triangles)
    for (auto v : tri) ++first[v + 1];
  for (std::size_t v = 0; v < V; ++v) first[v + 1] += first[v];
  {
    std::vector<std::uint32_t> at(first.begin(), first.end() - 1);
    for (std::size_t t = 0; t < T; ++t)
      for (auto v : tm.triangles[t]) faces[at[v]++] = static_cast<std::uint32_t>(t);
  }
  const double crease = std::cos(40.0 * M_PI / 180.0);
  Mesh m;
  m.name = name;
  m.triangles.reserve(T);
  std::map<std::tuple<std::uint32_t, float, float, float>, std::uint32_t> seen;
  for (std::size_t t = 0; t < T; ++t) {
    const double len = fn[t].norm();
    const Eigen::Vector3d n0 = len > 0 ? Eigen::Vector3d(fn[t] / len) : Eigen::Vector3d::UnitZ();
    std::array<std::uint32_t, 3> out{};
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t v = tm.triangles[t][c];
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      for (std::uint32_t k = first[v]; k < first[v + 1]; ++k) {
        const Eigen::Vector3d& f = fn[faces[k]];
        const double fl = f.norm();
        if (fl > 0 && f.dot(n0) >= crease * fl) n += f;
      }
      n = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : n0;
      const Eigen::Vector3f nf = n.cast<float>();
      const auto key = std::make_tuple(v, nf.x(), nf.y(), nf.z());
      auto it = seen.find(key);
      if (it == seen.end()) {
        it = seen.emplace(key, static_cast<std::uint32_t>(m.vertices.size())).first;
        m.vertices.push_back(tm.vertices[v].cast<float>());
        m.normals.push_back(nf);
      }
      out[c] = it->second;
    }
    m.triangles.push_back(out);
  }
  return m;
}

Shape unplaced(Shape s) {
  s.pose = Pose::Identity();
  return s;
}

Eigen::Vector3d bounds_top(const Eigen::AlignedBox3d& b) {
  return {0.5 * (b.min().x() + b.max().x()), 0.5 * (b.min().y() + b.max().y()), b.max().z()};
}

class Builder {
 public:
  Builder(const formats::Problem& pb, const formats::PlanFile& plan, const SceneOptions& opt)
      : pb_(pb), plan_(plan), opt_(opt) {}

  PlanScene build() {
    out_.title = pb_.name.empty() ? filesystem_title() : pb_.name;
    for (const auto& r : plan_.robots) out_.robots.push_back({r.robot, r.name, r.type, robot_colour(r.robot)});
    if (opt_.motion_frames && opt_.motion_frames->motions && opt_.motion_frames->parts) {
      out_.operations = motion_views(*opt_.motion_frames);
    } else {
      for (std::size_t k = 0; k < plan_.operations.size(); ++k) out_.operations.push_back(operation_view(k));
      for (const auto& rg : plan_.regrasp_steps) regrasp_views(rg);
    }
    environment();
    if (opt_.motion_nodes) motion_nodes();
    return std::move(out_);
  }

 private:
  // Without a /name: the problem file's name, its stem, or its folder's name for "problem.json".
  const std::string& plan_file() const { return plan_.path.empty() ? plan_.problem : plan_.path; }

  std::string filesystem_title() const {
    std::error_code ec;
    std::filesystem::path p = std::filesystem::absolute(pb_.path, ec);
    if (ec) p = pb_.path;
    const std::string stem = p.stem().string();
    if (stem == "problem" && !p.parent_path().filename().empty()) return p.parent_path().filename().string();
    return stem;
  }

  int material(const std::string& name, const Colour& c) {
    const auto key = std::make_tuple(c.r, c.g, c.b);
    auto it = materials_.find(key);
    if (it != materials_.end()) return it->second;
    const int id = static_cast<int>(out_.materials.size());
    out_.materials.push_back({name, c});
    materials_.emplace(key, id);
    return id;
  }

  int mesh_of(const std::string& key, const Shape& s) {
    auto it = meshes_.find(key);
    if (it != meshes_.end()) return it->second;
    const int id = static_cast<int>(out_.meshes.size());
    out_.meshes.push_back(make_mesh(key, precompute::tessellate(unplaced(s), opt_.cylinder_segments)));
    meshes_.emplace(key, id);
    return id;
  }

  int unit_box() { return mesh_of("unit_box", Shape::box(Eigen::Vector3d::Ones(), Pose::Identity())); }

  /// Shape nodes of a part, in the part's frame.
  void part_shapes(Node& parent, int part, int input, Eigen::AlignedBox3d& box, const Pose& world) {
    const auto& p = pb_.parts[part];
    const int mat = material("part " + p.name, part_colour(part, p));
    for (std::size_t s = 0; s < p.shapes.size(); ++s) {
      Node n;
      n.name = p.name + "/" + std::to_string(s);
      n.pose = p.shapes[s].pose;
      n.mesh = mesh_of("part/" + p.name + "/" + std::to_string(s), p.shapes[s]);
      n.material = mat;
      n.role = Role::Part;
      n.input = input;
      extend(box, world * p.shapes[s].pose, out_.meshes[n.mesh]);
      parent.children.push_back(std::move(n));
    }
  }

  static void extend(Eigen::AlignedBox3d& box, const Pose& T, const Mesh& m) {
    for (const auto& v : m.vertices) box.extend(T * v.cast<double>());
  }

  /// A robot posed in the world, its links as children (poses relative to the base).
  Node robot_node(const formats::PlanInput& in, const std::string& where, Eigen::AlignedBox3d& box,
                  Eigen::AlignedBox3d& base_box) {
    const int t = pb_.find_type(in.robot_type);
    if (t < 0) throw InputError(plan_file(), where + "/robot_type", "robot type \"" + in.robot_type + "\" is not in the problem");
    const formats::RobotModel& m = pb_.types[t].model;
    // Numbers a picture can hold: a base within 10 km, joints within 1000 rad (or m).
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(in.base[k]) || std::abs(in.base[k]) > 1e4)
        throw InputError(plan_file(), where + "/base/" + std::to_string(k),
                         "base value " + std::to_string(in.base[k]) + " outside [-1e4, 1e4]");
    for (const auto& [name, value] : in.joints)
      if (!std::isfinite(value) || std::abs(value) > 1e3)
        throw InputError(plan_file(), where + "/joints/" + name, "joint value " + std::to_string(value) + " outside [-1e3, 1e3]");
    if (!std::isfinite(in.opening) || in.opening > 1e3)
      throw InputError(plan_file(), where + "/opening", "opening " + std::to_string(in.opening) + " outside [0, 1e3]");
    std::vector<double> q(m.dof(), 0.0);
    for (int d = 0; d < m.dof(); ++d) {
      const std::string& jn = m.joints[m.arm_joints[d]].name;
      auto it = std::find_if(in.joints.begin(), in.joints.end(), [&](const auto& j) { return j.first == jn; });
      if (it == in.joints.end()) throw InputError(plan_file(), where + "/joints", "no value for joint \"" + jn + "\"");
      q[d] = it->second;
    }
    const auto T = precompute::link_poses(m, in.base[0], in.base[1], in.base[2], q.data(), in.opening);
    Node robot;
    robot.name = in.robot_name;
    robot.pose = T[0];
    robot.role = Role::Group;
    robot.robot = in.robot;
    const Colour base = robot_colour(in.robot);
    add_links(robot, m, t, T, T[0], base, in.robot, box, -1, {}, &base_box);
    return robot;
  }

  /// One child per link with geometry (visuals, else collisions) under
  /// `parent`, whose world pose is `parent_world`; link l at world pose T[l];
  /// only links in `keep` when it is not empty.
  void add_links(Node& parent, const formats::RobotModel& m, int type, const std::vector<Pose>& T,
                 const Pose& parent_world, const Colour& base, int robot, Eigen::AlignedBox3d& box, int input,
                 const std::vector<int>& keep = {}, Eigen::AlignedBox3d* base_box = nullptr) {
    const Pose rel = parent_world.inverse();
    int first_shaped = -1;
    for (std::size_t l = 0; l < m.links.size(); ++l) {
      if (!keep.empty() && std::find(keep.begin(), keep.end(), static_cast<int>(l)) == keep.end()) continue;
      const auto& link = m.links[l];
      Node ln;
      ln.name = link.name;
      ln.pose = rel * T[l];
      ln.role = Role::Group;
      ln.robot = robot;
      auto add = [&](const Shape& s, int k, const char* what, const Eigen::Vector4d* rgba) {
        Node sn;
        sn.name = link.name + "/" + std::to_string(k);
        sn.pose = s.pose;
        sn.mesh = mesh_of(pb_.types[type].name + "/" + link.name + "/" + what + std::to_string(k), s);
        Colour c = base;
        if (rgba) {  // the model's own colour tints the identity colour
          c = {0.7f * base.r + 0.3f * float((*rgba)[0]), 0.7f * base.g + 0.3f * float((*rgba)[1]),
               0.7f * base.b + 0.3f * float((*rgba)[2])};
        }
        sn.material = material("robot " + std::to_string(robot), c);
        sn.role = Role::Robot;
        sn.robot = robot;
        sn.input = input;
        extend(box, parent_world * ln.pose * s.pose, out_.meshes[sn.mesh]);
        if (first_shaped < 0) first_shaped = static_cast<int>(l);  // the base's body: the first link with geometry
        if (base_box && first_shaped == static_cast<int>(l)) extend(*base_box, parent_world * ln.pose * s.pose, out_.meshes[sn.mesh]);
        ln.children.push_back(std::move(sn));
      };
      if (!link.visuals.empty()) {
        for (std::size_t k = 0; k < link.visuals.size(); ++k)
          add(link.visuals[k].shape, static_cast<int>(k), "visual", link.visuals[k].has_colour ? &link.visuals[k].rgba : nullptr);
      } else {
        for (std::size_t k = 0; k < link.collisions.size(); ++k)
          add(link.collisions[k], static_cast<int>(k), "collision", nullptr);
      }
      if (!ln.children.empty()) parent.children.push_back(std::move(ln));
    }
  }

  // The robots' links and the parts as nodes of their own, for the viewer to pose.
  void motion_nodes() {
    Node& root = out_.motion;
    root.name = "motion";
    Eigen::AlignedBox3d box;
    for (const auto& r : plan_.robots) {
      const int t = pb_.find_type(r.type);
      if (t < 0) throw InputError(plan_file(), "/robots", "robot type \"" + r.type + "\" is not in the problem");
      const formats::RobotModel& m = pb_.types[t].model;
      const std::vector<double> q(m.dof(), 0.0);
      const auto T = precompute::link_poses(m, 0, 0, 0, q.data(), m.opening_max);
      Node robot;
      robot.name = r.name;
      robot.role = Role::Group;
      robot.robot = r.robot;
      add_links(robot, m, t, T, Pose::Identity(), robot_colour(r.robot), r.robot, box, -1);
      root.children.push_back(std::move(robot));
    }
    Node parts;
    parts.name = "motion parts";
    for (std::size_t p = 0; p < pb_.parts.size(); ++p) {
      Node part;
      part.name = pb_.parts[p].name;
      part_shapes(part, static_cast<int>(p), -1, box, Pose::Identity());
      parts.children.push_back(std::move(part));
    }
    root.children.push_back(std::move(parts));
  }

  int find_operation(const std::string& name, const std::string& where) const {
    for (std::size_t o = 0; o < pb_.operations.size(); ++o)
      if (pb_.operations[o].name == name) return static_cast<int>(o);
    throw InputError(plan_file(), where, "operation \"" + name + "\" is not in the problem");
  }

  View operation_view(std::size_t k) {
    const auto& po = plan_.operations[k];
    const std::string where = "/operations/" + std::to_string(k);
    const int o = find_operation(po.name, where + "/name");
    const auto& op = pb_.operations[o];
    View v;
    v.name = po.name;
    v.root.name = po.name;
    Eigen::AlignedBox3d all;
    std::vector<Node> inputs;
    for (std::size_t i = 0; i < po.inputs.size(); ++i) {
      const auto& in = po.inputs[i];
      const std::string iw = where + "/inputs/" + std::to_string(i);
      auto it = std::find(op.inputs.begin(), op.inputs.end(), in.input);
      if (it == op.inputs.end())
        throw InputError(plan_file(), iw + "/input", "\"" + in.input + "\" is not an input of operation \"" + op.name + "\"");
      const int a = static_cast<int>(it - op.inputs.begin());
      // The robot.
      Eigen::AlignedBox3d rbox, base_box;
      Node robot = robot_node(in, iw, rbox, base_box);
      if (base_box.isEmpty()) base_box = rbox;
      for (auto& c : robot.children)
        for (auto& s : c.children) s.input = a;
      robot.input = a;
      all.extend(rbox);
      std::string label = in.robot_name;
      for (const auto& c : plan_.carrying) {
        if (c.robot_name == in.robot_name && c.from_operation == po.name)
          label += " - carries " + c.assembly + " on to " + c.to_operation;
        if (c.robot_name == in.robot_name && c.to_operation == po.name) label += " - brought " + c.assembly;
      }
      v.labels.push_back({label, bounds_top(base_box) + Eigen::Vector3d(0, 0, 0.02), robot_colour(in.robot)});
      v.root.children.push_back(std::move(robot));
      // The input's parts.
      Node input;
      input.name = in.input;
      input.pose = op.pose * op.input_poses[a];
      input.input = a;
      Eigen::AlignedBox3d ibox;
      const Pose inv = op.input_poses[a].inverse();
      for (const auto& pp : pb_.input_parts(o, a)) {
        const Pose rel = inv * pp.pose;
        if (op.input_part[a] >= 0) {
          part_shapes(input, pp.part, a, ibox, input.pose);
        } else {
          Node part;
          part.name = pb_.parts[pp.part].name;
          part.pose = rel;
          part.input = a;
          part_shapes(part, pp.part, a, ibox, input.pose * rel);
          input.children.push_back(std::move(part));
        }
      }
      all.extend(ibox);
      v.labels.push_back({in.input, ibox.center(), {0.1f, 0.1f, 0.1f}});
      inputs.push_back(std::move(input));
    }
    for (auto& n : inputs) v.root.children.push_back(std::move(n));
    v.focus = all;
    v.title = std::to_string(k + 1) + "/" + std::to_string(plan_.operations.size()) + "  " + po.name + " -> " + po.output;
    for (const auto& c : plan_.carrying)
      if (c.from_operation == po.name) v.title += "; " + c.robot_name + " carries " + c.assembly + " on";
    return v;
  }

  const formats::PlanInput* find_grasp(const std::string& operation, std::int64_t grasp) const {
    for (const auto& po : plan_.operations)
      if (po.name == operation)
        for (const auto& in : po.inputs)
          if (in.grasp == grasp) return &in;
    return nullptr;
  }

  /// The gripper links (the tip link and every link below it) placed so that
  /// the tool frame sits at `tool_world`.
  void add_gripper(Node& parent, const formats::PlanInput& in, const Pose& tool_world, Eigen::AlignedBox3d& box) {
    const int t = pb_.find_type(in.robot_type);
    if (t < 0) return;
    const auto& m = pb_.types[t].model;
    std::vector<double> q(m.dof(), 0.0);
    auto T = precompute::link_poses(m, 0, 0, 0, q.data(), in.opening);
    std::vector<int> keep;
    for (std::size_t l = 0; l < m.links.size(); ++l)
      for (int a = static_cast<int>(l);; a = m.joints[m.links[a].parent_joint].parent_link) {
        if (a == m.tip_link) {
          keep.push_back(static_cast<int>(l));
          break;
        }
        if (m.links[a].parent_joint < 0) break;
      }
    const Pose tip_world = tool_world * m.tool_frame.inverse();
    const Pose rest_to_world = tip_world * T[m.tip_link].inverse();
    for (auto& p : T) p = rest_to_world * p;
    Node g;
    g.name = in.robot_name + " gripper";
    g.robot = in.robot;
    add_links(g, m, t, T, Pose::Identity(), robot_colour(in.robot), in.robot, box, -1, keep);
    parent.children.push_back(std::move(g));
  }

  // ---- motion frames ----------------------------------------------------------

  // Robot k's state at time t: its segment's waypoints interpolated (the yaw
  // the short way round); at home before its first move, where its last ended after.
  static formats::MotionWaypoint state_at(const formats::MotionsFile& m, std::size_t k, double t) {
    formats::MotionWaypoint st;
    const auto& r = m.robots[k];
    for (int i = 0; i < 3; ++i) st.base[i] = r.home[i];
    st.joints = r.home_joints;
    st.opening = -1;  // the gripper open at home: the caller puts opening_max
    for (const auto& s : m.segments) {
      if (s.robot != r.name || s.t_start > t) continue;
      const auto& w = s.waypoints;
      if (t >= s.t_end) {
        st = w.back();
        continue;
      }
      std::size_t i = 1;
      while (i + 1 < w.size() && w[i].t < t) ++i;
      const auto &a = w[i - 1], &b = w[i];
      const double f = b.t > a.t ? std::clamp((t - a.t) / (b.t - a.t), 0.0, 1.0) : 1.0;
      st = a;
      st.base[0] += f * (b.base[0] - a.base[0]);
      st.base[1] += f * (b.base[1] - a.base[1]);
      st.base[2] += f * std::remainder(b.base[2] - a.base[2], 2 * M_PI);
      for (std::size_t j = 0; j < st.joints.size(); ++j) st.joints[j] += f * (b.joints[j] - a.joints[j]);
      st.opening += f * (b.opening - a.opening);
    }
    return st;
  }

  std::vector<View> motion_views(const MotionFrames& what) {
    const auto& m = *what.motions;
    double t0 = 0, t1 = m.makespan_s;
    if (!what.transition.empty()) {
      t0 = 1e300, t1 = -1e300;
      for (const auto& s : m.segments)
        if (s.transition == what.transition) t0 = std::min(t0, s.t_start), t1 = std::max(t1, s.t_end);
      if (t1 < t0) throw InputError(m.path, "/segments", "no move of transition \"" + what.transition + "\"");
    }
    std::vector<View> out;
    const int n = std::max(1, what.frames);
    for (int f = 0; f < n; ++f) out.push_back(motion_view(m, *what.parts, n == 1 ? t0 : t0 + (t1 - t0) * f / (n - 1)));
    return out;
  }

 private:
  View motion_view(const formats::MotionsFile& m, const std::vector<std::vector<formats::MotionPartPose>>& parts, double t) {
    View v;
    char name[48];
    std::snprintf(name, sizeof name, "t=%.1fs", t);
    v.name = name;
    v.root.name = name;
    Eigen::AlignedBox3d all;
    std::vector<Pose> tools(m.robots.size(), Pose::Identity());
    for (std::size_t k = 0; k < m.robots.size(); ++k) {
      auto st = state_at(m, k, t);
      const int tk = pb_.find_type(m.robots[k].type);
      if (tk < 0) throw InputError(m.path, "/robots/" + std::to_string(k) + "/type", "robot type \"" + m.robots[k].type + "\" is not in the problem");
      if (st.opening < 0) st.opening = pb_.types[tk].model.opening_max;
      formats::PlanInput in;
      in.robot = static_cast<int>(k);
      for (const auto& pr : plan_.robots)
        if (pr.name == m.robots[k].name) in.robot = pr.robot;
      in.robot_name = m.robots[k].name;
      in.robot_type = m.robots[k].type;
      for (int i = 0; i < 3; ++i) in.base[i] = st.base[i];
      for (std::size_t j = 0; j < st.joints.size() && j < m.robots[k].joint_names.size(); ++j)
        in.joints.emplace_back(m.robots[k].joint_names[j], st.joints[j]);
      in.opening = st.opening;
      Eigen::AlignedBox3d rbox, base_box;
      v.root.children.push_back(robot_node(in, "/robots/" + std::to_string(k), rbox, base_box));
      all.extend(rbox);
      const int type = pb_.find_type(in.robot_type);
      const auto& model = pb_.types[type].model;
      std::vector<double> q(st.joints.begin(), st.joints.end());
      q.resize(model.dof(), 0.0);
      const auto T = precompute::link_poses(model, st.base[0], st.base[1], st.base[2], q.data(), st.opening);
      tools[k] = T[model.tip_link] * model.tool_frame;
    }
    // The move under way at t (the last begun) places the parts.
    std::size_t seg = m.segments.size();
    for (std::size_t s = 0; s < m.segments.size(); ++s)
      if (m.segments[s].t_start <= t) seg = s;
    v.title = m.segments.empty() || seg == m.segments.size()
                  ? std::string(name)
                  : std::string(name) + ": " + m.segments[seg].robot + " " + m.segments[seg].kind + " to " + m.segments[seg].to;
    if (seg < m.segments.size() && seg < parts.size()) {
      std::size_t mover = 0;
      for (std::size_t k = 0; k < m.robots.size(); ++k)
        if (m.robots[k].name == m.segments[seg].robot) mover = k;
      for (const auto& pp : parts[seg]) {
        const int p = pb_.find_part(pp.part);
        if (p < 0) continue;
        const Pose world = pp.in_tool ? tools[mover] * pp.pose : pp.pose;
        Node part;
        part.name = pp.part;
        part.pose = world;
        Eigen::AlignedBox3d box;
        part_shapes(part, p, -1, box, world);
        all.extend(box);
        v.root.children.push_back(std::move(part));
      }
    }
    v.focus = all;
    return v;
  }

  void regrasp_views(const formats::PlanRegrasp& rg) {
    RegraspInfo info{rg.assembly, rg.from_operation, rg.to_operation, rg.feasible, {}};
    const int producer = find_operation(rg.from_operation, "/regrasps");
    const auto parts = pb_.output_parts(producer);
    const formats::PlanInput* release = find_grasp(rg.from_operation, rg.from_grasp);
    const formats::PlanInput* pick = find_grasp(rg.to_operation, rg.to_grasp);
    for (std::size_t k = 0; k < rg.steps.size(); ++k) {
      const auto& st = rg.steps[k];
      View v;
      v.name = rg.assembly + " regrasp " + std::to_string(k + 1);
      v.root.name = v.name;
      Node asm_node;
      asm_node.name = rg.assembly;
      asm_node.pose = st.placement_pose;
      Eigen::AlignedBox3d box;
      for (const auto& pp : parts) {
        Node part;
        part.name = pb_.parts[pp.part].name;
        part.pose = pp.pose;
        part_shapes(part, pp.part, -1, box, asm_node.pose * pp.pose);
        asm_node.children.push_back(std::move(part));
      }
      v.labels.push_back({rg.assembly + " on placement " + std::to_string(st.placement), bounds_top(box) + Eigen::Vector3d(0, 0, 0.03),
                          {0.1f, 0.1f, 0.1f}});
      // The grippers whose grasp poses the plan knows: the release of the first
      // set-down (the producer's grasp) and the pick of the last (the consumer's).
      auto gripper_at = [&](const formats::PlanInput* in, std::int64_t grasp, const char* what) {
        if (!in || in->grasp != grasp) return;
        for (const auto& pp : parts)
          if (pb_.parts[pp.part].name == in->part) {
            Eigen::AlignedBox3d gb;
            add_gripper(v.root, *in, asm_node.pose * pp.pose * in->grasp_pose, gb);
            box.extend(gb);
            v.labels.push_back({in->robot_name + std::string(" ") + what, bounds_top(gb) + Eigen::Vector3d(0, 0, 0.03),
                                robot_colour(in->robot)});
            return;
          }
      };
      if (k == 0) gripper_at(release, st.release_grasp, "sets it down");
      if (k + 1 == rg.steps.size()) gripper_at(pick, st.pick_grasp, "picks it up");
      v.root.children.insert(v.root.children.begin(), std::move(asm_node));
      v.focus = box;
      v.title = rg.assembly + " regrasp " + rg.from_operation + " -> " + rg.to_operation + ": set-down " +
                std::to_string(k + 1) + "/" + std::to_string(rg.steps.size());
      info.views.push_back(static_cast<int>(out_.regrasps.size()));
      out_.regrasps.push_back(std::move(v));
    }
    out_.regrasp_info.push_back(std::move(info));
  }

  void environment() {
    Node& env = out_.environment;
    env.name = "environment";
    Eigen::AlignedBox3d all;
    for (const auto& v : out_.operations) all.extend(v.focus);
    for (const auto& v : out_.regrasps) all.extend(v.focus);
    for (std::size_t b = 0; b < pb_.environment.boxes.size(); ++b) {
      const Shape& s = pb_.environment.boxes[b];
      Node n;
      n.name = "box " + std::to_string(b);
      n.pose = s.pose;
      n.scale = s.size;
      n.mesh = unit_box();
      n.material = material("obstacle", {0.55f, 0.55f, 0.58f});
      n.role = Role::Obstacle;
      Eigen::Vector3d lo, hi;
      formats::shape_bounds(s, lo, hi);
      all.extend(lo);
      all.extend(hi);
      env.children.push_back(std::move(n));
    }
    if (!pb_.environment.octomap_path.empty()) {
      const auto tree = precompute::read_octomap(pb_.environment.octomap_path);
      struct Leaf {
        double x, y, z, size;
      };
      std::vector<Leaf> leaves;
      for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it)
        if (tree->isNodeOccupied(*it)) leaves.push_back({it.getX(), it.getY(), it.getZ(), it.getSize()});
      // A deterministic order (the iterator's is the tree's), lowest first past the cap.
      std::sort(leaves.begin(), leaves.end(), [](const Leaf& a, const Leaf& b) {
        return std::tie(a.z, a.y, a.x, a.size) < std::tie(b.z, b.y, b.x, b.size);
      });
      if (static_cast<int>(leaves.size()) > opt_.max_voxels) leaves.resize(opt_.max_voxels);
      const int mat = material("voxel", {0.45f, 0.52f, 0.60f});
      Node vox;
      vox.name = "octomap";
      for (std::size_t i = 0; i < leaves.size(); ++i) {
        Node n;
        n.name = "voxel " + std::to_string(i);
        n.pose = Pose::Identity();
        n.pose.translation() = Eigen::Vector3d(leaves[i].x, leaves[i].y, leaves[i].z);
        n.scale = Eigen::Vector3d::Constant(leaves[i].size);
        n.mesh = unit_box();
        n.material = mat;
        n.role = Role::Voxel;
        all.extend(n.pose.translation());
        vox.children.push_back(std::move(n));
      }
      env.children.push_back(std::move(vox));
    }
    if (pb_.environment.floor) {
      if (all.isEmpty()) all.extend(Eigen::Vector3d::Zero());
      const double margin = 1.5;
      Node f;
      f.name = "floor";
      f.pose = Pose::Identity();
      f.pose.translation() = Eigen::Vector3d(all.center().x(), all.center().y(), -0.0005);
      f.scale = Eigen::Vector3d(all.sizes().x() + 2 * margin, all.sizes().y() + 2 * margin, 0.001);
      f.mesh = unit_box();
      f.material = material("floor", {0.93f, 0.93f, 0.90f});
      f.role = Role::Floor;
      env.children.insert(env.children.begin(), std::move(f));
    }
  }

  const formats::Problem& pb_;
  const formats::PlanFile& plan_;
  SceneOptions opt_;
  PlanScene out_;
  std::map<std::string, int> meshes_;
  std::map<std::tuple<float, float, float>, int> materials_;
};

void flatten_into(const Node& n, const Eigen::Affine3d& parent, std::vector<PlacedMesh>& out) {
  Eigen::Affine3d T = parent * Eigen::Affine3d(n.pose.matrix());
  if (n.mesh >= 0) out.push_back({&n, T * Eigen::Scaling(n.scale)});
  for (const auto& c : n.children) flatten_into(c, T, out);
}

}  // namespace

PlanScene build_scene(const formats::Problem& problem, const formats::PlanFile& plan, const SceneOptions& options) {
  if (!plan.has_plan)
    throw InputError(plan.path, "/status", "the plan holds no operations (status \"" + plan.status + "\"): nothing to show");
  return Builder(problem, plan, options).build();
}

std::vector<PlacedMesh> flatten(const Node& root) {
  std::vector<PlacedMesh> out;
  flatten_into(root, Eigen::Affine3d::Identity(), out);
  return out;
}

}  // namespace teamgrasp::render
