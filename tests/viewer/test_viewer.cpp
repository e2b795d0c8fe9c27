// The viewer page and the glTF export, checked from outside:
//  - viewer::page() inlines the glb, the metadata and the bundle so that no
//    inlined text can end its <script> early;
//  - the chair plan's .glb (teamgrasp export --gltf) passes the Khronos glTF
//    validator (npm's gltf-validator, tests/viewer/validate_glb.mjs) with no
//    errors, and its node names are the plan's operations, robots and inputs;
//  - the chair plan's page (teamgrasp view) opened from the file system in
//    headless Chromium draws its first frame (body data-status="ready") with no
//    console error, and its screenshot is not blank (tests/viewer/png_stats.mjs).
//    Without Chromium the browser test skips, except under CI=true, where it fails.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "precompute/chair_cache.hpp"
#include "testutil.hpp"
#include "viewer/viewer_page.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using teamgrasp::test::make_temp_dir;
using teamgrasp::test::read_json;
using teamgrasp::test::run_cli;
using teamgrasp::test::source_path;
using teamgrasp::test::write_text;

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct Shell {
  int exit_code = -1;
  std::string output;
};
/// Runs a shell command line, stdout and stderr together.
Shell shell(const std::string& cmd) {
  Shell r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string decode_base64(std::string_view text) {
  auto digit = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : text) {
    const int d = digit(c);
    if (d < 0) continue;  // '=' and whitespace
    acc = acc << 6 | std::uint32_t(d);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += char(acc >> bits & 0xff);
    }
  }
  return out;
}

/// The text between `<script ... id="ID" ...>` and the next "</script".
std::string script_text(const std::string& html, const std::string& id) {
  const std::size_t at = html.find("id=\"" + id + "\"");
  if (at == std::string::npos) return "<missing>";
  const std::size_t begin = html.find('>', at) + 1;
  const std::size_t end = html.find("</script", begin);
  return html.substr(begin, end - begin);
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool under_ci() {
  const char* ci = std::getenv("CI");
  return ci && (lower(ci) == "true" || std::string(ci) == "1");
}

/// The chair plan: a coarse cache (seed 1, 2 threads), then `plan --seed 1`; made once per test program.
const std::string& chair_plan() {
  static const std::string path = [] {
    const std::string p = make_temp_dir("viewer") + "/plan.json";
    const auto r = run_cli("plan " + teamgrasp::test::coarse_chair_cache() + " -o " + p + " --seed 1");
    if (r.exit_code != 0) ADD_FAILURE() << r.output;
    return p;
  }();
  return path;
}
const std::string kChair = "examples/chair/problem.json";

/// The JSON chunk of a .glb (checks the header and the chunk layout).
json glb_json(const std::string& bytes) {
  auto u32 = [&](std::size_t at) {
    return std::uint32_t(std::uint8_t(bytes[at])) | std::uint32_t(std::uint8_t(bytes[at + 1])) << 8 |
           std::uint32_t(std::uint8_t(bytes[at + 2])) << 16 | std::uint32_t(std::uint8_t(bytes[at + 3])) << 24;
  };
  if (bytes.size() < 20) throw std::runtime_error("glb shorter than its header");
  if (u32(0) != 0x46546C67u) throw std::runtime_error("no glTF magic");
  if (u32(4) != 2) throw std::runtime_error("glTF container version " + std::to_string(u32(4)));
  if (u32(8) != bytes.size()) throw std::runtime_error("glb length field " + std::to_string(u32(8)) + " != file size");
  const std::uint32_t len = u32(12);
  if (u32(16) != 0x4E4F534Au) throw std::runtime_error("first chunk is not JSON");
  if (20 + std::size_t(len) > bytes.size()) throw std::runtime_error("JSON chunk past the end");
  return json::parse(bytes.substr(20, len));
}

}  // namespace

// ------------------------------------------------------------ page generator

