#pragma once
/// \file The robot-part database as a whole: the offline stage from a
/// problem to a cache file, in one process (values, then the pair tables
/// streamed to the file operation by operation, then the regrasp graphs), as
/// shards for job arrays (`precompute --shard I/K`, then `merge`), reusing
/// what an older cache already holds (`--reuse`), and the pieces a distributed
/// precompute (teamgrasp-precompute-mpi) sends between its ranks.
///
/// Every path writes the same bytes for the same inputs and seed: a cache is
/// laid out from its contents alone (the values of each variable, each pair
/// table and each regrasp graph), and each of those depends on the inputs its
/// key names (formats/README.md, "Keys"), never on where or how it was computed.
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "formats/cache.hpp"
#include "formats/problem.hpp"
#include "precompute/pairs.hpp"
#include "precompute/pipeline.hpp"
#include "precompute/regrasp.hpp"

namespace teamgrasp::precompute {

struct DatabaseOptions {
  PrecomputeOptions pre;
  double pair_margin = 0;     ///< m between robots in the pair tables
  bool skip_regrasp = false;  ///< no regrasp graphs
};

/// The "hash_parameters" string of a cache (what besides the files the input hash covers).
std::string hash_parameters(const formats::Problem& pb, const DatabaseOptions& opt);

/// A regrasp graph as the cache stores it (placements as 12 pose numbers and a stability each).
struct GraphData {
  std::uint32_t producer = 0, nodes = 0, placements = 0, components = 0, unreachable = 0, incidences = 0;
  std::uint64_t edges = 0;
  std::vector<double> placement;  ///< [placements][13]: R row-major, t, stability
  std::vector<std::uint32_t> node_grasp, node_first, inc_placement, component;
  std::vector<double> inc_witness;
  static GraphData from(const RegraspGraph& g);
};

/// One variable's values with what the search counted (the counts are
/// zero for values taken from an older cache, which does not store them).
struct ValuesUnit {
  VariableValues values;
  VariableStats stats;
  std::vector<VariableStats> type_stats;
  bool reused = false;
};

/// Everything of a cache that is neither values, nor pair tables, nor regrasp
/// graphs: the meta text, the names, the records, the grasps and the keys;
/// the same in every process and every shard of one precompute.
struct Frame {
  std::uint64_t input_hash = 0;
  std::uint32_t dof = 0;
  bool skip_regrasp = false;
  std::uint32_t shard_index = 0, shard_count = 1;  ///< for shard files
  std::string meta;
  std::vector<std::uint8_t> names;  ///< the encoded Names section
  struct Var {
    std::uint32_t operation, input;
    std::int32_t producer_operation;
  };
  std::vector<formats::cache::OperationRecord> ops;
  std::vector<Var> vars;
  std::vector<std::array<std::uint32_t, 2>> links;   ///< transfer keys: (producer variable, consumer variable)
  std::vector<std::array<std::uint32_t, 3>> tables;  ///< (operation, var_a, var_b), the cache's order
  std::vector<std::uint32_t> graphs;                 ///< producer operation of each graph (empty with skip_regrasp)
  std::vector<std::uint32_t> grasp_part, grasp_type;
  std::vector<double> grasp_pose, grasp_width, grasp_quality;
  std::vector<std::uint64_t> value_keys, table_keys, graph_keys;
  std::vector<std::uint8_t> geometry;  ///< the encoded Geometry section (precompute/cell.hpp)
};

/// The frame of a problem after the grasp stage (res: run_grasp_stage).
Frame make_frame(const formats::Problem& pb, const PrecomputeResult& res, const DatabaseOptions& opt);
/// Deterministic bytes of a frame and of the units (little-endian, length-prefixed;
/// decoding checks every length and throws formats::CacheError naming `source`).
std::vector<std::uint8_t> encode(const Frame& f);
Frame decode_frame(const std::uint8_t* data, std::size_t size, const std::string& source);
void encode(std::vector<std::uint8_t>& out, const ValuesUnit& u);
void encode(std::vector<std::uint8_t>& out, const PairTable& t);
void encode(std::vector<std::uint8_t>& out, const GraphData& g);

/// A byte reader over units, bounds-checked.
class UnitReader {
 public:
  UnitReader(const std::uint8_t* data, std::size_t size, std::string source)
      : p_(data), n_(size), source_(std::move(source)) {}
  bool done() const { return at_ == n_; }
  /// Bytes read so far.
  std::size_t offset() const { return at_; }
  std::uint8_t tag();
  std::uint32_t index();
  ValuesUnit values(int type_count);
  PairTable table();
  GraphData graph();
  template <class T>
  T pod();
  template <class T>
  std::vector<T> vec();

