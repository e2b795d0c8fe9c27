#include "render/gltf.hpp"

#include <cmath>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>

namespace teamgrasp::render {

namespace {

using nlohmann::json;

/// glTF's base colour is linear; the palette is written in sRGB.
double to_linear(float c) { return std::pow(static_cast<double>(c), 2.2); }

/// -90 degrees about x (x, y, z, w): the plan's +Z up frame in glTF's +Y up one.
const json kUpright = {-std::sqrt(0.5), 0.0, 0.0, std::sqrt(0.5)};

class GlbWriter {
 public:
  explicit GlbWriter(const PlanScene& s) : scene_(s) {}

  std::vector<std::uint8_t> write() {
    json doc;
    doc["asset"] = {{"version", "2.0"}, {"generator", "teamgrasp 0.1.0"}};
    doc["scene"] = 0;
    // glTF is +Y up; the plan's frame is +Z up. Every root node turns the
    // plan's frame upright (x stays, z becomes +Y, y becomes -Z).
    json roots = json::array();
    roots.push_back(node(scene_.environment, true));
    for (const auto& v : scene_.operations) roots.push_back(node(v.root, true));
    if (!scene_.regrasps.empty()) {
      const int id = static_cast<int>(nodes_.size());
      nodes_.push_back({{"name", "regrasps"}, {"rotation", kUpright}});
      json children = json::array();
      for (const auto& v : scene_.regrasps) children.push_back(node(v.root));
      nodes_[id]["children"] = children;
      roots.push_back(id);
    }
    if (!scene_.motion.children.empty()) roots.push_back(node(scene_.motion, true));
    doc["scenes"] = json::array({{{"name", scene_.title}, {"nodes", roots}}});
    doc["nodes"] = nodes_;
    if (!meshes_.empty()) doc["meshes"] = meshes_;
    if (!materials_.empty()) doc["materials"] = materials_;
    if (!accessors_.empty()) doc["accessors"] = accessors_;
    if (!views_.empty()) doc["bufferViews"] = views_;
    if (!bin_.empty()) doc["buffers"] = json::array({{{"byteLength", bin_.size()}}});

    std::string text = doc.dump();
    while (text.size() % 4) text.push_back(' ');
    while (bin_.size() % 4) bin_.push_back(0);
    std::vector<std::uint8_t> out;
    auto u32 = [&](std::uint32_t v) {
      for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    };
    const std::uint32_t total = 12 + 8 + static_cast<std::uint32_t>(text.size()) +
                                (bin_.empty() ? 0 : 8 + static_cast<std::uint32_t>(bin_.size()));
    u32(0x46546C67);  // "glTF"
    u32(2);
    u32(total);
    u32(static_cast<std::uint32_t>(text.size()));
    u32(0x4E4F534A);  // "JSON"
    out.insert(out.end(), text.begin(), text.end());
    if (!bin_.empty()) {
      u32(static_cast<std::uint32_t>(bin_.size()));
      u32(0x004E4942);  // "BIN\0"
      out.insert(out.end(), bin_.begin(), bin_.end());
    }
    return out;
  }

 private:
  struct Accessors {
    int position = -1, normal = -1, indices = -1;
  };