TEST(ViewerPage, Base64) {
  using teamgrasp::viewer::base64;
  const auto b = [](const std::string& s) { return base64(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()); };
  EXPECT_EQ(b(""), "");
  EXPECT_EQ(b("f"), "Zg==");
  EXPECT_EQ(b("fo"), "Zm8=");
  EXPECT_EQ(b("foo"), "Zm9v");
  EXPECT_EQ(b("foob"), "Zm9vYg==");
  EXPECT_EQ(b("fooba"), "Zm9vYmE=");
  EXPECT_EQ(b("foobar"), "Zm9vYmFy");
  std::string all;
  for (int i = 0; i < 256; ++i) all += char(i);
  EXPECT_EQ(decode_base64(b(all)), all);
}

TEST(ViewerPage, EscapesWhatWouldEndAScript) {
  using teamgrasp::viewer::escape_script_text;
  EXPECT_EQ(escape_script_text("a</script>b"), "a<\\/script>b");
  EXPECT_EQ(escape_script_text("x</SCRIPT y</sCrIpT"), "x<\\/SCRIPT y<\\/sCrIpT");
  EXPECT_EQ(escape_script_text("s = '<!-- <script>'"), "s = '\\x3C!-- <script>'");
  EXPECT_EQ(escape_script_text("a < b && c </ d"), "a < b && c </ d");
  EXPECT_EQ(teamgrasp::viewer::escape_json_text(R"({"t":"</script><!--"})"), R"({"t":"\u003c/script>\u003c!--"})");
  EXPECT_EQ(teamgrasp::viewer::escape_html("a<b>&\"c\""), "a&lt;b&gt;&amp;&quot;c&quot;");
}

TEST(ViewerPage, InlinesTheSceneTheMetadataAndTheBundle) {
  std::vector<std::uint8_t> glb;
  for (int i = 0; i < 1000; ++i) glb.push_back(std::uint8_t(i * 7 + 3));
  const json meta = {{"title", "chair </script><!-- x"},
                     {"operations", json::array({{{"name", "op </SCRIPT>"}, {"node", 1}}})}};
  const std::string html = teamgrasp::viewer::page("chair <b>&</b>", glb, meta.dump());
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("<title>chair &lt;b&gt;&amp;&lt;/b&gt;</title>"), std::string::npos);
  // Four script elements (metadata, glb, bundle) plus none opened by the inlined texts.
  const std::string l = lower(html);
  EXPECT_EQ(count(l, "</script"), count(l, "<script"));
  EXPECT_EQ(count(l, "<script"), 3u);
  EXPECT_EQ(count(html, "<!--"), 0u);
  EXPECT_EQ(count(html, "@@TEAMGRASP_"), 0u);
  // The metadata round-trips through the page; the glb decodes to its bytes.
  EXPECT_EQ(json::parse(script_text(html, "teamgrasp-metadata")), meta);
  const std::string data = script_text(html, "teamgrasp-glb");
  EXPECT_EQ(decode_base64(data), std::string(glb.begin(), glb.end()));
  EXPECT_NE(html.find("type=\"application/octet-stream\""), std::string::npos);
  // The bundle is in, once.
  const auto bundle = teamgrasp::viewer::bundle_script();
  EXPECT_GT(bundle.size(), 100000u);
  EXPECT_NE(html.find(std::string(bundle.substr(0, 200))), std::string::npos);
}

TEST(ViewerPage, BundlesThreeJs) {
  const std::string v(teamgrasp::viewer::three_version());
  EXPECT_EQ(v.rfind("0.", 0), 0u) << v;
  const std::string bundle(teamgrasp::viewer::bundle_script());
  // One IIFE script, no module syntax left, three's revision inside.
  EXPECT_EQ(bundle.rfind("(()=>{", 0), 0u) << bundle.substr(0, 40);
  EXPECT_EQ(bundle.find("import.meta"), std::string::npos);
  EXPECT_NE(bundle.find('"' + v.substr(2, v.find('.', 2) - 2) + '"'), std::string::npos) << "three's REVISION";
  EXPECT_NE(bundle.find("teamgrasp-glb"), std::string::npos);
  EXPECT_EQ(count(lower(bundle), "</script"), 0u);
}

