#pragma once
/// \file Input files and the limits on what they may hold (formats/README.md,
/// "Limits"). Every input file (problem, URDF, mesh, OctoMap, plan) is checked
/// with one helper before it is read: a path that is missing, a directory, a
/// device, a FIFO, unreadable or over the size limit of its kind is named as
/// such (InputError, exit 2), and reading never takes more than that limit.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace teamgrasp::formats {

/// The documented limits (formats/README.md, "Limits"). One place, so that the
/// loaders, the messages and the README agree.
namespace limits {
// File sizes, bytes.
inline constexpr std::uint64_t kProblemFileBytes = 16ull << 20;   ///< problem JSON: 16 MiB
inline constexpr std::uint64_t kUrdfFileBytes = 16ull << 20;      ///< URDF: 16 MiB
inline constexpr std::uint64_t kMeshFileBytes = 256ull << 20;     ///< mesh (STL, OBJ, ...): 256 MiB
inline constexpr std::uint64_t kOctomapFileBytes = 256ull << 20;  ///< OctoMap .bt/.ot: 256 MiB
inline constexpr std::uint64_t kPlanFileBytes = 256ull << 20;     ///< plan JSON: 256 MiB
// Structure.
inline constexpr std::size_t kJsonDepth = 64;          ///< nesting of arrays and objects
inline constexpr std::size_t kJsonArray = 100000;      ///< elements of one array (problem file)
inline constexpr std::size_t kPlanJsonArray = 1000000; ///< elements of one array (plan file)
inline constexpr std::size_t kJsonObjectKeys = 10000;  ///< members of one object
inline constexpr std::size_t kXmlDepth = 64;           ///< nesting of URDF elements
// Counts.
inline constexpr std::size_t kPictures = 1000;  ///< pictures of one `render` (operations, overview, regrasp set-downs)
inline constexpr std::size_t kParts = 10000;
inline constexpr std::size_t kOperations = 5000;
inline constexpr std::size_t kInputsPerOperation = 1000;
inline constexpr std::size_t kShapesPerPart = 1000;
inline constexpr std::size_t kShapes = 100000;         ///< shapes of all parts together
inline constexpr std::size_t kEnvironmentBoxes = 10000;
inline constexpr std::size_t kNames = 64;              ///< finger joints, package_path entries
inline constexpr std::size_t kNameBytes = 4096;        ///< bytes of one name
inline constexpr std::size_t kUrdfLinks = 1000;        ///< links (and joints) below the base link
inline constexpr std::size_t kArmJoints = 16;          ///< movable joints of one arm chain (precompute::ArmConfig's size)
inline constexpr std::size_t kUrdfShapesPerLink = 1000;
inline constexpr std::size_t kUrdfShapes = 10000;     ///< collisions and visuals of one robot
inline constexpr std::size_t kMeshTriangles = 2000000; ///< triangles of one mesh file
// Numbers.
inline constexpr double kMaxCoordinate = 1e4;   ///< m: any position (poses, mesh vertices, URDF origins)
inline constexpr double kMaxAngle = 1e3;        ///< rad: any angle of a pose, any joint limit
inline constexpr double kMinPartSize = 1e-4;    ///< m: part boxes, radii, lengths
inline constexpr double kMaxPartSize = 10;      ///< m
inline constexpr double kMaxObstacleSize = 1e3; ///< m: environment boxes
inline constexpr double kMaxRobotShapeSize = 100; ///< m: URDF boxes, radii, lengths
inline constexpr double kMaxScale = 1e3;        ///< mesh scale factors, (0, 1e3]
inline constexpr double kMaxMass = 1e6;         ///< kg: masses and payloads
inline constexpr double kMaxGripForce = 1e5;    ///< N: a gripper's squeeze per pad
inline constexpr double kMaxOpening = 10;       ///< m: gripper opening
inline constexpr double kMaxFriction = 10;
// Sampling.
inline constexpr double kMinGraspSpacing = 1e-3, kMaxGraspSpacing = 1;  ///< m
inline constexpr double kMinBaseSpacing = 5e-3, kMaxBaseSpacing = 1;    ///< m
inline constexpr double kMinAngleStepDeg = 1, kMaxAngleStepDeg = 360;   ///< deg
inline constexpr double kSurfaceSamplesPerPart = 1e6;  ///< estimated area / grasp_spacing^2
inline constexpr double kSurfaceSamples = 1e7;         ///< the same, all parts together
// Voxels of the environment map that precompute fills (floor, boxes, OctoMap).
inline constexpr double kEnvironmentVoxels = 2e7;
inline constexpr int kOctomapDepth = 16;
inline constexpr double kMinOctomapResolution = 1e-3, kMaxOctomapResolution = 10;  ///< m
}  // namespace limits

/// Why `path` cannot be read as an input file of at most `max_bytes` bytes
/// ("does not exist", "is a directory, not a file", "is a character device (such
/// as /dev/zero), not a file", "cannot be read: Permission denied", "is 300000000
/// bytes, over the limit of 268435456 bytes (256 MiB) for ..."); nullopt when
/// it can. `what` names the kind for the size message ("a robot description").
std::optional<std::string> input_file_problem(const std::string& path, std::uint64_t max_bytes,
                                              const std::string& what);

/// Throws InputError(path, "", "cannot read WHAT: REASON") unless the file can be read.
void check_input_file(const std::string& path, const std::string& what, std::uint64_t max_bytes);

/// What an existing path that is not a regular file is ("is a character
/// device (such as /dev/zero or /dev/null), not a file", a FIFO, a socket, a
/// directory), following symbolic links; empty for a regular file or a path
/// that does not exist.
std::string not_a_regular_file(const std::string& path);

/// Checks the file as above and reads it whole, never more than max_bytes
/// (a file that grows while it is read is refused the same way).
std::string read_input_file(const std::string& path, const std::string& what, std::uint64_t max_bytes);

/// Offset of the first byte of `text` that is not valid UTF-8, nullopt when all are.
std::optional<std::size_t> invalid_utf8_offset(const std::string& text);

/// "line L, column C" of a byte offset.
std::string line_column(const std::string& text, std::size_t offset);

/// The string with every byte that is not printable ASCII written as \xNN, for messages.
std::string printable(const std::string& s, std::size_t max_bytes = 200);

/// Checks an OctoMap file structurally (header, resolution, every node of the
/// tree present, depth, node count, nothing after it) without OctoMap; throws
/// InputError naming the file (and `pointer` of `problem_file` when given).
void check_octomap_file(const std::string& path);

}  // namespace teamgrasp::formats
