#include "formats/robot_model.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include "formats/error.hpp"
#include "formats/input_file.hpp"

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

bool RobotModel::below_tip(int l) const {
  while (l >= 0 && l < static_cast<int>(links.size())) {
    if (l == tip_link) return true;
    const int j = links[l].parent_joint;
    if (j < 0) return false;
    l = joints[j].parent_link;
  }
  return false;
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
  // A regular file; a path that exists but is something else (a folder, a
  // device) is returned too, when nothing better is found, so that loading it
  // names what it is instead of "not found".
  auto exists = [](const fs::path& p) { return fs::is_regular_file(p); };
  auto any = [](const fs::path& p) {
    std::error_code ec;
    return fs::exists(p, ec);
  };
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
    for (const auto& dir : package_path) {
      if (any(fs::path(dir) / name / rel)) return (fs::path(dir) / name / rel).string();
      if (fs::path(dir).filename() == name && any(fs::path(dir) / rel)) return (fs::path(dir) / rel).string();
    }
    return "";
  }
  std::string p = uri;
  if (p.rfind(file, 0) == 0) p = p.substr(file.size());
  fs::path path(p);
  if (path.is_relative()) path = fs::path(urdf_dir) / path;
  return exists(path) || any(path) ? path.string() : "";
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

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// Before urdfdom (tinyxml2 recurses per element): the text is UTF-8 and its
// elements are nested at most kXmlDepth deep. A scan of the markup that knows
// comments, CDATA, processing instructions, declarations and quoted values.
void check_xml_text(const std::string& xml, const std::string& file) {
  if (const auto bad = invalid_utf8_offset(xml))
    throw InputError(file, "", "invalid UTF-8 at " + line_column(xml, *bad) + " (byte " + std::to_string(*bad) +
                                   "): names and every other text of a URDF must be UTF-8");
  std::size_t depth = 0;
  const std::size_t n = xml.size();
  auto skip_to = [&](std::size_t from, const char* end) {
    const std::size_t e = xml.find(end, from);
    return e == std::string::npos ? n : e + std::strlen(end);
  };
  for (std::size_t i = 0; i < n;) {
    if (xml[i] != '<') {
      ++i;
      continue;
    }
    if (xml.compare(i, 4, "<!--") == 0) i = skip_to(i + 4, "-->");
    else if (xml.compare(i, 9, "<![CDATA[") == 0) i = skip_to(i + 9, "]]>");
    else if (xml.compare(i, 2, "<?") == 0) i = skip_to(i + 2, "?>");
    else if (xml.compare(i, 2, "<!") == 0) i = skip_to(i + 2, ">");
    else if (xml.compare(i, 2, "</") == 0) {
      if (depth > 0) --depth;
      i = skip_to(i + 2, ">");
    } else {
      const std::size_t start = i;
      char quote = 0;
      std::size_t j = i + 1;
      for (; j < n; ++j) {
        if (quote) {
          if (xml[j] == quote) quote = 0;
        } else if (xml[j] == '"' || xml[j] == '\'') {
          quote = xml[j];
        } else if (xml[j] == '>') {
          break;
        }
      }
      const bool self_closing = j < n && xml[j - 1] == '/';
      if (!self_closing && ++depth > limits::kXmlDepth)
        throw InputError(file, "", "XML elements nested deeper than " + std::to_string(limits::kXmlDepth) + " levels at " +
                                       line_column(xml, start));
      i = j < n ? j + 1 : n;
    }
  }
}

// Before urdfdom: its joints must form a tree (every link the child of at most
// one joint, no joint its own parent, no loop). urdfdom keeps the links of a
// loop alive through their shared child pointers when it refuses the file (a
// leak on every such input), so the loop is found here first, with the
// parser urdfdom itself uses (tinyxml), and named. Files tinyxml cannot read
// are left to urdfdom's message.
void check_joint_tree(const std::string& xml, const std::string& file) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) return;
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (!robot) return;
  std::map<std::string, std::pair<std::string, std::string>> parent_of;  // child link -> (joint, parent link)
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    const char* jname = j->Attribute("name");
    const TiXmlElement* pe = j->FirstChildElement("parent");
    const TiXmlElement* ce = j->FirstChildElement("child");
    const char* parent = pe ? pe->Attribute("link") : nullptr;
    const char* child = ce ? ce->Attribute("link") : nullptr;
    if (!jname || !parent || !child) continue;  // urdfdom says what is missing
    const std::string name = printable(jname, 80);
    if (std::strcmp(parent, child) == 0)
      throw InputError(file, "", "joint '" + name + "' has link '" + printable(child, 80) +
                                     "' as both its parent and its child: a URDF's joints form a tree");
    const auto [it, fresh] = parent_of.emplace(child, std::make_pair(std::string(jname), std::string(parent)));
    if (!fresh)
      throw InputError(file, "", "link '" + printable(child, 80) + "' is the child of two joints, '" +
                                     printable(it->second.first, 80) + "' and '" + name +
                                     "': a URDF's joints form a tree (every link has at most one parent joint)");
  }
  // With at most one parent per link, a loop is a walk up the parents that comes back.
  std::map<std::string, int> state;  // 1: on the current walk, 2: reaches a root
  for (const auto& start : parent_of) {
    std::vector<std::string> walk;
    std::string at = start.first;
    while (true) {
      const auto s = state.find(at);
      if (s != state.end()) {
        if (s->second == 1) {
          std::string loop;
          const auto from = std::find(walk.begin(), walk.end(), at);
          for (auto w = from; w != walk.end(); ++w) loop.append("'").append(printable(parent_of.at(*w).first, 80)).append("' ");
          throw InputError(file, "", "the joints " + loop + "form a loop through link '" + printable(at, 80) +
                                         "': a URDF's joints form a tree");
        }
        break;
      }
      state[at] = 1;
      walk.push_back(at);
      const auto p = parent_of.find(at);
      if (p == parent_of.end()) break;
      at = p->second.second;
    }
    for (const auto& w : walk) state[w] = 2;
  }
}

