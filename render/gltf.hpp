#pragma once
/// \file The plan as one glTF 2.0 binary file (.glb) and the viewer's metadata.
///
/// Scene nodes, in this order: "environment" (floor, boxes, voxels), one node
/// per operation named after it (children: one node per robot, named after the
/// plan's robot, with one child per link; one node per input, named after it,
/// with one child per part shape), then "regrasps" (one child per set-down
/// frame) when the plan has regrasps, then "motion" when the scene has motion
/// nodes (render/scene.hpp). Meshes are stored once and instanced.
/// glTF is +Y up: each root node carries a -90 degree turn about x, so the
/// plan's +Z up world stands upright in any viewer (node poses below the roots
/// are in the plan's frame).
#include <cstdint>
#include <string>
#include <vector>

#include "formats/motions.hpp"
#include "render/scene.hpp"

namespace teamgrasp::render {

/// What the viewer needs to play motions: the problem (its robot types'
/// joint trees), the motions file and, per segment, where the parts are
/// (validate::replay_parts).
struct MotionView {
  const formats::Problem* problem = nullptr;
  const formats::MotionsFile* motions = nullptr;
  const std::vector<std::vector<formats::MotionPartPose>>* parts = nullptr;
};

/// The scene as .glb bytes (JSON chunk + BIN chunk, little-endian).
std::vector<std::uint8_t> export_glb(const PlanScene& scene);

/// What the viewer page lists beside the 3-D view, as JSON text:
/// { "title", "up": "y", "robots": [{robot, name, type, colour: [r,g,b] (linear, as the glTF materials)}],
///   "operations": [{name, node, inputs: [{input, part, robot, robot_name, robot_type,
///                   base: [x,y,yaw], opening, joints: [[name, value]...], carried_in}],
///                   carrying: [{robot_name, assembly, to_operation}]}],
///   "regrasps": [{assembly, from_operation, to_operation, feasible, nodes: [node names]}],
///   "regrasp_count", "status" }
/// `node` is the index of the operation's node among the glTF scene's root nodes.
/// With motions (`motion` not null), also "motion": {makespan, status,
/// types: [{name, links, joints: [{name, type, parent, child, origin (4x4,
/// column-major), axis, lower, upper}], arm, fingers, opening_min, tip,
/// tool_frame}], robots: [{name, type, home: [x, y, yaw, joints..., opening]}],
/// segments: [{robot, kind, transition, from, to, carries, t0, t1, waypoints:
/// [[t, x, y, yaw, joints..., opening]], parts: [[part, "world"|"tool", 4x4]]}]},
/// which the page plays on the scene's "motion" nodes (viewer/README.md).
std::string viewer_metadata(const formats::PlanFile& plan, const PlanScene& scene, const MotionView* motion = nullptr);

}  // namespace teamgrasp::render
