#pragma once
/// \file The problem: a team of mobile manipulators of one or more types, the parts, the
/// sequence of assembly operations and the environment, loaded from the JSON
/// format documented in formats/README.md and fully validated.
///
/// A Problem is immutable after loading and safe to share between threads.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "formats/geometry.hpp"
#include "formats/pose.hpp"
#include "formats/robot_model.hpp"

namespace teamgrasp::formats {

/// A rigid part: one or more shapes in the part frame.
struct Part {
  std::string name;
  std::vector<Shape> shapes;
  std::optional<double> mass;  ///< kg, when given
  /// Centre of mass in the part frame: /parts/i/center_of_mass, or the
  /// volume-weighted centroid of its shapes at uniform density (overlaps
  /// counted twice; formats/README.md, "Grasp wrench").
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();
  bool center_of_mass_given = false;
  /// What loading did to its mesh, one line each ("/parts/0/mesh: mesh \"x.obj\":
  /// repaired: merged 4 duplicate vertices"); `teamgrasp check` and
  /// `precompute` print them as warnings.
  std::vector<std::string> repairs;
  bool convex_hull = false;  ///< its mesh was replaced by its convex hull (use_convex_hull)
};

/// One assembly operation o = (A_in, a_out, p).
struct Operation {
  std::string name;
  Pose pose = Pose::Identity();     ///< world pose of the output assembly frame
  std::vector<std::string> inputs;  ///< names: parts or outputs of earlier operations
  std::string output;               ///< name of the produced assembly
  std::vector<Pose> input_poses;    ///< per input: its frame in the output frame
  std::vector<int> input_part;      ///< per input: part index, or -1
  std::vector<int> input_operation; ///< per input: producing operation, or -1
};

/// The static environment.
struct Environment {
  bool floor = true;             ///< the plane z = 0, occupied below
  std::vector<Shape> boxes;      ///< obstacles in the world frame
  std::string octomap_path;      ///< resolved path of a .bt/.ot file, or ""
};

/// Discretisation parameters for the offline stage.
struct Sampling {
  double grasp_spacing = 0.01;       ///< m between surface samples
  double approach_step_deg = 15;     ///< deg between approach directions about the jaw axis
  double base_spacing = 0.05;        ///< m between candidate base positions
  double base_yaw_step_deg = 10;     ///< deg between candidate base headings
  double friction_coefficient = 0.5; ///< Coulomb friction at the finger pads
};

/// A CSP variable ^o x^a: the grasp of input `input` of operation `operation`.
struct Variable {
  int operation = -1;
  int input = -1;
  std::string name;  ///< "operation/input"
};

/// A possible transfer: the output of `producer` is input `consumer_input`
/// of operation `consumer`, so a robot of the producer may keep its grasp.
struct Transfer {
  int producer = -1;
  int consumer = -1;
  int consumer_input = -1;
};

/// A part placed in an assembly frame.
struct PlacedPart {
  int part = -1;
  Pose pose = Pose::Identity();
};

/// One kind of robot in the team: `count` identical robots of one model.
/// Types are in file order; robot j of type t has the team-wide index
/// first_index + j (the sum of the counts of the types before t, plus j).
struct RobotType {
  std::string name;               ///< unique among types
  RobotModel model;
  int count = 1;                  ///< 1..64; the whole team is at most 64
  std::optional<double> payload;  ///< kg; none = unlimited
  /// /robots/gripper/force: the squeeze per pad (N; the two pads' normal
  /// forces sum to twice it). Absent or null: no grasp-wrench check for this type.
  std::optional<double> grip_force;
  bool force_declared = false;    ///< the key is present (null counts: "no wrench check", said plainly)
  int first_index = 0;            ///< team-wide index of its first robot
  /// /robots/home: each robot's home base pose [x, y, yaw] for the motion
  /// stage (one per robot); empty: derived (formats/README.md, "Motions file").
  std::vector<std::array<double, 3>> home;
  std::string pointer;            ///< JSON pointer of its definition ("/robots" or "/robots/1")
};

/// Surface area of a part's shapes (m^2; overlaps counted twice): what the
/// grasp sampling covers at /sampling/grasp_spacing.
double surface_area(const Part& part);

struct Problem {
  std::string path;  ///< the problem file as given
  std::string name;  ///< /name, or empty (titles of pictures and pages)
  std::string units = "m";
  std::vector<RobotType> types;   ///< at least one, in file order
  RobotModel robot;               ///< = types[0].model (for single-type code)
  int robot_count = 0;            ///< the whole team (sum of the counts)
  std::vector<Part> parts;
  std::vector<Operation> operations;
  Environment environment;
  Sampling sampling;
  std::vector<Variable> variables;  ///< one per operation input, in file order
  std::vector<Transfer> transfers;  ///< one per consumed output, in producer order

  int find_part(const std::string& name) const;
  /// The parts of input `input` of operation `op`, placed in op's output frame.
  std::vector<PlacedPart> input_parts(int op, int input) const;
  /// The parts of the output of `op`, placed in its output frame.
  std::vector<PlacedPart> output_parts(int op) const;
  /// Mass (kg) of input `input` of operation `op`: the sum of its parts'
  /// masses (a part without a mass counts 0; when any type has a payload the
  /// loader requires every part's mass).
  double input_mass(int op, int input) const;
  /// Centre of mass (in op's output frame) of input `input` of operation
  /// `op`: the mass-weighted mean of its parts' centres (parts without a mass
  /// count 0; when every part is massless, the plain mean).
  Eigen::Vector3d input_center_of_mass(int op, int input) const;
  /// Mass and centre of mass (op's output frame) of the output of `op`.
  double output_mass(int op) const;
  Eigen::Vector3d output_center_of_mass(int op) const;
  /// Whether robots of type `type` may hold input `input` of `op`: true when
  /// the type has no payload, else input_mass <= payload.
  bool type_can_hold(int type, int op, int input) const;
  /// Index of the type with that name, -1 when absent.
  int find_type(const std::string& name) const;
};

struct LoadOptions {
  /// Extra directories searched for package:// URIs (before TEAMGRASP_PACKAGE_PATH).
  std::vector<std::string> package_path;
  /// Load the robots' <visual> geometry too (render, export --gltf, view).
  bool visuals = false;
};

/// The torsion lever e (m) of a grasp's pad contacts (formats/README.md,
/// "Grasp wrench"): L/4 for a line contact of length L when both contacts lie
/// on the side of one of the part's cylinders with the jaw across its axis (L:
/// the pad's chord along the axis, within the cylinder), else 2a/3 for a pad
/// patch of radius a (half the smaller side of the pads' inner faces, from
/// measure_gripper; 5 mm when the gripper cannot be measured).
double torsion_lever(const Part& part, const Pose& grasp_in_part, double width, const GripperMeasure& pads);

/// Loads and validates a problem file; relative paths inside it are relative
/// to its folder. Throws InputError naming the file, the JSON pointer and the
/// value for every error.
Problem load_problem(const std::string& path, const LoadOptions& options = {});

}  // namespace teamgrasp::formats
