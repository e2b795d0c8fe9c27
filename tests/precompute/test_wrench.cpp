// The grasp-wrench model (formats/README.md, "Grasp wrench"): the chair's
// screws cannot carry its sub-assemblies, closed forms for simple loads, zero
// friction and zero force, line against patch contacts, the precompute's
// filter against validate's independent computation and a brute-force check
// of the limit surface, and validate on a hand-edited plan.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "formats/problem.hpp"
#include "precompute/pipeline.hpp"
#include "precompute/wrench.hpp"
#include "testutil.hpp"
#include "validate/wrench.hpp"

using namespace teamgrasp;
using formats::Pose;
using Eigen::Vector3d;

namespace {

const formats::Problem& chair() {
  static const formats::Problem pb = formats::load_problem(test::source_path("examples/chair/problem.json"));
  return pb;
}

std::size_t variable(const formats::Problem& pb, const std::string& name) {
  for (std::size_t v = 0; v < pb.variables.size(); ++v)
    if (pb.variables[v].name == name) return v;
  throw std::runtime_error("no variable " + name);
}

// A grasp across a cylinder at its middle: the jaw along the part's x, the approach along its y.
precompute::Grasp across_cylinder(double radius) {
  precompute::Grasp g;
  Eigen::Matrix3d R;
  R.col(0) = Vector3d::UnitZ();
  R.col(1) = Vector3d::UnitX();
  R.col(2) = R.col(0).cross(R.col(1));
  g.pose.linear() = R;
  g.width = 2 * radius;
  return g;
}

// A brute-force check of the limit surface: the pads' tangential forces from
// the closed form of the two-contact statics, the split of the moment about
// the jaw axis searched on a grid.
bool brute_force_holds(const precompute::GraspLoad& L, double w, double mu, double e, double F) {
  const double n1 = F - 0.5 * L.force.y(), n2 = F + 0.5 * L.force.y();
  if (n1 < 0 || n2 < 0) return false;
  const double a1 = 0.5 * (L.force.x() - 2 * L.torque.z() / w), a2 = 0.5 * (L.force.x() + 2 * L.torque.z() / w);
  const double c1 = 0.5 * (L.force.z() + 2 * L.torque.x() / w), c2 = 0.5 * (L.force.z() - 2 * L.torque.x() / w);
  const double ty = L.torque.y();
  const int N = 20000;
  const double span = std::abs(ty) + 1e-9;
  for (int k = 0; k <= N; ++k) {
    const double m1 = -span + 2 * span * k / N, m2 = ty - m1;
    auto inside = [&](double a, double c, double m, double n) {
      if (n <= 0) return a == 0 && c == 0 && m == 0;
      const double u = std::hypot(a, c) / (mu * n), v = e > 0 ? m / (mu * e * n) : (m == 0 ? 0 : 1e300);
      return u * u + v * v <= 1;
    };
    if (inside(a1, c1, m1, n1) && inside(a2, c2, m2, n2)) return true;
  }
  return false;
}

}  // namespace

TEST(Wrench, AScrewCannotCarryTheChairsA2) {
  const auto& pb = chair();
  const double mu = pb.sampling.friction_coefficient;
  const auto pads = formats::measure_gripper(pb.robot);
  const int screw = pb.find_part("screw_2");
  const auto g = across_cylinder(0.005);
  const double need = precompute::needed_grip_force(pb, variable(pb, "right_side_to_A2/A2"), screw, g, pads, mu);
  EXPECT_GT(need, *pb.types[0].grip_force) << "a 10 mm screw holding the 1.87 kg A2";
  // The same screw alone (its own input) is light.
  const double alone = precompute::needed_grip_force(pb, variable(pb, "seat_to_A1/screw_2"), screw, g, pads, mu);
  EXPECT_LT(alone, 1.0);
}

TEST(Wrench, TheChairsLeastForcesAreBelowTheDeclaredForce) {
  const auto& pb = chair();
  precompute::PrecomputeOptions opt;
  opt.resolution = precompute::Resolution::Coarse;
  const auto res = precompute::run_grasp_stage(pb, opt);
  const auto need = precompute::least_grip_forces(pb, res);
  for (std::size_t v = 0; v < pb.variables.size(); ++v) {
    EXPECT_LE(need[v][0], *pb.types[0].grip_force) << pb.variables[v].name;
    EXPECT_GT(need[v][0], 0) << pb.variables[v].name;
  }
  // The seat (1.2 kg, 60 mm thick) needs far more than a screw.
  EXPECT_GT(need[variable(pb, "seat_to_A1/seat")][0], 20 * need[variable(pb, "seat_to_A1/screw_2")][0]);
}