// ------------------------------------------------------------ the chair's .glb

TEST(ChairGltf, PassesTheKhronosValidatorAndNamesThePlan) {
  const std::string dir = make_temp_dir("gltf");
  const std::string glb = dir + "/chair.glb";
  const auto r = run_cli("export --gltf " + source_path(kChair) + " " + chair_plan() + " " + glb);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::exists(glb)) << r.output;

  const auto v = shell(quote(TEAMGRASP_NODE) + " " + quote(source_path("tests/viewer/validate_glb.mjs")) + " " + quote(glb) +
                       " --modules " + quote(TEAMGRASP_VIEWER_NODE_MODULES) + " --json " + quote(dir + "/report.json"));
  std::cout << v.output;
  EXPECT_EQ(v.exit_code, 0) << "the Khronos validator reports errors:\n" << v.output;
  EXPECT_NE(v.output.find("errors 0,"), std::string::npos) << v.output;

  const json doc = glb_json(read_file(glb));
  const json plan = read_json(chair_plan());
  const json& nodes = doc.at("nodes");
  const json& roots = doc.at("scenes").at(doc.value("scene", 0)).at("nodes");
  auto name = [&](const json& index) { return nodes.at(index.get<std::size_t>()).value("name", std::string()); };
  std::vector<std::string> root_names;
  for (const auto& i : roots) root_names.push_back(name(i));
  // "environment", then the operations in execution order, then "regrasps" when the plan has any.
  std::vector<std::string> expected = {"environment", "back_to_left_side", "seat_to_A1", "right_side_to_A2"};
  ASSERT_EQ(plan.at("operations").size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(plan["operations"][k]["name"], expected[k + 1]);
  if (plan.value("regrasps", 0) > 0) expected.push_back("regrasps");
  EXPECT_EQ(root_names, expected);

  std::set<std::string> team;
  for (const auto& rb : plan.at("robots")) team.insert(rb.at("name").get<std::string>());
  for (std::size_t k = 0; k < plan["operations"].size() && k + 1 < roots.size(); ++k) {
    const json& op = plan["operations"][k];
    const json& node = nodes.at(roots[k + 1].get<std::size_t>());
    std::set<std::string> children;
    for (const auto& c : node.value("children", json::array())) children.insert(name(c));
    std::set<std::string> inputs;
    for (const auto& in : op.at("inputs")) {
      const std::string robot = in.at("robot_name"), input = in.at("input");
      inputs.insert(input);
      EXPECT_TRUE(children.count(robot)) << op["name"] << ": no robot node " << robot;
      EXPECT_TRUE(children.count(input)) << op["name"] << ": no input node " << input;
    }
    for (const auto& c : children)
      EXPECT_TRUE(team.count(c) || inputs.count(c)) << op["name"] << ": node " << c << " is neither a robot nor an input";
  }
}

// ------------------------------------------------------------ the chair's page