// urdfdom reports why it refuses a file through console_bridge: keep the
// first error (and say nothing on the console), to put it in the message.
class UrdfErrors : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first.empty()) first = text;
  }
  std::string first;
};

urdf::ModelInterfaceSharedPtr parse_urdf(const std::string& xml, std::string& why) {
  static std::mutex m;  // console_bridge's handler is global
  std::lock_guard<std::mutex> lock(m);
  UrdfErrors errors;
  console_bridge::useOutputHandler(&errors);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    if (errors.first.empty()) errors.first = e.what();
    model.reset();
  }
  console_bridge::restorePreviousOutputHandler();
  why = printable(errors.first, 300);
  return model;
}

// An origin: finite, the position within +-kMaxCoordinate.
void check_origin(const urdf::Pose& p, const std::string& file, const std::string& where) {
  const double v[7] = {p.position.x, p.position.y, p.position.z, p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w};
  for (double x : v)
    if (!std::isfinite(x))
      throw InputError(file, "", where + ": the origin is not finite (xyz or rpy holds NaN or infinity)");
  for (int k = 0; k < 3; ++k)
    if (std::abs(v[k]) > limits::kMaxCoordinate)
      throw InputError(file, "", where + ": the origin's position " + num(v[k]) + " m is beyond +-" +
                                     num(limits::kMaxCoordinate) + " m");
}

// A size of a URDF shape: finite, > 0 and at most kMaxRobotShapeSize.
void check_size(double v, const std::string& file, const std::string& where, const char* field) {
  if (!(std::isfinite(v) && v > 0 && v <= limits::kMaxRobotShapeSize))
    throw InputError(file, "", where + ": " + field + " " + num(v) + " must be > 0 and <= " +
                                   num(limits::kMaxRobotShapeSize) + " m");
}

/// Checks the numbers of a URDF geometry: sizes, radii, lengths finite, > 0
/// and at most kMaxRobotShapeSize, mesh scales finite, > 0 and at most kMaxScale.
void check_geometry(const urdf::Geometry& g, const std::string& where, const std::string& urdf_file) {
  switch (g.type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(g);
      check_size(b.dim.x, urdf_file, where + " box", "size x");
      check_size(b.dim.y, urdf_file, where + " box", "size y");
      check_size(b.dim.z, urdf_file, where + " box", "size z");
      return;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cy = static_cast<const urdf::Cylinder&>(g);
      check_size(cy.radius, urdf_file, where + " cylinder", "radius");
      check_size(cy.length, urdf_file, where + " cylinder", "length");
      return;
    }
    case urdf::Geometry::SPHERE:
      check_size(static_cast<const urdf::Sphere&>(g).radius, urdf_file, where + " sphere", "radius");
      return;
    case urdf::Geometry::MESH: {
      const auto& me = static_cast<const urdf::Mesh&>(g);
      for (double sc : {me.scale.x, me.scale.y, me.scale.z})
        if (!(std::isfinite(sc) && sc > 0 && sc <= limits::kMaxScale))
          throw InputError(urdf_file, "", where + " mesh \"" + printable(me.filename) + "\": scale " + num(sc) +
                                              " must be > 0 and <= " + num(limits::kMaxScale));
      return;
    }
  }
  throw InputError(urdf_file, "", where + ": unknown geometry type");
}

