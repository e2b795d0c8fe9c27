#include "formats/motions.hpp"

#include <cmath>

#include "formats/detail/json_reader.hpp"

namespace teamgrasp::formats {

using nlohmann::json;
using detail::JsonReader;

namespace {

constexpr int kVersion = 1;

json waypoint_json(const MotionWaypoint& w) {
  json j{{"t", w.t}, {"base", {w.base[0], w.base[1], w.base[2]}}, {"joints", w.joints}, {"opening", w.opening}};
  j["carries"] = w.carries.empty() ? json(nullptr) : json(w.carries);
  return j;
}

json segment_json(const MotionSegment& s) {
  json w = json::array();
  for (const auto& p : s.waypoints) w.push_back(waypoint_json(p));
  return {{"index", s.index},     {"robot", s.robot},
          {"kind", s.kind},       {"from", s.from},
          {"to", s.to},           {"transition", s.transition},
          {"carries", s.carries.empty() ? json(nullptr) : json(s.carries)},
          {"t_start", s.t_start}, {"t_end", s.t_end},
          {"planning_s", s.planning_s}, {"iterations", s.iterations},
          {"base_path_m", s.base_path_m}, {"joint_path_rad", s.joint_path_rad}, {"waypoints", std::move(w)}};
}

}  // namespace

std::string motions_to_json(const MotionsFile& m) {
  json robots = json::array(), segments = json::array(), failures = json::array();
  for (const auto& r : m.robots)
    robots.push_back({{"name", r.name},
                      {"type", r.type},
                      {"joint_names", r.joint_names},
                      {"home", {r.home[0], r.home[1], r.home[2]}},
                      {"home_joints", r.home_joints},
                      {"home_from", r.home_from}});
  for (const auto& s : m.segments) segments.push_back(segment_json(s));
  for (const auto& f : m.failures)
    failures.push_back({{"robot", f.robot}, {"kind", f.kind}, {"from", f.from}, {"to", f.to},
                        {"transition", f.transition}, {"reason", f.reason}, {"iterations", f.iterations}});
  const json j{{"format", "teamgrasp-motions"}, {"version", kVersion}, {"problem", m.problem},
               {"plan", m.plan},             {"seed", m.seed},         {"status", m.status},
               {"makespan_s", m.makespan_s}, {"step_m", m.step_m},     {"planning_s", m.planning_s},
               {"robots", robots},           {"segments", segments},   {"failures", failures}};
  return j.dump(1) + "\n";
}

void write_motions(const std::string& path, const MotionsFile& m, Flush flush) {
  write_file_atomically(path, motions_to_json(m), flush);
}

namespace {

std::string str(const JsonReader& r, const char* key) { return r.at(key).as_string(); }

std::string optional_name(const JsonReader& r) { return r.raw().is_null() ? std::string() : r.as_string(); }

// Bounds on what a motions file may hold (formats/README.md, "Motions file"):
// a base within 10 km, joints within 1000 rad (or m), an opening within 10 m,
// times within 10^7 s; so that no reader's work grows without bound.
constexpr double kMaxBase = 1e4, kMaxJoint = 1e3, kMaxOpening = 10, kMaxTime = 1e7;

double bounded(const JsonReader& r, double limit) {
  const double v = r.as_number();
  if (!(std::abs(v) <= limit)) r.fail("value " + r.quoted() + " outside [-" + std::to_string(limit) + ", " + std::to_string(limit) + "]");
  return v;
}

void read_base(const JsonReader& r, double* out) {
  r.array_size(3);
  for (int k = 0; k < 3; ++k) out[k] = bounded(r.at(static_cast<std::size_t>(k)), kMaxBase);
}

std::vector<double> read_numbers(const JsonReader& r) {
  std::vector<double> v(r.array_size());
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = bounded(r.at(k), kMaxJoint);
  return v;
}

MotionRobot read_robot(const JsonReader& r) {
  r.expect_object({"name", "type", "joint_names", "home", "home_joints", "home_from"});
  MotionRobot out;
  out.name = str(r, "name");
  out.type = str(r, "type");
  const JsonReader jn = r.at("joint_names");
  for (std::size_t k = 0; k < jn.array_size(); ++k) out.joint_names.push_back(jn.at(k).as_string());
  read_base(r.at("home"), out.home);
  out.home_joints = read_numbers(r.at("home_joints"));
  if (out.home_joints.size() != out.joint_names.size())
    r.at("home_joints").fail("has " + std::to_string(out.home_joints.size()) + " values for " +
                             std::to_string(out.joint_names.size()) + " joints");
  out.home_from = str(r, "home_from");
  return out;
}

MotionWaypoint read_waypoint(const JsonReader& r, std::size_t dof) {
  r.expect_object({"t", "base", "joints", "opening", "carries"});
  MotionWaypoint w;
  w.t = r.at("t").as_nonnegative();
  if (w.t > kMaxTime) r.at("t").fail("time " + r.at("t").quoted() + " beyond 10^7 s");
  read_base(r.at("base"), w.base);
  w.joints = read_numbers(r.at("joints"));
  if (w.joints.size() != dof)
    r.at("joints").fail("has " + std::to_string(w.joints.size()) + " values; the robot has " + std::to_string(dof) + " joints");
  w.opening = r.at("opening").as_nonnegative();
  if (w.opening > kMaxOpening) r.at("opening").fail("opening " + r.at("opening").quoted() + " beyond 10 m");
  w.carries = optional_name(r.at("carries"));
  return w;
}

// A segment: its robot named in /robots, at least two waypoints in time order
// from t_start to t_end.
MotionSegment read_segment(const JsonReader& r, const std::vector<MotionRobot>& robots) {
  r.expect_object({"index", "robot", "kind", "from", "to", "transition", "carries", "t_start", "t_end", "planning_s",
                   "iterations", "base_path_m", "joint_path_rad", "waypoints"});
  MotionSegment s;
  s.index = static_cast<int>(r.at("index").as_int());
  s.robot = str(r, "robot");
  std::size_t dof = 0;
  bool known = false;
  for (const auto& rb : robots)
    if (rb.name == s.robot) known = true, dof = rb.joint_names.size();
  if (!known) r.at("robot").fail("names no robot of /robots: " + r.at("robot").quoted());
  s.kind = str(r, "kind");
  s.from = str(r, "from");
  s.to = str(r, "to");
  s.transition = str(r, "transition");
  s.carries = optional_name(r.at("carries"));
  s.t_start = r.at("t_start").as_nonnegative();
  s.t_end = r.at("t_end").as_nonnegative();
  if (s.t_end < s.t_start) r.at("t_end").fail("ends before it starts (t_start " + r.at("t_start").quoted() + ")");
  s.planning_s = r.at("planning_s").as_nonnegative();
  s.iterations = static_cast<int>(r.at("iterations").as_int());
  s.base_path_m = r.at("base_path_m").as_nonnegative();
  s.joint_path_rad = r.at("joint_path_rad").as_nonnegative();
  const JsonReader w = r.at("waypoints");
  const std::size_t n = w.array_size();
  if (n < 2) w.fail("a segment has at least two waypoints, its start and its end");
  for (std::size_t k = 0; k < n; ++k) {
    s.waypoints.push_back(read_waypoint(w.at(k), dof));
    if (k > 0 && s.waypoints[k].t < s.waypoints[k - 1].t) w.at(k).at("t").fail("goes back in time");
  }
  if (std::abs(s.waypoints.front().t - s.t_start) > 1e-6 || std::abs(s.waypoints.back().t - s.t_end) > 1e-6)
    w.fail("the first and last waypoints must be at t_start and t_end");
  return s;
}

}  // namespace

MotionsFile read_motions(const std::string& path) {
  const json doc = detail::read_json_file(path, "a motions file", limits::kPlanFileBytes,
                                          detail::JsonLimits{limits::kJsonDepth, limits::kPlanJsonArray, limits::kJsonObjectKeys});
  const JsonReader root(doc, path, "");
  root.expect_object({"format", "version", "problem", "plan", "seed", "status", "makespan_s", "step_m", "planning_s",
                      "robots", "segments", "failures"});
  if (str(root, "format") != "teamgrasp-motions")
    root.at("format").fail("not a teamgrasp motions file: " + root.at("format").quoted());
  if (root.at("version").as_int() != kVersion)
    root.at("version").fail("unsupported motions version " + root.at("version").quoted() + " (this program reads version " +
                            std::to_string(kVersion) + "; run teamgrasp motion again)");
  MotionsFile m;
  m.path = path;
  m.problem = str(root, "problem");
  m.plan = str(root, "plan");
  m.seed = root.at("seed").as_uint64();
  m.status = str(root, "status");
  if (m.status != "complete" && m.status != "incomplete")
    root.at("status").fail("status must be complete or incomplete, got " + root.at("status").quoted());
  m.makespan_s = root.at("makespan_s").as_nonnegative();
  m.step_m = root.at("step_m").as_positive();
  m.planning_s = root.at("planning_s").as_nonnegative();
  const JsonReader rs = root.at("robots");
  for (std::size_t k = 0; k < rs.array_size(); ++k) {
    m.robots.push_back(read_robot(rs.at(k)));
    for (std::size_t j = 0; j + 1 < m.robots.size(); ++j)
      if (m.robots[j].name == m.robots.back().name) rs.at(k).at("name").fail("robot " + rs.at(k).at("name").quoted() + " is listed twice");
  }
  const JsonReader ss = root.at("segments");
  for (std::size_t k = 0; k < ss.array_size(); ++k) {
    m.segments.push_back(read_segment(ss.at(k), m.robots));
    if (k > 0 && m.segments[k].t_start < m.segments[k - 1].t_start)
      ss.at(k).at("t_start").fail("segments are in time order; this one starts before the one above it");
  }
  const JsonReader fs = root.at("failures");
  for (std::size_t k = 0; k < fs.array_size(); ++k) {
    const JsonReader f = fs.at(k);
    f.expect_object({"robot", "kind", "from", "to", "transition", "reason", "iterations"});
    m.failures.push_back({str(f, "robot"), str(f, "kind"), str(f, "from"), str(f, "to"), str(f, "transition"),
                          str(f, "reason"), static_cast<int>(f.at("iterations").as_int())});
  }
  return m;
}

}  // namespace teamgrasp::formats