namespace {
/// Chromium from $TEAMGRASP_CHROMIUM or the PATH ("" when absent).
std::string find_chromium() {
  if (const char* c = std::getenv("TEAMGRASP_CHROMIUM"); c && *c) return c;
  for (const char* name : {"chromium", "chromium-browser"}) {
    const auto r = shell(std::string("command -v ") + name);
    if (r.exit_code == 0 && !r.output.empty()) return r.output.substr(0, r.output.find('\n'));
  }
  return "";
}

/// Skips the test without Chromium, or fails it under CI=true.
#define REQUIRE_CHROMIUM(var)                                                                                  \
  const std::string var = find_chromium();                                                                    \
  if (var.empty()) {                                                                                          \
    if (under_ci()) FAIL() << "chromium is not installed, and CI=true requires the browser test (.ci/run installs it)"; \
    GTEST_SKIP() << "chromium is not installed: the viewer's browser test is skipped (apt-get install chromium)";     \
  }

struct Browsed {
  std::string dom, log, screenshot;
};

/// Opens file://PAGE#FRAGMENT in headless Chromium at 1024x768 (WebGL through ANGLE's SwiftShader, no host
/// resolves): the DOM after the page settled, Chromium's log (console messages included), a screenshot.
Browsed browse(const std::string& chromium, const std::string& page, const std::string& fragment, const std::string& dir) {
  Browsed b;
  b.screenshot = dir + "/shot" + std::to_string(std::hash<std::string>{}(fragment) % 10000) + ".png";
  const std::string dom = b.screenshot + ".dom.html", log = b.screenshot + ".log";
  const std::string cmd = "timeout 180 " + quote(chromium) +
                          " --headless --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader"
                          " --window-size=1024,768 --hide-scrollbars --no-first-run --disable-extensions"
                          " --host-resolver-rules='MAP * ~NOTFOUND'"
                          " --user-data-dir=" + quote(b.screenshot + ".profile") +
                          " --enable-logging=stderr --v=0 --virtual-time-budget=15000"
                          " --screenshot=" + quote(b.screenshot) + " --dump-dom " + quote("file://" + page + fragment) +
                          " > " + quote(dom) + " 2> " + quote(log);
  const int rc = std::system(cmd.c_str());
  b.dom = read_file(dom);
  b.log = read_file(log);
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << "chromium failed (" << rc << "):\n" << b.log;
  return b;
}

/// The page drew its first frame with no error, Chromium logged no console error, and the 3-D view
/// (left of the panel, below the panel button) of the screenshot is not blank.
void expect_drawn(const Browsed& b) {
  const std::size_t body = b.dom.find("<body");
  ASSERT_NE(body, std::string::npos) << b.dom.substr(0, 500) << "\n" << b.log;
  const std::string tag = b.dom.substr(body, b.dom.find('>', body) - body + 1);
  std::cout << "page status: " << tag << "\n";
  EXPECT_NE(tag.find("data-status=\"ready\""), std::string::npos) << tag << "\n" << b.log;
  EXPECT_EQ(tag.find("data-errors"), std::string::npos) << tag;

  // Chromium logs every console message as INFO:CONSOLE; none may be an error.
  std::istringstream lines(b.log);
  int console = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.find(":CONSOLE") == std::string::npos) continue;
    ++console;
    std::cout << "console: " << line << "\n";
    const std::string l = lower(line);
    EXPECT_TRUE(l.find("error") == std::string::npos && l.find("uncaught") == std::string::npos &&
                l.find("exception") == std::string::npos && l.find("failed") == std::string::npos)
        << line;
  }
  std::cout << "console messages: " << console << "\n";

  ASSERT_TRUE(fs::exists(b.screenshot)) << b.log;
  const auto stats = shell(quote(TEAMGRASP_NODE) + " " + quote(source_path("tests/viewer/png_stats.mjs")) + " " +
                           quote(b.screenshot) + " 0 48 600 768");
  ASSERT_EQ(stats.exit_code, 0) << stats.output;
  std::cout << "screenshot " << b.screenshot << ": " << stats.output;
  const json s = json::parse(stats.output);
  EXPECT_EQ(s["width"], 1024);
  EXPECT_EQ(s["height"], 768);
  EXPECT_GT(s["variance"].get<double>(), 100.0) << "the 3-D view looks blank";
  EXPECT_GT(s["colours"].get<int>(), 64) << "the 3-D view has too few colours";
  EXPECT_GT(s["saturated"].get<double>(), 0.005) << "nothing coloured (robot, part) in view";
}
}  // namespace