 private:
  [[noreturn]] void fail(const std::string& what) const;
  const std::uint8_t* p_;
  std::size_t n_, at_ = 0;
  std::string source_;
};
/// Unit tags in shard files and in messages between ranks.
enum UnitTag : std::uint8_t { kValuesUnit = 1, kTableUnit = 2, kGraphUnit = 3 };
void put_tag(std::vector<std::uint8_t>& out, UnitTag tag, std::uint32_t index);

/// What a run did, for the report.
struct TableSummary {
  int operation = -1, var_a = -1, var_b = -1;
  std::uint32_t rows = 0, cols = 0;
  std::uint64_t compatible = 0;
  PairCounters counters;
  bool reused = false;
  static TableSummary of(const PairTable& t, bool reused);
};
struct GraphSummary {
  int producer = -1;
  std::uint32_t placements = 0, nodes = 0, components = 0, unreachable = 0;
  std::uint64_t edges = 0;
  bool reused = false;
  static GraphSummary of(const GraphData& g, bool reused);
};
struct DatabaseReport {
  std::uint64_t input_hash = 0;
  PrecomputeResult res;  ///< grasps, values and their counts (values of shards: only theirs)
  std::vector<char> value_reused;  ///< per variable
  std::vector<TableSummary> tables;
  std::vector<GraphSummary> graphs;
  double pair_seconds = 0, regrasp_seconds = 0, write_seconds = 0;
  std::string reused_from;  ///< the --reuse cache, or ""
  std::size_t values_reused = 0, tables_reused = 0, graphs_reused = 0;
  std::uint64_t file_size = 0;
};

/// The start every way of precomputing shares: the grasp stage into rep.res,
/// the frame, rep.input_hash, and rep.value_reused sized to the variables.
Frame begin_database(const formats::Problem& pb, const DatabaseOptions& opt, DatabaseReport& rep);

/// Writes a cache from its frame, every variable's values (values[v]), the
/// pair tables in the frame's order (table(i) is called once per table, in
/// order, and its result written and freed before the next) and the graphs.
/// Returns the file's size.
/// With `verify`, the finished file is read back and checked as `plan` would
/// (CacheReader::check_file) before it is renamed into place (merge: shards are inputs).
std::uint64_t write_database(const Frame& f, const std::vector<VariableValues>& values,
                             const std::function<PairTable(std::size_t)>& table, const std::vector<GraphData>& graphs,
                             const std::string& path, bool verify = false);

/// The whole offline stage in this process: `teamgrasp precompute`. With
/// `reuse` (a cache file, "" for none), values, tables and graphs whose keys
/// the older cache holds are copied from it instead of computed; `path` may
/// name that cache itself. Throws NoValuesError, formats::CacheError,
/// formats::InputError.
DatabaseReport precompute_database(const formats::Problem& pb, const DatabaseOptions& opt, const std::string& path,
                                   const std::string& reuse = "");

/// The operations of shard `index` of `count`: a contiguous block.
std::pair<int, int> shard_operations(int operations, int index, int count);
/// Shard `index` of `count` (`precompute --shard I/K`): the values of its
/// operations' variables, their pair tables and the regrasp graphs of the
/// transfers they produce, in a shard file (formats/README.md, "Shard files").
DatabaseReport precompute_shard(const formats::Problem& pb, const DatabaseOptions& opt, int index, int count,
                                const std::string& path);
/// `teamgrasp merge`: the cache of a complete set of shards; refuses shards
/// of other inputs, seeds, versions or counts and a missing or repeated shard.
struct MergeReport {
  std::uint64_t input_hash = 0, file_size = 0;
  std::size_t shards = 0, values = 0, tables = 0, graphs = 0;
};
MergeReport merge_shards(const std::vector<std::string>& shards, const std::string& path);

}  // namespace teamgrasp::precompute
