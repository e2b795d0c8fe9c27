#include "formats/plan.hpp"

#include "formats/atomic_write.hpp"
#include "formats/detail/json_reader.hpp"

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

}  // namespace

std::string plan_to_json(const PlanFile& p) {
  json j;
  j["format"] = "teamgrasp-plan";
  j["version"] = 1;
  j["cache"] = p.cache;
  j["problem"] = p.problem;
  j["input_hash"] = p.input_hash;
  j["hash_parameters"] = p.hash_parameters;
  j["algorithm"] = p.algorithm;
  j["seed"] = p.seed;
  j["status"] = p.status;
  if (!p.reason.empty()) j["reason"] = p.reason;
  j["stats"] = {{"time_to_first_s", p.time_to_first_s}, {"time_to_best_s", p.time_to_best_s}, {"total_s", p.total_s},
                {"nodes", p.nodes}, {"steps", p.steps}, {"improvements", json::array()}};
  for (const auto& i : p.improvements)
    j["stats"]["improvements"].push_back({{"t", i.t}, {"regrasps", i.regrasps}, {"transfers", i.transfers}, {"algorithm", i.algorithm}});
  if (!p.has_plan) return j.dump(2) + "\n";
  j["regrasps"] = p.regrasps;
  j["operations"] = json::array();
  for (const auto& o : p.operations) {
    json jo{{"name", o.name}, {"output", o.output}, {"inputs", json::array()}};
    for (const auto& in : o.inputs) {
      json jj = json::object();
      for (const auto& [name, v] : in.joints) jj[name] = v;
      jo["inputs"].push_back({{"input", in.input}, {"variable", in.variable}, {"robot", in.robot}, {"value", in.value},
                              {"part", in.part}, {"grasp", in.grasp}, {"grasp_pose", pose_json(in.grasp_pose)},
                              {"width", in.width}, {"base", {in.base[0], in.base[1], in.base[2]}}, {"joints", jj},
                              {"opening", in.opening}});
    }
    j["operations"].push_back(jo);
  }
  j["transfers"] = json::array();
  for (const auto& t : p.transfers)
    j["transfers"].push_back({{"assembly", t.assembly}, {"from_operation", t.from_operation}, {"to_operation", t.to_operation},
                              {"robot", t.robot}, {"source", t.source}, {"consumer", t.consumer}, {"part", t.part},
                              {"grasp", t.grasp}});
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

void write_plan(const std::string& path, const PlanFile& plan) { write_file_atomically(path, plan_to_json(plan)); }

PlanFile read_plan(const std::string& path) {
  const json doc = detail::read_json_file(path);
  const JsonReader root(doc, path, "");
  if (str(root, "format") != "teamgrasp-plan") root.at("format").fail("not a teamgrasp plan: " + root.at("format").quoted());
  if (root.at("version").as_int() != 1) root.at("version").fail("unsupported plan version " + root.at("version").quoted());
  PlanFile p;
  p.cache = str(root, "cache");
  p.problem = str(root, "problem");
  p.input_hash = str(root, "input_hash");
  p.hash_parameters = str(root, "hash_parameters");
  p.algorithm = str(root, "algorithm");
  p.status = str(root, "status");
  if (auto r = root.find("reason")) p.reason = r->as_string();
  p.seed = static_cast<std::uint64_t>(root.at("seed").as_int());
  p.has_plan = root.has("operations");
  if (!p.has_plan) return p;
  p.regrasps = static_cast<int>(root.at("regrasps").as_int());
  const JsonReader ops = root.at("operations");
  for (std::size_t o = 0; o < ops.array_size(); ++o) {
    const JsonReader jo = ops.at(o);
    PlanOperation op;
    op.name = str(jo, "name");
    op.output = str(jo, "output");
    const JsonReader ins = jo.at("inputs");
    for (std::size_t k = 0; k < ins.array_size(); ++k) {
      const JsonReader ji = ins.at(k);
      PlanInput in;
      in.input = str(ji, "input");
      in.variable = str(ji, "variable");
      in.robot = static_cast<int>(ji.at("robot").as_int());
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
      op.inputs.push_back(std::move(in));
    }
    p.operations.push_back(std::move(op));
  }
  const JsonReader trs = root.at("transfers");
  for (std::size_t t = 0; t < trs.array_size(); ++t) {
    const JsonReader jt = trs.at(t);
    p.transfers.push_back({str(jt, "assembly"), str(jt, "from_operation"), str(jt, "to_operation"), str(jt, "source"),
                           str(jt, "consumer"), str(jt, "part"), static_cast<int>(jt.at("robot").as_int()),
                           jt.at("grasp").as_int()});
  }
  const JsonReader st = root.at("stats");
  p.time_to_first_s = st.at("time_to_first_s").as_number();
  p.time_to_best_s = st.at("time_to_best_s").as_number();
  p.total_s = st.at("total_s").as_number();
  return p;
}

}  // namespace teamgrasp::formats