  int view(const void* data, std::size_t bytes, int target) {
    while (bin_.size() % 4) bin_.push_back(0);
    const std::size_t offset = bin_.size();
    bin_.resize(offset + bytes);
    std::memcpy(bin_.data() + offset, data, bytes);
    views_.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}, {"target", target}});
    return static_cast<int>(views_.size()) - 1;
  }

  const Accessors& accessors(int m) {
    auto it = mesh_accessors_.find(m);
    if (it != mesh_accessors_.end()) return it->second;
    const Mesh& mesh = scene_.meshes[m];
    Accessors a;
    std::vector<float> pos, nrm;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = -lo;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      for (int k = 0; k < 3; ++k) pos.push_back(mesh.vertices[v][k]);
      const Eigen::Vector3f n = mesh.normals[v].normalized();
      for (int k = 0; k < 3; ++k) nrm.push_back(n[k]);
      lo = lo.cwiseMin(mesh.vertices[v]);
      hi = hi.cwiseMax(mesh.vertices[v]);
    }
    std::vector<std::uint32_t> idx;
    for (const auto& t : mesh.triangles) idx.insert(idx.end(), t.begin(), t.end());
    const auto count = mesh.vertices.size();
    a.position = static_cast<int>(accessors_.size());
    accessors_.push_back({{"bufferView", view(pos.data(), pos.size() * 4, 34962)},
                          {"componentType", 5126},
                          {"count", count},
                          {"type", "VEC3"},
                          {"min", {lo.x(), lo.y(), lo.z()}},
                          {"max", {hi.x(), hi.y(), hi.z()}}});
    a.normal = static_cast<int>(accessors_.size());
    accessors_.push_back({{"bufferView", view(nrm.data(), nrm.size() * 4, 34962)},
                          {"componentType", 5126},
                          {"count", count},
                          {"type", "VEC3"}});
    a.indices = static_cast<int>(accessors_.size());
    accessors_.push_back({{"bufferView", view(idx.data(), idx.size() * 4, 34963)},
                          {"componentType", 5125},
                          {"count", idx.size()},
                          {"type", "SCALAR"}});
    return mesh_accessors_.emplace(m, a).first->second;
  }

  int material(int m) {
    auto it = material_ids_.find(m);
    if (it != material_ids_.end()) return it->second;
    const Material& mat = scene_.materials[m];
    materials_.push_back({{"name", mat.name},
                          {"pbrMetallicRoughness",
                           {{"baseColorFactor", {to_linear(mat.colour.r), to_linear(mat.colour.g), to_linear(mat.colour.b), 1.0}},
                            {"metallicFactor", 0.0},
                            {"roughnessFactor", 0.8}}}});
    return material_ids_.emplace(m, static_cast<int>(materials_.size()) - 1).first->second;
  }

  /// One glTF mesh per (mesh, material): the accessors are shared by every material.
  int mesh(int m, int mat) {
    const auto key = std::make_pair(m, mat);
    auto it = mesh_ids_.find(key);
    if (it != mesh_ids_.end()) return it->second;
    if (scene_.meshes[m].triangles.empty()) return -1;
    const Accessors& a = accessors(m);
    json prim = {{"attributes", {{"POSITION", a.position}, {"NORMAL", a.normal}}}, {"indices", a.indices}, {"mode", 4}};
    if (mat >= 0) prim["material"] = material(mat);
    meshes_.push_back({{"name", scene_.meshes[m].name}, {"primitives", json::array({prim})}});
    return mesh_ids_.emplace(key, static_cast<int>(meshes_.size()) - 1).first->second;
  }

  int node(const Node& n, bool upright = false) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.push_back(json::object());
    json j;
    if (!n.name.empty()) j["name"] = n.name;
    const Pose pose = upright ? Pose(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX())) * n.pose : n.pose;
    const Eigen::Vector3d t = pose.translation();
    if (t.squaredNorm() > 0) j["translation"] = {t.x(), t.y(), t.z()};
    Eigen::Quaterniond q(pose.rotation());
    q.normalize();
    if (std::abs(q.w()) < 1 - 1e-15) {
      if (q.w() < 0) q.coeffs() = -q.coeffs();
      j["rotation"] = {q.x(), q.y(), q.z(), q.w()};
    }
    if (n.scale != Eigen::Vector3d::Ones()) j["scale"] = {n.scale.x(), n.scale.y(), n.scale.z()};
    if (n.mesh >= 0) {
      const int gm = mesh(n.mesh, n.material);
      if (gm >= 0) j["mesh"] = gm;
    }
    if (n.robot >= 0 && n.mesh < 0) j["extras"] = {{"robot", n.robot}};
    json children = json::array();
    for (const auto& c : n.children) children.push_back(node(c));
    if (!children.empty()) j["children"] = children;
    nodes_[id] = std::move(j);
    return id;
  }

  const PlanScene& scene_;
  json nodes_ = json::array(), meshes_ = json::array(), materials_ = json::array(), accessors_ = json::array(),
       views_ = json::array();
  std::vector<std::uint8_t> bin_;
  std::map<int, Accessors> mesh_accessors_;
  std::map<int, int> material_ids_;
  std::map<std::pair<int, int>, int> mesh_ids_;
};

}  // namespace

std::vector<std::uint8_t> export_glb(const PlanScene& scene) { return GlbWriter(scene).write(); }

namespace {

json matrix_json(const Pose& p) {  // column-major, as THREE.Matrix4.fromArray reads it
  json a = json::array();
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) a.push_back(p.matrix()(r, c));
  return a;
}

// Per robot type: the joint tree as the viewer's forward kinematics walks it
// (formats::RobotModel: joints sorted parent first; arm joints from the
// state, fingers from the opening, every other joint at 0 clamped into its limits).
json type_json(const formats::RobotType& t) {
  const auto& m = t.model;
  json links = json::array(), joints = json::array();
  for (const auto& l : m.links) links.push_back(l.name);
  for (const auto& j : m.joints)
    joints.push_back({{"name", j.name},
                      {"type", formats::to_string(j.type)},
                      {"parent", j.parent_link},
                      {"child", j.child_link},
                      {"origin", matrix_json(j.origin)},
                      {"axis", {j.axis.x(), j.axis.y(), j.axis.z()}},
                      {"lower", j.lower},
                      {"upper", j.upper}});
  return {{"name", t.name}, {"links", links},           {"joints", joints},
          {"arm", m.arm_joints}, {"fingers", m.finger_joints}, {"opening_min", m.opening_min},
          {"tip", m.tip_link}, {"tool_frame", matrix_json(m.tool_frame)}};
}