TEST(Wrench, ClosedFormsZeroFrictionAndZeroForce) {
  const double mu = 0.5, e = 0.005, w = 0.03;
  // A load along the approach axis through the tool point: each pad takes half by friction.
  precompute::GraspLoad along;
  along.force = Vector3d(0, 0, 10);
  EXPECT_NEAR(precompute::least_grip_force(along, w, mu, e), 10.0 / (2 * mu), 1e-6);
  // Along the jaw axis: the normal forces take it, friction is not needed.
  precompute::GraspLoad jaw;
  jaw.force = Vector3d(0, 8, 0);
  EXPECT_NEAR(precompute::least_grip_force(jaw, w, 0.0, e), 4.0, 1e-6);
  EXPECT_TRUE(precompute::grasp_holds(jaw, w, 0.0, e, 4.0 + 1e-6));
  // Zero friction and a load across the jaw: no force holds it.
  EXPECT_TRUE(std::isinf(precompute::least_grip_force(along, w, 0.0, e)));
  // Zero force holds only no load.
  EXPECT_FALSE(precompute::grasp_holds(along, w, mu, e, 0.0));
  EXPECT_TRUE(precompute::grasp_holds(precompute::GraspLoad{}, w, mu, e, 0.0));
  // A moment about the jaw axis alone: torsion at both pads, 2 mu e F.
  precompute::GraspLoad twist;
  twist.torque = Vector3d(0, 0.1, 0);
  EXPECT_NEAR(precompute::least_grip_force(twist, w, mu, e), 0.1 / (2 * mu * e), 1e-6);
  // A moment across the jaw: a couple of tangential forces w apart.
  precompute::GraspLoad tilt;
  tilt.torque = Vector3d(0.3, 0, 0);
  EXPECT_NEAR(precompute::least_grip_force(tilt, w, mu, e), 0.3 / w / mu, 1e-6);
}

TEST(Wrench, ALineContactOnACylinderAgainstAPadPatch) {
  const auto& pb = chair();
  const auto pads = formats::measure_gripper(pb.robot);
  ASSERT_TRUE(pads.measured);
  // The chair's pads: 20 mm across (tool x), 40 mm along the approach.
  const double patch = 2.0 / 3.0 * 0.5 * std::min(pads.pad_x_hi - pads.pad_x_lo, pads.pad_z_hi - pads.pad_z_lo);
  EXPECT_NEAR(patch, 2.0 / 3.0 * 0.01, 1e-6);
  const formats::Part& screw = pb.parts[pb.find_part("screw_1")];
  const auto g = across_cylinder(0.005);
  // The screw's axis runs along the tool's x: the pad's 20 mm chord, within the 50 mm screw.
  const double line = formats::torsion_lever(screw, g.pose, g.width, pads);
  EXPECT_NEAR(line, 0.02 / 4, 1e-6);
  const formats::Part& back = pb.parts[pb.find_part("back")];
  precompute::Grasp on_face;  // across the back's 20 mm thickness (its x)
  on_face.pose.linear() = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()).toRotationMatrix();
  on_face.width = 0.02;
  EXPECT_NEAR(formats::torsion_lever(back, on_face.pose, on_face.width, pads), patch, 1e-9);
  // The same twist needs force in inverse proportion to the lever.
  precompute::GraspLoad twist;
  twist.torque = Vector3d(0, 0.05, 0);
  const double f_line = precompute::least_grip_force(twist, 0.01, 0.5, line);
  const double f_patch = precompute::least_grip_force(twist, 0.02, 0.5, patch);
  EXPECT_NEAR(f_line / f_patch, patch / line, 1e-6);
}

