// Pictures of plans: the chair's pictures through the CLI (they decode, have
// the asked size and are not blank), pixel probes that land on the expected
// objects, identical bytes at 1 and 2 threads, the regrasp set-down frames of
// the tree example, and the robot loader's visual geometry.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "formats/error.hpp"
#include "formats/plan.hpp"
#include "formats/problem.hpp"
#include "precompute/chair_cache.hpp"
#include "render/gltf.hpp"
#include "render/raytrace.hpp"
#include "render/scene.hpp"
#include "testutil.hpp"

namespace fs = std::filesystem;
using namespace teamgrasp;

namespace {

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

double variance(const render::Image& img) {
  double sum = 0, sq = 0;
  const std::size_t n = img.rgb.size();
  for (auto v : img.rgb) {
    sum += v;
    sq += double(v) * v;
  }
  return sq / n - (sum / n) * (sum / n);
}

const std::string& chair_plan() {
  static const std::string path = [] {
    const std::string p = test::make_temp_dir("render") + "/plan.json";
    const auto r = test::run_cli("plan " + test::coarse_chair_cache() + " -o " + p + " --seed 1");
    if (r.exit_code != 0) ADD_FAILURE() << r.output;
    return p;
  }();
  return path;
}

formats::Problem load(const std::string& rel) {
  formats::LoadOptions lo;
  lo.visuals = true;
  return formats::load_problem(test::source_path(rel), lo);
}

}  // namespace

TEST(Render, ChairPicturesDecodeAtTheirSizeAndAreNotBlank) {
  const std::string dir = test::make_temp_dir("render") + "/pics";
  const auto r = test::run_cli("render " + test::source_path("examples/chair/problem.json") + " " + chair_plan() + " -o " +
                               dir + " --size 320x240");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> files = {"1_back_to_left_side.png", "2_seat_to_A1.png", "3_right_side_to_A2.png"};
  for (const auto& f : files) {
    const auto img = render::decode_png(read_bytes(dir + "/" + f));
    EXPECT_EQ(img.width, 320) << f;
    EXPECT_EQ(img.height, 240) << f;
    EXPECT_GT(variance(img), 200.0) << f;
  }
  const auto ov = render::decode_png(read_bytes(dir + "/overview.png"));
  EXPECT_GT(ov.width, 3 * 160);  // three tiles of half the size side by side
  EXPECT_GT(variance(ov), 200.0);
  // Nothing else: the chair's plan has no regrasp.
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ".png";
  EXPECT_EQ(n, 4);
}

// Titles come from the problem's /name, else from the file or folder name.
TEST(Render, TitleIsTheProblemsName) {
  auto pb = load("examples/chair/problem.json");
  const auto plan = formats::read_plan(chair_plan());
  pb.name = "the chair, by four youBots";
  EXPECT_EQ(render::build_scene(pb, plan).title, "the chair, by four youBots");
  pb.name.clear();
  EXPECT_EQ(render::build_scene(pb, plan).title, "chair") << "the folder of problem.json";
  EXPECT_EQ(load("examples/mesh_team/chair.json").name, "chair_mesh_team");
}

