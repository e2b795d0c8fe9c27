#pragma once
/// \file The plan as a scene: every operation's robots posed at their base and
/// joint values (fingers at the grasp width), its parts at their operation
/// poses, the floor, obstacle boxes and OctoMap voxels, and one frame per
/// set-down of every regrasp. Meshes are stored once (one per link visual, per
/// part shape, one unit box) and instanced by the nodes, so that the ray
/// tracer (render/raytrace.hpp) and the glTF writer (render/gltf.hpp) read the
/// same data.
///
/// Plain data; a PlanScene is immutable after build_scene and safe to share.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "formats/motions.hpp"
#include "formats/plan.hpp"
#include "formats/pose.hpp"
#include "formats/problem.hpp"

namespace teamgrasp::render {

using formats::Pose;

/// Linear RGB, each in [0, 1].
struct Colour {
  float r = 0.8f, g = 0.8f, b = 0.8f;
};

/// A triangle mesh in its own frame (metres), outward-oriented, with one
/// normal per vertex (flat shading duplicates vertices at sharp edges).
struct Mesh {
  std::string name;
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3f> normals;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

struct Material {
  std::string name;
  Colour colour;
};

/// What a node stands for; the ray tracer's pixel probes report it.
enum class Role : std::uint8_t { Group, Floor, Obstacle, Voxel, Part, Robot };
const char* to_string(Role r);

/// A node of the scene tree, as in glTF: a transform relative to its parent,
/// at most one mesh with one material, children.
struct Node {
  std::string name;
  Pose pose = Pose::Identity();                 ///< in the parent's frame
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  ///< applied before pose (voxels, floor)
  int mesh = -1;                                ///< index into PlanScene::meshes, -1: none
  int material = -1;                            ///< index into PlanScene::materials
  Role role = Role::Group;
  int robot = -1;  ///< team-wide robot index (robot links and groups), else -1
  int input = -1;  ///< index of the operation input this belongs to, else -1
  std::vector<Node> children;
};

/// A text placed at a world point (pictures draw it at the point's projection).
struct Label {
  std::string text;
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();
  Colour colour;
};

/// One picture's worth: an operation, or one set-down of a regrasp.
struct View {
  std::string name;   ///< operation name, or "<assembly> regrasp k"
  std::string title;  ///< caption drawn on the picture
  Node root;          ///< the view's own nodes, world frame (environment excluded)
  std::vector<Label> labels;
  Eigen::AlignedBox3d focus;  ///< what the automatic camera frames
};

struct RobotInfo {
  int robot = -1;
  std::string name, type;
  Colour colour;  ///< the same in every picture
};

struct RegraspInfo {
  std::string assembly, from_operation, to_operation;
  bool feasible = false;
  std::vector<int> views;  ///< indices into PlanScene::regrasps, one per set-down
};

struct PlanScene {
  std::string title;  ///< the problem's name
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  Node environment;               ///< floor (when the problem has one), boxes, voxels
  std::vector<View> operations;   ///< in the plan's (execution) order
  std::vector<View> regrasps;     ///< set-down frames, regrasp by regrasp
  std::vector<RegraspInfo> regrasp_info;
  std::vector<RobotInfo> robots;  ///< the whole team
  /// With SceneOptions::motion_nodes: the nodes the viewer moves when it
  /// plays motions: "motion" with one child per robot (named after it; one
  /// child per link with geometry, named after the link, at the link's pose
  /// with the robot at the origin) and "motion parts" (one child per part,
  /// named after it, with its shapes). Empty otherwise.
  Node motion;
};

/// The colour of team-wide robot index i (a fixed palette, repeated past its end).
Colour robot_colour(int i);

/// Frames of a motions file for pictures: `frames` views evenly over the
/// moves of `transition` (every move when empty), each with every robot at its
/// state at that time (its segment's waypoints interpolated; at home before its
/// first move) and every part where `parts` (validate::replay_parts) puts it.
/// Named "t=12.3s", titled with the move under way (build_scene with
/// SceneOptions::motion_frames). build_scene throws formats::InputError for a
/// transition the file does not have.
struct MotionFrames {
  const formats::MotionsFile* motions = nullptr;
  const std::vector<std::vector<formats::MotionPartPose>>* parts = nullptr;
  std::string transition;
  int frames = 8;
};

struct SceneOptions {
  int cylinder_segments = 24;     ///< facets around a cylinder
  int max_voxels = 200000;        ///< OctoMap leaves kept (the lowest first past it)
  bool motion_nodes = false;      ///< also PlanScene::motion (the viewer's motion playback)
  /// Pictures of motions: the views are these frames instead of the
  /// operations (no regrasp frames).
  const MotionFrames* motion_frames = nullptr;
};

/// Builds the scene of a plan. Robots use their links' visual geometry
/// (collision geometry where a link has none). Throws formats::InputError for
/// a plan that does not fit the problem (unknown operation, robot type, joint)
/// or an OctoMap that cannot be read.
PlanScene build_scene(const formats::Problem& problem, const formats::PlanFile& plan,
                      const SceneOptions& options = {});


/// World transform of every meshed node under `root` (parent transforms and
/// scale applied), depth first, with the node.
struct PlacedMesh {
  const Node* node = nullptr;
  Eigen::Affine3d transform = Eigen::Affine3d::Identity();
};
std::vector<PlacedMesh> flatten(const Node& root);

}  // namespace teamgrasp::render
