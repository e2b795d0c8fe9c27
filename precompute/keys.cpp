// The keys of the database: what every value set, pair table and regrasp
// graph depends on, for --reuse (formats/README.md, "Keys").
#include "precompute/database.hpp"
#include "precompute/database_internal.hpp"

#define XXH_INLINE_ALL
#include <xxhash.h>

#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "formats/cache.hpp"
#include "formats/input_hash.hpp"

namespace teamgrasp::precompute {

using formats::CacheError;
using namespace formats::cache;
using namespace detail;

namespace {

// What the results of this program's offline stage are: bump it with every
// change that changes a value set, a pair table or a regrasp graph for the
// same inputs (sampling, IK, filters, collision tests), so that --reuse never
// copies an older program's results. Part of every key.
constexpr const char* kAlgorithmVersion = "teamgrasp-0.1.0-precompute-3";  // 2: the pad rule, the grasp-wrench filter; 3: the numeric IK race (damped least squares and SQP)

// A key: XXH3 of bytes appended field by field.
struct KeyBuilder {
  std::string blob;
  template <class T>
  KeyBuilder& pod(const T& v) {
    blob.append(reinterpret_cast<const char*>(&v), sizeof(T));
    return *this;
  }
  KeyBuilder& str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    blob += s;
    return *this;
  }
  KeyBuilder& pose(const formats::Pose& p) {
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) pod<double>(p.matrix()(r, c));
    return *this;
  }
  std::uint64_t done() const { return checksum(blob.data(), blob.size()); }
};

}  // namespace

// The keys of every value set, pair table and regrasp graph (formats/README.md, "Keys").
void detail::make_keys(const formats::Problem& pb, const DatabaseOptions& opt, Frame& f) {
  // What everything depends on: the problem without its operations, every
  // file it reads, the sampling and tolerances, and the operations' extent
  // (the workspace and the environment map are laid over it).
  KeyBuilder common;
  common.str("teamgrasp-keys-v1").pod<std::uint32_t>(kVersion).str(kAlgorithmVersion);
  // Settings a library caller may change (not on the command line): in the key too.
  common.pod(opt.pre.env_resolution).pod(opt.pre.workspace_margin);
  auto json = nlohmann::json::parse(formats::read_input_bytes(pb.path));
  if (json.is_object()) json.erase("operations");
  common.str(json.dump());
  for (const auto& file : formats::input_files(pb)) common.str(formats::read_input_bytes(file));
  common.str(hash_parameters(pb, opt));
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const auto& op : pb.operations)
    for (int k = 0; k < 2; ++k) {
      lo[k] = std::min(lo[k], op.pose.translation()[k]);
      hi[k] = std::max(hi[k], op.pose.translation()[k]);
    }
  common.pod(lo).pod(hi);
  const std::uint64_t base = common.done();

  auto op_scene = [&](KeyBuilder& k, int o) {
    const auto& op = pb.operations[o];
    k.pod<std::int32_t>(o).pose(op.pose).pod<std::uint64_t>(op.inputs.size());
    for (std::size_t i = 0; i < op.inputs.size(); ++i) {
      const auto parts = pb.input_parts(o, static_cast<int>(i));
      k.pod<std::uint64_t>(parts.size());
      for (const auto& pp : parts) k.pod<std::int32_t>(pp.part).pose(pp.pose);
    }
  };
  f.value_keys.clear();
  for (std::size_t v = 0; v < pb.variables.size(); ++v) {
    KeyBuilder k;
    k.pod(base).str("values").pod<std::uint64_t>(v).pod<std::int32_t>(pb.variables[v].input);
    op_scene(k, pb.variables[v].operation);
    // An assembly input's values depend on its producer too (the grasp-wrench
    // check of the output at the producer's pose).
    const auto& op = pb.operations[pb.variables[v].operation];
    if (const int p = op.input_operation[pb.variables[v].input]; p >= 0) op_scene(k, p);
    f.value_keys.push_back(k.done());
  }
  f.table_keys.clear();
  for (const auto& t : f.tables) {
    KeyBuilder k;
    k.pod(base).str("table").pod(t).pod(f.value_keys[t[1]]).pod(f.value_keys[t[2]]);
    f.table_keys.push_back(k.done());
  }
  f.graph_keys.clear();
  if (!opt.skip_regrasp)
    for (const auto& t : pb.transfers) {
      KeyBuilder k;
      k.pod(base).str("graph").pod<std::int32_t>(t.producer).pod<std::int32_t>(t.consumer).pod<std::int32_t>(t.consumer_input);
      k.pose(pb.operations[t.producer].pose);
      for (const auto& pp : pb.output_parts(t.producer)) k.pod<std::int32_t>(pp.part).pose(pp.pose);
      for (std::size_t v = 0; v < pb.variables.size(); ++v) {
        const auto& var = pb.variables[v];
        if (var.operation == t.producer || (var.operation == t.consumer && var.input == t.consumer_input))
          k.pod(f.value_keys[v]);
      }
      f.graph_keys.push_back(k.done());
    }
}

std::string hash_parameters(const formats::Problem& pb, const DatabaseOptions& opt) {
  const auto es = effective_sampling(pb, opt.pre);
  std::ostringstream params;
  params << std::setprecision(17);  // every digit: 0.05 and 0.05000001 are different inputs
  params << "resolution=" << to_string(opt.pre.resolution) << ";seed=" << opt.pre.seed << ";cap=" << es.cap_per_variable
         << ";tol=" << opt.pre.position_tolerance << "," << opt.pre.rotation_tolerance << ";pad=" << opt.pre.pad_tolerance
         << ";pair_margin=" << opt.pair_margin;
  return params.str();
}

}  // namespace teamgrasp::precompute