TEST(Render, ProbesLandOnGrippersPartsAndTheFloor) {
  const auto pb = load("examples/chair/problem.json");
  const auto plan = formats::read_plan(chair_plan());
  const auto scene = render::build_scene(pb, plan);
  ASSERT_EQ(scene.operations.size(), 3u);
  render::RenderOptions o;
  o.width = 400;
  o.height = 300;
  int grasps = 0, on_target = 0;
  for (std::size_t k = 0; k < plan.operations.size(); ++k) {
    const auto& po = plan.operations[k];
    int op = -1;
    for (std::size_t i = 0; i < pb.operations.size(); ++i)
      if (pb.operations[i].name == po.name) op = static_cast<int>(i);
    ASSERT_GE(op, 0);
    const render::Tracer tracer(scene, scene.operations[k]);
    for (const auto& in : po.inputs) {
      const auto& ops = pb.operations[op].inputs;
      const int a = static_cast<int>(std::find(ops.begin(), ops.end(), in.input) - ops.begin());
      // The grasp point in the world: the part's pose in the operation, then the grasp.
      formats::Pose part = formats::Pose::Identity();
      bool found = false;
      for (const auto& pp : pb.input_parts(op, a))
        if (pb.parts[pp.part].name == in.part) {
          part = pb.operations[op].pose * pp.pose;
          found = true;
        }
      ASSERT_TRUE(found) << in.part;
      const Eigen::Vector3d g = (part * in.grasp_pose).translation();
      const auto px = tracer.project(o, g);
      ASSERT_TRUE(px.has_value());
      ++grasps;
      const auto hit = tracer.probe(o, px->x(), px->y());
      ASSERT_TRUE(hit.hit) << po.name << "/" << in.input;
      EXPECT_TRUE(hit.role == render::Role::Robot || hit.role == render::Role::Part)
          << po.name << "/" << in.input << " hit " << render::to_string(hit.role);
      // Mostly this input's own gripper or part; another robot may stand in front.
      if ((hit.role == render::Role::Robot && hit.robot == in.robot) || (hit.role == render::Role::Part && hit.input == a))
        ++on_target;
    }
    // Floor points round the operation: where the probe sees the floor, it sees that very point.
    int floor_hits = 0, tried = 0;
    const Eigen::Vector3d c = pb.operations[op].pose.translation();
    for (int i = -4; i <= 4; ++i)
      for (int j = -4; j <= 4; ++j) {
        const Eigen::Vector3d p(c.x() + 0.3 * i, c.y() + 0.3 * j, 0.0);
        const auto px = tracer.project(o, p);
        if (!px || px->x() < 0 || px->y() < 0 || px->x() >= o.width || px->y() >= o.height) continue;
        ++tried;
        const auto hit = tracer.probe(o, px->x(), px->y());
        if (hit.hit && hit.role == render::Role::Floor) {
          ++floor_hits;
          EXPECT_LT((hit.point - p).norm(), 0.005) << "floor point " << p.transpose();
        }
      }
    EXPECT_GT(tried, 20);
    EXPECT_GT(floor_hits, tried / 3) << po.name;
  }
  EXPECT_EQ(grasps, 10);
  EXPECT_GE(on_target, grasps * 7 / 10);
}

TEST(Render, SameBytesAtOneAndTwoThreads) {
  const auto pb = load("examples/chair/problem.json");
  const auto plan = formats::read_plan(chair_plan());
  const auto scene = render::build_scene(pb, plan);
  render::RenderOptions o;
  o.width = 240;
  o.height = 180;
  for (const auto& v : scene.operations) {
    const render::Tracer tracer(scene, v);
    o.threads = 1;
    const auto a = render::encode_png(tracer.render(o));
    o.threads = 2;
    const auto b = render::encode_png(tracer.render(o));
    EXPECT_EQ(a, b) << v.name;
  }
  // And through the CLI, whole folders.
  const std::string d1 = test::make_temp_dir("render") + "/t1", d2 = test::make_temp_dir("render") + "/t2";
  const std::string args = "render " + test::source_path("examples/chair/problem.json") + " " + chair_plan() + " --size 200x150";
  ASSERT_EQ(test::run_cli(args + " -o " + d1 + " --threads 1").exit_code, 0);
  ASSERT_EQ(test::run_cli(args + " -o " + d2 + " --threads 2").exit_code, 0);
  for (const auto& e : fs::directory_iterator(d1))
    EXPECT_EQ(read_bytes(e.path().string()), read_bytes(d2 + "/" + e.path().filename().string())) << e.path();
}

