#pragma once
/// \file The hash of a problem's canonical inputs, stored in a cache's header
/// and in every plan: the problem (as canonical JSON, which holds every
/// type's count and payload), every type's robot description, every mesh and
/// OctoMap file they use, and a parameter string.
#include <cstdint>
#include <set>
#include <string>

#include "formats/cache.hpp"
#include "formats/problem.hpp"

namespace teamgrasp::formats {

std::uint64_t input_hash(const Problem& pb, const std::string& parameters);

/// The files besides the problem file that the problem reads: every type's
/// URDF and collision meshes, the part meshes and the OctoMap file.
std::set<std::string> input_files(const Problem& pb);
/// The bytes of an input file, whole ("" when it cannot be read: the problem
/// loader has read it already, so the hashes see what the problem saw).
std::string read_input_bytes(const std::string& path);

/// hex64 (formats/cache.hpp): the form caches and plans print hashes in.

}  // namespace teamgrasp::formats
