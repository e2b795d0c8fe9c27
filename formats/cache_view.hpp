#pragma once
/// \file One typed, checked view of a cache: made once from an open reader,
/// with every structural check done there (CacheReader::validate and the
/// checks across sections below), then read through typed accessors. Every
/// consumer in the repo (the planner's CSP, the plan file, the regrasp
/// sequences, the obstacle masks, `precompute --reuse`, `inspect --verify`)
/// reads a cache through it instead of decoding sections by hand.
///
/// Standard library only (part of teamgrasp_cache). The view points into the
/// reader's memory: the reader must outlive it. Immutable, thread-safe.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "formats/cache.hpp"
#include "formats/cell_geometry.hpp"

namespace teamgrasp::formats {

class CacheView {
 public:
  /// Checks the reader (validate() unless done) and that the sections a plan
  /// needs are there and agree: meta, names, operations, variables, the grasp
  /// and value arrays, the pair tables (one per pair of variables of an
  /// operation), the team and the joint stride. Throws CacheError naming the
  /// file and what is wrong.
  explicit CacheView(const CacheReader& r);

  const CacheReader& reader() const { return *r_; }
  const std::string& path() const { return r_->path(); }
  const cache::Names& names() const { return names_; }

  /// A robot type: `count` robots, team-wide indices first_index ..; `dof`
  /// arm joints (names().joints[t]).
  struct Type {
    std::string name;
    int count = 1, first_index = 0;
    std::uint32_t dof = 0;
  };
  const std::vector<Type>& team() const { return team_; }
  /// Joints per value in value_joints (the largest dof over the types).
  std::uint32_t joint_stride() const { return stride_; }

  std::span<const cache::OperationRecord> operations() const { return ops_; }
  std::span<const cache::VariableRecord> variables() const { return vars_; }

  // Grasps, by global id.
  std::uint64_t grasp_count() const { return grasp_part_.size(); }
  std::uint32_t grasp_part(std::uint64_t g) const { return grasp_part_[g]; }
  std::uint32_t grasp_type(std::uint64_t g) const { return grasp_type_.empty() ? 0 : grasp_type_[g]; }
  const double* grasp_pose(std::uint64_t g) const { return grasp_pose_.data() + 12 * g; }  ///< R row-major, t
  double grasp_width(std::uint64_t g) const { return grasp_width_[g]; }

  // Values, by index in the cache (a variable's values are first_value ..).
  std::uint64_t value_count() const { return value_part_.size(); }
  std::span<const std::uint32_t> value_grasps() const { return value_grasp_; }
  std::uint32_t value_part(std::uint64_t i) const { return value_part_[i]; }
  std::uint32_t value_grasp(std::uint64_t i) const { return value_grasp_[i]; }
  std::uint32_t value_type(std::uint64_t i) const { return grasp_type(value_grasp_[i]); }
  double value_x(std::uint64_t i) const { return base_[i]; }
  double value_y(std::uint64_t i) const { return base_[value_count() + i]; }
  double value_yaw(std::uint64_t i) const { return base_[2 * value_count() + i]; }
  const double* value_joints(std::uint64_t i) const { return joints_.data() + i * stride_; }
  double value_opening(std::uint64_t i) const { return opening_[i]; }
  double value_quality(std::uint64_t i) const { return quality_[i]; }

  struct PairTable {
    const cache::PairTableRecord* record = nullptr;
    const std::uint64_t* ab = nullptr;  ///< rows x row_words
    const std::uint64_t* ba = nullptr;  ///< cols x col_words
  };
  const std::vector<PairTable>& pair_tables() const { return tables_; }

  struct Graph {
    const cache::RegraspGraphRecord* record = nullptr;
    const double* placements = nullptr;  ///< [placements][13]
    const std::uint32_t *node_grasp = nullptr, *node_first = nullptr, *inc_placement = nullptr, *component = nullptr;
    const double* witness = nullptr;     ///< [incidences][3 + joint_stride]
  };
  /// The regrasp graphs (empty when the cache has none).
  const std::vector<Graph>& graphs() const { return graphs_; }
  /// The graph of the output of `producer`, or nullptr.
  const Graph* graph(std::uint32_t producer) const;

  /// The dependency keys of `precompute --reuse` (empty when absent or when
  /// their counts do not match the variables, tables and graphs).
  std::span<const std::uint64_t> value_keys() const { return value_keys_; }
  std::span<const std::uint64_t> table_keys() const { return table_keys_; }
  std::span<const std::uint64_t> graph_keys() const { return graph_keys_; }
  bool has_keys() const { return has_keys_; }

  /// The geometry obstacle boxes are tested against (nullptr for a cache
  /// without it) and each value's bounds.
  const cell::Geometry* geometry() const { return geometry_.get(); }
  std::span<const float> value_boxes() const { return value_boxes_; }

 private:
  // The constructor's steps, in order.
  void read_arrays(const CacheReader& r);
  void read_team(const CacheReader& r);
  void read_joint_stride(const CacheReader& r);
  void check_arrays() const;
  void read_pair_tables(const CacheReader& r);
  void read_graphs(const CacheReader& r);
  void read_keys(const CacheReader& r);
  void read_geometry(const CacheReader& r);
  [[noreturn]] void fail(const std::string& what) const;
  const CacheReader* r_;
  cache::Names names_;
  std::vector<Type> team_;
  std::uint32_t stride_ = 0;
  std::span<const cache::OperationRecord> ops_;
  std::span<const cache::VariableRecord> vars_;
  std::span<const std::uint32_t> grasp_part_, grasp_type_, value_part_, value_grasp_;
  std::span<const double> grasp_pose_, grasp_width_, base_, joints_, opening_, quality_;
  std::vector<PairTable> tables_;
  std::vector<Graph> graphs_;
  std::span<const std::uint64_t> value_keys_, table_keys_, graph_keys_;
  bool has_keys_ = false;
  std::shared_ptr<const cell::Geometry> geometry_;
  std::span<const float> value_boxes_;
};

}  // namespace teamgrasp::formats
