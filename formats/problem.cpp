#include "formats/problem.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "formats/detail/json_reader.hpp"
#include "formats/input_file.hpp"
#include "formats/mesh.hpp"

namespace fs = std::filesystem;

namespace teamgrasp::formats {

using detail::JsonReader;

int Problem::find_part(const std::string& name) const {
  for (std::size_t i = 0; i < parts.size(); ++i)
    if (parts[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<PlacedPart> Problem::output_parts(int op) const {
  std::vector<PlacedPart> out;
  const Operation& o = operations.at(op);
  for (std::size_t i = 0; i < o.inputs.size(); ++i) {
    auto sub = input_parts(op, static_cast<int>(i));
    out.insert(out.end(), sub.begin(), sub.end());
  }
  return out;
}

std::vector<PlacedPart> Problem::input_parts(int op, int input) const {
  const Operation& o = operations.at(op);
  const Pose& in_pose = o.input_poses.at(input);
  if (o.input_part[input] >= 0) return {PlacedPart{o.input_part[input], in_pose}};
  std::vector<PlacedPart> sub = output_parts(o.input_operation[input]);
  for (auto& p : sub) p.pose = in_pose * p.pose;
  return sub;
}

namespace {
Eigen::Vector3d weighted_centre(const Problem& pb, const std::vector<PlacedPart>& placed) {
  double m = 0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero(), plain = Eigen::Vector3d::Zero();
  for (const auto& pp : placed) {
    const Eigen::Vector3d w = pp.pose * pb.parts[pp.part].center_of_mass;
    const double mi = pb.parts[pp.part].mass.value_or(0.0);
    c += mi * w;
    m += mi;
    plain += w;
  }
  if (m > 0) return c / m;
  return placed.empty() ? plain : Eigen::Vector3d(plain / static_cast<double>(placed.size()));
}
}  // namespace

Eigen::Vector3d Problem::input_center_of_mass(int op, int input) const { return weighted_centre(*this, input_parts(op, input)); }

double Problem::output_mass(int op) const {
  double m = 0;
  for (const auto& pp : output_parts(op)) m += parts[pp.part].mass.value_or(0.0);
  return m;
}

Eigen::Vector3d Problem::output_center_of_mass(int op) const { return weighted_centre(*this, output_parts(op)); }

double torsion_lever(const Part& part, const Pose& grasp, double width, const GripperMeasure& pads) {
  // A measured pad of no extent (a point or a line) gives no torsion (a = 0);
  // 5 mm only when the gripper cannot be measured.
  const bool measured = pads.measured;
  const double xlo = measured ? pads.pad_x_lo : -0.005, xhi = measured ? pads.pad_x_hi : 0.005;
  const double zlo = measured ? pads.pad_z_lo : -0.005, zhi = measured ? pads.pad_z_hi : 0.005;
  const double a = std::max(0.0, 0.5 * std::min(xhi - xlo, zhi - zlo));
  const Eigen::Vector3d jaw = grasp.linear().col(1);
  for (const auto& s : part.shapes) {
    if (s.kind != Shape::Kind::Cylinder) continue;
    const Eigen::Vector3d axis = s.pose.linear().col(2);
    if (std::abs(axis.dot(jaw)) > 0.05) continue;  // the jaw is not across the axis
    bool on_side = true;
    double qz = 0;
    for (double side : {-1.0, 1.0}) {
      const Eigen::Vector3d q = s.pose.inverse() * (grasp.translation() + side * 0.5 * width * jaw);
      const double r = std::hypot(q.x(), q.y());
      on_side = on_side && std::abs(r - s.radius) <= 1e-4 + 0.02 * s.radius && std::abs(q.z()) <= 0.5 * s.length + 1e-6;
      qz = q.z();
    }
    if (!on_side) continue;
    // The axis in the pad plane (tool x, z) through the tool point: its chord of the pad rectangle.
    const Eigen::Vector3d u = grasp.linear().transpose() * axis;
    const double ux = u.x(), uz = u.z(), len = std::hypot(ux, uz);
    if (len < 1e-9) continue;
    double t0 = -1e300, t1 = 1e300;
    auto clip = [&](double d, double lo, double hi) {
      if (std::abs(d) < 1e-12) {
        if (lo > 0 || hi < 0) t0 = 1, t1 = 0;
        return;
      }
      const double a0 = lo / d, a1 = hi / d;
      t0 = std::max(t0, std::min(a0, a1));
      t1 = std::min(t1, std::max(a0, a1));
    };
    clip(ux / len, xlo, xhi);
    clip(uz / len, zlo, zhi);
    // Within the cylinder: the contact sits at qz along its axis, and a step
    // s along the axis moves len * s in the pad plane.
    t0 = std::max(t0, (-0.5 * s.length - qz) * len);
    t1 = std::min(t1, (0.5 * s.length - qz) * len);
    return std::max(0.0, t1 - t0) / len / 4.0;
  }
  return 2.0 * a / 3.0;
}

double Problem::input_mass(int op, int input) const {
  double m = 0;
  for (const auto& pp : input_parts(op, input)) m += parts[pp.part].mass.value_or(0.0);
  return m;
}

bool Problem::type_can_hold(int type, int op, int input) const {
  const RobotType& t = types.at(type);
  if (!t.payload) return true;
  return input_mass(op, input) <= *t.payload;
}

int Problem::find_type(const std::string& name) const {
  for (std::size_t i = 0; i < types.size(); ++i)
    if (types[i].name == name) return static_cast<int>(i);
  return -1;
}

namespace {

std::string resolve_path(const std::string& problem_dir, const std::string& rel) {
  fs::path p(rel);
  if (p.is_relative()) p = fs::path(problem_dir) / p;
  return p.lexically_normal().string();
}

std::string fmt_g(double v) {
  std::ostringstream os;
  os << std::setprecision(4) << v;
  return os.str();
}

// A number in [lo, hi] (in (lo, hi] with `open_lo`); the message names the
// quantity, the range and its unit (formats/README.md, "Limits").
double in_range(const JsonReader& r, const std::string& what, double lo, double hi, bool open_lo,
                const std::string& unit) {
  const double v = r.as_number();
  if ((open_lo ? v > lo : v >= lo) && v <= hi) return v;
  r.fail(what + " must be " + (open_lo ? "> " : ">= ") + fmt_g(lo) + " and <= " + fmt_g(hi) + (unit.empty() ? "" : " " + unit) +
         ", got " + r.quoted());
}

// A pose: positions within +-1e4 m, angles within +-1e3 rad.
Pose read_pose(const JsonReader& r) {
  r.array_size(6);
  std::array<double, 6> v{};
  for (int k = 0; k < 6; ++k) {
    const JsonReader e = r.at(static_cast<std::size_t>(k));
    if (k < 3) v[k] = in_range(e, "a position", -limits::kMaxCoordinate, limits::kMaxCoordinate, false, "m");
    else v[k] = in_range(e, "an angle", -limits::kMaxAngle, limits::kMaxAngle, false, "rad");
  }
  return pose_from_xyzrpy(v);
}

// A name: a non-empty string of at most kNameBytes bytes (JSON strings are UTF-8).
std::string read_name(const JsonReader& r, const char* what) {
  std::string s = r.as_string();
  if (s.empty()) r.fail(std::string(what) + " must not be empty");
  if (s.size() > limits::kNameBytes)
    r.fail(std::string(what) + " is " + std::to_string(s.size()) + " bytes long; names are at most " +
           std::to_string(limits::kNameBytes) + " bytes");
  return s;
}

// Part primitives: 0.1 mm to 10 m; obstacles: up to 1 km.
double part_size(const JsonReader& r, const char* what, bool obstacle) {
  if (obstacle) return in_range(r, what, 0, limits::kMaxObstacleSize, true, "m");
  return in_range(r, what, limits::kMinPartSize, limits::kMaxPartSize, false, "m");
}

Shape read_box(const JsonReader& r, bool obstacle = false) {
  r.expect_object({"size", "pose"});
  const JsonReader sz = r.at("size");
  sz.array_size(3);
  std::array<double, 3> size{};
  for (int k = 0; k < 3; ++k) size[k] = part_size(sz.at(static_cast<std::size_t>(k)), "a box size", obstacle);
  Pose pose = Pose::Identity();
  if (auto p = r.find("pose")) pose = read_pose(*p);
  return Shape::box({size[0], size[1], size[2]}, pose);
}

Shape read_cylinder(const JsonReader& r) {
  r.expect_object({"radius", "length", "pose"});
  const double radius = part_size(r.at("radius"), "a cylinder radius", false);
  const double length = part_size(r.at("length"), "a cylinder length", false);
  Pose pose = Pose::Identity();
  if (auto p = r.find("pose")) pose = read_pose(*p);
  return Shape::cylinder(radius, length, pose);
}

Shape read_sphere(const JsonReader& r) {
  r.expect_object({"radius", "pose"});
  const double radius = part_size(r.at("radius"), "a sphere radius", false);
  Pose pose = Pose::Identity();
  if (auto p = r.find("pose")) pose = read_pose(*p);
  return Shape::sphere(radius, pose);
}

// Surface area of a shape (m^2), for the estimate of grasp samples.
double shape_area(const Shape& s) {
  switch (s.kind) {
    case Shape::Kind::Box: return 2 * (s.size.x() * s.size.y() + s.size.y() * s.size.z() + s.size.z() * s.size.x());
    case Shape::Kind::Cylinder: return 2 * M_PI * s.radius * (s.length + s.radius);
    case Shape::Kind::Sphere: return 4 * M_PI * s.radius * s.radius;
    case Shape::Kind::Mesh: {
      double a = 0;
      for (const auto& t : s.mesh->triangles)
        a += 0.5 * (s.mesh->vertices[t[1]] - s.mesh->vertices[t[0]]).cross(s.mesh->vertices[t[2]] - s.mesh->vertices[t[0]]).norm();
      return a;
    }
  }
  return 0;
}

// "does not exist" becomes "not found (looked for P)"; anything else names what the path is.
void check_referenced_file(const JsonReader& field, const std::string& what, const std::string& resolved,
                           std::uint64_t max_bytes, const std::string& kind) {
  const auto why = input_file_problem(resolved, max_bytes, kind);
  if (!why) return;
  if (*why == "does not exist") field.fail(what + " " + field.quoted() + " not found (looked for " + resolved + ")");
  field.fail(what + " " + field.quoted() + " (" + resolved + ") " + *why);
}

// A mesh's "scale": one factor, or one per axis, each in (0, kMaxScale].
Eigen::Vector3d read_mesh_scale(const JsonReader& s) {
  if (s.raw().is_number()) return Eigen::Vector3d::Constant(in_range(s, "a mesh scale", 0, limits::kMaxScale, true, ""));
  s.array_size(3);
  Eigen::Vector3d scale;
  for (int k = 0; k < 3; ++k) scale[k] = in_range(s.at(static_cast<std::size_t>(k)), "a mesh scale", 0, limits::kMaxScale, true, "");
  return scale;
}

bool is_stl(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".stl";
}

// A part of more than 5 m or less than 1 mm is most likely in other units:
// refused, with the scale that would bring it between the two.
void check_mesh_extent(const JsonReader& r, const MeshReport& rep, const std::string& file, const std::string& quoted,
                       const Eigen::Vector3d& scale) {
  if (!(rep.extent > 5.0 || rep.extent < 1e-3)) return;
  double suggest = 1;
  for (double f : {0.001, 0.01, 0.0254, 1000.0, 100.0})
    if (rep.extent * f >= 1e-3 && rep.extent * f <= 5.0) {
      suggest = f;
      break;
    }
  std::string hint;
  if (suggest == 0.001) hint = "a file in millimetres needs \"scale\": 0.001";
  else if (suggest == 0.01) hint = "a file in centimetres needs \"scale\": 0.01";
  else if (suggest == 0.0254) hint = "a file in inches needs \"scale\": 0.0254";
  else if (suggest != 1) hint = "give \"scale\": " + fmt_g(suggest);
  else hint = "give \"scale\"";
  r.fail(quoted + " is " + fmt_g(rep.extent) + " m across (the largest side of its bounding box" +
         (scale != Eigen::Vector3d::Ones() ? ", after its scale" : "") +
         "); parts are between 1 mm and 5 m, so the file is probably in other units: " + hint + " in " +
         r.pointer() + " ({\"file\": \"" + file + "\", \"scale\": " + fmt_g(suggest) + "}); units are metres");
}

// The convex hull of a mesh, to take its place; recorded in `repairs`.
std::shared_ptr<TriangleMesh> hull_of(const JsonReader& r, const std::string& quoted, const TriangleMesh& mesh,
                                      const std::string& source, const MeshReport& rep, std::vector<std::string>& repairs) {
  std::shared_ptr<TriangleMesh> hull;
  try {
    hull = convex_hull_mesh(mesh.vertices);
  } catch (const std::exception& e) {
    r.fail("cannot make the convex hull of " + quoted + ": " + e.what());
  }
  hull->source = source;
  repairs.push_back(r.pointer() + ": " + quoted + ": replaced by its convex hull (" +
                    std::to_string(hull->vertices.size()) + " vertices, " + std::to_string(hull->triangles.size()) +
                    " triangles)" + (rep.closed() ? "" : ", as \"use_convex_hull\" asks; the mesh itself is not closed: " + rep.defects()));
  return hull;
}

// A part mesh: loaded, repaired where that is safe (duplicate vertices merged,
// zero-area and repeated triangles dropped, an inward-facing surface
// reversed), checked for its size and for a closed surface; replaced by its
// convex hull when the part asks for it. Repairs are recorded in `repairs`.
Shape read_mesh(const JsonReader& r, const std::string& dir, std::vector<std::string>& repairs, bool& hull) {
  std::string file;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  Pose pose = Pose::Identity();
  JsonReader file_field = r;
  hull = false;
  if (r.raw().is_string()) {
    file = r.as_string();
  } else {
    r.expect_object({"file", "scale", "pose", "use_convex_hull"});
    file_field = r.at("file");
    file = file_field.as_string();
    if (auto s = r.find("scale")) scale = read_mesh_scale(*s);
    if (auto p = r.find("pose")) pose = read_pose(*p);
    if (auto h = r.find("use_convex_hull")) hull = h->as_bool();
  }
  const std::string path = resolve_path(dir, file);
  Shape s;
  s.kind = Shape::Kind::Mesh;
  s.pose = pose;
  check_referenced_file(file_field, "mesh file", path, limits::kMeshFileBytes, "a mesh file");
  std::shared_ptr<const TriangleMesh> raw;
  try {
    raw = load_mesh(path, scale);  // assimp joins vertices identical in every attribute
  } catch (const std::exception& e) {
    file_field.fail("cannot load mesh \"" + file + "\": " + e.what());
  }
  MeshReport rep;
  std::shared_ptr<TriangleMesh> mesh = repair_mesh(*raw, rep);
  // STL stores every triangle's corners on their own: merging them is how
  // the file is read, not a repair worth a warning.
  if (is_stl(path)) rep.merged_vertices = 0;
  const std::string quoted = "mesh \"" + file + "\"";
  if (mesh->triangles.empty())
    file_field.fail(quoted + " holds no triangle of non-zero area (" + std::to_string(rep.degenerate_triangles) +
                    " degenerate triangles)");
  check_mesh_extent(r, rep, file, quoted, scale);
  if (!rep.closed() && !hull)
    r.fail(quoted + " is not closed: " + rep.defects() +
           "; the inside test needs a closed surface (every edge shared by two triangles of opposite direction). "
           "Repair the mesh, or use its convex hull: {\"file\": \"" + file + "\", \"use_convex_hull\": true} in " +
           r.pointer());
  const auto fixes = rep.repairs();
  if (!fixes.empty()) {
    std::string list;
    for (const auto& f : fixes) list += (list.empty() ? "" : ", ") + f;
    repairs.push_back(r.pointer() + ": " + quoted + ": repaired: " + list);
  }
  if (hull) mesh = hull_of(r, quoted, *mesh, raw->source, rep, repairs);
  s.mesh = std::move(mesh);
  return s;
}

template <class F>
void read_list(const JsonReader& parent, const char* key, F&& each) {
  if (auto list = parent.find(key)) {
    const std::size_t n = list->array_size();
    for (std::size_t i = 0; i < n; ++i) each(list->at(i));
  }
}

std::vector<std::string> split_path_list(const char* s) {
  std::vector<std::string> out;
  if (!s) return out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ':'))
    if (!item.empty()) out.push_back(item);
  return out;
}

// Volume-weighted centroid of a part's shapes (uniform density; overlaps
// counted twice); the mean of the shapes' origins when no shape has volume.
Eigen::Vector3d shapes_centroid(const std::vector<Shape>& shapes) {
  double vol = 0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero(), plain = Eigen::Vector3d::Zero();
  for (const auto& s : shapes) {
    double v = 0;
    Eigen::Vector3d ci = s.pose.translation();
    plain += ci;
    switch (s.kind) {
      case Shape::Kind::Box: v = s.size.prod(); break;
      case Shape::Kind::Cylinder: v = M_PI * s.radius * s.radius * s.length; break;
      case Shape::Kind::Sphere: v = 4.0 / 3.0 * M_PI * s.radius * s.radius * s.radius; break;
      case Shape::Kind::Mesh: {
        // Signed tetrahedra from the origin.
        Eigen::Vector3d acc = Eigen::Vector3d::Zero();
        for (const auto& t : s.mesh->triangles) {
          const auto& a = s.mesh->vertices[t[0]];
          const auto& b = s.mesh->vertices[t[1]];
          const auto& d = s.mesh->vertices[t[2]];
          const double tv = a.dot(b.cross(d)) / 6.0;
          v += tv;
          acc += tv * (a + b + d) / 4.0;
        }
        if (std::abs(v) > 0) ci = s.pose * Eigen::Vector3d(acc / v);
        v = std::abs(v);
        break;
      }
    }
    vol += v;
    c += v * ci;
  }
  if (vol > 0) return c / vol;
  return shapes.empty() ? plain : Eigen::Vector3d(plain / static_cast<double>(shapes.size()));
}

// The robot description: its path, resolved against the problem's folder,
// names a readable file.
void read_model_path(const JsonReader& model, const std::string& dir, RobotSpec& spec) {
  spec.urdf_path = resolve_path(dir, model.as_string());
  check_referenced_file(model, "robot model", spec.urdf_path, limits::kUrdfFileBytes, "a robot description");
}

int read_count(const JsonReader& count) {
  const auto n = count.as_int();
  if (n < 1 || n > 64) count.fail("robot count must be between 1 and 64, got " + count.quoted());
  return static_cast<int>(n);
}

double read_payload(const JsonReader& p) {
  if (!p.raw().is_number() || !(p.as_number() > 0) || !std::isfinite(p.as_number()))
    p.fail("payload must be a number > 0 (kg), got " + p.quoted());
  if (p.as_number() > limits::kMaxMass) p.fail("payload must be <= " + fmt_g(limits::kMaxMass) + " kg, got " + p.quoted());
  return p.as_number();
}

// A planar base on a link of the model, at an optional height above the floor.
void read_base(const JsonReader& base, RobotSpec& spec) {
  base.expect_object({"type", "link", "height"});
  const JsonReader type = base.at("type");
  if (type.as_string() != "planar")
    type.fail("unsupported base type " + type.quoted() + " (only \"planar\": x, y, yaw)");
  const JsonReader link = base.at("link");
  spec.base_link = read_name(link, "a link name");
  spec.base_pointer = link.pointer();
  spec.height_pointer = base.pointer() + "/height";
  if (auto h = base.find("height")) {
    if (!h->raw().is_number() || !std::isfinite(h->as_number()) || std::abs(h->as_number()) > 10)
      h->fail("base height must be a number of metres (the base link above the floor, |h| <= 10), got " + h->quoted());
    spec.base_height = h->as_number();
  }
}

void read_arm(const JsonReader& arm, RobotSpec& spec) {
  arm.expect_object({"root", "tip"});
  spec.arm_root = read_name(arm.at("root"), "a link name");
  spec.root_pointer = arm.at("root").pointer();
  spec.arm_tip = read_name(arm.at("tip"), "a link name");
  spec.tip_pointer = arm.at("tip").pointer();
}

// "force": null (no wrench check) or the squeeze per pad; declared either way.
void read_grip_force(const JsonReader& f, RobotType& rt) {
  rt.force_declared = true;
  if (f.raw().is_null()) return;
  if (!f.raw().is_number() || !std::isfinite(f.as_number()) || f.as_number() < 0 || f.as_number() > limits::kMaxGripForce)
    f.fail("gripper force must be null (no wrench check) or a number of newtons in [0, " +
           fmt_g(limits::kMaxGripForce) + "] (the squeeze per pad), got " + f.quoted());
  rt.grip_force = f.as_number();
}

void read_opening(const JsonReader& op, RobotSpec& spec) {
  const auto o = op.as_numbers<2>();
  if (!(o[0] >= 0) || !(o[1] > o[0]))
    op.fail("opening must be [min, max] with 0 <= min < max (m), got " + op.quoted());
  if (o[1] > limits::kMaxOpening)
    op.fail("opening must be at most " + fmt_g(limits::kMaxOpening) + " m, got " + op.quoted());
  spec.opening_min = o[0];
  spec.opening_max = o[1];
  spec.opening_pointer = op.pointer();
}

void read_finger_joints(const JsonReader& fj, RobotSpec& spec) {
  spec.fingers_pointer = fj.pointer();
  const std::size_t n = fj.array_size();
  if (n > limits::kNames) fj.fail("at most " + std::to_string(limits::kNames) + " finger joints, got " + std::to_string(n));
  for (std::size_t i = 0; i < n; ++i) spec.finger_joints.push_back(read_name(fj.at(i), "a joint name"));
}

void read_gripper(const JsonReader& g, RobotType& rt, RobotSpec& spec) {
  g.expect_object({"tool_frame", "opening", "finger_joints", "force"});
  if (auto f = g.find("force")) read_grip_force(*f, rt);
  spec.tool_frame = read_pose(g.at("tool_frame"));
  read_opening(g.at("opening"), spec);
  if (auto fj = g.find("finger_joints")) read_finger_joints(*fj, spec);
}

// The folders searched for package:// URIs, in order: --package-path, the
// type's "package_path", TEAMGRASP_PACKAGE_PATH, the folder above the URDF's.
void collect_package_path(const JsonReader& robots, const std::string& dir, const LoadOptions& options, RobotSpec& spec) {
  for (const auto& p : options.package_path) spec.package_path.push_back(p);
  if (auto pp = robots.find("package_path"); pp && pp->array_size() > limits::kNames)
    pp->fail("at most " + std::to_string(limits::kNames) + " package_path folders, got " + std::to_string(pp->array_size()));
  read_list(robots, "package_path", [&](const JsonReader& r) { spec.package_path.push_back(resolve_path(dir, r.as_string())); });
  for (const auto& p : split_path_list(std::getenv("TEAMGRASP_PACKAGE_PATH"))) spec.package_path.push_back(p);
  // The folder above the URDF's folder, so package://<folder>/... resolves
  // for a URDF that lives inside its own package folder.
  spec.package_path.push_back(fs::path(spec.urdf_path).parent_path().parent_path().string());
}

// /robots/home: one planar base pose [x, y, yaw] (m, rad) per robot of the
// type, where the motion stage starts and ends it (formats/README.md, "Motions file").
void read_homes(const JsonReader& h, RobotType& rt) {
  const std::size_t n = h.array_size();
  if (n != static_cast<std::size_t>(rt.count))
    h.fail("lists " + std::to_string(n) + " home poses for " + std::to_string(rt.count) + " robots (one [x, y, yaw] per robot)");
  for (std::size_t k = 0; k < n; ++k) {
    const auto v = h.at(k).as_numbers<3>();
    for (std::size_t i = 0; i < 3; ++i)
      if (!(std::abs(v[i]) <= 1e4)) h.at(k).at(i).fail("a home pose value is within [-1e4, 1e4], got " + h.at(k).at(i).quoted());
    rt.home.push_back(v);
  }
}

RobotType read_robot_type(const JsonReader& robots, const std::string& dir, const std::string& path,
                          const LoadOptions& options) {
  robots.expect_object({"name", "model", "count", "base", "arm", "gripper", "payload", "package_path", "home"});
  RobotType rt;
  rt.pointer = robots.pointer().empty() ? "/" : robots.pointer();
  RobotSpec spec;
  spec.problem_file = path;
  read_model_path(robots.at("model"), dir, spec);
  rt.count = read_count(robots.at("count"));
  if (auto p = robots.find("payload")) rt.payload = read_payload(*p);
  if (auto h = robots.find("home")) read_homes(*h, rt);
  read_base(robots.at("base"), spec);
  read_arm(robots.at("arm"), spec);
  read_gripper(robots.at("gripper"), rt, spec);
  collect_package_path(robots, dir, options, spec);
  spec.load_visuals = options.visuals;
  rt.model = load_robot(spec);
  if (auto nm = robots.find("name")) {
    rt.name = read_name(*nm, "a robot type name");
  } else {
    rt.name = rt.model.name;
  }
  return rt;
}

}  // namespace

double surface_area(const Part& part) {
  double a = 0;
  for (const auto& sh : part.shapes) a += shape_area(sh);
  return a;
}

namespace {

// ---- the steps of load_problem ----------------------------------------------

// The problem's name (free text; empty means none) and its units.
void read_name_and_units(const JsonReader& root, Problem& pb) {
  if (auto n = root.find("name")) {
    pb.name = n->as_string();
    if (pb.name.size() > limits::kNameBytes)
      n->fail("the problem's name is " + std::to_string(pb.name.size()) + " bytes long; names are at most " +
              std::to_string(limits::kNameBytes) + " bytes");
  }
  if (auto u = root.find("units")) {
    pb.units = u->as_string();
    if (pb.units != "m") u->fail("unsupported units " + u->quoted() + " (only \"m\" is supported)");
  }
}

// The definition of type `t` in /robots: a list of types, or one object.
JsonReader type_definition(const JsonReader& robots, std::size_t t) {
  return robots.raw().is_array() ? robots.at(t) : robots;
}

// /robots: one type (an object) or a list of 1 to 64 types.
void read_robot_types(const JsonReader& robots, const std::string& dir, const std::string& path,
                      const LoadOptions& options, std::vector<RobotType>& types) {
  if (robots.raw().is_array()) {
    const std::size_t n = robots.array_size();
    if (n == 0) robots.fail("at least one robot type is required");
    if (n > 64) robots.fail("at most 64 robot types (a team has at most 64 robots), got " + std::to_string(n));
    for (std::size_t i = 0; i < n; ++i) types.push_back(read_robot_type(robots.at(i), dir, path, options));
  } else {
    types.push_back(read_robot_type(robots, dir, path, options));
  }
}

// The team the types make: distinct type names, each type's first robot in
// the team, at most 64 robots in all.
void number_the_team(const JsonReader& robots, Problem& pb) {
  std::map<std::string, std::string> type_names;  // name -> pointer of its definition
  int total = 0;
  for (std::size_t t = 0; t < pb.types.size(); ++t) {
    RobotType& rt = pb.types[t];
    const JsonReader def = type_definition(robots, t);
    if (type_names.count(rt.name)) {
      const JsonReader where = def.has("name") ? def.at("name") : def;
      where.fail("duplicate robot type name \"" + rt.name + "\" (first defined at " + type_names[rt.name] +
                 "); give each type a distinct \"name\"");
    }
    type_names[rt.name] = rt.pointer;
    rt.first_index = total;
    total += rt.count;
    if (total > 64)
      def.at("count").fail("the team would have " + std::to_string(total) +
                           " robots; a team has at most 64 (all types together)");
  }
  pb.robot_count = total;
}

// A part's shapes, counted before any is read: at most kShapesPerPart, and
// at most kShapes in the parts up to this one (`all_shapes`).
void count_shapes(const JsonReader& pr, const std::string& part_name, std::size_t& all_shapes) {
  std::size_t shapes = pr.has("mesh") ? 1 : 0;
  for (const char* k : {"boxes", "cylinders", "spheres"})
    if (auto l = pr.find(k)) shapes += l->array_size();
  if (shapes > limits::kShapesPerPart)
    pr.fail("part \"" + part_name + "\" has " + std::to_string(shapes) + " shapes; a part has at most " +
            std::to_string(limits::kShapesPerPart));
  all_shapes += shapes;
  if (all_shapes > limits::kShapes)
    pr.fail("the parts up to this one have " + std::to_string(all_shapes) + " shapes; all parts together have at most " +
            std::to_string(limits::kShapes));
}

// The given center of mass, or the centroid of the part's shapes.
void read_center_of_mass(const JsonReader& pr, Part& part) {
  if (auto c = pr.find("center_of_mass")) {
    const auto v = c->as_numbers<3>();
    for (double x : v)
      if (!std::isfinite(x) || std::abs(x) > limits::kMaxCoordinate)
        c->fail("center_of_mass must be [x, y, z] in the part frame (m, finite, within +-1e4), got " + c->quoted());
    part.center_of_mass = Eigen::Vector3d(v[0], v[1], v[2]);
    part.center_of_mass_given = true;
  } else {
    part.center_of_mass = shapes_centroid(part.shapes);
  }
}

// One part; `names` (name -> pointer of its definition) gets its name.
Part read_part(const JsonReader& pr, const std::string& dir, std::map<std::string, std::string>& names,
               std::size_t& all_shapes) {
  pr.expect_object({"name", "mesh", "boxes", "cylinders", "spheres", "mass", "center_of_mass"});
  Part part;
  const JsonReader name = pr.at("name");
  part.name = read_name(name, "a part name");
  count_shapes(pr, part.name, all_shapes);
  if (names.count(part.name)) name.fail("duplicate name \"" + part.name + "\" (first defined at " + names[part.name] + ")");
  names[part.name] = name.pointer();
  if (auto m = pr.find("mesh")) part.shapes.push_back(read_mesh(*m, dir, part.repairs, part.convex_hull));
  read_list(pr, "boxes", [&](const JsonReader& r) { part.shapes.push_back(read_box(r)); });
  read_list(pr, "cylinders", [&](const JsonReader& r) { part.shapes.push_back(read_cylinder(r)); });
  read_list(pr, "spheres", [&](const JsonReader& r) { part.shapes.push_back(read_sphere(r)); });
  if (part.shapes.empty()) pr.fail("part \"" + part.name + "\" has no geometry (give \"mesh\", \"boxes\", \"cylinders\" or \"spheres\")");
  if (auto ms = pr.find("mass")) part.mass = in_range(*ms, "a mass", 0, limits::kMaxMass, true, "kg");
  read_center_of_mass(pr, part);
  return part;
}

void read_parts(const JsonReader& parts, const std::string& dir, std::map<std::string, std::string>& names,
                Problem& pb) {
  const std::size_t n = parts.array_size();
  if (n == 0) parts.fail("at least one part is required");
  if (n > limits::kParts) parts.fail("at most " + std::to_string(limits::kParts) + " parts, got " + std::to_string(n));
  std::size_t all_shapes = 0;
  for (std::size_t i = 0; i < n; ++i) pb.parts.push_back(read_part(parts.at(i), dir, names, all_shapes));
}

// Parts with mass: every robot type must say how hard its gripper squeezes
// (or "force": null, no wrench check), so that no force is assumed in silence.
void require_grip_forces(const JsonReader& robots, const Problem& pb) {
  bool massive = false;
  for (const auto& p : pb.parts) massive = massive || p.mass.value_or(0.0) > 0;
  if (!massive) return;
  for (std::size_t t = 0; t < pb.types.size(); ++t) {
    if (pb.types[t].force_declared) continue;
    const JsonReader def = type_definition(robots, t);
    def.at("gripper").fail("robot type \"" + pb.types[t].name +
                           "\": the parts have mass, so the gripper needs \"force\": its squeeze per pad in newtons "
                           "(or null for no grasp-wrench check; formats/README.md, \"Grasp wrench\")");
  }
}

// Payload checks need the mass of every input a type might hold.
void require_part_masses(const JsonReader& parts, const Problem& pb) {
  for (const auto& rt : pb.types)
    if (rt.payload)
      for (std::size_t i = 0; i < pb.parts.size(); ++i)
        if (!pb.parts[i].mass)
          parts.at(i).fail("part \"" + pb.parts[i].name + "\" has no \"mass\"; robot type \"" + rt.name +
                           "\" has a payload (" + rt.pointer + "/payload), so every part needs a mass");
}

// What reading the operations keeps track of.
struct OperationBook {
  std::map<std::string, std::string>& names;  // part and output name -> pointer of its definition
  std::map<std::string, int> output_of;       // output name -> the operation that makes it
  std::map<std::string, std::string> used;    // input name -> pointer where it is used
  std::set<std::string> op_names;
};

// Outputs of every operation, so that a forward reference can be named.
std::map<std::string, int> outputs_of(const JsonReader& ops, std::size_t n) {
  std::map<std::string, int> output_of;
  for (std::size_t i = 0; i < n; ++i) {
    const JsonReader o = ops.at(i);
    if (auto out = o.find("output"); out && out->raw().is_string()) output_of.emplace(out->as_string(), static_cast<int>(i));
  }
  return output_of;
}

// The operation whose output input `s` of operation `op` is: an earlier one.
int producer_of(const JsonReader& in, const std::string& s, std::size_t op, const std::map<std::string, int>& output_of) {
  auto it = output_of.find(s);
  if (it == output_of.end() || it->second >= static_cast<int>(op)) {
    if (it != output_of.end() && it->second == static_cast<int>(op))
      in.fail("\"" + s + "\" is the output of this operation itself");
    if (it != output_of.end())
      in.fail("\"" + s + "\" is the output of a later operation (/operations/" +
              std::to_string(it->second) + "); the file order is the execution order");
    in.fail("\"" + s + "\" is neither a part nor the output of an earlier operation");
  }
  return it->second;
}

// The inputs of operation `i`: each a part or an earlier output, used once.
void read_inputs(const JsonReader& inputs, std::size_t i, const Problem& pb, OperationBook& book, Operation& op) {
  const std::size_t ni = inputs.array_size();
  if (ni == 0) inputs.fail("an operation needs at least one input");
  if (ni > limits::kInputsPerOperation)
    inputs.fail("at most " + std::to_string(limits::kInputsPerOperation) + " inputs per operation, got " + std::to_string(ni));
  for (std::size_t k = 0; k < ni; ++k) {
    const JsonReader in = inputs.at(k);
    const std::string s = in.as_string();
    const int part = pb.find_part(s);
    const int producer = part < 0 ? producer_of(in, s, i, book.output_of) : -1;
    if (book.used.count(s))
      in.fail("\"" + s + "\" is already used at " + book.used[s] + "; every part and every output is used exactly once");
    book.used[s] = in.pointer();
    op.inputs.push_back(s);
    op.input_part.push_back(part);
    op.input_operation.push_back(producer);
  }
}

// A pose for every input, in the order of the inputs, and for nothing else.
void read_part_poses(const JsonReader& poses, const std::string& path, Operation& op) {
  for (const auto& key : poses.keys())
    if (std::find(op.inputs.begin(), op.inputs.end(), key) == op.inputs.end())
      throw InputError(path, poses.pointer() + "/" + detail::escape_pointer_token(key),
                       "\"" + key + "\" is not an input of operation \"" + op.name + "\"");
  for (const auto& in : op.inputs) {
    if (!poses.has(in)) poses.fail("missing the pose of input \"" + in + "\"");
    op.input_poses.push_back(read_pose(poses.at(in)));
  }
}

Operation read_operation(const JsonReader& o, std::size_t i, const std::string& path, const Problem& pb,
                         OperationBook& book) {
  o.expect_object({"name", "pose", "inputs", "output", "part_poses"});
  Operation op;
  const JsonReader name = o.at("name");
  op.name = read_name(name, "an operation name");
  if (!book.op_names.insert(op.name).second) name.fail("duplicate operation name \"" + op.name + "\"");
  op.pose = read_pose(o.at("pose"));
  const JsonReader output = o.at("output");
  op.output = read_name(output, "an output name");
  if (book.names.count(op.output))
    output.fail("duplicate name \"" + op.output + "\" (already defined at " + book.names[op.output] + ")");
  read_inputs(o.at("inputs"), i, pb, book, op);
  read_part_poses(o.at("part_poses"), path, op);
  book.names[op.output] = output.pointer();
  return op;
}

// Every part is used, and every output but the last operation's.
void require_all_used(const JsonReader& root, const JsonReader& ops, const std::map<std::string, std::string>& used,
                      const Problem& pb) {
  for (std::size_t i = 0; i < pb.parts.size(); ++i)
    if (!used.count(pb.parts[i].name))
      root.at("parts").at(i).at("name").fail("part \"" + pb.parts[i].name + "\" is used by no operation");
  for (std::size_t i = 0; i + 1 < pb.operations.size(); ++i)
    if (!used.count(pb.operations[i].output))
      ops.at(i).at("output").fail("output \"" + pb.operations[i].output +
                                   "\" is consumed by no later operation; only the last operation's "
                                   "output may be the finished assembly");
}

void read_operations(const JsonReader& root, const std::string& path, std::map<std::string, std::string>& names,
                     Problem& pb) {
  const JsonReader ops = root.at("operations");
  const std::size_t n = ops.array_size();
  if (n == 0) ops.fail("at least one operation is required");
  if (n > limits::kOperations) ops.fail("at most " + std::to_string(limits::kOperations) + " operations, got " + std::to_string(n));
  OperationBook book{names, outputs_of(ops, n), {}, {}};
  for (std::size_t i = 0; i < n; ++i) pb.operations.push_back(read_operation(ops.at(i), i, path, pb, book));
  require_all_used(root, ops, book.used, pb);
}

// An OctoMap file (.bt or .ot) that can be read; its resolved path.
std::string read_octomap(const JsonReader& om, const std::string& dir) {
  const std::string file = om.as_string();
  const std::string p = resolve_path(dir, file);
  const std::string ext = fs::path(p).extension().string();
  if (ext != ".bt" && ext != ".ot") om.fail("octomap file " + om.quoted() + " must end in .bt or .ot");
  check_referenced_file(om, "octomap file", p, limits::kOctomapFileBytes, "an OctoMap file");
  try {
    check_octomap_file(p);
  } catch (const InputError& e) {
    om.fail("octomap file " + om.quoted() + " (" + p + "): " + e.message());
  }
  return p;
}

void read_environment(const JsonReader& env, const std::string& dir, Environment& out) {
  env.expect_object({"floor", "boxes", "octomap"});
  if (auto f = env.find("floor")) out.floor = f->as_bool();
  if (auto b = env.find("boxes"); b && b->array_size() > limits::kEnvironmentBoxes)
    b->fail("at most " + std::to_string(limits::kEnvironmentBoxes) + " obstacle boxes, got " + std::to_string(b->array_size()));
  read_list(env, "boxes", [&](const JsonReader& r) { out.boxes.push_back(read_box(r, true)); });
  if (auto om = env.find("octomap")) out.octomap_path = read_octomap(*om, dir);
}

void read_sampling(const JsonReader& s, Sampling& out) {
  s.expect_object({"grasp_spacing", "approach_step_deg", "base_spacing", "base_yaw_step_deg", "friction_coefficient"});
  if (auto v = s.find("grasp_spacing"))
    out.grasp_spacing = in_range(*v, "grasp_spacing", limits::kMinGraspSpacing, limits::kMaxGraspSpacing, false, "m");
  if (auto v = s.find("approach_step_deg"))
    out.approach_step_deg = in_range(*v, "approach_step_deg", limits::kMinAngleStepDeg, limits::kMaxAngleStepDeg, false, "deg");
  if (auto v = s.find("base_spacing"))
    out.base_spacing = in_range(*v, "base_spacing", limits::kMinBaseSpacing, limits::kMaxBaseSpacing, false, "m");
  if (auto v = s.find("base_yaw_step_deg"))
    out.base_yaw_step_deg = in_range(*v, "base_yaw_step_deg", limits::kMinAngleStepDeg, limits::kMaxAngleStepDeg, false, "deg");
  if (auto v = s.find("friction_coefficient"))
    out.friction_coefficient = in_range(*v, "friction_coefficient", 0, limits::kMaxFriction, false, "");
}

// The work the sampling implies: grasp samples per part and for all parts.
void check_grasp_samples(const JsonReader& root, const Problem& pb) {
  const double cell = pb.sampling.grasp_spacing * pb.sampling.grasp_spacing;
  double total = 0;
  for (std::size_t i = 0; i < pb.parts.size(); ++i) {
    const double area = surface_area(pb.parts[i]);
    const double samples = area / cell;
    total += samples;
    if (samples > limits::kSurfaceSamplesPerPart)
      root.at("parts").at(i).fail("part \"" + pb.parts[i].name + "\" (" + fmt_g(area) + " m^2 of surface) would take about " +
                                  fmt_g(samples) + " grasp samples at grasp_spacing " + fmt_g(pb.sampling.grasp_spacing) +
                                  " m; the limit is " + fmt_g(limits::kSurfaceSamplesPerPart) +
                                  " per part: give a larger /sampling/grasp_spacing");
  }
  if (total > limits::kSurfaceSamples)
    root.at("parts").fail("the parts would take about " + fmt_g(total) + " grasp samples at grasp_spacing " +
                          fmt_g(pb.sampling.grasp_spacing) + " m; the limit is " + fmt_g(limits::kSurfaceSamples) +
                          " for all parts: give a larger /sampling/grasp_spacing");
}

// Derived: the CSP variables (one per operation input) and the possible
// transfers, by producer.
void derive_variables_and_transfers(Problem& pb) {
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    const Operation& op = pb.operations[o];
    for (std::size_t k = 0; k < op.inputs.size(); ++k) {
      pb.variables.push_back({static_cast<int>(o), static_cast<int>(k), op.name + "/" + op.inputs[k]});
      if (op.input_operation[k] >= 0) pb.transfers.push_back({op.input_operation[k], static_cast<int>(o), static_cast<int>(k)});
    }
  }
  std::sort(pb.transfers.begin(), pb.transfers.end(),
            [](const Transfer& a, const Transfer& b) { return a.producer < b.producer; });
}

}  // namespace

Problem load_problem(const std::string& path, const LoadOptions& options) {
  const nlohmann::json doc = detail::read_json_file(path);
  const JsonReader root(doc, path, "");
  root.expect_object({"units", "robots", "parts", "operations", "environment", "sampling", "name", "description"});
  const std::string dir = fs::path(path).parent_path().string();

  Problem pb;
  pb.path = path;
  read_name_and_units(root, pb);
  const JsonReader robots = root.at("robots");
  read_robot_types(robots, dir, path, options, pb.types);
  number_the_team(robots, pb);
  pb.robot = pb.types[0].model;
  std::map<std::string, std::string> names;  // part and output name -> pointer of its definition
  const JsonReader parts = root.at("parts");
  read_parts(parts, dir, names, pb);
  require_grip_forces(robots, pb);
  require_part_masses(parts, pb);
  read_operations(root, path, names, pb);
  if (auto env = root.find("environment")) read_environment(*env, dir, pb.environment);
  if (auto s = root.find("sampling")) read_sampling(*s, pb.sampling);
  check_grasp_samples(root, pb);
  derive_variables_and_transfers(pb);
  return pb;
}

}  // namespace teamgrasp::formats
