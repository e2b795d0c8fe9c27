#pragma once
/// \file validate's own computation of the grasp-wrench model (formats/README.md,
/// "Grasp wrench"): the pads' forces solved as a linear system (Eigen), the
/// torsional moments as an interval intersection. It shares no code with the
/// precompute's filter (precompute/wrench.hpp), only the model's definition.
#include <Eigen/Core>

#include "formats/pose.hpp"

namespace teamgrasp::validate {

struct WrenchVerdict {
  bool holds = false;
  double needed = 0;  ///< least squeeze per pad that holds (N; infinity when none)
  Eigen::Vector3d force = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();  ///< load in the tool frame
};

/// Holding `mass` kg with its centre of mass at `com_world` by a grasp whose
/// tool frame is at `tool_world`, jaw width `width`, friction `mu`, torsion
/// lever `e` (m), with `force` N per pad.
WrenchVerdict check_wrench(const formats::Pose& tool_world, double mass, const Eigen::Vector3d& com_world, double width,
                           double mu, double e, double force);

/// Whether the pads hold a load given in the tool frame (what the pads must supply).
bool pads_hold(const Eigen::Vector3d& force, const Eigen::Vector3d& torque, double width, double mu, double e, double squeeze);

}  // namespace teamgrasp::validate