// The precompute's filter against validate's independent computation and a
// brute-force search of the limit surface, on 10,000 random grasps and loads.
TEST(Wrench, FilterAgreesWithIndependentComputations) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  std::size_t held = 0, dropped = 0, skipped = 0, disagree_validate = 0, disagree_brute = 0;
  for (int n = 0; n < 10000; ++n) {
    // A random grasp of a random load: mass, centre of mass within 0.3 m, tool turned anyhow.
    const double mass = 0.05 + 2 * (U(rng) + 1);
    Pose tool = Pose::Identity();
    tool.linear() = Eigen::Quaterniond(U(rng), U(rng), U(rng), U(rng)).normalized().toRotationMatrix();
    tool.translation() = Vector3d(U(rng), U(rng), 0.5 + 0.3 * U(rng));
    const Vector3d com = tool.translation() + 0.3 * Vector3d(U(rng), U(rng), U(rng)) * std::abs(U(rng));
    const double w = 0.005 + 0.03 * (U(rng) + 1), mu = n % 50 == 0 ? 0.0 : 0.05 + 0.5 * (U(rng) + 1);
    const double e = 0.001 + 0.01 * (U(rng) + 1), F = 100 * (U(rng) + 1);
    const auto L = precompute::gravity_load(tool, mass, com);
    const double star = precompute::least_grip_force(L, w, mu, e);
    if (std::isfinite(star) && std::abs(F - star) < 1e-2 * (1 + star)) {
      ++skipped;  // within 1 % of the boundary: rounding decides
      continue;
    }
    const bool ours = precompute::grasp_holds(L, w, mu, e, F);
    EXPECT_EQ(ours, std::isfinite(star) && F >= star);
    const auto v = validate::check_wrench(tool, mass, com, w, mu, e, F);
    disagree_validate += v.holds != ours;
    EXPECT_NEAR((v.force - L.force).norm(), 0, 1e-9);
    disagree_brute += brute_force_holds(L, w, mu, e, F) != ours;
    held += ours;
    dropped += !ours;
  }
  EXPECT_EQ(disagree_validate, 0u);
  EXPECT_EQ(disagree_brute, 0u);
  EXPECT_GT(held, 1000u);
  EXPECT_GT(dropped, 1000u);
  std::printf("wrench filter, 10000 random grasps: %zu hold, %zu do not, %zu within 1 %% of the boundary skipped\n", held,
              dropped, skipped);
}

// A hand-edited chair plan whose carrier holds A2 by screw_2 (grasp and
// width of the screw's own input): validate names the wrench.
TEST(Wrench, ValidateRejectsAPlanThatCarriesA2ByAScrew) {
  const std::string dir = test::make_temp_dir("wrench_plan");
  const std::string problem = test::source_path("examples/chair/problem.json");
  ASSERT_EQ(test::run_cli("precompute " + problem + " -o " + dir + "/c.tgc --resolution coarse").exit_code, 0);
  ASSERT_EQ(test::run_cli("plan " + dir + "/c.tgc -o " + dir + "/p.json --algorithm exact").exit_code, 0);
  auto j = test::read_json(dir + "/p.json");
  // With the declared force the optimum carries no assembly by a screw.
  ASSERT_EQ(j["status"], "optimal");
  for (const auto& t : j["transfers"])
    EXPECT_NE(t["part"].get<std::string>().rfind("screw", 0), 0u) << t.dump();
  nlohmann::json screw;
  for (const auto& op : j["operations"])
    for (const auto& in : op["inputs"])
      if (in["variable"] == "seat_to_A1/screw_2") screw = in;
  ASSERT_FALSE(screw.is_null());
  bool edited = false;
  for (auto& op : j["operations"])
    for (auto& in : op["inputs"])
      if (in["variable"] == "right_side_to_A2/A2") {
        in["part"] = "screw_2";
        in["grasp_pose"] = screw["grasp_pose"];
        in["width"] = screw["width"];
        in["opening"] = screw["opening"];
        edited = true;
      }
  ASSERT_TRUE(edited);
  test::write_text(dir + "/screw.json", j.dump(2));
  const auto va = test::run_cli("validate " + problem + " " + dir + "/screw.json");
  EXPECT_NE(va.exit_code, 0);
  EXPECT_NE(va.output.find("right_side_to_A2/A2: the grasp on \"screw_2\" cannot hold its"), std::string::npos) << va.output;
  EXPECT_NE(va.output.find("N per pad (margin -"), std::string::npos) << va.output;
  // The plan as made holds.
  EXPECT_EQ(test::run_cli("validate " + problem + " " + dir + "/p.json").exit_code, 0);
}