TEST(Render, TreeRegraspHasItsSetDownFrame) {
  const std::string dir = test::make_temp_dir("render");
  const std::string problem = test::source_path("examples/tree/problem.json");
  auto r = test::run_cli("precompute " + problem + " -o " + dir + "/tree.tgc --resolution coarse --threads 2 --seed 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_cli("plan " + dir + "/tree.tgc -o " + dir + "/plan.json --seed 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto plan = formats::read_plan(dir + "/plan.json");
  ASSERT_EQ(plan.regrasps, 1);
  ASSERT_EQ(plan.regrasp_steps.size(), 1u);
  ASSERT_TRUE(plan.regrasp_steps[0].feasible);
  const auto pb = load("examples/tree/problem.json");
  const auto scene = render::build_scene(pb, plan);
  ASSERT_EQ(scene.regrasps.size(), plan.regrasp_steps[0].steps.size());
  ASSERT_FALSE(scene.regrasps.empty());
  // The set-down frame shows the assembly at its placement: a ray through
  // the projection of its centre hits a part.
  const auto& view = scene.regrasps[0];
  render::RenderOptions o;
  o.width = 320;
  o.height = 240;
  const render::Tracer tracer(scene, view);
  Eigen::AlignedBox3d parts;
  for (const auto& pm : render::flatten(view.root))
    if (pm.node->role == render::Role::Part)
      for (const auto& v : scene.meshes[pm.node->mesh].vertices) parts.extend(pm.transform * v.cast<double>());
  ASSERT_FALSE(parts.isEmpty());
  EXPECT_NEAR(parts.min().z(), 0.0, 1e-6);  // resting on the floor
  const auto px = tracer.project(o, parts.center());
  ASSERT_TRUE(px.has_value());
  const auto hit = tracer.probe(o, px->x(), px->y());
  EXPECT_TRUE(hit.hit && (hit.role == render::Role::Part || hit.role == render::Role::Robot));
  r = test::run_cli("render " + problem + " " + dir + "/plan.json -o " + dir + "/pics --size 200x150");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir + "/pics/regrasp_A_join_A_B_1.png")) << r.output;
}

