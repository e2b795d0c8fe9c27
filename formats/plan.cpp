#include "formats/plan.hpp"

#include "formats/atomic_write.hpp"
#include "formats/detail/json_reader.hpp"

#include <cmath>

namespace teamgrasp::formats {

using nlohmann::json;
using detail::JsonReader;

namespace {

json pose_json(const Pose& p) {
  std::vector<double> R, t;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R.push_back(p.linear()(r, c));
  for (int k = 0; k < 3; ++k) t.push_back(p.translation()[k]);
  return {{"rotation", R}, {"translation", t}};
}

Pose read_pose_json(const JsonReader& r) {
  r.expect_object({"rotation", "translation"});
  const auto R = r.at("rotation").as_numbers<9>();
  const auto t = r.at("translation").as_numbers<3>();
  Pose p = Pose::Identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.linear()(i, j) = R[3 * i + j];
  p.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  const double err = (p.linear().transpose() * p.linear() - Eigen::Matrix3d::Identity()).norm();
  if (err > 1e-6 || p.linear().determinant() < 0) r.at("rotation").fail("not a rotation matrix");
  return p;
}

std::string str(const JsonReader& r, const char* key) { return r.at(key).as_string(); }

// An integer that must fit an int (robot indices, counts): a larger value is
// an error, never truncated.
int small_int(const JsonReader& r) {
  const std::int64_t v = r.as_int();
  if (v < -(std::int64_t{1} << 30) || v > (std::int64_t{1} << 30)) r.fail("integer out of range: " + r.quoted());
  return static_cast<int>(v);
}

PlanChanges read_changes(const detail::JsonReader& c) {
  c.expect_object({"unavailable", "excluded", "obstacles"});
  PlanChanges out;
  if (auto u = c.find("unavailable"))
    for (std::size_t k = 0; k < u->array_size(); ++k) out.unavailable.push_back(u->at(k).as_string());
  if (auto e = c.find("excluded"))
    for (std::size_t k = 0; k < e->array_size(); ++k) {
      const JsonReader x = e->at(k);
      x.expect_object({"variable", "value"});
      const std::int64_t v = x.at("value").as_int();
      if (v < 0) x.at("value").fail("a value index is 0 or more, got " + x.at("value").quoted());
      out.excluded.emplace_back(str(x, "variable"), v);
    }
  if (auto o = c.find("obstacles"))
    for (std::size_t k = 0; k < o->array_size(); ++k) {
      const JsonReader b = o->at(k);
      b.expect_object({"size", "pose"});
      PlanChanges::Box box;
      const JsonReader size = b.at("size");
      size.array_size(3);
      for (std::size_t i = 0; i < 3; ++i) {
        box.size[i] = size.at(i).as_positive();
        if (box.size[i] > 1e6) size.at(i).fail("a box size beyond 1e6 m: " + size.at(i).quoted());
      }
      const auto pose = b.at("pose").as_numbers<6>();
      for (std::size_t i = 0; i < 6; ++i) {
        if (std::abs(pose[i]) > 1e6) b.at("pose").fail("a pose coordinate beyond 1e6: " + b.at("pose").quoted());
        box.pose[i] = pose[i];
      }
      out.obstacles.push_back(box);
    }
  return out;
}

}  // namespace

PlanChanges parse_changes(const std::string& text, const std::string& origin) {
  const json doc = detail::parse_json_text(text, origin, detail::JsonLimits{limits::kJsonDepth, limits::kPlanJsonArray, limits::kJsonObjectKeys});
  return read_changes(JsonReader(doc, origin, ""));
}

PlanChanges read_changes_file(const std::string& path) {
  const json doc = detail::read_json_file(path, "a changes file", limits::kPlanFileBytes,
                                          detail::JsonLimits{limits::kJsonDepth, limits::kPlanJsonArray, limits::kJsonObjectKeys});
  return read_changes(JsonReader(doc, path, ""));
}

std::string plan_to_json(const PlanFile& p) {
  json j;
  j["format"] = "teamgrasp-plan";
  j["version"] = 2;
  j["cache"] = p.cache;
  j["problem"] = p.problem;
  j["input_hash"] = p.input_hash;
  j["hash_parameters"] = p.hash_parameters;
  j["algorithm"] = p.algorithm;
  j["seed"] = p.seed;
  j["status"] = p.status;
  if (!p.reason.empty()) j["reason"] = p.reason;
  j["stats"] = {{"time_to_first_s", p.time_to_first_s}, {"time_to_best_s", p.time_to_best_s}, {"total_s", p.total_s},
                {"nodes", p.nodes}, {"steps", p.steps}, {"termination", p.termination},
                {"threads", json::array()}, {"improvements", json::array()}};
  for (const auto& t : p.threads)
    j["stats"]["threads"].push_back({{"algorithm", t.algorithm}, {"termination", t.termination}, {"seconds", t.seconds},
                                     {"nodes", t.nodes}, {"steps", t.steps}, {"searches", t.searches},
                                     {"subproblems", t.subproblems}});
  for (const auto& i : p.improvements)
    j["stats"]["improvements"].push_back({{"t", i.t}, {"regrasps", i.regrasps}, {"transfers", i.transfers}, {"algorithm", i.algorithm}});
  if (!p.changes.empty()) {
    json c{{"unavailable", p.changes.unavailable}, {"excluded", json::array()}, {"obstacles", json::array()}};
    for (const auto& [v, i] : p.changes.excluded) c["excluded"].push_back({{"variable", v}, {"value", i}});
    for (const auto& b : p.changes.obstacles) c["obstacles"].push_back({{"size", b.size}, {"pose", b.pose}});
    j["changes"] = c;
  }
  if (!p.has_plan) return j.dump(2) + "\n";
  j["regrasps"] = p.regrasps;
  j["robots"] = json::array();
  for (const auto& r : p.robots)
    j["robots"].push_back({{"robot", r.robot}, {"name", r.name}, {"type", r.type}, {"type_index", r.type_index},
                           {"index", r.index}});
  j["operations"] = json::array();
  for (const auto& o : p.operations) {
    json jo{{"name", o.name}, {"output", o.output}, {"inputs", json::array()}};
    for (const auto& in : o.inputs) {
      json jj = json::object();
      for (const auto& [name, v] : in.joints) jj[name] = v;
      jo["inputs"].push_back({{"input", in.input}, {"variable", in.variable}, {"robot", in.robot},
                              {"robot_name", in.robot_name}, {"robot_type", in.robot_type}, {"value", in.value},
                              {"part", in.part}, {"grasp", in.grasp}, {"grasp_pose", pose_json(in.grasp_pose)},
                              {"width", in.width}, {"base", {in.base[0], in.base[1], in.base[2]}}, {"joints", jj},
                              {"opening", in.opening}});
    }
    j["operations"].push_back(jo);
  }
  j["transfers"] = json::array();
  for (const auto& t : p.transfers)
    j["transfers"].push_back({{"assembly", t.assembly}, {"from_operation", t.from_operation}, {"to_operation", t.to_operation},
                              {"robot", t.robot}, {"robot_name", t.robot_name}, {"source", t.source},
                              {"consumer", t.consumer}, {"part", t.part}, {"grasp", t.grasp}});
  j["carrying"] = json::array();
  for (const auto& c : p.carrying)
    j["carrying"].push_back({{"robot", c.robot}, {"robot_name", c.robot_name}, {"assembly", c.assembly},
                             {"from_operation", c.from_operation}, {"to_operation", c.to_operation},
                             {"through", c.through}});
  j["regrasp_steps"] = json::array();
  for (const auto& r : p.regrasp_steps) {
    json jr{{"assembly", r.assembly}, {"from_operation", r.from_operation}, {"to_operation", r.to_operation},
            {"feasible", r.feasible}, {"to_grasp", r.to_grasp}, {"robot_after", r.robot_after}};
    if (r.feasible) {
      jr["robot_before"] = r.robot_before;
      jr["from_grasp"] = r.from_grasp;
      jr["steps"] = json::array();
      for (const auto& s : r.steps)
        jr["steps"].push_back({{"placement", s.placement}, {"placement_pose", pose_json(s.placement_pose)},
                               {"release_grasp", s.release_grasp}, {"pick_grasp", s.pick_grasp}});
    } else {
      jr["reason"] = r.reason;
    }
    j["regrasp_steps"].push_back(jr);
  }
  return j.dump(2) + "\n";
}

void write_plan(const std::string& path, const PlanFile& plan, Flush flush) {
  write_file_atomically(path, plan_to_json(plan), flush);
}

namespace {

// ---- the steps of read_plan -------------------------------------------------

// The format, the version and the fields every plan has, with or without
// operations; whether it has them agrees with its status.
void read_header(const JsonReader& root, PlanFile& p) {
  if (str(root, "format") != "teamgrasp-plan") root.at("format").fail("not a teamgrasp plan: " + root.at("format").quoted());
  if (root.at("version").as_int() != 2)
    root.at("version").fail("unsupported plan version " + root.at("version").quoted() +
                            " (this program reads version 2, which names the team; plan again with teamgrasp plan)");
  p.cache = str(root, "cache");
  p.problem = str(root, "problem");
  p.input_hash = str(root, "input_hash");
  p.hash_parameters = str(root, "hash_parameters");
  p.algorithm = str(root, "algorithm");
  p.status = str(root, "status");
  if (p.status != "optimal" && p.status != "best_found" && p.status != "infeasible" && p.status != "no_plan")
    root.at("status").fail("status must be optimal, best_found, infeasible or no_plan, got " + root.at("status").quoted());
  if (auto r = root.find("reason")) p.reason = r->as_string();
  p.seed = root.at("seed").as_uint64();
  if (auto c = root.find("changes")) p.changes = read_changes(*c);
  p.has_plan = root.has("operations");
  const bool solved = p.status == "optimal" || p.status == "best_found";
  if (p.has_plan != solved)
    root.at("status").fail(p.has_plan ? "a plan with operations has status " + root.at("status").quoted() + " (optimal or best_found)"
                                      : "status " + root.at("status").quoted() + " but no operations");
}

void read_robots(const JsonReader& robots, std::vector<PlanRobot>& out) {
  for (std::size_t i = 0; i < robots.array_size(); ++i) {
    const JsonReader jr = robots.at(i);
    out.push_back({small_int(jr.at("robot")), str(jr, "name"), str(jr, "type"),
                   small_int(jr.at("type_index")), small_int(jr.at("index"))});
  }
}

PlanInput read_input(const JsonReader& ji) {
  PlanInput in;
  in.input = str(ji, "input");
  in.variable = str(ji, "variable");
  in.robot = small_int(ji.at("robot"));
  in.robot_name = str(ji, "robot_name");
  in.robot_type = str(ji, "robot_type");
  in.value = ji.at("value").as_int();
  in.part = str(ji, "part");
  in.grasp = ji.at("grasp").as_int();
  in.grasp_pose = read_pose_json(ji.at("grasp_pose"));
  in.width = ji.at("width").as_nonnegative();
  const auto b = ji.at("base").as_numbers<3>();
  for (int i = 0; i < 3; ++i) in.base[i] = b[i];
  const JsonReader jj = ji.at("joints");
  for (const auto& name : jj.keys()) in.joints.emplace_back(name, jj.at(name).as_number());
  in.opening = ji.at("opening").as_nonnegative();
  return in;
}

void read_operations(const JsonReader& ops, std::vector<PlanOperation>& out) {
  for (std::size_t o = 0; o < ops.array_size(); ++o) {
    const JsonReader jo = ops.at(o);
    PlanOperation op;
    op.name = str(jo, "name");
    op.output = str(jo, "output");
    const JsonReader ins = jo.at("inputs");
    for (std::size_t k = 0; k < ins.array_size(); ++k) op.inputs.push_back(read_input(ins.at(k)));
    out.push_back(std::move(op));
  }
}

void read_transfers(const JsonReader& trs, std::vector<PlanTransfer>& out) {
  for (std::size_t t = 0; t < trs.array_size(); ++t) {
    const JsonReader jt = trs.at(t);
    out.push_back({str(jt, "assembly"), str(jt, "from_operation"), str(jt, "to_operation"), str(jt, "source"),
                   str(jt, "consumer"), str(jt, "part"), small_int(jt.at("robot")),
                   jt.at("grasp").as_int(), str(jt, "robot_name")});
  }
}

void read_carrying(const JsonReader& car, std::vector<PlanCarry>& out) {
  for (std::size_t c = 0; c < car.array_size(); ++c) {
    const JsonReader jc = car.at(c);
    PlanCarry pc{small_int(jc.at("robot")), str(jc, "robot_name"), str(jc, "assembly"),
                 str(jc, "from_operation"), str(jc, "to_operation"), {}};
    const JsonReader th = jc.at("through");
    for (std::size_t k = 0; k < th.array_size(); ++k) pc.through.push_back(th.at(k).as_string());
    out.push_back(std::move(pc));
  }
}

PlanRegraspStep read_regrasp_step(const JsonReader& js) {
  const std::int64_t placement = js.at("placement").as_int();
  if (placement < 0 || placement > 0xFFFFFFFFll) js.at("placement").fail("a placement index must be 0..2^32-1");
  return {static_cast<std::uint32_t>(placement), read_pose_json(js.at("placement_pose")),
          js.at("release_grasp").as_int(), js.at("pick_grasp").as_int()};
}

// A regrasp entry: its steps when it is feasible, else why not (optional).
PlanRegrasp read_regrasp(const JsonReader& jr) {
  PlanRegrasp r;
  r.assembly = str(jr, "assembly");
  r.from_operation = str(jr, "from_operation");
  r.to_operation = str(jr, "to_operation");
  r.feasible = jr.at("feasible").as_bool();
  r.to_grasp = jr.at("to_grasp").as_int();
  r.robot_after = small_int(jr.at("robot_after"));
  if (r.feasible) {
    r.robot_before = small_int(jr.at("robot_before"));
    r.from_grasp = jr.at("from_grasp").as_int();
    const JsonReader steps = jr.at("steps");
    for (std::size_t i = 0; i < steps.array_size(); ++i) r.steps.push_back(read_regrasp_step(steps.at(i)));
  } else if (auto why = jr.find("reason")) {
    r.reason = why->as_string();
  }
  return r;
}

}  // namespace

PlanFile read_plan(const std::string& path) {
  const json doc = detail::read_json_file(path, "a plan file", limits::kPlanFileBytes,
                                          detail::JsonLimits{limits::kJsonDepth, limits::kPlanJsonArray, limits::kJsonObjectKeys});
  const JsonReader root(doc, path, "");
  PlanFile p;
  p.path = path;
  read_header(root, p);
  if (!p.has_plan) return p;
  (void)root.at("regrasp_steps");  // required with a plan (every consumed output without a transfer has an entry)
  p.regrasps = small_int(root.at("regrasps"));
  read_robots(root.at("robots"), p.robots);
  read_operations(root.at("operations"), p.operations);
  read_transfers(root.at("transfers"), p.transfers);
  read_carrying(root.at("carrying"), p.carrying);
  if (auto rs = root.find("regrasp_steps"))
    for (std::size_t k = 0; k < rs->array_size(); ++k) p.regrasp_steps.push_back(read_regrasp(rs->at(k)));
  const JsonReader st = root.at("stats");
  p.time_to_first_s = st.at("time_to_first_s").as_number();
  p.time_to_best_s = st.at("time_to_best_s").as_number();
  p.total_s = st.at("total_s").as_number();
  return p;
}

}  // namespace teamgrasp::formats