/// A URDF geometry as a Shape placed at `origin` in its link's frame.
Shape read_shape(const urdf::Geometry& g, const Pose& origin, const std::string& link, const char* what,
                 const std::string& urdf_file, const std::string& urdf_dir, const RobotSpec& spec) {
  const std::string where = "link \"" + printable(link) + "\": " + what;
  check_geometry(g, where, urdf_file);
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
    default: break;
  }
  const auto& me = static_cast<const urdf::Mesh&>(g);
  const std::string path = resolve_mesh_uri(me.filename, urdf_dir, spec.package_path);
  if (path.empty()) {
    std::string searched;
    if (me.filename.rfind("package://", 0) == 0) {
      const std::string rest = me.filename.substr(10);
      const std::string name = rest.substr(0, rest.find('/'));
      for (const auto& d : spec.package_path) searched += (searched.empty() ? "" : ", ") + printable(d, 200);
      searched = "searched for package \"" + printable(name, 80) + "\" in " +
                 (searched.empty() ? std::string("no folder") : searched) +
                 " (in order: --package-path, the problem's /robots/package_path, TEAMGRASP_PACKAGE_PATH, the "
                 "folder above the URDF's)";
    } else {
      std::string p = me.filename.rfind("file://", 0) == 0 ? me.filename.substr(7) : me.filename;
      if (fs::path(p).is_relative()) p = (fs::path(urdf_dir) / p).string();
      searched = "looked for " + printable(p, 400);
    }
    throw InputError(urdf_file, "",
                     "link \"" + link + "\": " + what + " mesh \"" + me.filename + "\" not found; " + searched);
  }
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

// ---- the steps of load_robot ------------------------------------------------

// The URDF file read, checked before urdfdom sees it (UTF-8, nesting, a
// tree of joints) and parsed.
urdf::ModelInterfaceSharedPtr read_urdf(const std::string& urdf_file) {
  const std::string xml = read_input_file(urdf_file, "a robot description", limits::kUrdfFileBytes);
  if (xml.find("<robot") == std::string::npos)
    throw InputError(urdf_file, "", "not a URDF file: no <robot> element");
  check_xml_text(xml, urdf_file);
  check_joint_tree(xml, urdf_file);
  std::string why;
  urdf::ModelInterfaceSharedPtr urdf = parse_urdf(xml, why);
  // urdfdom drops some elements it cannot read (a cylinder of length "nan")
  // with an error on the console but still returns a model: refuse those too.
  if (urdf && !why.empty())
    throw InputError(urdf_file, "", "malformed URDF: urdfdom could not read part of it (" + why + ")");
  if (!urdf)
    throw InputError(urdf_file, "",
                     "malformed URDF: urdfdom could not parse it (" + (why.empty() ? std::string("check that every link "
                     "and joint is well formed and that the links form one tree") : why) + ")");
  return urdf;
}

// At most kUrdfShapesPerLink collision and visual elements in a link, and
// kUrdfShapes below the base link (`shapes`: those of the links before it).
void count_link_shapes(const urdf::Link& ul, const std::string& urdf_file, std::size_t& shapes) {
  if (ul.collision_array.size() + ul.visual_array.size() > limits::kUrdfShapesPerLink)
    throw InputError(urdf_file, "", "link \"" + printable(ul.name) + "\" has more than " +
                                        std::to_string(limits::kUrdfShapesPerLink) + " collision and visual elements");
  shapes += ul.collision_array.size() + ul.visual_array.size();
  if (shapes > limits::kUrdfShapes)
    throw InputError(urdf_file, "", "more than " + std::to_string(limits::kUrdfShapes) +
                                        " collision and visual elements below the base link");
}

// A visual's origin and geometry, checked as a collision's are.
void check_visual(const urdf::Visual& v, const std::string& link, const std::string& urdf_file) {
  check_origin(v.origin, urdf_file, "link \"" + printable(link) + "\": visual origin");
  check_geometry(*v.geometry, "link \"" + printable(link) + "\": visual", urdf_file);
}

