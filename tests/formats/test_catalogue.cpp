// The bad-input catalogue (issue 12, item 3): problem files, URDFs, part
// meshes and OctoMap files that are truncated, of the wrong types, hold NaN,
// 1e308 or 1e309, zero or negative sizes, duplicate names or keys, cycles,
// huge arrays, deep nesting or bytes that are not UTF-8, or are directories,
// devices, FIFOs or unreadable files in place of files. Every case exits 2
// with a message naming the file (and the JSON pointer where there is one);
// none crashes, hangs or exits 3. Cases that only fail later (the map that
// precompute builds) pass `check` and must be refused by `precompute` in time.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>

#include "formats/atomic_write.hpp"
#include "formats/input_file.hpp"
#include "testutil.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// "p12": a generated name. (Built by appending: GCC 12 warns of an overlap in
// the inlined `"p" + std::to_string(i)`, which there is not.)
std::string numbered(const char* stem, std::size_t i) {
  std::string s(stem);
  s += std::to_string(i);
  return s;
}

enum class Kind { Problem, Urdf, Mesh, Octomap };

/// The scratch copy of the chair a case edits: `doc` is written to
/// `problem` after `make` (unless `make` wrote the problem itself and set
/// doc to null); `urdf` is the text of the robot written to robots/youbot/t.urdf.
struct Workspace {
  std::string root, problem, urdf_path;
  json doc;
  std::string urdf;
  std::string target;      ///< what `check` is run on (default: the problem file)
  std::string unreadable;  ///< for When::Unreadable: the file made mode 000
};

enum class When {
  Check,       ///< `check` exits 2
  CheckAlso,   ///< `check` exits 2 and so does `precompute`, in time
  Later,       ///< `check` may pass; `precompute` exits 2, in time
  Unreadable,  ///< `check` exits 2 as a user without the right to read the file
};

struct Case {
  const char* name;
  Kind kind;
  std::function<void(Workspace&)> make;
  std::vector<std::string> expect;  ///< substrings of the message: the file, the pointer
  When when = When::Check;
};

struct Outcome {
  int exit_code = -1;
  bool signalled = false;
  std::string output;
  double seconds = 0;
};

