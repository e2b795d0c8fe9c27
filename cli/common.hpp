#pragma once
/// \file Internal helpers shared by the subcommands.
#include <cstdint>
#include <string>

#include "cli/terminal.hpp"
#include "formats/cache.hpp"
#include "formats/problem.hpp"

namespace teamgrasp::cli {

/// Hash of the canonical inputs: the problem (as canonical JSON, which holds
/// every type's count and payload), every type's robot description, every
/// mesh and OctoMap file they use, and `parameters`.
std::uint64_t input_hash(const formats::Problem& pb, const std::string& parameters);

/// Robots operation `op` needs (one per input) against the team: "" when the
/// team can staff it (a matching of its inputs to robots whose type may hold
/// them, payload), else a message naming the operation, the robots it needs
/// and those the team has.
std::string team_shortfall(const formats::Problem& pb, int op);
/// The team as text: "2 x youbot_long (payload 2.5 kg), 2 x youbot_std (...)".
std::string team_summary(const formats::Problem& pb);

/// Prints what loading repaired in the part meshes (Part::repairs), one
/// "teamgrasp: warning: PROBLEM: POINTER: ..." line each, on stderr.
void print_mesh_repairs(const formats::Problem& pb);
/// The robot loader's warnings (RobotModel::warnings: visual meshes drawn
/// with collision geometry instead), on stderr; print_mesh_repairs calls it.
void print_robot_warnings(const formats::Problem& pb);

using formats::hex64;  // formats/cache.hpp

}  // namespace teamgrasp::cli