// A visual's colour: its URDF material's, else its mesh file's own.
void set_colour(const urdf::Visual& v, Visual& vis) {
  if (v.material) {
    const auto& c = v.material->color;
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
}

// The visuals of a link, after its collisions are read.
void read_visuals(const urdf::Link& ul, const RobotSpec& spec, const std::string& urdf_dir, Link& link,
                  std::vector<std::string>& warnings) {
  const std::string& urdf_file = spec.urdf_path;
  bool drawn_with_collisions = false;  // a visual mesh is missing: the collision shapes stand in, once
  for (const auto& v : ul.visual_array) {
    if (!v || !v->geometry) continue;
    check_visual(*v, ul.name, urdf_file);
    Visual vis;
    try {
      vis.shape = read_shape(*v->geometry, to_pose(v->origin), ul.name, "visual", urdf_file, urdf_dir, spec);
    } catch (const InputError& e) {
      if (v->geometry->type != urdf::Geometry::MESH) throw;
      // A visual mesh that is missing or unreadable: the link is drawn
      // with its collision geometry instead (pictures only; the
      // collision geometry is what every check uses).
      warnings.push_back(std::string(e.what()) + "; drawing the link's collision geometry instead");
      if (!drawn_with_collisions)
        for (const auto& c : link.collisions) {
          Visual fb;
          fb.shape = c;
          link.visuals.push_back(std::move(fb));
        }
      drawn_with_collisions = true;
      continue;
    }
    vis.material = v->material_name;
    set_colour(*v, vis);
    link.visuals.push_back(std::move(vis));
  }
}

// A link with its collision shapes; its visuals are loaded when the spec
// asks for them, and checked alike when not.
Link read_link(const urdf::Link& ul, int parent_joint, const RobotSpec& spec, const std::string& urdf_dir,
               std::vector<std::string>& warnings) {
  const std::string& urdf_file = spec.urdf_path;
  Link link;
  link.name = ul.name;
  link.parent_joint = parent_joint;
  for (const auto& c : ul.collision_array) {
    if (!c || !c->geometry) continue;
    check_origin(c->origin, urdf_file, "link \"" + printable(ul.name) + "\": collision origin");
    link.collisions.push_back(read_shape(*c->geometry, to_pose(c->origin), ul.name, "collision", urdf_file, urdf_dir, spec));
  }
  if (spec.load_visuals) {
    read_visuals(ul, spec, urdf_dir, link, warnings);
  } else {
    for (const auto& v : ul.visual_array)  // not loaded, but checked alike
      if (v && v->geometry) check_visual(*v, ul.name, urdf_file);
  }
  return link;
}

std::string joint_label(const urdf::Joint& uj) { return "joint \"" + printable(uj.name) + "\""; }

JointType joint_type(const urdf::Joint& uj) {
  switch (uj.type) {
    case urdf::Joint::FIXED: return JointType::Fixed;
    case urdf::Joint::REVOLUTE: return JointType::Revolute;
    case urdf::Joint::CONTINUOUS: return JointType::Continuous;
    case urdf::Joint::PRISMATIC: return JointType::Prismatic;
    default:
      // Floating and planar joints inside the robot are held at zero.
      return JointType::Fixed;
  }
}

// A continuous joint turns through +-pi; a revolute or prismatic joint needs
// a <limit> element with finite limits, lower <= upper.
void read_limits(const urdf::Joint& uj, const std::string& jw, const std::string& urdf_file, Joint& j) {
  // <limit velocity>: the motion stage's speed limit; absent, negative or not
  // finite reads as "not given" (0), and the stage's documented default applies.
  if (uj.limits && std::isfinite(uj.limits->velocity) && uj.limits->velocity > 0) j.velocity = uj.limits->velocity;
  if (j.type == JointType::Continuous) {
    j.lower = -M_PI;
    j.upper = M_PI;
  } else if (j.type != JointType::Fixed) {
    if (!uj.limits)
      throw InputError(urdf_file, "", "joint \"" + j.name + "\" (" + to_string(j.type) +
                                          ") has no <limit> element");
    j.lower = uj.limits->lower;
    j.upper = uj.limits->upper;
    if (!(std::abs(j.lower) <= limits::kMaxAngle && std::abs(j.upper) <= limits::kMaxAngle))
      throw InputError(urdf_file, "", jw + ": limits " + num(j.lower) + ", " + num(j.upper) +
                                          " must be finite and within +-" + num(limits::kMaxAngle) + " (rad or m)");
    if (!(j.lower <= j.upper))
      throw InputError(urdf_file, "", "joint \"" + j.name + "\" has lower limit " +
                                          std::to_string(j.lower) + " above upper limit " +
                                          std::to_string(j.upper));
  }
}

Joint read_joint(const urdf::Joint& uj, int parent_link, const std::string& urdf_file) {
  Joint j;
  j.name = uj.name;
  j.parent_link = parent_link;
  const std::string jw = joint_label(uj);
  check_origin(uj.parent_to_joint_origin_transform, urdf_file, jw);
  j.origin = to_pose(uj.parent_to_joint_origin_transform);
  Eigen::Vector3d axis(uj.axis.x, uj.axis.y, uj.axis.z);
  if (!axis.allFinite()) throw InputError(urdf_file, "", jw + ": the axis is not finite");
  j.type = joint_type(uj);
  if (j.type != JointType::Fixed) {
    if (axis.norm() < 1e-12)
      throw InputError(urdf_file, "", "joint \"" + j.name + "\" has a zero axis");
    j.axis = axis.normalized();
  }
  read_limits(uj, jw, urdf_file, j);
  return j;
}

// The child link of a joint, met for the first time: a link met twice
// closes a loop (`seen`: the links met so far).
urdf::LinkConstSharedPtr child_link(const urdf::ModelInterface& urdf, const urdf::Joint& uj, std::set<std::string>& seen,
                                    const std::string& urdf_file) {
  const std::string jw = joint_label(uj);
  auto child = urdf.getLink(uj.child_link_name);
  if (!child)
    throw InputError(urdf_file, "", jw + ": its child link \"" + printable(uj.child_link_name) + "\" is not a link");
  if (!seen.insert(child->name).second)
    throw InputError(urdf_file, "", jw + " leads back to link \"" + printable(child->name) +
                                        "\": the links form a loop (a URDF is a tree)");
  if (seen.size() > limits::kUrdfLinks)
    throw InputError(urdf_file, "", "more than " + std::to_string(limits::kUrdfLinks) + " links below the base link");
  return child;
}

// Breadth-first over the subtree of the base link: its links and joints
// into `m`, every link after its parent joint.
void read_tree(const urdf::ModelInterface& urdf, const urdf::LinkConstSharedPtr& base, const RobotSpec& spec,
               RobotModel& m) {
  const std::string& urdf_file = spec.urdf_path;
  const std::string urdf_dir = fs::path(urdf_file).parent_path().string();
  std::deque<std::pair<urdf::LinkConstSharedPtr, int>> queue;  // link, parent joint index
  std::set<std::string> seen{base->name};  // a link met twice closes a loop
  std::size_t shapes = 0;
  queue.emplace_back(base, -1);
  while (!queue.empty()) {
    auto [ul, pj] = queue.front();
    queue.pop_front();
    count_link_shapes(*ul, urdf_file, shapes);
    const int li = static_cast<int>(m.links.size());
    m.links.push_back(read_link(*ul, pj, spec, urdf_dir, m.warnings));
    if (pj >= 0) m.joints[pj].child_link = li;
    for (const auto& uj : ul->child_joints) {
      const int ji = static_cast<int>(m.joints.size());
      m.joints.push_back(read_joint(*uj, li, urdf_file));
      queue.emplace_back(child_link(urdf, *uj, seen, urdf_file), ji);
    }
  }
}

// A link of the arm (its root or its tip, named at `pointer`), found below
// the base link.
int arm_link(const RobotModel& m, const urdf::ModelInterface& urdf, const RobotSpec& spec, const std::string& name,
             const std::string& pointer) {
  const int l = m.find_link(name);
  if (l < 0) {
    const bool in_urdf = static_cast<bool>(urdf.getLink(name));
    throw InputError(spec.problem_file, pointer,
                     "\"" + name + "\" " +
                         (in_urdf ? "is not below the base link \"" + spec.base_link + "\""
                                  : "is not a link of " + spec.urdf_path));
  }
  return l;
}

// The joints from the base link down to the tip, in that order.
std::vector<int> chain_to_tip(const RobotModel& m, const RobotSpec& spec) {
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
  return up;
}

// The arm: the movable joints of the chain below the arm root (1 to
// kArmJoints); the joints above the root must be fixed.
void collect_arm_joints(const RobotSpec& spec, RobotModel& m) {
  bool below_root = m.arm_root_link == 0;
  for (int ji : m.chain_joints) {
    const Joint& j = m.joints[ji];
    if (j.parent_link == m.arm_root_link) below_root = true;
    if (!below_root && j.type != JointType::Fixed)
      throw InputError(spec.problem_file, spec.root_pointer,
                       "joint \"" + j.name + "\" (" + to_string(j.type) + ") between the base link \"" + spec.base_link +
                           "\" and the arm root \"" + spec.arm_root +
                           "\" is not fixed; the arm root must be rigidly attached to the base. A sliding or "
                           "turning joint there (a torso) may be part of the arm: set the arm root to \"" +
                           m.links[j.parent_link].name + "\", the link above it");
    if (below_root && j.type != JointType::Fixed) m.arm_joints.push_back(ji);
  }
  if (m.arm_joints.empty())
    throw InputError(spec.problem_file, spec.tip_pointer,
                     "the chain from \"" + spec.arm_root + "\" to \"" + spec.arm_tip +
                         "\" has no movable joint");
  if (m.arm_joints.size() > limits::kArmJoints)
    throw InputError(spec.problem_file, spec.tip_pointer,
                     "the chain from \"" + spec.arm_root + "\" to \"" + spec.arm_tip + "\" has " +
                         std::to_string(m.arm_joints.size()) + " movable joints; at most " +
                         std::to_string(limits::kArmJoints) + " are supported");
}

void find_arm(const urdf::ModelInterface& urdf, const RobotSpec& spec, RobotModel& m) {
  m.arm_root_link = arm_link(m, urdf, spec, spec.arm_root, spec.root_pointer);
  m.tip_link = arm_link(m, urdf, spec, spec.arm_tip, spec.tip_pointer);
  m.chain_joints = chain_to_tip(m, spec);
  collect_arm_joints(spec, m);
}

// The finger joints: prismatic joints below the base link, off the arm
// chain, each with the travel the declared opening needs.
void find_finger_joints(const RobotSpec& spec, RobotModel& m) {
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
}

// The base link placed `height` above the floor: its shapes and the joints
// that hang off it move up by `height`.
void lift_base(double height, RobotModel& m) {
  Pose lift = Pose::Identity();
  lift.translation() = Eigen::Vector3d(0, 0, height);
  for (auto& j : m.joints)
    if (j.parent_link == 0) j.origin = lift * j.origin;
  for (auto& s : m.links[0].collisions) s.pose = lift * s.pose;
  for (auto& v : m.links[0].visuals) v.shape.pose = lift * v.shape.pose;
  m.base_height = height;
}

}  // namespace