TEST(ChairView, WritesAPageThatHeadlessChromiumDraws) {
  REQUIRE_CHROMIUM(chromium);
  const std::string dir = make_temp_dir("view");
  const std::string page = dir + "/chair.html";
  const auto r = run_cli("view " + source_path(kChair) + " " + chair_plan() + " -o " + page);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote " + page), std::string::npos) << r.output;
  const std::string html = read_file(page);
  ASSERT_GT(html.size(), 100000u);
  // Nothing to fetch: no linked style sheet, no script or image by URL (Chromium resolves no host either).
  EXPECT_EQ(count(lower(html), "<link"), 0u);
  EXPECT_EQ(count(lower(html), "src=\""), 0u);

  const Browsed b = browse(chromium, page, "", dir);
  expect_drawn(b);
  EXPECT_NE(b.dom.find("<title>chair</title>"), std::string::npos);
  // The panel lists the operations, the first one's inputs and the team.
  for (const char* op : {"back_to_left_side", "seat_to_A1", "right_side_to_A2"}) EXPECT_NE(b.dom.find(op), std::string::npos) << op;
  for (const auto& in : read_json(chair_plan()).at("operations").at(0).at("inputs"))
    EXPECT_NE(b.dom.find("data-input=\"" + in.at("input").get<std::string>() + "\""), std::string::npos) << in.at("input");
  for (const auto& rb : read_json(chair_plan()).at("robots"))
    EXPECT_NE(b.dom.find(rb.at("name").get<std::string>()), std::string::npos) << rb.at("name");

  // All operations side by side.
  expect_drawn(browse(chromium, page, "#all", dir));
}

TEST(ChairView, PlaysTheTeamsMotions) {
  REQUIRE_CHROMIUM(chromium);
  const std::string dir = make_temp_dir("view-motion");
  const std::string motions = dir + "/motions.json", page = dir + "/chair.html";
  auto r = run_cli("motion " + source_path(kChair) + " " + chair_plan() + " -o " + motions);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_cli("view " + source_path(kChair) + " " + chair_plan() + " --motions " + motions + " -o " + page);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The motions' glTF node and the metadata the player reads.
  const std::string html = read_file(page);
  EXPECT_NE(html.find("\"makespan\""), std::string::npos);
  auto tag = [](const Browsed& b) {
    const std::size_t body = b.dom.find("<body");
    return body == std::string::npos ? std::string() : b.dom.substr(body, b.dom.find('>', body) - body + 1);
  };
  auto attr = [&](const Browsed& b, const std::string& name) {
    const std::string t = tag(b), key = name + "=\"";
    const std::size_t at = t.find(key);
    return at == std::string::npos ? -1.0 : std::atof(t.c_str() + at + key.size());
  };
  // Playing (20 times real time under Chromium's virtual clock): time goes on and the frames change.
  const Browsed play = browse(chromium, page, "#play&speed=20", dir);
  expect_drawn(play);
  EXPECT_GT(attr(play, "data-motion-time"), 1.0) << tag(play);
  // How many frames the virtual clock gets drawn depends on the machine's load; at least one changed.
  EXPECT_GE(attr(play, "data-motion-frames"), 2) << tag(play);
  EXPECT_GE(attr(play, "data-motion-changes"), 1) << tag(play);
  // Scrubbed to two times: the team stands elsewhere, and the pictures differ.
  const Browsed at0 = browse(chromium, page, "#motion&t=0", dir), at40 = browse(chromium, page, "#motion&t=40", dir);
  expect_drawn(at0);
  expect_drawn(at40);
  EXPECT_EQ(attr(at40, "data-motion-time"), 40.0) << tag(at40);
  EXPECT_NE(read_file(at0.screenshot), read_file(at40.screenshot));
}

