#pragma once
/// \file Pairwise robot-robot collision tables: for two variables of one
/// operation, a packed bit matrix whose bit (i, j) is 1 exactly when the robot
/// at value i and the robot at value j do not collide (every box of one
/// against every box of the other, fingers included).
///
/// Broad phase: a whole-robot axis-aligned box per value, then a box per link
/// shape; narrow phase: the exact separating-axis test on the oriented boxes
/// (conservative for cylinders and meshes, see obb.hpp). Rows are built in
/// parallel with TBB; the result does not depend on the thread count.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "formats/robot_model.hpp"
#include "precompute/collision.hpp"
#include "precompute/pipeline.hpp"

namespace teamgrasp::precompute {

/// The placed collision boxes of every value of one variable, structure of
/// arrays, made once per variable.
struct ValueGeometry {
  std::size_t values = 0, boxes = 0;  ///< boxes per value
  static constexpr int kGroups = 3;   ///< base, distal arm, proximal arm
  std::size_t group_first[kGroups + 1] = {0, 0, 0, 0};  ///< box ranges of the groups
  std::size_t stride = 0;             ///< floats per value in `aabb`: 6 * (1 + kGroups + boxes)
  /// [value]: AABBs (lo x, y, z, hi x, y, z) of the whole robot, of each group
  /// (the boxes rigid with the base; the distal and the proximal half of the
  /// arm), then of each box in group order,
  /// contiguous so that one pair test touches few cache lines.
  std::vector<float> aabb;
  std::vector<Obb> obb;                   ///< [value][box], in the same box order
};

/// Places every value (base, joints, opening) and records its boxes, each
/// value with its own type's model (`values.type`; empty means type 0) and
/// joints at `stride` doubles per value. Every type shares one box layout:
/// each group is padded to the largest type's box count with empty boxes
/// (inverted AABBs: they overlap nothing, so they never collide).
ValueGeometry make_value_geometry(const std::vector<const formats::RobotModel*>& robots,
                                  const std::vector<const RobotShapes*>& shapes, const VariableValues& values,
                                  int stride, double margin);
/// One type (stride = robot.dof()).
ValueGeometry make_value_geometry(const formats::RobotModel& robot, const RobotShapes& shapes,
                                  const VariableValues& values, double margin);
/// Every type of the problem; shapes[t] = make_robot_shapes(pb.types[t].model).
ValueGeometry make_value_geometry(const formats::Problem& pb, const std::vector<RobotShapes>& shapes,
                                  const VariableValues& values, int stride, double margin);

struct PairCounters {
  std::uint64_t pairs = 0;          ///< value pairs tested
  std::uint64_t culled_robot = 0;   ///< decided free by the whole-robot boxes
  std::uint64_t narrow_tests = 0;   ///< oriented-box tests run
  std::uint64_t compatible = 0;     ///< pairs marked compatible
};

/// Whether the robots at value a of A and value b of B collide.
bool values_collide(const ValueGeometry& A, std::size_t a, const ValueGeometry& B, std::size_t b,
                    PairCounters* counters = nullptr);

/// A packed bit matrix and its transpose. Rows are `row_words` 64-bit words
/// long, a multiple of 8, so that every row starts on a 64-byte boundary.
struct PairTable {
  int operation = -1, var_a = -1, var_b = -1;  ///< problem variable indices
  std::uint32_t rows = 0, cols = 0;
  std::uint32_t row_words = 0, col_words = 0;  ///< words per row of ab, of ba
  std::vector<std::uint64_t> ab;  ///< rows x row_words
  std::vector<std::uint64_t> ba;  ///< cols x col_words (the transpose)
  std::uint64_t compatible = 0;
  PairCounters counters;
  double seconds = 0;

  bool bit(std::uint32_t i, std::uint32_t j) const { return (ab[i * row_words + j / 64] >> (j % 64)) & 1u; }
  bool bit_t(std::uint32_t j, std::uint32_t i) const { return (ba[j * col_words + i / 64] >> (i % 64)) & 1u; }
};

/// Words per row for `n` columns (rounded up to 8 words = 64 bytes).
std::uint32_t padded_words(std::uint32_t n);

/// Builds the table of two variables of one operation in parallel over row blocks.
PairTable build_pair_table(const ValueGeometry& A, const ValueGeometry& B, int operation, int var_a, int var_b);

/// Every table of the problem: each pair of variables of each operation, in
/// operation order, then (a, b) with a < b.
std::vector<PairTable> build_pair_tables(const formats::Problem& pb, const PrecomputeResult& res, double margin,
                                         const std::function<void(const std::string&)>& progress = {});

/// The tables build_pair_tables makes, in its order: (operation, var_a, var_b).
std::vector<std::array<int, 3>> pair_table_list(const formats::Problem& pb);
/// The tables of one operation (its variables' values in res), in that order;
/// shapes[t] = make_robot_shapes(pb.types[t].model).
std::vector<PairTable> build_operation_tables(const formats::Problem& pb, const PrecomputeResult& res,
                                              const std::vector<RobotShapes>& shapes, int operation, double margin,
                                              const std::function<void(const std::string&)>& progress = {});

}  // namespace teamgrasp::precompute