TEST(Render, BadArgumentsAreInputErrors) {
  const std::string problem = test::source_path("examples/chair/problem.json");
  const std::string dir = test::make_temp_dir("render");
  for (const std::string& extra : {std::string("--size 0x10"), std::string("--size abc"), std::string("--camera 1,2,3"),
                                   std::string("--camera 1,1,1,1,1,1"), std::string("--operation nonsense")}) {
    const auto r = test::run_cli("render " + problem + " " + chair_plan() + " -o " + dir + "/x " + extra);
    EXPECT_EQ(r.exit_code, 2) << extra << "\n" << r.output;
  }
  // Plans that do not fit the problem, or hold numbers no picture can: exit 2 naming the plan and the pointer.
  struct Bad {
    const char* pointer;
    nlohmann::json value;
    const char* says;
  };
  for (const Bad& b : {Bad{"/operations/0/inputs/0/base/0", 1e300, "/operations/0/inputs/0/base/0"},
                       Bad{"/operations/1/inputs/2/robot_type", "nope", "robot type \"nope\""},
                       Bad{"/operations/0/name", "elsewhere", "operation \"elsewhere\""},
                       Bad{"/operations/2/inputs/0/input", "stool", "\"stool\" is not an input"},
                       Bad{"/operations/0/inputs/1/joints/arm_joint_2", -1e9, "arm_joint_2"}}) {
    auto j = test::read_json(chair_plan());
    j[nlohmann::json::json_pointer(b.pointer)] = b.value;
    const std::string bad = dir + "/bad_plan.json";
    test::write_text(bad, j.dump());
    for (const char* cmd : {"render", "export --gltf", "view"}) {
      const std::string out = std::string(cmd) == "render" ? " -o " + dir + "/p" : std::string(cmd) == "view" ? " -o " + dir + "/p.html" : " " + dir + "/p.glb";
      const auto r = test::run_cli(std::string(cmd) + " " + problem + " " + bad + out);
      EXPECT_EQ(r.exit_code, 2) << cmd << " " << b.pointer << "\n" << r.output;
      EXPECT_NE(r.output.find(b.says), std::string::npos) << cmd << " " << b.pointer << "\n" << r.output;
      EXPECT_NE(r.output.find("bad_plan.json"), std::string::npos) << r.output;
    }
  }
  // The output folder may not hold an input under an output's name.
  const auto r = test::run_cli("render " + problem + " /nonexistent/plan.json -o " + dir + "/y");
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

TEST(RobotVisuals, VisualsColoursAndFramesAreKept) {
  const std::string dir = test::make_temp_dir("visuals");
  // A visual mesh with a material of its own in the mesh file (OBJ + MTL),
  // placed off the link frame; a URDF material by reference; a link with
  // collision geometry only.
  test::write_text(dir + "/tri.mtl", "newmtl red\nKd 0.9 0.1 0.1\n");
  test::write_text(dir + "/tri.obj",
                   "mtllib tri.mtl\nusemtl red\nv 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  test::write_text(dir + "/r.urdf", R"(<robot name="r">
  <material name="blue"><color rgba="0 0 1 1"/></material>
  <link name="base"><visual><origin xyz="0 0 0.5"/><geometry><box size="1 1 1"/></geometry><material name="blue"/></visual>
    <collision><geometry><box size="1 1 1"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="l1"><visual><origin xyz="0.2 0 0" rpy="0 0 1.5707963"/><geometry><mesh filename="tri.obj" scale="2 2 2"/></geometry></visual>
    <collision><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="tip"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="tip"><collision><geometry><sphere radius="0.02"/></geometry></collision></link>
</robot>)");
  formats::RobotSpec spec;
  spec.urdf_path = dir + "/r.urdf";
  spec.base_link = "base";
  spec.arm_root = "base";
  spec.arm_tip = "tip";
  spec.base_height = 0.25;
  const auto plain = formats::load_robot(spec);
  for (const auto& l : plain.links) EXPECT_TRUE(l.visuals.empty()) << "visuals are loaded only on request";
  spec.load_visuals = true;
  const auto m = formats::load_robot(spec);
  const auto& base = m.links[m.find_link("base")];
  ASSERT_EQ(base.visuals.size(), 1u);
  EXPECT_TRUE(base.visuals[0].has_colour);
  EXPECT_NEAR(base.visuals[0].rgba[2], 1.0, 1e-12);
  EXPECT_NEAR(base.visuals[0].shape.pose.translation().z(), 0.75, 1e-12);  // 0.5 plus the base height
  const auto& l1 = m.links[m.find_link("l1")];
  ASSERT_EQ(l1.visuals.size(), 1u);
  const auto& vis = l1.visuals[0];
  ASSERT_EQ(vis.shape.kind, formats::Shape::Kind::Mesh);
  EXPECT_NEAR(vis.shape.pose.translation().x(), 0.2, 1e-12);
  EXPECT_TRUE(vis.has_colour) << "the OBJ's material colour";
  EXPECT_NEAR(vis.rgba[0], 0.9, 1e-6);
  EXPECT_NEAR(vis.rgba[1], 0.1, 1e-6);
  double hi = 0;
  for (const auto& v : vis.shape.mesh->vertices) hi = std::max(hi, v.maxCoeff());
  EXPECT_NEAR(hi, 0.2, 1e-6);  // scaled by 2
  EXPECT_TRUE(m.links[m.find_link("tip")].visuals.empty());
  // The scene uses visuals where a link has them and collisions where not.
  const std::string missing = dir + "/bad.urdf";
  test::write_text(missing, R"(<robot name="r"><link name="base"><visual><geometry><mesh filename="nope.stl"/></geometry></visual>
  <collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="t"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="t"/></robot>)");
  spec.urdf_path = missing;
  spec.arm_tip = "t";
  spec.base_height = 0;
  // A missing visual mesh: the link is drawn with its collision geometry, and the loader says so.
  const auto fb = formats::load_robot(spec);
  ASSERT_EQ(fb.warnings.size(), 1u);
  EXPECT_NE(fb.warnings[0].find("\"nope.stl\" not found; looked for " + dir + "/nope.stl"), std::string::npos) << fb.warnings[0];
  EXPECT_NE(fb.warnings[0].find("drawing the link's collision geometry instead"), std::string::npos) << fb.warnings[0];
  const auto& fbase = fb.links[fb.find_link("base")];
  ASSERT_EQ(fbase.visuals.size(), 1u);
  EXPECT_EQ(fbase.visuals[0].shape.kind, formats::Shape::Kind::Box);
  spec.load_visuals = false;
  EXPECT_NO_THROW(formats::load_robot(spec)) << "a missing visual mesh does not matter to planning";
}

TEST(Render, ObstacleBoxesAndOctoMapVoxelsAreDrawnAndExported) {
  const std::string dir = test::make_temp_dir("render-env");
  {
    octomap::OcTree tree(0.05);
    for (double z = 0.025; z < 0.5; z += 0.05) tree.updateNode(octomap::point3d(0.025, 1.525, z), true);
    tree.updateInnerOccupancy();
    ASSERT_TRUE(tree.writeBinary(dir + "/cell.bt"));
  }
  fs::create_directories(dir + "/robots/youbot");
  fs::create_directories(dir + "/chair");
  fs::copy_file(test::source_path("examples/robots/youbot/youbot.urdf"), dir + "/robots/youbot/youbot.urdf");
  auto doc = test::read_json(test::source_path("examples/chair/problem.json"));
  doc["environment"]["octomap"] = "../cell.bt";
  doc["environment"]["boxes"] = nlohmann::json::array({{{"size", {0.3, 0.3, 0.4}}, {"pose", {0.0, -1.5, 0.2, 0, 0, 0.3}}}});
  test::write_text(dir + "/chair/problem.json", doc.dump());
  formats::LoadOptions lo;
  lo.visuals = true;
  const auto pb = formats::load_problem(dir + "/chair/problem.json", lo);
  const auto plan = formats::read_plan(chair_plan());
  const auto scene = render::build_scene(pb, plan);
  int voxels = 0, boxes = 0;
  for (const auto& pm : render::flatten(scene.environment)) {
    voxels += pm.node->role == render::Role::Voxel;
    boxes += pm.node->role == render::Role::Obstacle;
  }
  EXPECT_EQ(voxels, 10);
  EXPECT_EQ(boxes, 1);
  render::RenderOptions o;
  o.width = 320;
  o.height = 240;
  o.camera = render::parse_camera("4,0,2.5,0,0,0.2");
  const render::Tracer tracer(scene, scene.operations[0]);
  auto probe_at = [&](const Eigen::Vector3d& p) {
    const auto px = tracer.project(o, p);
    EXPECT_TRUE(px.has_value());
    return px ? tracer.probe(o, px->x(), px->y()) : render::Probe{};
  };
  EXPECT_EQ(probe_at({0.0, -1.5, 0.4}).role, render::Role::Obstacle);   // the box's top face
  EXPECT_EQ(probe_at({0.025, 1.525, 0.5}).role, render::Role::Voxel);   // the top of the voxel column
  // The glTF scene holds them: its JSON chunk names the octomap node and ten voxels.
  const auto glb = render::export_glb(scene);
  ASSERT_GT(glb.size(), 20u);
  const std::uint32_t json_len = glb[12] | glb[13] << 8 | glb[14] << 16 | glb[15] << 24;
  const auto j = nlohmann::json::parse(std::string(glb.begin() + 20, glb.begin() + 20 + json_len));
  int named_voxels = 0;
  bool octomap_node = false;
  for (const auto& n : j["nodes"]) {
    const std::string name = n.value("name", "");
    named_voxels += name.rfind("voxel ", 0) == 0;
    octomap_node = octomap_node || name == "octomap";
  }
  EXPECT_TRUE(octomap_node);
  EXPECT_EQ(named_voxels, 10);
  EXPECT_EQ(j["scenes"][0]["nodes"].size(), 1u + scene.operations.size());  // environment + operations
}