Outcome run(const std::string& cmd) {
  const auto t0 = std::chrono::steady_clock::now();
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  Outcome r;
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.signalled = !WIFEXITED(status) || WEXITSTATUS(status) >= 128;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string q(const std::string& s) { return "'" + s + "'"; }

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write(const std::string& path, const std::string& text) { teamgrasp::test::write_text(path, text); }

// ---- building blocks ---------------------------------------------------------

/// Replace the first match of `from` in the URDF (the case fails loudly if absent).
void urdf_replace(Workspace& w, const std::string& from, const std::string& to) {
  const auto at = w.urdf.find(from);
  ASSERT_NE(at, std::string::npos) << "not in the URDF: " << from;
  w.urdf.replace(at, from.size(), to);
}
void urdf_append(Workspace& w, const std::string& xml) { urdf_replace(w, "</robot>", xml + "</robot>"); }

/// The part "seat" as the given mesh file (with an optional scale).
void seat_mesh(Workspace& w, const std::string& file, const std::string& text, const json& scale = nullptr) {
  if (!text.empty()) write(w.root + "/chair/" + file, text);
  json m = {{"file", file}};
  if (!scale.is_null()) m["scale"] = scale;
  w.doc["parts"][3] = {{"name", "seat"}, {"mass", 1.2}, {"mesh", m}};
}

std::string box_obj(double a = 0.2, double h = 0.05) {
  static const int tris[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                                  {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  std::string s;
  for (int i = 0; i < 8; ++i)
    s += "v " + std::to_string((i == 1 || i == 2 || i == 5 || i == 6) ? a : 0.0) + " " +
         std::to_string((i == 2 || i == 3 || i == 6 || i == 7) ? a : 0.0) + " " + std::to_string(i >= 4 ? h : 0.0) + "\n";
  for (auto& t : tris) s += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) + "\n";
  return s;
}

/// An OctoMap file: the header (as OctoMap writes it) and `data`.
std::string octomap(bool binary, const std::string& size, const std::string& res, const std::string& data,
                    const std::string& id = "OcTree") {
  std::string s = binary ? "# Octomap OcTree binary file\n" : "# Octomap OcTree file\n";
  s += "# (feel free to add / change comments, but leave the first line as it is!)\n#\n";
  s += "id " + id + "\nsize " + size + "\nres " + res + "\ndata\n" + data;
  return s;
}
/// .bt data: a chain of `inner` inner nodes (child 0 each), then a node whose child 0 is an occupied leaf.
std::string bt_chain(int inner) {
  std::string d;
  for (int i = 0; i < inner; ++i) d += std::string("\x03\x00", 2);
  d += std::string("\x02\x00", 2);
  return d;
}
/// .ot data: the same chain with log-odds values.
std::string ot_chain(int inner, float value = 2.0f) {
  std::string d;
  auto node = [&](unsigned char children) {
    d.append(reinterpret_cast<const char*>(&value), sizeof value);
    d += static_cast<char>(children);
  };
  for (int i = 0; i <= inner; ++i) node(1);
  node(0);
  return d;
}
void use_octomap(Workspace& w, const std::string& file, const std::string& text) {
  if (!text.empty()) write(w.root + "/chair/" + file, text);
  w.doc["environment"]["octomap"] = file;
}

/// A sparse file of `bytes` bytes (no disk used).
void sparse(const std::string& path, std::uintmax_t bytes) {
  write(path, "");
  fs::resize_file(path, bytes);
}

/// The problem's text with the first occurrence of `from` replaced (for what JSON values cannot say).
void raw_problem(Workspace& w, const std::string& from, const std::string& to) {
  std::string text = w.doc.dump(1);
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << "not in the problem: " << from;
  text.replace(at, from.size(), to);
  write(w.problem, text);
  w.doc = nullptr;
}

std::string nested(char open, char close, int depth) { return std::string(depth, open) + std::string(depth, close); }

// ---- the catalogue ------------------------------------------------------------

using W = Workspace;
const char* P = "problem.json";
const char* U = "t.urdf";

std::vector<Case> catalogue() {
  std::vector<Case> c;
  auto problem = [&](const char* name, std::function<void(W&)> f, std::vector<std::string> expect, When when = When::Check) {
    c.push_back({name, Kind::Problem, std::move(f), std::move(expect), when});
  };
  auto urdf = [&](const char* name, std::function<void(W&)> f, std::vector<std::string> expect, When when = When::Check) {
    c.push_back({name, Kind::Urdf, std::move(f), std::move(expect), when});
  };
  auto mesh = [&](const char* name, std::function<void(W&)> f, std::vector<std::string> expect, When when = When::Check) {
    c.push_back({name, Kind::Mesh, std::move(f), std::move(expect), when});
  };
  auto omap = [&](const char* name, std::function<void(W&)> f, std::vector<std::string> expect, When when = When::Check) {
    c.push_back({name, Kind::Octomap, std::move(f), std::move(expect), when});
  };

  // -- problem files: the text --------------------------------------------------
  problem("truncated_half", [](W& w) { const std::string t = w.doc.dump(1); write(w.problem, t.substr(0, t.size() / 2)); w.doc = nullptr; },
          {P, "invalid JSON at line"});
  problem("truncated_last_brace", [](W& w) { const std::string t = w.doc.dump(); write(w.problem, t.substr(0, t.size() - 1)); w.doc = nullptr; },
          {P, "invalid JSON"});
  problem("empty_file", [](W& w) { write(w.problem, ""); w.doc = nullptr; }, {P, "invalid JSON"});
  problem("not_json", [](W& w) { write(w.problem, "robots: four youbots\n"); w.doc = nullptr; }, {P, "invalid JSON at line 1"});
  problem("trailing_garbage", [](W& w) { write(w.problem, w.doc.dump() + " x"); w.doc = nullptr; }, {P, "invalid JSON"});
  problem("comment", [](W& w) { write(w.problem, "// chair\n" + w.doc.dump()); w.doc = nullptr; }, {P, "invalid JSON at line 1"});
  problem("top_level_array", [](W& w) { w.doc = json::array({w.doc}); }, {P, "expected an object"});
  problem("nan_literal", [](W& w) { w.doc["operations"][0]["pose"][2] = 12345.5; raw_problem(w, "12345.5", "NaN"); },
          {P, "invalid JSON", "/operations/0/pose/2"});
  problem("infinity_literal", [](W& w) { w.doc["operations"][0]["pose"][2] = 12345.5; raw_problem(w, "12345.5", "-Infinity"); },
          {P, "invalid JSON", "/operations/0/pose/2"});
  problem("number_1e309", [](W& w) { w.doc["operations"][0]["pose"][2] = 12345.5; raw_problem(w, "12345.5", "1e309"); },
          {P, "out of range", "/operations/0/pose/2"});
  problem("count_1e309", [](W& w) { raw_problem(w, "\"count\": 4", "\"count\": 1e309"); }, {P, "out of range", "/robots/count"});
  problem("count_minus_1e309", [](W& w) { raw_problem(w, "\"count\": 4", "\"count\": -1e309"); }, {P, "out of range"});
  problem("count_huge_integer", [](W& w) { raw_problem(w, "\"count\": 4", "\"count\": 18446744073709551615"); }, {P, "/robots/count"});
  problem("duplicate_key_top", [](W& w) { raw_problem(w, "\"units\": \"m\"", "\"units\": \"m\", \"units\": \"mm\""); },
          {P, "/units", "duplicate key \"units\""});
  problem("duplicate_key_part", [](W& w) { raw_problem(w, "\"name\": \"back\"", "\"name\": \"back\", \"name\": \"seat2\""); },
          {P, "/parts/2/name", "duplicate key"});
  problem("duplicate_key_part_poses", [](W& w) { raw_problem(w, "\"back\": [", "\"back\": [0,0,0,0,0,0], \"back\": ["); },
          {P, "/operations/0/part_poses/back", "duplicate key"});
  problem("nested_arrays_100000", [](W& w) { write(w.problem, nested('[', ']', 100000)); w.doc = nullptr; }, {P, "nested deeper than 64"});
  problem("nested_objects_100000", [](W& w) {
            std::string s;
            for (int i = 0; i < 100000; ++i) s += "{\"a\":";
            s += "1" + std::string(100000, '}');
            write(w.problem, s);
            w.doc = nullptr;
          }, {P, "nested deeper than 64"});
  problem("nested_in_a_field", [](W& w) { raw_problem(w, "\"description\": \"", "\"x\": " + nested('[', ']', 70) + ", \"description\": \""); },
          {P, "/x/0/0/0", "nested deeper than 64"});
  problem("array_100001", [](W& w) {
            std::string a = "[0";
            for (int i = 0; i < 100000; ++i) a += ",0";
            raw_problem(w, "\"description\": \"", "\"x\": " + a + "], \"description\": \"");
          }, {P, "/x", "more than 100000 elements"});
  problem("utf8_invalid_part_name", [](W& w) { raw_problem(w, "\"name\": \"back\"", "\"name\": \"b\xff" "ck\""); },
          {P, "/parts/2/name", "UTF-8"});
  problem("utf8_overlong", [](W& w) { raw_problem(w, "\"name\": \"back\"", "\"name\": \"b\xc0\x80k\""); }, {P, "UTF-8"});
  problem("utf8_in_description", [](W& w) { raw_problem(w, "\"description\": \"A", "\"description\": \"\xfe\xff"); },
          {P, "/description", "UTF-8"});
  problem("lone_surrogate", [](W& w) { raw_problem(w, "\"name\": \"back\"", "\"name\": \"\\ud800\""); }, {P, "/parts/2/name", "surrogate"});
  problem("latin1_byte_outside_string", [](W& w) { raw_problem(w, "\"units\"", "\xe9\"units\""); }, {P, "invalid JSON"});
  // -- problem files: wrong types -----------------------------------------------
  problem("robots_a_string", [](W& w) { w.doc["robots"] = "youbot"; }, {P, "/robots", "expected an object"});
  problem("parts_an_object", [](W& w) { w.doc["parts"] = json::object(); }, {P, "/parts", "expected an array"});
  problem("count_fraction", [](W& w) { w.doc["robots"]["count"] = 2.5; }, {P, "/robots/count", "expected an integer"});
  problem("pose_of_strings", [](W& w) { w.doc["operations"][0]["pose"] = {"0", "0", "0", "0", "0", "0"}; }, {P, "/operations/0/pose/0"});
  problem("pose_null", [](W& w) { w.doc["operations"][0]["pose"][3] = nullptr; }, {P, "/operations/0/pose/3"});
  problem("floor_a_number", [](W& w) { w.doc["environment"]["floor"] = 1; }, {P, "/environment/floor"});
  problem("inputs_a_string", [](W& w) { w.doc["operations"][1]["inputs"] = "A1"; }, {P, "/operations/1/inputs"});
  problem("sampling_a_list", [](W& w) { w.doc["sampling"] = json::array({0.01}); }, {P, "/sampling"});
  // -- problem files: numbers -----------------------------------------------------
  problem("pose_1e308", [](W& w) { w.doc["operations"][0]["pose"][0] = 1e308; }, {P, "/operations/0/pose/0", "1e+04"}, When::CheckAlso);
  problem("pose_minus_1e308", [](W& w) { w.doc["operations"][2]["pose"][1] = -1e308; }, {P, "/operations/2/pose/1"});
  problem("part_pose_1e308", [](W& w) { w.doc["operations"][0]["part_poses"]["back"][2] = 1e308; },
          {P, "/operations/0/part_poses/back/2"});
  problem("angle_1e300", [](W& w) { w.doc["operations"][1]["pose"][5] = 1e300; }, {P, "/operations/1/pose/5", "rad"});
  problem("box_pose_beyond_1e4", [](W& w) { w.doc["parts"][3]["boxes"][0]["pose"][0] = 20000.0; }, {P, "/parts/3/boxes/0/pose/0"});
  problem("tool_frame_1e308", [](W& w) { w.doc["robots"]["gripper"]["tool_frame"][2] = 1e308; }, {P, "/robots/gripper/tool_frame/2"});
  problem("box_size_zero", [](W& w) { w.doc["parts"][3]["boxes"][0]["size"][0] = 0; }, {P, "/parts/3/boxes/0/size/0"});
  problem("box_size_negative", [](W& w) { w.doc["parts"][0]["boxes"][1]["size"][2] = -0.2; }, {P, "/parts/0/boxes/1/size/2"});
  problem("box_size_1e308", [](W& w) { w.doc["parts"][3]["boxes"][0]["size"][1] = 1e308; }, {P, "/parts/3/boxes/0/size/1"}, When::CheckAlso);
  problem("box_size_tiny", [](W& w) { w.doc["parts"][3]["boxes"][0]["size"][1] = 1e-300; }, {P, "/parts/3/boxes/0/size/1"});
  problem("cylinder_radius_zero", [](W& w) { w.doc["parts"][4]["cylinders"][0]["radius"] = 0; }, {P, "/parts/4/cylinders/0/radius"});
  problem("cylinder_length_negative", [](W& w) { w.doc["parts"][5]["cylinders"][0]["length"] = -0.05; }, {P, "/parts/5/cylinders/0/length"});
  problem("sphere_radius_negative", [](W& w) { w.doc["parts"][6] = {{"name", "screw_3"}, {"spheres", {{{"radius", -1}}}}}; },
          {P, "/parts/6/spheres/0/radius"});
  problem("obstacle_size_negative", [](W& w) { w.doc["environment"]["boxes"] = {{{"size", {1, -1, 1}}}}; }, {P, "/environment/boxes/0/size/1"});
  problem("obstacle_size_1e308", [](W& w) { w.doc["environment"]["boxes"] = {{{"size", {1e308, 1, 1}}}}; }, {P, "/environment/boxes/0/size/0"});
  problem("mass_negative", [](W& w) { w.doc["parts"][0]["mass"] = -0.35; }, {P, "/parts/0/mass"});
  problem("mass_1e308", [](W& w) { w.doc["parts"][0]["mass"] = 1e308; }, {P, "/parts/0/mass"});
  problem("payload_1e300", [](W& w) { w.doc["robots"]["payload"] = 1e300; }, {P, "/robots/payload"});
  problem("opening_1e308", [](W& w) { w.doc["robots"]["gripper"]["opening"] = {0.0, 1e308}; }, {P, "/robots/gripper/opening"});
  problem("base_height_1e308", [](W& w) { w.doc["robots"]["base"]["height"] = 1e308; }, {P, "/robots/base/height"});
  problem("grasp_spacing_1e_minus_9", [](W& w) { w.doc["sampling"]["grasp_spacing"] = 1e-9; }, {P, "/sampling/grasp_spacing"}, When::CheckAlso);
  problem("grasp_spacing_negative", [](W& w) { w.doc["sampling"]["grasp_spacing"] = -0.01; }, {P, "/sampling/grasp_spacing"});
  problem("grasp_spacing_1e308", [](W& w) { w.doc["sampling"]["grasp_spacing"] = 1e308; }, {P, "/sampling/grasp_spacing"});
  problem("base_spacing_1e_minus_9", [](W& w) { w.doc["sampling"]["base_spacing"] = 1e-9; }, {P, "/sampling/base_spacing"}, When::CheckAlso);
  problem("approach_step_1e_minus_9", [](W& w) { w.doc["sampling"]["approach_step_deg"] = 1e-9; }, {P, "/sampling/approach_step_deg"});
  problem("yaw_step_zero", [](W& w) { w.doc["sampling"]["base_yaw_step_deg"] = 0; }, {P, "/sampling/base_yaw_step_deg"});
  problem("friction_negative", [](W& w) { w.doc["sampling"]["friction_coefficient"] = -1; }, {P, "/sampling/friction_coefficient"});
  problem("too_many_grasp_samples", [](W& w) {
            w.doc["sampling"]["grasp_spacing"] = 0.001;
            w.doc["parts"][3]["boxes"][0]["size"] = {2.0, 2.0, 2.0};
          }, {P, "/parts/3", "grasp samples"});
  // -- problem files: names, counts, cycles -------------------------------------------
  problem("duplicate_part_name", [](W& w) { w.doc["parts"][5]["name"] = "screw_1"; }, {P, "/parts/5/name", "duplicate name"});
  problem("duplicate_operation_name", [](W& w) { w.doc["operations"][1]["name"] = "back_to_left_side"; },
          {P, "/operations/1/name", "duplicate operation name"});
  problem("output_named_like_a_part", [](W& w) { w.doc["operations"][0]["output"] = "seat"; }, {P, "/operations/0/output", "duplicate name"});
  problem("empty_part_name", [](W& w) { w.doc["parts"][0]["name"] = ""; }, {P, "/parts/0/name"});
  problem("name_5000_bytes", [](W& w) { w.doc["parts"][0]["name"] = std::string(5000, 'a'); }, {P, "/parts/0/name", "at most 4096 bytes"});
  problem("cycle_own_output", [](W& w) { w.doc["operations"][1]["inputs"][0] = "A2"; }, {P, "/operations/1/inputs/0", "this operation itself"});
  problem("cycle_two_operations", [](W& w) {
            w.doc["operations"][0]["inputs"].push_back("A2");
            w.doc["operations"][0]["part_poses"]["A2"] = {0, 0, 0, 0, 0, 0};
          }, {P, "/operations/0/inputs/3", "later operation"});
  problem("parts_over_the_limit", [](W& w) {
            for (std::size_t i = 0; i <= teamgrasp::formats::limits::kParts; ++i) w.doc["parts"].push_back({{"name", numbered("p", i)}, {"boxes", {{{"size", {0.1, 0.1, 0.1}}}}}});
          }, {P, "/parts", "at most " + std::to_string(teamgrasp::formats::limits::kParts) + " parts"});
  problem("shapes_1001", [](W& w) {
            json boxes = json::array();
            for (int i = 0; i < 1001; ++i) boxes.push_back({{"size", {0.1, 0.1, 0.1}}});
            w.doc["parts"][3]["boxes"] = boxes;
          }, {P, "/parts/3", "at most 1000"});
  static_assert(teamgrasp::formats::limits::kShapes == 100000, "shapes_100001_in_all counts on 100,000 shapes in all");
  problem("shapes_100001_in_all", [](W& w) {
            json boxes = json::array();
            for (int i = 0; i < 1000; ++i) boxes.push_back({{"size", {0.1, 0.1, 0.1}}});
            for (int k = 0; k < 8; ++k) {
              w.doc["parts"][k].erase("cylinders");
              w.doc["parts"][k]["boxes"] = boxes;
            }
            for (int i = 0; i < 3; ++i) w.doc["parts"][7]["boxes"].erase(w.doc["parts"][7]["boxes"].size() - 1);  // 7997 so far
            for (int k = 0; k < 93; ++k) w.doc["parts"].push_back({{"name", numbered("extra", k)}, {"boxes", boxes}});  // 100,997
          }, {P, "/parts/100", "at most 100000"});
  problem("operations_over_the_limit", [](W& w) {
            for (std::size_t i = 0; i <= teamgrasp::formats::limits::kOperations; ++i) w.doc["operations"].push_back(w.doc["operations"][0]);
          }, {P, "/operations", "at most " + std::to_string(teamgrasp::formats::limits::kOperations) + " operations"});
  problem("inputs_1001", [](W& w) {
            for (int i = 0; i < 1001; ++i) w.doc["operations"][0]["inputs"].push_back(numbered("x", i));
          }, {P, "/operations/0/inputs", "at most 1000 inputs"});
  problem("obstacles_10001", [](W& w) {
            json boxes = json::array();
            for (int i = 0; i < 10001; ++i) boxes.push_back({{"size", {0.1, 0.1, 0.1}}});
            w.doc["environment"]["boxes"] = boxes;
          }, {P, "/environment/boxes", "at most 10000"});
  problem("finger_joints_65", [](W& w) {
            for (int i = 0; i < 65; ++i) w.doc["robots"]["gripper"]["finger_joints"].push_back("j");
          }, {P, "/robots/gripper/finger_joints"});
  problem("robot_types_65", [](W& w) {
            json t = w.doc["robots"];
            t["count"] = 1;
            w.doc["robots"] = json::array();
            for (int i = 0; i < 65; ++i) { t["name"] = numbered("t", i); w.doc["robots"].push_back(t); }
          }, {P, "/robots", "at most 64"});
  // -- problem files: the work they imply (precompute's map) -----------------------------
  problem("obstacle_of_900_m", [](W& w) { w.doc["environment"]["boxes"] = {{{"size", {900, 900, 900}}, {"pose", {0, 0, -460, 0, 0, 0}}}}; },
          {P, "/environment/boxes/0", "voxels"}, When::Later);
  problem("operations_9_km_apart", [](W& w) { w.doc["operations"][2]["pose"][0] = 9000.0; }, {P, "/environment/floor"}, When::Later);
  problem("obstacle_9_km_away", [](W& w) { w.doc["environment"]["boxes"] = {{{"size", {1, 1, 1}}, {"pose", {9000, 0, 0, 0, 0, 0}}}}; },
          {P, "/environment/boxes/0"}, When::Later);
  // -- problem files: paths that are not files ----------------------------------------------
  problem("problem_is_a_directory", [](W& w) { w.target = w.root + "/chair"; }, {"chair", "is a directory"});
  problem("problem_is_dev_zero", [](W& w) { w.target = "/dev/zero"; }, {"/dev/zero", "character device"});
  problem("problem_is_dev_null", [](W& w) { w.target = "/dev/null"; }, {"/dev/null", "character device"});
  problem("problem_is_a_fifo", [](W& w) { w.target = w.root + "/chair/fifo.json"; ::mkfifo(w.target.c_str(), 0644); }, {"fifo.json", "FIFO"});
  problem("problem_over_16_MiB", [](W& w) { w.target = w.root + "/chair/big.json"; sparse(w.target, 17u << 20); }, {"big.json", "over the limit"});
  problem("problem_missing", [](W& w) { w.target = w.root + "/chair/none.json"; }, {"none.json", "does not exist"});
  problem("problem_unreadable", [](W& w) { w.unreadable = w.problem; }, {P, "Permission denied"}, When::Unreadable);
  problem("model_is_a_directory", [](W& w) { w.doc["robots"]["model"] = "../robots/youbot"; }, {P, "/robots/model", "is a directory"});
  problem("model_is_dev_zero", [](W& w) { w.doc["robots"]["model"] = "/dev/zero"; }, {P, "/robots/model", "character device"});
  problem("model_over_16_MiB", [](W& w) { sparse(w.root + "/robots/youbot/big.urdf", 17u << 20); w.doc["robots"]["model"] = "../robots/youbot/big.urdf"; },
          {P, "/robots/model", "over the limit"});
  problem("package_path_65", [](W& w) {
            for (int i = 0; i < 65; ++i) w.doc["robots"]["package_path"].push_back(".");
          }, {P, "/robots/package_path"});

  // -- URDFs -----------------------------------------------------------------------------------
  urdf("truncated", [](W& w) { w.urdf = w.urdf.substr(0, w.urdf.size() / 2); }, {U, "malformed URDF"});
  urdf("empty", [](W& w) { w.urdf = ""; }, {U, "no <robot> element"});
  urdf("not_xml", [](W& w) { w.urdf = "<robot name='x'> <<< >>> &&& </rob"; }, {U, "malformed URDF"});
  urdf("collision_box_negative", [](W& w) {
         urdf_replace(w, "<collision><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/><geometry><box size=\"0.570 0.360 0.100\"/>",
                      "<collision><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/><geometry><box size=\"0.570 -0.360 0.100\"/>");
       }, {U, "link \"base_link\"", "size y -0.36"});
  urdf("collision_box_zero", [](W& w) { urdf_append(w, "<link name=\"z\"><collision><geometry><box size=\"0 0 0\"/></geometry></collision></link>"
                                                       "<joint name=\"zj\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"z\"/></joint>"); },
       {U, "link \"z\"", "size x 0"});
  urdf("visual_box_negative", [](W& w) { urdf_replace(w, "<visual><geometry><box size=\"0.570 0.360 0.100\"/>", "<visual><geometry><box size=\"-0.570 0.360 0.100\"/>"); },
       {U, "link \"base_link\": visual box"});
  urdf("cylinder_radius_negative", [](W& w) { urdf_replace(w, "radius=\"0.0475\"", "radius=\"-0.0475\""); }, {U, "radius -0.0475"});
  urdf("cylinder_length_nan", [](W& w) {
         urdf_append(w, "<link name=\"c\"><collision><geometry><cylinder radius=\"0.1\" length=\"nan\"/></geometry></collision></link>"
                        "<joint name=\"cj\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"c\"/></joint>");
       }, {U, "length [nan]"});
  urdf("sphere_radius_negative", [](W& w) {
         urdf_append(w, "<link name=\"s\"><collision><geometry><sphere radius=\"-1\"/></geometry></collision></link>"
                        "<joint name=\"sj\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"s\"/></joint>");
       }, {U, "link \"s\"", "radius -1"});
  urdf("box_size_1e308", [](W& w) {
         urdf_append(w, "<link name=\"b\"><collision><geometry><box size=\"1e308 1 1\"/></geometry></collision></link>"
                        "<joint name=\"bj\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"b\"/></joint>");
       }, {U, "link \"b\""});
  urdf("mesh_scale_negative", [](W& w) {
         write(w.root + "/robots/youbot/m.obj", box_obj());
         urdf_append(w, "<link name=\"m\"><collision><geometry><mesh filename=\"m.obj\" scale=\"1 -1 1\"/></geometry></collision></link>"
                        "<joint name=\"mj\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"m\"/></joint>");
       }, {U, "link \"m\"", "scale -1"});
  urdf("mesh_scale_zero", [](W& w) {
         write(w.root + "/robots/youbot/m.obj", box_obj());
         urdf_append(w, "<link name=\"m\"><collision><geometry><mesh filename=\"m.obj\" scale=\"0 0 0\"/></geometry></collision></link>"
                        "<joint name=\"mj\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"m\"/></joint>");
       }, {U, "link \"m\"", "scale 0"});
  urdf("mesh_not_found", [](W& w) {
         urdf_append(w, "<link name=\"m\"><collision><geometry><mesh filename=\"nowhere.stl\"/></geometry></collision></link>"
                        "<joint name=\"mj\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"m\"/></joint>");
       }, {U, "link \"m\"", "not found"});
  urdf("mesh_is_a_directory", [](W& w) {
         fs::create_directories(w.root + "/robots/youbot/d.stl");
         urdf_append(w, "<link name=\"m\"><collision><geometry><mesh filename=\"d.stl\"/></geometry></collision></link>"
                        "<joint name=\"mj\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"m\"/></joint>");
       }, {U, "link \"m\"", "is a directory"});
  urdf("mesh_is_dev_zero", [](W& w) {
         fs::create_symlink("/dev/zero", w.root + "/robots/youbot/z.stl");
         urdf_append(w, "<link name=\"m\"><collision><geometry><mesh filename=\"z.stl\"/></geometry></collision></link>"
                        "<joint name=\"mj\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"m\"/></joint>");
       }, {U, "link \"m\"", "character device"});
  urdf("origin_1e308", [](W& w) { urdf_replace(w, "<origin xyz=\"0 0 0.0815\"", "<origin xyz=\"0 0 1e308\""); }, {U, "joint \"", "origin"});
  urdf("origin_nan", [](W& w) { urdf_replace(w, "<origin xyz=\"0 0 0.0815\"", "<origin xyz=\"0 nan 0\""); }, {U});
  urdf("limit_infinite", [](W& w) {
         const std::regex lower("lower=\"[^\"]*\"");
         w.urdf = std::regex_replace(w.urdf, lower, "lower=\"-inf\"", std::regex_constants::format_first_only);
       }, {U, "malformed URDF", "-inf"});
  urdf("limit_1e300", [](W& w) {
         const std::regex upper("upper=\"[^\"]*\"");
         w.urdf = std::regex_replace(w.urdf, upper, "upper=\"1e300\"", std::regex_constants::format_first_only);
       }, {U, "limits"});
  urdf("kinematic_loop", [](W& w) {
         urdf_append(w, "<link name=\"X\"/><link name=\"Y\"/>"
                        "<joint name=\"xy\" type=\"fixed\"><parent link=\"X\"/><child link=\"Y\"/></joint>"
                        "<joint name=\"yx\" type=\"fixed\"><parent link=\"Y\"/><child link=\"X\"/></joint>");
         w.doc["robots"]["base"]["link"] = "X";
       }, {U, "loop"});
  urdf("loop_through_the_root", [](W& w) {
         urdf_append(w, "<joint name=\"back\" type=\"fixed\"><parent link=\"arm_link_5\"/><child link=\"base_footprint\"/></joint>");
       }, {U, "loop", "'back'", "base_footprint"});
  urdf("two_parents", [](W& w) {
         urdf_append(w, "<joint name=\"again\" type=\"fixed\"><parent link=\"arm_link_5\"/><child link=\"arm_link_3\"/></joint>");
       }, {U, "child of two joints", "'again'", "arm_link_3"});
  // A loop inside the arm (found by the fuzzer: urdfdom leaked the links of such a loop).
  urdf("loop_inside_the_arm", [](W& w) {
         urdf_replace(w, "<parent link=\"arm_link_0\"/><child link=\"arm_link_1\"/>", "<parent link=\"arm_link_3\"/><child link=\"arm_link_1\"/>");
       }, {U, "form a loop", "arm_joint_1", "arm_joint_2", "arm_joint_3"});
  urdf("joint_its_own_parent", [](W& w) {
         urdf_append(w, "<link name=\"X\"/><joint name=\"self\" type=\"fixed\"><parent link=\"X\"/><child link=\"X\"/></joint>");
       }, {U, "both its parent and its child", "'self'"});
  urdf("missing_child_link", [](W& w) {
         urdf_append(w, "<joint name=\"x\" type=\"fixed\"><parent link=\"arm_link_5\"/><child link=\"nolink\"/></joint>");
       }, {U, "nolink"});
  urdf("missing_parent_link", [](W& w) {
         urdf_append(w, "<link name=\"orphan\"/><joint name=\"x\" type=\"fixed\"><parent link=\"nolink\"/><child link=\"orphan\"/></joint>");
       }, {U, "nolink"});
  urdf("duplicate_link", [](W& w) { urdf_append(w, "<link name=\"arm_link_5\"/>"); }, {U, "arm_link_5", "not unique"});
  urdf("duplicate_joint", [](W& w) {
         urdf_append(w, "<link name=\"q\"/><joint name=\"arm_joint_1\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"q\"/></joint>");
       }, {U, "arm_joint_1"});
  urdf("nested_100000", [](W& w) {
         std::string s;
         for (int i = 0; i < 100000; ++i) s += "<a>";
         for (int i = 0; i < 100000; ++i) s += "</a>";
         urdf_append(w, s);
       }, {U, "nested deeper than 64"});
  urdf("utf8_joint_name", [](W& w) { urdf_replace(w, "name=\"arm_joint_1\"", "name=\"arm_joint_\xff\""); }, {U, "invalid UTF-8 at line"});
  urdf("utf8_link_name", [](W& w) { urdf_replace(w, "<link name=\"base_link\">", "<link name=\"base_\xc3(link\">"); }, {U, "invalid UTF-8"});
  urdf("links_1001", [](W& w) {
         std::string s;
         for (int i = 0; i < 1001; ++i)
           s += "<link name=\"x" + std::to_string(i) + "\"/><joint name=\"xj" + std::to_string(i) +
                "\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"x" + std::to_string(i) + "\"/></joint>";
         urdf_append(w, s);
       }, {U, "more than 1000 links"});

  // -- part meshes ---------------------------------------------------------------------------------
  mesh("empty_obj", [](W& w) { seat_mesh(w, "empty.obj", " "); }, {P, "/parts/3/mesh", "empty.obj"});
  mesh("garbage", [](W& w) { seat_mesh(w, "junk.stl", std::string(300, '\x07')); }, {P, "/parts/3/mesh", "junk.stl"});
  mesh("truncated_binary_stl", [](W& w) {
         std::string stl(80, ' ');
         const std::uint32_t n = 1000;
         stl.append(reinterpret_cast<const char*>(&n), 4);
         stl += std::string(100, '\0');
         seat_mesh(w, "cut.stl", stl);
       }, {P, "/parts/3/mesh", "cut.stl"});
  mesh("vertex_nan", [](W& w) { std::string t = box_obj(); t.replace(t.find("v ") + 2, 8, "nan     "); seat_mesh(w, "nan.obj", t); },
       {P, "/parts/3/mesh", "nan.obj"});
  mesh("vertex_1e308", [](W& w) { std::string t = box_obj(); t.replace(t.find("v ") + 2, 8, "1e308   "); seat_mesh(w, "far.obj", t); },
       {P, "/parts/3/mesh", "far.obj"});
  mesh("index_out_of_range", [](W& w) { seat_mesh(w, "idx.obj", box_obj() + "f 1 2 99\n"); }, {P, "/parts/3/mesh", "idx.obj"});
  mesh("only_degenerate", [](W& w) { seat_mesh(w, "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"); }, {P, "/parts/3/mesh", "flat.obj"});
  mesh("bad_ply_header", [](W& w) { seat_mesh(w, "bad.ply", "ply\nformat ascii 1.0\nelement vertex -5\nend_header\n"); }, {P, "/parts/3/mesh", "bad.ply"});
  mesh("scale_zero", [](W& w) { seat_mesh(w, "s.obj", box_obj(), 0); }, {P, "/parts/3/mesh/scale"});
  mesh("scale_negative", [](W& w) { seat_mesh(w, "s.obj", box_obj(), json::array({1, -1, 1})); }, {P, "/parts/3/mesh/scale/1"});
  mesh("scale_1e308", [](W& w) { seat_mesh(w, "s.obj", box_obj(), 1e308); }, {P, "/parts/3/mesh/scale"});
  mesh("is_a_directory", [](W& w) { fs::create_directories(w.root + "/chair/d.obj"); seat_mesh(w, "d.obj", ""); },
       {P, "/parts/3/mesh", "is a directory"});
  mesh("is_dev_zero", [](W& w) { fs::create_symlink("/dev/zero", w.root + "/chair/z.stl"); seat_mesh(w, "z.stl", ""); },
       {P, "/parts/3/mesh", "character device"});
  mesh("over_256_MiB", [](W& w) { sparse(w.root + "/chair/huge.stl", 257u << 20); seat_mesh(w, "huge.stl", ""); },
       {P, "/parts/3/mesh", "over the limit"});
  mesh("unreadable", [](W& w) { seat_mesh(w, "s.obj", box_obj()); w.unreadable = w.root + "/chair/s.obj"; }, {P, "/parts/3/mesh", "Permission denied"},
       When::Unreadable);

  // -- OctoMap files ---------------------------------------------------------------------------------
  omap("header_without_data", [](W& w) { use_octomap(w, "m.bt", octomap(true, "17", "0.05", "")); }, {P, "/environment/octomap", "m.bt", "truncated"}, When::CheckAlso);
  omap("no_data_line", [](W& w) { use_octomap(w, "m.bt", "# Octomap OcTree binary file\nid OcTree\nsize 17\nres 0.05\n"); },
       {P, "/environment/octomap", "no tree"});
  omap("empty_tree", [](W& w) { use_octomap(w, "m.bt", octomap(true, "0", "0.05", "")); }, {P, "/environment/octomap", "empty"});
  omap("truncated_bt", [](W& w) { const std::string d = bt_chain(15); use_octomap(w, "m.bt", octomap(true, "17", "0.05", d.substr(0, 11))); },
       {P, "m.bt", "truncated"}, When::CheckAlso);
  omap("truncated_ot", [](W& w) { const std::string d = ot_chain(15); use_octomap(w, "m.ot", octomap(false, "17", "0.05", d.substr(0, 23))); },
       {P, "m.ot", "truncated"});
  omap("wrong_magic", [](W& w) { std::string t = octomap(true, "17", "0.05", bt_chain(15)); t[2] = 'X'; use_octomap(w, "m.bt", t); }, {P, "m.bt", "first line"});
  omap("color_octree", [](W& w) { use_octomap(w, "m.ot", octomap(false, "17", "0.05", ot_chain(15), "ColorOcTree")); }, {P, "m.ot", "ColorOcTree"});
  omap("resolution_zero", [](W& w) { use_octomap(w, "m.bt", octomap(true, "17", "0", bt_chain(15))); }, {P, "m.bt", "resolution"});
  omap("resolution_nan", [](W& w) { use_octomap(w, "m.bt", octomap(true, "17", "nan", bt_chain(15))); }, {P, "m.bt", "resolution"});
  omap("resolution_negative", [](W& w) { use_octomap(w, "m.bt", octomap(true, "17", "-0.05", bt_chain(15))); }, {P, "m.bt", "resolution"});
  omap("resolution_1e308", [](W& w) { use_octomap(w, "m.bt", octomap(true, "17", "1e308", bt_chain(15))); }, {P, "m.bt", "resolution"});
  omap("size_not_a_number", [](W& w) { use_octomap(w, "m.bt", octomap(true, "many", "0.05", bt_chain(15))); }, {P, "m.bt", "size"});
  omap("size_mismatch", [](W& w) { use_octomap(w, "m.bt", octomap(true, "5", "0.05", bt_chain(15))); }, {P, "m.bt", "announces 5 nodes"});
  omap("trailing_bytes", [](W& w) { use_octomap(w, "m.bt", octomap(true, "17", "0.05", bt_chain(15) + "xyz")); }, {P, "m.bt", "follow the end"});
  omap("node_value_nan", [](W& w) { use_octomap(w, "m.ot", octomap(false, "17", "0.05", ot_chain(15, std::nanf("")))); }, {P, "m.ot", "finite"});
  omap("tree_100000_deep", [](W& w) { use_octomap(w, "m.bt", octomap(true, "100002", "0.05", bt_chain(100000))); },
       {P, "m.bt", "deeper than 16"}, When::CheckAlso);
  omap("ot_tree_100000_deep", [](W& w) { use_octomap(w, "m.ot", octomap(false, "100002", "0.05", ot_chain(100000))); }, {P, "m.ot", "deeper than 16"});
  omap("wrong_extension", [](W& w) { use_octomap(w, "m.txt", octomap(true, "17", "0.05", bt_chain(15))); }, {P, "/environment/octomap", ".bt or .ot"});
  omap("is_a_directory", [](W& w) { fs::create_directories(w.root + "/chair/d.bt"); use_octomap(w, "d.bt", ""); }, {P, "/environment/octomap", "is a directory"});
  omap("is_dev_zero", [](W& w) { fs::create_symlink("/dev/zero", w.root + "/chair/z.bt"); use_octomap(w, "z.bt", ""); },
       {P, "/environment/octomap", "character device"});
  omap("is_dev_null", [](W& w) { fs::create_symlink("/dev/null", w.root + "/chair/n.ot"); use_octomap(w, "n.ot", ""); },
       {P, "/environment/octomap", "character device"});
  omap("over_256_MiB", [](W& w) { sparse(w.root + "/chair/huge.bt", 257u << 20); use_octomap(w, "huge.bt", ""); },
       {P, "/environment/octomap", "over the limit"});
  omap("unreadable", [](W& w) { use_octomap(w, "m.bt", octomap(true, "17", "0.05", bt_chain(15))); w.unreadable = w.root + "/chair/m.bt"; },
       {P, "/environment/octomap", "Permission denied"}, When::Unreadable);
  omap("voxel_of_3_km", [](W& w) { use_octomap(w, "m.bt", octomap(true, "2", "0.1", std::string("\x02\x00", 2))); },
       {"m.bt", "beyond the environment map"}, When::Later);
  return c;
}

const std::vector<Case>& cases() {
  static const std::vector<Case> c = catalogue();
  return c;
}

class Catalogue : public ::testing::TestWithParam<std::size_t> {};

TEST_P(Catalogue, ExitsTwoNamingTheFile) {
  const Case& c = cases()[GetParam()];
  Workspace w;
  w.root = teamgrasp::test::make_temp_dir("catalogue");
  fs::create_directories(w.root + "/chair");
  fs::create_directories(w.root + "/robots/youbot");
  w.problem = w.root + "/chair/problem.json";
  w.urdf_path = w.root + "/robots/youbot/t.urdf";
  w.urdf = slurp(teamgrasp::test::source_path("examples/robots/youbot/youbot.urdf"));
  w.doc = teamgrasp::test::read_json(teamgrasp::test::source_path("examples/chair/problem.json"));
  w.doc["robots"]["model"] = "../robots/youbot/t.urdf";
  w.target = w.problem;
  c.make(w);
  if (HasFatalFailure()) return;
  write(w.urdf_path, w.urdf);
  if (!w.doc.is_null()) write(w.problem, w.doc.dump(1));

  std::string prefix;
  if (c.when == When::Unreadable) {
    ASSERT_EQ(::chmod(w.unreadable.c_str(), 0), 0);
    if (::geteuid() == 0) {
      if (run("command -v setpriv").exit_code != 0) GTEST_SKIP() << "setpriv is missing: cannot make an unreadable case as root";
      // The user 65534 must reach the files: the folders open to all.
      for (const auto& d : {w.root, w.root + "/chair", w.root + "/robots", w.root + "/robots/youbot"}) ::chmod(d.c_str(), 0755);
      for (const auto& f : fs::recursive_directory_iterator(w.root))
        if (f.is_regular_file() && f.path() != w.unreadable) ::chmod(f.path().c_str(), 0644);
      prefix = "setpriv --reuid=65534 --regid=65534 --clear-groups ";
    }
  }
  const std::string bin = TEAMGRASP_BIN;
  const Outcome r = run(prefix + bin + " check " + q(w.target));
  EXPECT_FALSE(r.signalled) << "check crashed: " << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  EXPECT_LT(r.seconds, 60.0);
  if (c.when != When::Later) {
    EXPECT_EQ(r.exit_code, 2) << r.output;
    for (const auto& e : c.expect) EXPECT_NE(r.output.find(e), std::string::npos) << "expected \"" << e << "\" in: " << r.output;
  } else {
    EXPECT_NE(r.exit_code, 3) << r.output;
  }
  if (c.when == When::CheckAlso || c.when == When::Later) {
    const Outcome p = run(bin + " precompute " + q(w.target) + " -o " + q(w.root + "/c.tgc") + " --resolution coarse");
    EXPECT_EQ(p.exit_code, 2) << p.output;
    EXPECT_FALSE(p.signalled) << "precompute crashed: " << p.output;
    EXPECT_EQ(p.output.find("internal error"), std::string::npos) << p.output;
    EXPECT_LT(p.seconds, 60.0) << "precompute took " << p.seconds << " s";
    for (const auto& e : c.expect) EXPECT_NE(p.output.find(e), std::string::npos) << "expected \"" << e << "\" in: " << p.output;
    EXPECT_FALSE(fs::exists(w.root + "/c.tgc"));
  }
  std::error_code ec;
  fs::remove_all(w.root, ec);
}

std::string case_name(const ::testing::TestParamInfo<std::size_t>& info) {
  const char* const kinds[] = {"problem", "urdf", "mesh", "octomap"};
  const Case& c = cases()[info.param];
  return std::string(kinds[static_cast<int>(c.kind)]) + "_" + c.name;
}

INSTANTIATE_TEST_SUITE_P(Inputs, Catalogue, ::testing::Range<std::size_t>(0, cases().size()), case_name);

// The catalogue's size by input kind (issue 12 asks for the counts).
TEST(Catalogue, CountsByKind) {
  int n[4] = {0, 0, 0, 0};
  for (const auto& c : cases()) ++n[static_cast<int>(c.kind)];
  std::printf("catalogue: %zu cases: %d problem files, %d URDFs, %d meshes, %d OctoMap files\n", cases().size(), n[0], n[1],
              n[2], n[3]);
  EXPECT_GE(cases().size(), 70u);
}

// Stale temporaries: PATH.tmp.PID of a process that no longer runs goes, a
// live one's, other names and folders stay; write_file_atomically does it first.
TEST(Catalogue, StaleTemporariesAreRemoved) {
  const std::string dir = teamgrasp::test::make_temp_dir("stale");
  const std::string plan = dir + "/p.json";
  const pid_t child = ::fork();  // a PID that no longer runs: a child, exited and reaped
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  ASSERT_FALSE(fs::exists("/proc/" + std::to_string(child)));
  const std::string dead = plan + ".tmp." + std::to_string(child);
  const std::string live = plan + ".tmp.1";                          // init runs
  const std::string mine = plan + ".tmp." + std::to_string(::getpid());
  const std::string other = plan + ".tmp.12x", zero = plan + ".tmp.0123", neighbour = dir + "/q.json.tmp." + std::to_string(child);
  const std::string folder = plan + ".tmp.999999999";
  for (const auto& f : {dead, live, mine, other, zero, neighbour}) write(f, "partial");
  fs::create_directories(folder);
  EXPECT_EQ(teamgrasp::formats::remove_stale_temporaries(plan), 1);
  EXPECT_FALSE(fs::exists(dead));
  for (const auto& f : {live, mine, other, zero, neighbour, folder}) EXPECT_TRUE(fs::exists(f)) << f;
  // Through the writer: a second dead one goes when the file is written.
  write(dead, "partial");
  teamgrasp::formats::write_file_atomically(plan, "{}\n");
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_EQ(slurp(plan), "{}\n");
  fs::remove_all(dir);
}

}  // namespace