RobotModel load_robot(const RobotSpec& spec) {
  const std::string& urdf_file = spec.urdf_path;
  const urdf::ModelInterfaceSharedPtr urdf = read_urdf(urdf_file);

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
  read_tree(*urdf, base, spec, m);
  find_arm(*urdf, spec, m);
  find_finger_joints(spec, m);
  m.package_path = spec.package_path;
  if (spec.base_height != 0) lift_base(spec.base_height, m);
  return m;
}

namespace {
// Link poses in the base frame for a value of every joint (RobotModel::joint_values order).
std::vector<Pose> poses_for_values(const RobotModel& m, const std::vector<double>& v) {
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
}  // namespace

std::vector<Pose> rest_link_poses(const RobotModel& m) {
  std::vector<double> q(m.dof(), 0.0);
  const std::vector<double> v = m.joint_values(q.data(), m.opening_min);
  return poses_for_values(m, v);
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

// ---- what `check` measures on the model ---------------------------------------

namespace {

// Link poses with every joint at 0 clamped into its limits, the arm at its
// rest values and each finger joint at `finger` (a value per finger joint).
std::vector<Pose> poses_with_fingers(const RobotModel& m, const std::vector<double>& finger) {
  std::vector<double> q(m.dof(), 0.0);
  for (int k = 0; k < m.dof(); ++k) q[k] = std::clamp(0.0, m.joints[m.arm_joints[k]].lower, m.joints[m.arm_joints[k]].upper);
  std::vector<double> v = m.joint_values(q.data(), m.opening_min);
  for (std::size_t k = 0; k < m.finger_joints.size(); ++k) v[m.finger_joints[k]] = finger[k];
  return poses_for_values(m, v);
}

// Points that span a shape (box corners, a cylinder's rims at 64 points, a
// sphere's 6 poles, a mesh's vertices), in the owner's frame.
std::vector<Eigen::Vector3d> shape_points(const Shape& s) {
  std::vector<Eigen::Vector3d> p;
  switch (s.kind) {
    case Shape::Kind::Box:
      for (int i = 0; i < 8; ++i)
        p.emplace_back(0.5 * s.size.x() * ((i & 1) ? 1 : -1), 0.5 * s.size.y() * ((i & 2) ? 1 : -1), 0.5 * s.size.z() * ((i & 4) ? 1 : -1));
      break;
    case Shape::Kind::Cylinder:
      for (int k = 0; k < 64; ++k)
        for (double z : {-0.5 * s.length, 0.5 * s.length})
          p.emplace_back(s.radius * std::cos(k * M_PI / 32), s.radius * std::sin(k * M_PI / 32), z);
      break;
    case Shape::Kind::Sphere:
      for (int a = 0; a < 3; ++a)
        for (double sg : {-1.0, 1.0}) p.push_back(sg * s.radius * Eigen::Vector3d::Unit(a));
      break;
    case Shape::Kind::Mesh: p = s.mesh->vertices; break;
  }
  for (auto& x : p) x = s.pose * x;
  return p;
}

std::string mm(double v) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(1) << v * 1000 << " mm";
  return os.str();
}

// The links each finger joint carries: the finger (0 or 1) per link, -1 for none.
std::vector<int> finger_of_links(const RobotModel& m) {
  std::vector<int> finger_of(m.links.size(), -1);
  for (std::size_t ji = 0; ji < m.joints.size(); ++ji) {
    const Joint& j = m.joints[ji];
    for (std::size_t k = 0; k < 2; ++k)
      if (m.finger_joints[k] == static_cast<int>(ji)) finger_of[j.child_link] = static_cast<int>(k);
    if (finger_of[j.child_link] < 0) finger_of[j.child_link] = finger_of[j.parent_link];
  }
  return finger_of;
}

// Why the fingers do not both open along the tool frame's y axis (the jaw
// axis); nothing when they do.
std::optional<std::string> jaw_axis_problem(const RobotModel& m) {
  std::vector<double> v;
  for (int f : m.finger_joints) v.push_back(m.joints[f].lower);
  const auto T = poses_with_fingers(m, v);
  const Eigen::Matrix3d tool = (T[m.tip_link] * m.tool_frame).linear();
  for (int f : m.finger_joints) {
    const Joint& j = m.joints[f];
    const Eigen::Vector3d a = tool.transpose() * (T[j.parent_link].linear() * (j.origin.linear() * j.axis)).normalized();
    if (std::abs(a.y()) < std::cos(5 * M_PI / 180)) {
      std::ostringstream os;
      os << "finger joint \"" << j.name << "\" opens along (" << a.x() << ", " << a.y() << ", " << a.z()
         << ") in the tool frame, not along its y axis (the jaw axis): rotate the tool frame";
      return os.str();
    }
  }
  return std::nullopt;
}

// A finger's inner face in the tool frame: where it lies along the jaw axis
// (y), and its extent along the approach (z) and across it (x).
struct FingerSide {
  double inner = 0, z_lo = 0, z_hi = 0, x_lo = 0, x_hi = 0;
};

// The points of each finger's collision shapes in the tool frame, with the
// finger joints at their lower or `upper` limits.
void finger_points(const RobotModel& m, const std::vector<int>& finger_of, bool upper, std::vector<Eigen::Vector3d> pts[2]) {
  std::vector<double> v;
  for (int f : m.finger_joints) v.push_back(upper ? m.joints[f].upper : m.joints[f].lower);
  const auto T = poses_with_fingers(m, v);
  const Pose inv = (T[m.tip_link] * m.tool_frame).inverse();
  for (std::size_t l = 0; l < m.links.size(); ++l) {
    if (finger_of[l] < 0) continue;
    for (const auto& s : m.links[l].collisions)
      for (const auto& p : shape_points(s)) pts[finger_of[l]].push_back(inv * (T[l] * p));
  }
}

// The inner face of a finger with points `pts`, on the +y side of the other
// finger when `plus`.
FingerSide inner_face(const std::vector<Eigen::Vector3d>& pts, bool plus) {
  double inner = plus ? 1e300 : -1e300;
  for (const auto& p : pts) inner = plus ? std::min(inner, p.y()) : std::max(inner, p.y());
  // The inner face's extent along the approach: points within 1 mm of it.
  double lo = 1e300, hi = -1e300, xlo = 1e300, xhi = -1e300;
  for (const auto& p : pts)
    if (std::abs(p.y() - inner) <= 1e-3) {
      lo = std::min(lo, p.z()), hi = std::max(hi, p.z());
      xlo = std::min(xlo, p.x()), xhi = std::max(xhi, p.x());
    }
  return {inner, lo, hi, xlo, xhi};
}

// Both fingers' inner faces at the finger joints' lower or `upper` limits,
// side[0] the +y finger's; false when a finger has no collision geometry.
bool measure_sides(const RobotModel& m, const std::vector<int>& finger_of, bool upper, FingerSide side[2]) {
  std::vector<Eigen::Vector3d> pts[2];
  finger_points(m, finger_of, upper, pts);
  if (pts[0].empty() || pts[1].empty()) return false;
  double mean[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    for (const auto& p : pts[k]) mean[k] += p.y();
    mean[k] /= static_cast<double>(pts[k].size());
  }
  for (int k = 0; k < 2; ++k) side[k] = inner_face(pts[k], mean[k] > mean[1 - k]);  // this finger sits on the +y side
  if (mean[0] < mean[1]) std::swap(side[0], side[1]);  // side[0]: the +y finger
  return true;
}

// Where the measured pads disagree with the declared opening, or the tool
// point is not between them.
void add_pad_warnings(const RobotModel& m, GripperMeasure& g) {
  const double slack = 5e-4;
  if (std::abs(g.gap_lower - m.opening_min) > slack)
    g.warnings.push_back("the declared opening minimum is " + mm(m.opening_min) + ", but the finger pads are " +
                         mm(g.gap_lower) + " apart at the finger joints' lower limits: declare \"opening\": [" +
                         std::to_string(std::max(0.0, g.gap_lower)) + ", ...]");
  if (g.gap_upper < m.opening_max - slack)
    g.warnings.push_back("the declared opening maximum is " + mm(m.opening_max) + ", but the finger pads open to " +
                         mm(g.gap_upper) + " at the finger joints' upper limits");
  if (g.gap_lower < -slack)
    g.warnings.push_back("the finger pads overlap by " + mm(-g.gap_lower) + " at the lower limits");
  if (std::abs(g.centre_y) > slack)
    g.warnings.push_back("the tool point lies " + mm(g.centre_y) + " off the middle of the pads along the jaw axis (tool y)");
  if (g.pad_z_lo > g.pad_z_hi)
    g.warnings.push_back("the two fingers' inner faces do not face each other along the approach axis (tool z)");
  else if (0 < g.pad_z_lo - slack || 0 > g.pad_z_hi + slack)
    g.warnings.push_back("the tool point lies outside the pads along the approach axis (they span " + mm(g.pad_z_lo) +
                         " .. " + mm(g.pad_z_hi) + " about it): move the tool frame by " +
                         mm(0.5 * (g.pad_z_lo + g.pad_z_hi)) + " along z to put it at the pads' centre");
}

}  // namespace

GripperMeasure measure_gripper(const RobotModel& m) {
  GripperMeasure g;
  if (m.finger_joints.size() != 2) {
    g.why = std::to_string(m.finger_joints.size()) + " finger joints (measured for two)";
    return g;
  }
  const std::vector<int> finger_of = finger_of_links(m);
  // Both fingers must open along the tool frame's y axis (the jaw axis).
  if (auto why = jaw_axis_problem(m)) {
    g.why = std::move(*why);
    g.warnings.push_back(g.why);
    return g;
  }
  FingerSide lo[2], hi[2];
  if (!measure_sides(m, finger_of, false, lo) || !measure_sides(m, finger_of, true, hi)) {
    g.why = "a finger has no collision geometry";
    return g;
  }
  g.measured = true;
  g.gap_lower = lo[0].inner - lo[1].inner;
  g.gap_upper = hi[0].inner - hi[1].inner;
  g.pad_z_lo = std::max(lo[0].z_lo, lo[1].z_lo);
  g.pad_z_hi = std::min(lo[0].z_hi, lo[1].z_hi);
  g.pad_x_lo = std::max(lo[0].x_lo, lo[1].x_lo);
  g.pad_x_hi = std::min(lo[0].x_hi, lo[1].x_hi);
  g.centre_y = 0.5 * (lo[0].inner + lo[1].inner);
  add_pad_warnings(m, g);
  return g;
}

std::vector<VisualMismatch> visual_collision_mismatches(const RobotModel& m, double threshold) {
  std::vector<VisualMismatch> out;
  auto bounds = [](const Shape& s, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
    Eigen::Vector3d a, b;
    shape_bounds(s, a, b);
    lo = lo.cwiseMin(a);
    hi = hi.cwiseMax(b);
  };
  auto name = [](const Shape& s) { return s.kind == Shape::Kind::Mesh ? s.mesh->source : std::string(to_string(s.kind)); };
  for (const auto& l : m.links) {
    if (l.visuals.empty() || l.collisions.empty()) continue;
    Eigen::Vector3d vl = Eigen::Vector3d::Constant(1e300), vh = -vl, cl = vl, ch = -vl;
    std::string vn, cn;
    for (const auto& v : l.visuals) bounds(v.shape, vl, vh), vn += (vn.empty() ? "" : ", ") + name(v.shape);
    for (const auto& c : l.collisions) bounds(c, cl, ch), cn += (cn.empty() ? "" : ", ") + name(c);
    // Boxes thinner than 1 mm count as 1 mm thick, so that a flat visual is not 0.
    auto vol = [](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
      return (hi - lo).cwiseMax(1e-3).prod();
    };
    const Eigen::Vector3d il = vl.cwiseMax(cl), ih = vh.cwiseMin(ch);
    const double inter = (ih - il).minCoeff() < -1e-3 ? 0.0 : vol(il, ih.cwiseMax(il));
    const double iou = inter / (vol(vl, vh) + vol(cl, ch) - inter);
    if (iou < threshold) out.push_back({l.name, vn, cn, iou});
  }
  return out;
}

std::vector<std::pair<ShapeRef, ShapeRef>> self_collision_pairs(const RobotModel& m) {
  auto movable = [&](int ji) {
    return std::find(m.arm_joints.begin(), m.arm_joints.end(), ji) != m.arm_joints.end() ||
           std::find(m.finger_joints.begin(), m.finger_joints.end(), ji) != m.finger_joints.end();
  };
  // Rigid body of each link: the last arm or finger joint on its path from the base (-1: the base's).
  std::vector<int> body(m.links.size(), -1);
  for (std::size_t ji = 0; ji < m.joints.size(); ++ji) {
    const Joint& j = m.joints[ji];
    body[j.child_link] = movable(static_cast<int>(ji)) ? static_cast<int>(ji) : body[j.parent_link];
  }
  auto parent_body = [&](int b) { return b < 0 ? -2 : body[m.joints[b].parent_link]; };
  // The rest configuration.
  std::vector<double> q(m.dof());
  for (int k = 0; k < m.dof(); ++k) q[k] = std::clamp(0.0, m.joints[m.arm_joints[k]].lower, m.joints[m.arm_joints[k]].upper);
  const std::vector<double> v = m.joint_values(q.data(), m.opening_min);
  const std::vector<Pose> T = poses_for_values(m, v);
  struct Placed {
    ShapeRef ref;
    int body;
    Eigen::Vector3d lo, hi;
  };
  std::vector<Placed> all;
  for (std::size_t l = 0; l < m.links.size(); ++l)
    for (std::size_t i = 0; i < m.links[l].collisions.size(); ++i) {
      Shape s = m.links[l].collisions[i];
      s.pose = T[l] * s.pose;
      Placed p{{static_cast<int>(l), static_cast<int>(i)}, body[l], {}, {}};
      shape_bounds(s, p.lo, p.hi);
      all.push_back(p);
    }
  std::vector<std::pair<ShapeRef, ShapeRef>> out;
  const double margin = 1e-7;
  for (std::size_t a = 0; a < all.size(); ++a)
    for (std::size_t b = a + 1; b < all.size(); ++b) {
      const int ba = all[a].body, bb = all[b].body;
      if (ba == bb) continue;                                      // one rigid body
      if (parent_body(ba) == bb || parent_body(bb) == ba) continue;  // adjacent bodies
      const bool touching = (all[a].lo.array() <= all[b].hi.array() + margin).all() &&
                            (all[b].lo.array() <= all[a].hi.array() + margin).all();
      if (touching) continue;  // touching at rest: by design
      out.emplace_back(all[a].ref, all[b].ref);
    }
  return out;
}

}  // namespace teamgrasp::formats