TEST(ChairView, StepsThroughTheRegraspSetDowns) {
  REQUIRE_CHROMIUM(chromium);
  // Every transfer a regrasp: the chair has a feasible one (A2, set down once) at seed 1.
  const std::string dir = make_temp_dir("view");
  const std::string plan = dir + "/plan.json", page = dir + "/regrasps.html";
  const auto p = run_cli("plan " + teamgrasp::test::coarse_chair_cache() + " -o " + plan + " --algorithm all-regrasps --seed 1");
  ASSERT_EQ(p.exit_code, 0) << p.output;
  const auto r = run_cli("view " + source_path(kChair) + " " + plan + " -o " + page);
  ASSERT_EQ(r.exit_code, 0) << r.output;

  // The metadata's set-down frames are children of the embedded glb's "regrasps" node.
  const std::string html = read_file(page);
  const json meta = json::parse(script_text(html, "teamgrasp-metadata"));
  const json doc = glb_json(decode_base64(script_text(html, "teamgrasp-glb")));
  const json& roots = doc.at("scenes").at(doc.value("scene", 0)).at("nodes");
  ASSERT_FALSE(roots.empty());
  const json& last = doc.at("nodes").at(roots.back().get<std::size_t>());
  ASSERT_EQ(last.value("name", ""), "regrasps");
  std::set<std::string> frames;
  for (const auto& c : last.value("children", json::array())) frames.insert(doc["nodes"][c.get<std::size_t>()].value("name", ""));
  int feasible = -1, listed = 0;
  for (std::size_t k = 0; k < meta.at("regrasps").size(); ++k) {
    const json& rg = meta["regrasps"][k];
    for (const auto& n : rg.at("nodes")) {
      EXPECT_TRUE(frames.count(n.get<std::string>())) << n;
      ++listed;
    }
    if (rg.at("feasible").get<bool>() && !rg.at("nodes").empty() && feasible < 0) feasible = static_cast<int>(k);
  }
  EXPECT_EQ(listed, static_cast<int>(frames.size()));
  ASSERT_GE(feasible, 0) << "no feasible regrasp with set-down frames in\n" << meta.dump(1);

  const Browsed b = browse(chromium, page, "#regrasp=" + std::to_string(feasible + 1) + "&frame=1", dir);
  expect_drawn(b);
  EXPECT_NE(b.dom.find("Regrasp of " + meta["regrasps"][feasible]["assembly"].get<std::string>()), std::string::npos);
  EXPECT_NE(b.dom.find("1 / " + std::to_string(meta["regrasps"][feasible]["nodes"].size())), std::string::npos);
}

TEST(ChairView, RefusesToWriteOverItsInputs) {
  const std::string plan = chair_plan();
  const std::string before = read_file(plan);
  const auto r = run_cli("view " + source_path(kChair) + " " + plan + " -o " + plan);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(read_file(plan), before);
  const auto m = run_cli("view " + source_path(kChair) + " " + plan + " -o /nonexistent-folder/x.html");
  EXPECT_EQ(m.exit_code, 2) << m.output;
}

TEST(ChairView, APlanWithoutAnAssignmentIsNoSolution) {
  const std::string dir = make_temp_dir("view");
  json plan = read_json(chair_plan());
  json none = {{"format", plan["format"]}, {"version", plan["version"]}, {"cache", plan["cache"]},
               {"problem", plan["problem"]}, {"input_hash", plan["input_hash"]},
               {"hash_parameters", plan["hash_parameters"]}, {"algorithm", plan["algorithm"]},
               {"seed", plan["seed"]}, {"status", "infeasible"}, {"reason", "test"}, {"stats", plan["stats"]}};
  write_text(dir + "/none.json", none.dump(2));
  const auto r = run_cli("view " + source_path(kChair) + " " + dir + "/none.json -o " + dir + "/x.html");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no assignment"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/x.html"));
}

TEST(ChairView, HelpDescribesTheCommand) {
  const auto r = run_cli("view --help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* s : {"problem", "plan", "-o", "--title", "--package-path", "no network"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
}