json motion_metadata(const MotionView& v) {
  json types = json::array(), robots = json::array(), segments = json::array();
  for (const auto& t : v.problem->types) types.push_back(type_json(t));
  for (const auto& r : v.motions->robots) {
    json home = {r.home[0], r.home[1], r.home[2]};
    for (double q : r.home_joints) home.push_back(q);
    const int t = v.problem->find_type(r.type);
    home.push_back(t >= 0 ? v.problem->types[t].model.opening_max : 0.0);
    robots.push_back({{"name", r.name}, {"type", t}, {"home", home}});
  }
  for (std::size_t k = 0; k < v.motions->segments.size(); ++k) {
    const auto& s = v.motions->segments[k];
    int robot = -1;
    for (std::size_t r = 0; r < v.motions->robots.size(); ++r)
      if (v.motions->robots[r].name == s.robot) robot = static_cast<int>(r);
    json wp = json::array();
    for (const auto& w : s.waypoints) {
      json a = {w.t, w.base[0], w.base[1], w.base[2]};
      for (double q : w.joints) a.push_back(q);
      a.push_back(w.opening);
      wp.push_back(a);
    }
    json parts = json::array();
    if (k < v.parts->size())
      for (const auto& p : (*v.parts)[k]) parts.push_back({p.part, p.in_tool ? "tool" : "world", matrix_json(p.pose)});
    segments.push_back({{"robot", robot}, {"kind", s.kind}, {"transition", s.transition}, {"from", s.from}, {"to", s.to},
                        {"carries", s.carries}, {"t0", s.t_start}, {"t1", s.t_end}, {"waypoints", wp}, {"parts", parts}});
  }
  return {{"makespan", v.motions->makespan_s}, {"status", v.motions->status}, {"types", types},
          {"robots", robots},                 {"segments", segments}};
}

}  // namespace

std::string viewer_metadata(const formats::PlanFile& plan, const PlanScene& scene, const MotionView* motion) {
  json m;
  m["title"] = scene.title;
  m["status"] = plan.status;
  m["algorithm"] = plan.algorithm;
  m["regrasp_count"] = plan.regrasps;
  m["up"] = "y";  // export_glb turns the plan's +Z up frame into glTF's +Y up
  json robots = json::array();
  for (const auto& r : scene.robots)
    robots.push_back({{"robot", r.robot},
                      {"name", r.name},
                      {"type", r.type},
                      {"colour", {to_linear(r.colour.r), to_linear(r.colour.g), to_linear(r.colour.b)}}});
  m["robots"] = robots;
  json ops = json::array();
  for (std::size_t k = 0; k < plan.operations.size(); ++k) {
    const auto& po = plan.operations[k];
    json inputs = json::array();
    for (const auto& in : po.inputs) {
      json joints = json::array();
      for (const auto& [name, value] : in.joints) joints.push_back({name, value});
      bool carried_in = false;
      for (const auto& c : plan.carrying)
        if (c.robot_name == in.robot_name && c.to_operation == po.name) carried_in = true;
      inputs.push_back({{"input", in.input},
                        {"part", in.part},
                        {"robot", in.robot},
                        {"robot_name", in.robot_name},
                        {"robot_type", in.robot_type},
                        {"base", {in.base[0], in.base[1], in.base[2]}},
                        {"opening", in.opening},
                        {"joints", joints},
                        {"carried_in", carried_in}});
    }
    json carrying = json::array();
    for (const auto& c : plan.carrying)
      if (c.from_operation == po.name)
        carrying.push_back({{"robot_name", c.robot_name}, {"assembly", c.assembly}, {"to_operation", c.to_operation}});
    ops.push_back({{"name", po.name},
                   {"output", po.output},
                   {"node", k + 1},
                   {"title", k < scene.operations.size() ? scene.operations[k].title : po.name},
                   {"inputs", inputs},
                   {"carrying", carrying}});
  }
  m["operations"] = ops;
  json regrasps = json::array();
  for (const auto& info : scene.regrasp_info) {
    json nodes = json::array();
    for (int v : info.views) nodes.push_back(scene.regrasps[v].root.name);
    regrasps.push_back({{"assembly", info.assembly},
                        {"from_operation", info.from_operation},
                        {"to_operation", info.to_operation},
                        {"feasible", info.feasible},
                        {"nodes", nodes}});
  }
  m["regrasps"] = regrasps;
  if (motion) m["motion"] = motion_metadata(*motion);
  return m.dump();
}

}  // namespace teamgrasp::render
