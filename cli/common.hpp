#pragma once
/// \file Internal helpers shared by the subcommands.
#include <cstdint>
#include <string>

#include "formats/problem.hpp"

namespace teamgrasp::cli {

/// Hash of the canonical inputs: the problem (as canonical JSON), the robot
/// description, every mesh and OctoMap file it uses, and `parameters`.
std::uint64_t input_hash(const formats::Problem& pb, const std::string& parameters);

/// Whether stderr is a terminal (progress displays only then).
bool stderr_is_tty();

/// "0x%016x".
std::string hex64(std::uint64_t v);

}  // namespace teamgrasp::cli
