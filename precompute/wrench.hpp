#pragma once
/// \file The grasp-wrench model (formats/README.md, "Grasp wrench"): can a
/// parallel-jaw grasp that squeezes with a given force per pad hold the
/// gravity load of what it carries?
///
/// Two soft-finger contacts at the pads, at +-width/2 along the tool frame's
/// y axis (the jaw axis). The load (the gravity wrench of the held object
/// about the tool point, in the tool frame) is taken as follows: its force
/// along the jaw axis by the difference of the two normal forces (which sum
/// to twice the squeeze), its force across the jaw axis and its moments
/// about the two axes across it by the pads' tangential forces (a couple of
/// opposite tangential forces `width` apart), and its moment about the jaw
/// axis by the pads' torsional friction. Moments from the pressure
/// distribution over a pad are not modelled (conservative). Per pad, the
/// limit surface (|f_t| / (mu n))^2 + (m / (mu e n))^2 <= 1.
#include <Eigen/Core>
#include <limits>

#include "formats/pose.hpp"
#include "formats/problem.hpp"

namespace teamgrasp::precompute {

/// What the pads must supply, in the tool frame, about the tool point.
struct GraspLoad {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
};

inline constexpr double kGravity = 9.81;  ///< m/s^2, along world -z

/// The load of holding `mass` kg with its centre of mass at `com_world`, the
/// tool at `tool_world`.
GraspLoad gravity_load(const formats::Pose& tool_world, double mass, const Eigen::Vector3d& com_world);

/// Whether a squeeze of `force` N per pad holds the load with jaw width
/// `width`, friction `mu` and torsion lever `e` (m).
bool grasp_holds(const GraspLoad& load, double width, double mu, double e, double force);

/// The least squeeze per pad that holds the load (0 for no load; infinity
/// when no force does, e.g. mu = 0 with a load across the jaw axis).
double least_grip_force(const GraspLoad& load, double width, double mu, double e);

}  // namespace teamgrasp::precompute
