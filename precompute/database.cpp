#include "precompute/database.hpp"

#include "precompute/progress.hpp"

#define XXH_INLINE_ALL
#include <xxhash.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "formats/cache.hpp"
#include "formats/cache_view.hpp"
#include "formats/input_hash.hpp"
#include "formats/temporaries.hpp"
#include "precompute/cell.hpp"
#include "precompute/collision.hpp"

namespace teamgrasp::precompute {

using formats::CacheError;
using namespace formats::cache;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

template <class T>
void put_pod(std::vector<std::uint8_t>& out, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}
template <class T>
void put_vec(std::vector<std::uint8_t>& out, const std::vector<T>& v) {
  put_pod<std::uint64_t>(out, v.size());
  const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
  out.insert(out.end(), p, p + v.size() * sizeof(T));
}
void put_str(std::vector<std::uint8_t>& out, const std::string& s) {
  put_pod<std::uint64_t>(out, s.size());
  out.insert(out.end(), s.begin(), s.end());
}

std::string fmt(double v, int prec = 6) {
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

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

// The keys of every value set, pair table and regrasp graph (formats/README.md, "Keys").
void make_keys(const formats::Problem& pb, const DatabaseOptions& opt, Frame& f) {
  // What everything depends on: the problem without its operations, every
  // file it reads, the sampling and tolerances, and the operations' extent
  // (the workspace and the environment map are laid over it).
  KeyBuilder common;
  common.str("teamgrasp-keys-v1").pod<std::uint32_t>(kVersion).str(kAlgorithmVersion);
  // Settings a library caller may change (not on the command line): in the key too.
  common.pod(opt.pre.env_resolution).pod(opt.pre.workspace_margin);
  auto json = nlohmann::json::parse(read_all(pb.path));
  if (json.is_object()) json.erase("operations");
  common.str(json.dump());
  for (const auto& file : formats::input_files(pb)) common.str(read_all(file));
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

}  // namespace

std::string hash_parameters(const formats::Problem& pb, const DatabaseOptions& opt) {
  const auto es = effective_sampling(pb, opt.pre);
  std::ostringstream params;
  params << std::setprecision(17);  // every digit: 0.05 and 0.05000001 are different inputs
  params << "resolution=" << to_string(opt.pre.resolution) << ";seed=" << opt.pre.seed << ";cap=" << es.cap_per_variable
         << ";tol=" << opt.pre.position_tolerance << "," << opt.pre.rotation_tolerance << ";pad=" << opt.pre.pad_tolerance
         << ";pair_margin=" << opt.pair_margin;
  return params.str();
}

GraphData GraphData::from(const RegraspGraph& g) {
  GraphData d;
  d.producer = static_cast<std::uint32_t>(g.producer);
  d.nodes = static_cast<std::uint32_t>(g.node_grasp.size());
  d.placements = static_cast<std::uint32_t>(g.placements.size());
  d.components = g.components;
  d.unreachable = g.unreachable;
  d.incidences = static_cast<std::uint32_t>(g.inc_placement.size());
  d.edges = g.edges;
  for (const auto& P : g.placements) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) d.placement.push_back(P.pose.linear()(r, c));
    for (int k = 0; k < 3; ++k) d.placement.push_back(P.pose.translation()[k]);
    d.placement.push_back(P.stability);
  }
  d.node_grasp = g.node_grasp;
  d.node_first = g.node_first;
  d.inc_placement = g.inc_placement;
  d.inc_witness = g.inc_witness;
  d.component = g.component;
  return d;
}

// ---- the frame -----------------------------------------------------------------

Frame make_frame(const formats::Problem& pb, const PrecomputeResult& res, const DatabaseOptions& opt) {
  Frame f;
  const std::string params = hash_parameters(pb, opt);
  f.input_hash = formats::input_hash(pb, params);
  f.dof = static_cast<std::uint32_t>(res.dof);
  f.skip_regrasp = opt.skip_regrasp;
  f.geometry = formats::cell::encode_geometry(make_cell_geometry(pb));
  const auto& es = res.sampling;
  std::ostringstream meta;
  meta << "format=teamgrasp-cache\nprogram_version=0.1.0\n";
  meta << "problem=" << pb.path << "\nunits=" << pb.units << "\nrobot_count=" << pb.robot_count
       << "\ntype_count=" << pb.types.size() << "\njoint_stride=" << res.dof << "\n";
  // Names in meta are for people reading the file: percent-escaped ('%', ',',
  // CR and LF). Programs read them from the length-prefixed Names section.
  auto esc = [](const std::string& n) {
    std::string o;
    for (const char c : n) {
      if (c == '%') o += "%25";
      else if (c == ',') o += "%2C";
      else if (c == '\n') o += "%0A";
      else if (c == '\r') o += "%0D";
      else o += c;
    }
    return o;
  };
  Names names;
  for (std::size_t t = 0; t < pb.types.size(); ++t) {
    const auto& rt = pb.types[t];
    const std::string k = "type." + std::to_string(t) + ".";
    names.types.push_back(rt.name);
    names.joints.emplace_back();
    meta << k << "name=" << esc(rt.name) << "\n" << k << "count=" << rt.count << "\n" << k << "first_index=" << rt.first_index
         << "\n" << k << "dof=" << rt.model.dof() << "\n" << k << "joint_names=";
    for (int j = 0; j < rt.model.dof(); ++j) {
      const std::string& jn = rt.model.joints[rt.model.arm_joints[j]].name;
      names.joints.back().push_back(jn);
      meta << (j ? "," : "") << esc(jn);
    }
    meta << "\n" << k << "model=" << rt.model.urdf_path << "\n" << k << "payload=";
    if (rt.payload) meta << fmt(*rt.payload, 17);
    meta << "\n";
  }
  meta << "part_names=";
  for (std::size_t p = 0; p < pb.parts.size(); ++p) {
    meta << (p ? "," : "") << esc(pb.parts[p].name);
    names.parts.push_back(pb.parts[p].name);
  }
  meta << "\noperation_names=";
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    meta << (o ? "," : "") << esc(pb.operations[o].name);
    names.operations.push_back(pb.operations[o].name);
  }
  meta << "\noutput_names=";
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    meta << (o ? "," : "") << esc(pb.operations[o].output);
    names.outputs.push_back(pb.operations[o].output);
  }
  meta << "\n";
  for (std::size_t v = 0; v < pb.variables.size(); ++v) {
    meta << "variable." << v << "=" << esc(pb.variables[v].name) << "\n";
    names.variables.push_back(pb.variables[v].name);
  }
  meta << "seed=" << opt.pre.seed << "\nresolution=" << to_string(opt.pre.resolution)
       << "\ngrasp_spacing=" << fmt(es.grasp_spacing, 17) << "\napproach_step_deg=" << fmt(es.approach_step_deg, 17)
       << "\nbase_spacing=" << fmt(es.base_spacing, 17) << "\nbase_yaw_step_deg=" << fmt(es.base_yaw_step_deg, 17)
       << "\nfriction_coefficient=" << fmt(es.friction, 17) << "\ncap_per_variable=" << es.cap_per_variable
       << "\nenv_resolution=" << fmt(es.env_resolution, 17)
       << "\nposition_tolerance=" << fmt(opt.pre.position_tolerance, 17)
       << "\nrotation_tolerance=" << fmt(opt.pre.rotation_tolerance, 17)
       << "\npad_tolerance=" << fmt(opt.pre.pad_tolerance, 17) << "\npair_margin=" << fmt(opt.pair_margin, 17)
       << "\ninput_hash=" << formats::hex64(f.input_hash) << "\nhash_parameters=" << params << "\n";
  f.meta = meta.str();
  f.names = encode_names(names);

  std::uint32_t first_var = 0;
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    const auto n = static_cast<std::uint32_t>(pb.operations[o].inputs.size());
    f.ops.push_back({first_var, n, -1, -1});
    for (std::uint32_t k = 0; k < n; ++k)
      f.vars.push_back({static_cast<std::uint32_t>(o), k, pb.operations[o].input_operation[k]});
    first_var += n;
  }
  for (const auto& t : pb.transfers) {
    f.ops[t.producer].consumer_operation = t.consumer;
    f.ops[t.producer].consumer_input = t.consumer_input;
    std::uint32_t consumer = 0;
    for (std::size_t v = 0; v < pb.variables.size(); ++v)
      if (pb.variables[v].operation == t.consumer && pb.variables[v].input == t.consumer_input)
        consumer = static_cast<std::uint32_t>(v);
    for (std::size_t v = 0; v < pb.variables.size(); ++v)
      if (pb.variables[v].operation == t.producer) f.links.push_back({static_cast<std::uint32_t>(v), consumer});
  }
  for (const auto& t : pair_table_list(pb))
    f.tables.push_back({static_cast<std::uint32_t>(t[0]), static_cast<std::uint32_t>(t[1]), static_cast<std::uint32_t>(t[2])});
  if (!opt.skip_regrasp)
    for (const auto& t : pb.transfers) f.graphs.push_back(static_cast<std::uint32_t>(t.producer));
  for (std::size_t sl = 0; sl < res.grasps.size(); ++sl)
    for (const auto& g : res.grasps[sl]) {
      f.grasp_part.push_back(static_cast<std::uint32_t>(sl % res.part_count));
      f.grasp_type.push_back(static_cast<std::uint32_t>(sl / res.part_count));
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) f.grasp_pose.push_back(g.pose.linear()(r, c));
      for (int k = 0; k < 3; ++k) f.grasp_pose.push_back(g.pose.translation()[k]);
      f.grasp_width.push_back(g.width);
      f.grasp_quality.push_back(g.quality);
    }
  make_keys(pb, opt, f);
  return f;
}

std::vector<std::uint8_t> encode(const Frame& f) {
  std::vector<std::uint8_t> out;
  put_str(out, "teamgrasp-frame");
  put_pod(out, f.input_hash);
  put_pod(out, f.dof);
  put_pod<std::uint8_t>(out, f.skip_regrasp);
  put_pod(out, f.shard_index);
  put_pod(out, f.shard_count);
  put_str(out, f.meta);
  put_vec(out, f.names);
  put_vec(out, f.ops);
  put_vec(out, f.vars);
  put_vec(out, f.links);
  put_vec(out, f.tables);
  put_vec(out, f.graphs);
  put_vec(out, f.grasp_part);
  put_vec(out, f.grasp_type);
  put_vec(out, f.grasp_pose);
  put_vec(out, f.grasp_width);
  put_vec(out, f.grasp_quality);
  put_vec(out, f.value_keys);
  put_vec(out, f.table_keys);
  put_vec(out, f.graph_keys);
  put_vec(out, f.geometry);
  return out;
}

void UnitReader::fail(const std::string& what) const {
  throw CacheError(source_ + ": " + what + " at byte " + std::to_string(at_) + " (the file is corrupt or not from this program)");
}

template <class T>
T UnitReader::pod() {
  if (n_ - at_ < sizeof(T)) fail("truncated");
  T v;
  std::memcpy(&v, p_ + at_, sizeof(T));
  at_ += sizeof(T);
  return v;
}

template <class T>
std::vector<T> UnitReader::vec() {
  const auto n = pod<std::uint64_t>();
  if (n > (n_ - at_) / sizeof(T)) fail("an array of " + std::to_string(n) + " elements runs past the end");
  std::vector<T> v(static_cast<std::size_t>(n));
  if (n) std::memcpy(v.data(), p_ + at_, static_cast<std::size_t>(n) * sizeof(T));
  at_ += static_cast<std::size_t>(n) * sizeof(T);
  return v;
}

std::uint8_t UnitReader::tag() { return pod<std::uint8_t>(); }
std::uint32_t UnitReader::index() { return pod<std::uint32_t>(); }

Frame decode_frame(const std::uint8_t* data, std::size_t size, const std::string& source) {
  UnitReader r(data, size, source);
  const auto magic = r.vec<char>();
  if (std::string(magic.begin(), magic.end()) != "teamgrasp-frame") throw CacheError(source + ": not a teamgrasp shard frame");
  Frame f;
  f.input_hash = r.pod<std::uint64_t>();
  f.dof = r.pod<std::uint32_t>();
  f.skip_regrasp = r.pod<std::uint8_t>() != 0;
  f.shard_index = r.pod<std::uint32_t>();
  f.shard_count = r.pod<std::uint32_t>();
  const auto meta = r.vec<char>();
  f.meta.assign(meta.begin(), meta.end());
  f.names = r.vec<std::uint8_t>();
  f.ops = r.vec<OperationRecord>();
  f.vars = r.vec<Frame::Var>();
  f.links = r.vec<std::array<std::uint32_t, 2>>();
  f.tables = r.vec<std::array<std::uint32_t, 3>>();
  f.graphs = r.vec<std::uint32_t>();
  f.grasp_part = r.vec<std::uint32_t>();
  f.grasp_type = r.vec<std::uint32_t>();
  f.grasp_pose = r.vec<double>();
  f.grasp_width = r.vec<double>();
  f.grasp_quality = r.vec<double>();
  f.value_keys = r.vec<std::uint64_t>();
  f.table_keys = r.vec<std::uint64_t>();
  f.graph_keys = r.vec<std::uint64_t>();
  f.geometry = r.vec<std::uint8_t>();
  if (!r.done()) throw CacheError(source + ": bytes follow the frame");
  // What the writer indexes with: checked here, so that no shard can make it read out of bounds.
  const std::size_t V = f.vars.size(), O = f.ops.size(), G = f.grasp_part.size();
  auto bad = [&](const std::string& what) { throw CacheError(source + ": frame: " + what + " (the file is corrupt)"); };
  if (f.dof > 64) bad("joint stride " + std::to_string(f.dof));
  if (f.value_keys.size() != V || f.table_keys.size() != f.tables.size() || f.graph_keys.size() != f.graphs.size())
    bad("key counts differ from the item counts");
  if (f.grasp_type.size() != G || f.grasp_pose.size() != 12 * G || f.grasp_width.size() != G || f.grasp_quality.size() != G)
    bad("grasp arrays of different lengths");
  for (const auto& v : f.vars)
    if (v.operation >= O) bad("a variable of operation " + std::to_string(v.operation));
  for (const auto& l : f.links)
    if (l[0] >= V || l[1] >= V) bad("a transfer link of variable " + std::to_string(std::max(l[0], l[1])));
  for (const auto& t : f.tables)
    if (t[0] >= O || t[1] >= V || t[2] >= V) bad("a pair table of variable " + std::to_string(std::max(t[1], t[2])));
  for (const auto g : f.graphs)
    if (g >= O) bad("a graph of operation " + std::to_string(g));
  if (f.shard_count == 0 || f.shard_index >= f.shard_count) bad("shard " + std::to_string(f.shard_index) + " of " + std::to_string(f.shard_count));
  return f;
}

void put_tag(std::vector<std::uint8_t>& out, UnitTag tag, std::uint32_t index) {
  put_pod<std::uint8_t>(out, tag);
  put_pod(out, index);
}

void encode(std::vector<std::uint8_t>& out, const ValuesUnit& u) {
  const auto& v = u.values;
  put_vec(out, v.part);
  put_vec(out, v.grasp);
  put_vec(out, v.type);
  put_vec(out, v.x);
  put_vec(out, v.y);
  put_vec(out, v.yaw);
  put_vec(out, v.joints);
  put_vec(out, v.opening);
  put_vec(out, v.quality);
  put_pod(out, u.stats);
  put_vec(out, u.type_stats);
}

ValuesUnit UnitReader::values(int type_count) {
  ValuesUnit u;
  auto& v = u.values;
  v.part = vec<std::uint32_t>();
  v.grasp = vec<std::uint32_t>();
  v.type = vec<std::uint32_t>();
  v.x = vec<double>();
  v.y = vec<double>();
  v.yaw = vec<double>();
  v.joints = vec<double>();
  v.opening = vec<double>();
  v.quality = vec<double>();
  u.stats = pod<VariableStats>();
  u.type_stats = vec<VariableStats>();
  const std::size_t n = v.part.size();
  if (v.grasp.size() != n || v.type.size() != n || v.x.size() != n || v.y.size() != n || v.yaw.size() != n ||
      v.opening.size() != n || v.quality.size() != n || (n && v.joints.size() % n != 0))
    fail("a value set's arrays differ in length");
  for (const auto t : v.type)
    if (t >= static_cast<std::uint32_t>(type_count)) fail("a value of robot type " + std::to_string(t));
  if (n == 0 && !v.joints.empty()) fail("joints of a value set without values");
  if (static_cast<int>(u.type_stats.size()) != type_count) u.type_stats.resize(static_cast<std::size_t>(type_count));
  return u;
}

void encode(std::vector<std::uint8_t>& out, const PairTable& t) {
  put_pod<std::int32_t>(out, t.operation);
  put_pod<std::int32_t>(out, t.var_a);
  put_pod<std::int32_t>(out, t.var_b);
  put_pod(out, t.rows);
  put_pod(out, t.cols);
  put_pod(out, t.row_words);
  put_pod(out, t.col_words);
  put_pod(out, t.compatible);
  put_pod(out, t.counters);
  put_vec(out, t.ab);
  put_vec(out, t.ba);
}

PairTable UnitReader::table() {
  PairTable t;
  t.operation = pod<std::int32_t>();
  t.var_a = pod<std::int32_t>();
  t.var_b = pod<std::int32_t>();
  t.rows = pod<std::uint32_t>();
  t.cols = pod<std::uint32_t>();
  t.row_words = pod<std::uint32_t>();
  t.col_words = pod<std::uint32_t>();
  t.compatible = pod<std::uint64_t>();
  t.counters = pod<PairCounters>();
  t.ab = vec<std::uint64_t>();
  t.ba = vec<std::uint64_t>();
  if (t.ab.size() != std::uint64_t{t.rows} * t.row_words || t.ba.size() != std::uint64_t{t.cols} * t.col_words)
    fail("a pair table's bits do not match its size");
  return t;
}

void encode(std::vector<std::uint8_t>& out, const GraphData& g) {
  put_pod(out, g.producer);
  put_pod(out, g.nodes);
  put_pod(out, g.placements);
  put_pod(out, g.components);
  put_pod(out, g.unreachable);
  put_pod(out, g.incidences);
  put_pod(out, g.edges);
  put_vec(out, g.placement);
  put_vec(out, g.node_grasp);
  put_vec(out, g.node_first);
  put_vec(out, g.inc_placement);
  put_vec(out, g.component);
  put_vec(out, g.inc_witness);
}

GraphData UnitReader::graph() {
  GraphData g;
  g.producer = pod<std::uint32_t>();
  g.nodes = pod<std::uint32_t>();
  g.placements = pod<std::uint32_t>();
  g.components = pod<std::uint32_t>();
  g.unreachable = pod<std::uint32_t>();
  g.incidences = pod<std::uint32_t>();
  g.edges = pod<std::uint64_t>();
  g.placement = vec<double>();
  g.node_grasp = vec<std::uint32_t>();
  g.node_first = vec<std::uint32_t>();
  g.inc_placement = vec<std::uint32_t>();
  g.component = vec<std::uint32_t>();
  g.inc_witness = vec<double>();
  if (g.placement.size() != 13ull * g.placements || g.node_grasp.size() != g.nodes || g.node_first.size() != g.nodes + 1ull ||
      g.inc_placement.size() != g.incidences || g.component.size() != g.nodes ||
      (g.incidences ? g.inc_witness.size() % g.incidences != 0 || g.inc_witness.size() / g.incidences < 3 : !g.inc_witness.empty()))
    fail("a regrasp graph's arrays do not match its counts");
  return g;
}

// ---- the cache file --------------------------------------------------------------

std::uint64_t write_database(const Frame& f, const std::vector<VariableValues>& values,
                             const std::function<PairTable(std::size_t)>& table, const std::vector<GraphData>& graphs,
                             const std::string& path, bool verify) {
  if (values.size() != f.vars.size()) throw std::logic_error("write_database: one value set per variable");
  formats::CacheFileWriter w(path, 21);
  w.add(Section::Meta, f.meta.data(), f.meta.size());
  w.add(Section::Names, f.names.data(), f.names.size());
  w.add(Section::Operations, f.ops.data(), f.ops.size() * sizeof(OperationRecord));
  std::vector<VariableRecord> vars;
  std::uint64_t first = 0;
  for (std::size_t v = 0; v < f.vars.size(); ++v) {
    const auto n = values[v].size();
    vars.push_back({f.vars[v].operation, f.vars[v].input, first, n, f.vars[v].producer_operation, 0});
    first += n;
  }
  w.add(Section::Variables, vars.data(), vars.size() * sizeof(VariableRecord));
  auto add = [&](Section k, const auto& vec) { w.add(k, vec.data(), vec.size() * sizeof(vec[0])); };
  add(Section::GraspPart, f.grasp_part);
  add(Section::GraspPose, f.grasp_pose);
  add(Section::GraspWidth, f.grasp_width);
  add(Section::GraspQuality, f.grasp_quality);
  add(Section::GraspType, f.grasp_type);
  {
    std::vector<std::uint32_t> vpart, vgrasp;
    std::vector<double> base, vjoints, vopen, vqual;
    for (const auto& v : values) {
      vpart.insert(vpart.end(), v.part.begin(), v.part.end());
      vgrasp.insert(vgrasp.end(), v.grasp.begin(), v.grasp.end());
    }
    add(Section::ValuePart, vpart);
    add(Section::ValueGrasp, vgrasp);
    for (const auto& v : values) base.insert(base.end(), v.x.begin(), v.x.end());
    for (const auto& v : values) base.insert(base.end(), v.y.begin(), v.y.end());
    for (const auto& v : values) base.insert(base.end(), v.yaw.begin(), v.yaw.end());
    add(Section::ValueBase, base);
    for (const auto& v : values) {
      if (v.joints.size() != v.size() * f.dof) throw CacheError(path + ": a value set of another joint stride");
      vjoints.insert(vjoints.end(), v.joints.begin(), v.joints.end());
      vopen.insert(vopen.end(), v.opening.begin(), v.opening.end());
      vqual.insert(vqual.end(), v.quality.begin(), v.quality.end());
    }
    add(Section::ValueJoints, vjoints);
    add(Section::ValueOpening, vopen);
    add(Section::ValueQuality, vqual);
  }
  // Transfer keys: per variable, its distinct grasp ids and their value
  // ranges; per transfer and producer variable, each value's matching range
  // in the consumer variable.
  {
    formats::SectionBuilder sb;
    std::vector<TransferLinkRecord> links;
    for (const auto& l : f.links) links.push_back({l[0], l[1], 0, 0, 0});
    TransferKeysHeader h{};
    h.variable_count = static_cast<std::uint32_t>(f.vars.size());
    h.link_count = static_cast<std::uint32_t>(links.size());
    sb.append(&h, sizeof h);
    std::vector<KeyIndexRecord> idx(f.vars.size());
    const auto idx_at = sb.append(idx);
    const auto links_at = sb.append(links);
    for (std::size_t v = 0; v < f.vars.size(); ++v) {
      const auto& g = values[v].grasp;  // sorted by grasp id
      std::vector<std::uint32_t> keys, ranges;
      for (std::size_t i = 0; i < g.size(); ++i)
        if (i == 0 || g[i] != g[i - 1]) {
          keys.push_back(g[i]);
          ranges.push_back(static_cast<std::uint32_t>(i));
        }
      ranges.push_back(static_cast<std::uint32_t>(g.size()));
      idx[v] = {sb.append(keys), sb.append(ranges), static_cast<std::uint32_t>(keys.size()), 0, 0};
    }
    for (auto& l : links) {
      const auto& pg = values[l.producer_variable].grasp;
      const auto& cg = values[l.consumer_variable].grasp;
      std::vector<std::uint32_t> firsts(pg.size()), counts(pg.size());
      for (std::size_t i = 0; i < pg.size(); ++i) {
        const auto range = std::equal_range(cg.begin(), cg.end(), pg[i]);
        firsts[i] = static_cast<std::uint32_t>(range.first - cg.begin());
        counts[i] = static_cast<std::uint32_t>(range.second - range.first);
      }
      l.first_offset = sb.append(firsts);
      l.count_offset = sb.append(counts);
    }
    sb.patch(idx_at, idx.data(), idx.size() * sizeof(KeyIndexRecord));
    sb.patch(links_at, links.data(), links.size() * sizeof(TransferLinkRecord));
    const auto bytes = sb.take();
    w.add(Section::TransferKeys, bytes.data(), bytes.size());
  }
  {
    formats::SectionBuilder sb;
    KeysHeader h{};
    h.value_keys = static_cast<std::uint32_t>(f.value_keys.size());
    h.table_keys = static_cast<std::uint32_t>(f.table_keys.size());
    h.graph_keys = static_cast<std::uint32_t>(f.graph_keys.size());
    const auto h_at = sb.append(&h, sizeof h);
    h.values_offset = sb.append(f.value_keys);
    h.tables_offset = sb.append(f.table_keys);
    h.graphs_offset = sb.append(f.graph_keys);
    sb.patch(h_at, &h, sizeof h);
    const auto bytes = sb.take();
    w.add(Section::Keys, bytes.data(), bytes.size());
  }
  // Pair tables, streamed: one table in memory at a time.
  {
    w.begin(Section::PairTables);
    PairTablesHeader h{};
    h.table_count = static_cast<std::uint32_t>(f.tables.size());
    w.append(&h, sizeof h);
    std::vector<PairTableRecord> recs(f.tables.size());
    const auto rec_at = w.append(recs);
    for (std::size_t i = 0; i < f.tables.size(); ++i) {
      const PairTable t = table(i);
      if (t.operation != static_cast<int>(f.tables[i][0]) || t.var_a != static_cast<int>(f.tables[i][1]) ||
          t.var_b != static_cast<int>(f.tables[i][2]) || t.rows != values[t.var_a].size() || t.cols != values[t.var_b].size())
        throw CacheError(path + ": pair table " + std::to_string(i) + " does not belong where it is written");
      recs[i] = PairTableRecord{static_cast<std::uint32_t>(t.operation), static_cast<std::uint32_t>(t.var_a),
                                static_cast<std::uint32_t>(t.var_b), t.rows, t.cols, t.row_words, t.col_words, 0,
                                w.append(t.ab), w.append(t.ba), t.compatible, 0};
    }
    w.patch(rec_at, recs.data(), recs.size() * sizeof(PairTableRecord));
    w.end();
  }
  {
    if (graphs.size() != f.graphs.size()) throw std::logic_error("write_database: one graph per transfer");
    w.begin(Section::RegraspGraphs);
    RegraspHeader h{};
    h.graph_count = static_cast<std::uint32_t>(graphs.size());
    h.dof = f.dof;
    w.append(&h, sizeof h);
    std::vector<RegraspGraphRecord> recs(graphs.size());
    const auto rec_at = w.append(recs);
    for (std::size_t i = 0; i < graphs.size(); ++i) {
      const auto& g = graphs[i];
      if (g.producer != f.graphs[i]) throw CacheError(path + ": regrasp graph " + std::to_string(i) + " is of another operation");
      RegraspGraphRecord& r = recs[i];
      r.producer_operation = g.producer;
      r.nodes = g.nodes;
      r.placements = g.placements;
      r.components = g.components;
      r.unreachable = g.unreachable;
      r.incidences = g.incidences;
      r.edges = g.edges;
      r.placements_offset = w.append(g.placement);
      r.node_grasp_offset = w.append(g.node_grasp);
      r.node_first_offset = w.append(g.node_first);
      r.inc_placement_offset = w.append(g.inc_placement);
      r.inc_witness_offset = w.append(g.inc_witness);
      r.component_offset = w.append(g.component);
    }
    w.patch(rec_at, recs.data(), recs.size() * sizeof(RegraspGraphRecord));
    w.end();
  }
  {
    // What obstacle boxes are tested against online: the frame's geometry
    // and each value's bounds from it.
    w.add(Section::Geometry, f.geometry.data(), f.geometry.size());
    const auto geo = formats::cell::decode_geometry(f.geometry.data(), f.geometry.size(), path);
    const auto boxes = value_boxes(geo, values, f.dof);
    w.add(Section::ValueBoxes, boxes.data(), boxes.size() * sizeof(float));
  }
  if (verify) w.commit(f.input_hash, [](const std::string& tmp) { formats::CacheReader::open(tmp); });
  else w.commit(f.input_hash);
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? static_cast<std::uint64_t>(st.st_size) : 0;
}

// ---- reuse -----------------------------------------------------------------------

namespace {

// What an older cache holds, by key.
struct ReuseSource {
  // On the heap, so that the view's pointer to its reader survives a move.
  std::unique_ptr<formats::CacheReader> r;
  std::unique_ptr<formats::CacheView> view;
  std::map<std::uint64_t, std::uint32_t> values, tables, graphs;  // key -> index in the old cache
  std::uint32_t dof = 0;

  static std::optional<ReuseSource> open(const std::string& path, std::uint32_t dof, std::string& why) {
    ReuseSource s;
    try {
      s.r = std::make_unique<formats::CacheReader>(formats::CacheReader::open(path));
      s.view = std::make_unique<formats::CacheView>(*s.r);  // every check plan makes
      const auto& v = *s.view;
      if (!v.has_keys()) {
        why = s.r->has(Section::Keys) ? "its keys do not match its variables, tables and graphs" : "it has no keys section";
        return std::nullopt;
      }
      if (!s.r->has(Section::GraspType) || !s.r->has(Section::RegraspGraphs)) {
        why = std::string("it has no ") + (s.r->has(Section::GraspType) ? "regrasp_graphs" : "grasp_type") + " section";
        return std::nullopt;
      }
      for (std::uint32_t i = 0; i < v.value_keys().size(); ++i) s.values.emplace(v.value_keys()[i], i);
      for (std::uint32_t i = 0; i < v.table_keys().size(); ++i) s.tables.emplace(v.table_keys()[i], i);
      for (std::uint32_t i = 0; i < v.graph_keys().size(); ++i) s.graphs.emplace(v.graph_keys()[i], i);
      s.dof = v.joint_stride();
      if (s.dof != dof) {
        why = "its joint stride differs";
        return std::nullopt;
      }
    } catch (const std::exception& e) {
      why = e.what();
      return std::nullopt;
    }
    return s;
  }

  VariableValues values_of(std::uint32_t ov) const {
    const auto& v = *view;
    const auto& rec = v.variables()[ov];
    VariableValues out;
    for (std::uint64_t i = rec.first_value; i < rec.first_value + rec.value_count; ++i) {
      out.part.push_back(v.value_part(i));
      out.grasp.push_back(v.value_grasp(i));
      out.x.push_back(v.value_x(i));
      out.y.push_back(v.value_y(i));
      out.yaw.push_back(v.value_yaw(i));
      out.joints.insert(out.joints.end(), v.value_joints(i), v.value_joints(i) + dof);
      out.opening.push_back(v.value_opening(i));
      out.quality.push_back(v.value_quality(i));
      out.type.push_back(v.value_type(i));
    }
    return out;
  }

  PairTable table_of(std::uint32_t oi) const {
    const auto& pt = view->pair_tables().at(oi);
    const auto& rec = *pt.record;
    PairTable t;
    t.operation = static_cast<int>(rec.operation);
    t.var_a = static_cast<int>(rec.var_a);
    t.var_b = static_cast<int>(rec.var_b);
    t.rows = rec.rows;
    t.cols = rec.cols;
    t.row_words = rec.row_words;
    t.col_words = rec.col_words;
    t.compatible = rec.compatible;
    t.ab.assign(pt.ab, pt.ab + std::uint64_t{rec.rows} * rec.row_words);
    t.ba.assign(pt.ba, pt.ba + std::uint64_t{rec.cols} * rec.col_words);
    return t;
  }

  GraphData graph_of(std::uint32_t oi) const {
    const auto& gv = view->graphs().at(oi);
    const auto& g = *gv.record;
    GraphData d;
    d.producer = g.producer_operation;
    d.nodes = g.nodes;
    d.placements = g.placements;
    d.components = g.components;
    d.unreachable = g.unreachable;
    d.incidences = g.incidences;
    d.edges = g.edges;
    d.placement.assign(gv.placements, gv.placements + 13ull * g.placements);
    d.node_grasp.assign(gv.node_grasp, gv.node_grasp + g.nodes);
    d.node_first.assign(gv.node_first, gv.node_first + g.nodes + 1ull);
    d.inc_placement.assign(gv.inc_placement, gv.inc_placement + g.incidences);
    d.inc_witness.assign(gv.witness, gv.witness + std::uint64_t{g.incidences} * (3 + dof));
    d.component.assign(gv.component, gv.component + g.nodes);
    return d;
  }
};


// Tables of one operation at a time, computed when the first is asked for.
struct TableFeed {
  const formats::Problem& pb;
  const PrecomputeResult& res;
  const Frame& f;
  const DatabaseOptions& opt;
  std::vector<RobotShapes> shapes;
  int op = -1;
  std::vector<PairTable> batch;
  TableFeed(const formats::Problem& p, const PrecomputeResult& r, const Frame& fr, const DatabaseOptions& o)
      : pb(p), res(r), f(fr), opt(o) {
    for (const auto& t : pb.types) shapes.push_back(make_robot_shapes(t.model));
  }
  PairTable next(std::size_t i) {
    const int o = static_cast<int>(f.tables[i][0]);
    if (o != op) {
      batch = build_operation_tables(pb, res, shapes, o, opt.pair_margin, opt.pre.progress);
      op = o;
    }
    for (auto& t : batch)
      if (t.var_a == static_cast<int>(f.tables[i][1]) && t.var_b == static_cast<int>(f.tables[i][2])) return std::move(t);
    throw std::logic_error("TableFeed: table not in its operation's batch");
  }
};

}  // namespace

TableSummary TableSummary::of(const PairTable& t, bool reused) {
  return {t.operation, t.var_a, t.var_b, t.rows, t.cols, t.compatible, t.counters, reused};
}
GraphSummary GraphSummary::of(const GraphData& g, bool reused) {
  return {static_cast<int>(g.producer), g.placements, g.nodes, g.components, g.unreachable, g.edges, reused};
}

Frame begin_database(const formats::Problem& pb, const DatabaseOptions& opt, DatabaseReport& rep) {
  rep.res = run_grasp_stage(pb, opt.pre);
  Frame f = make_frame(pb, rep.res, opt);
  rep.input_hash = f.input_hash;
  rep.value_reused.assign(f.vars.size(), 0);
  return f;
}

DatabaseReport precompute_database(const formats::Problem& pb, const DatabaseOptions& opt, const std::string& path,
                                   const std::string& reuse) {
  DatabaseReport rep;
  const Frame f = begin_database(pb, opt, rep);
  const std::size_t V = f.vars.size();
  std::optional<ReuseSource> old;
  if (!reuse.empty()) {
    std::string why;
    old = ReuseSource::open(reuse, f.dof, why);
    if (!old) throw CacheError(reuse + ": cannot reuse this cache: " + why);
    rep.reused_from = reuse;
  }
  std::vector<char> which(V, 1);
  if (old)
    for (std::size_t v = 0; v < V; ++v) {
      const auto it = old->values.find(f.value_keys[v]);
      if (it == old->values.end()) continue;
      rep.res.values[v] = old->values_of(it->second);
      rep.value_reused[v] = 1;
      which[v] = 0;
      ++rep.values_reused;
    }
  run_value_stage(pb, opt.pre, rep.res, which);
  rep.res.skipped = payload_skips(pb);

  // Graphs first (they are small): reused or built, all at once.
  const auto tr = Clock::now();
  std::vector<GraphData> graphs(f.graphs.size());
  {
    std::vector<char> build(pb.transfers.size(), 0);
    bool any = false;
    for (std::size_t t = 0; t < f.graphs.size(); ++t) {
      if (old && old->graphs.count(f.graph_keys[t]) &&
          (graphs[t] = old->graph_of(old->graphs.at(f.graph_keys[t]))).producer == f.graphs[t]) {
        ++rep.graphs_reused;
      } else {
        build[t] = 1;
        any = true;
      }
    }
    if (any) {
      if (opt.pre.progress) opt.pre.progress("regrasp graphs");
      const auto built = build_regrasp_graphs(pb, rep.res, opt.pre, build);
      for (std::size_t t = 0; t < f.graphs.size(); ++t)
        if (build[t]) graphs[t] = GraphData::from(built[t]);
    }
    for (std::size_t t = 0; t < f.graphs.size(); ++t) rep.graphs.push_back(GraphSummary::of(graphs[t], !build[t]));
  }
  rep.regrasp_seconds = since(tr);

  const auto tp = Clock::now();
  if (opt.pre.meter)
    opt.pre.meter->stage("pair tables", static_cast<double>(f.tables.size()), std::to_string(f.tables.size()) + " tables");
  TableFeed feed(pb, rep.res, f, opt);
  auto table = [&](std::size_t i) {
    if (old) {
      const auto it = old->tables.find(f.table_keys[i]);
      if (it != old->tables.end()) {
        PairTable t = old->table_of(it->second);
        ++rep.tables_reused;
        rep.tables.push_back(TableSummary::of(t, true));
        if (opt.pre.meter) opt.pre.meter->add(1);
        return t;
      }
    }
    PairTable t = feed.next(i);
    rep.tables.push_back(TableSummary::of(t, false));
    if (opt.pre.meter) opt.pre.meter->add(1);
    return t;
  };
  rep.file_size = write_database(f, rep.res.values, table, graphs, path);
  rep.pair_seconds = since(tp);
  return rep;
}

// ---- shards ----------------------------------------------------------------------

namespace {

constexpr char kShardMagic[8] = {'T', 'G', 'S', 'H', 'A', 'R', 'D', '\0'};

#pragma pack(push, 1)
struct ShardHeader {
  char magic[8];
  std::uint32_t version;  // = the cache format version
  std::uint32_t index, count;
  std::uint32_t reserved;
  std::uint64_t input_hash;
  std::uint64_t frame_bytes, units_bytes;
  std::uint64_t checksum;  // XXH3 of everything after the header
  std::uint64_t header_checksum;
};
#pragma pack(pop)
static_assert(sizeof(ShardHeader) == 64);

std::uint64_t shard_header_checksum(ShardHeader h) {
  h.header_checksum = 0;
  return checksum(&h, sizeof h);
}

// Appends bytes to a shard file (a TemporaryFile) as they come, hashing them in order.
class ShardWriter {
 public:
  explicit ShardWriter(const std::string& path) {
    try {
      file_ = std::make_unique<formats::TemporaryFile>(path);
    } catch (const formats::WriteError& e) {
      throw CacheError(e.what());
    }
    st_ = XXH3_createState();
    XXH3_64bits_reset_withSeed(st_, 0);
    ShardHeader h{};
    put(&h, sizeof h, false);
  }
  ~ShardWriter() { XXH3_freeState(st_); }
  ShardWriter(const ShardWriter&) = delete;
  ShardWriter& operator=(const ShardWriter&) = delete;
  void put(const void* p, std::size_t n, bool hashed = true) {
    if (hashed) XXH3_64bits_update(st_, p, n);
    io([&] { file_->write(p, n); });
  }
  void finish(ShardHeader h) {
    h.checksum = XXH3_64bits_digest(st_);
    h.header_checksum = shard_header_checksum(h);
    io([&] {
      file_->write_at(&h, sizeof h, 0);
      file_->commit(formats::Flush::ToDisk);
    });
  }

 private:
  template <class F>
  static void io(F&& f) {
    try {
      f();
    } catch (const formats::WriteError& e) {
      throw CacheError(e.what());
    }
  }
  std::unique_ptr<formats::TemporaryFile> file_;
  XXH3_state_t* st_ = nullptr;
};

// A shard file mapped read-only: its bytes are read where they lie, and the
// pages of what has been read are handed back as the merge goes (release), so
// that the merge's memory holds one table at a time, not the shards.
class ShardFile {
 public:
  ShardFile() = default;
  ShardFile(ShardFile&& o) noexcept { *this = std::move(o); }
  ShardFile& operator=(ShardFile&& o) noexcept {
    std::swap(map_, o.map_);
    std::swap(map_size_, o.map_size_);
    h = o.h;
    frame = std::move(o.frame);
    return *this;
  }
  ~ShardFile() {
    if (map_) ::munmap(map_, map_size_);
  }
  ShardHeader h{};
  Frame frame;
  // The frame, then the units (after the header).
  const std::uint8_t* bytes() const { return static_cast<const std::uint8_t*>(map_) + sizeof(ShardHeader); }
  const std::uint8_t* units() const { return bytes() + h.frame_bytes; }
  // Drops the pages of bytes [from, to) of the units from this process's
  // memory (they stay in the page cache; a later read faults them back).
  void release(std::uint64_t from, std::uint64_t to) const {
    const auto page = static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
    const std::uint64_t base = sizeof(ShardHeader) + h.frame_bytes;
    const std::uint64_t a = (base + from + page - 1) / page * page, b = (base + to) / page * page;
    if (b > a) ::madvise(static_cast<char*>(map_) + a, static_cast<std::size_t>(b - a), MADV_DONTNEED);
  }
  void map(int fd, std::size_t size, const std::string& path) {
    map_size_ = size;
    map_ = ::mmap(nullptr, size, PROT_READ, MAP_SHARED, fd, 0);
    if (map_ == MAP_FAILED) {
      map_ = nullptr;
      throw CacheError(path + ": cannot map the shard file: " + std::strerror(errno));
    }
  }

 private:
  void* map_ = nullptr;
  std::size_t map_size_ = 0;
};

// XXH3 of `size` bytes at `p`, handing each 64 MiB back once hashed.
std::uint64_t checksum_releasing(const ShardFile& s, const std::uint8_t* p, std::uint64_t size) {
  XXH3_state_t* st = XXH3_createState();
  XXH3_64bits_reset_withSeed(st, 0);
  constexpr std::uint64_t kChunk = std::uint64_t{64} << 20;
  for (std::uint64_t at = 0; at < size; at += kChunk) {
    const std::uint64_t n = std::min(kChunk, size - at);
    XXH3_64bits_update(st, p + at, static_cast<std::size_t>(n));
    if (at + n > s.h.frame_bytes) s.release(at > s.h.frame_bytes ? at - s.h.frame_bytes : 0, at + n - s.h.frame_bytes);
  }
  const std::uint64_t h = XXH3_64bits_digest(st);
  XXH3_freeState(st);
  return h;
}

ShardFile read_shard(const std::string& path) {
  ShardFile s;
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) throw CacheError(path + ": cannot open shard file: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode))
    throw CacheError(path + ": not a regular file (" + (S_ISDIR(st.st_mode) ? "a directory" : "a device, pipe or socket") +
                     "); expected a shard file from teamgrasp precompute --shard I/K");
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw CacheError(path + ": cannot open shard file: " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) throw CacheError(path + ": cannot open shard file: not a regular file");
  if (::pread(fd, &s.h, sizeof s.h, 0) != static_cast<ssize_t>(sizeof s.h) || std::memcmp(s.h.magic, kShardMagic, 8) != 0)
    throw CacheError(path + ": not a teamgrasp shard (wrong magic or shorter than the header); shards come from teamgrasp precompute --shard I/K");
  if (shard_header_checksum(s.h) != s.h.header_checksum) throw CacheError(path + ": shard header checksum mismatch (the file is corrupt)");
  if (s.h.version != kVersion)
    throw CacheError(path + ": shard of cache format version " + std::to_string(s.h.version) + ", this program writes version " +
                     std::to_string(kVersion) + "; make the shards again with this program");
  const auto file_size = static_cast<std::uint64_t>(st.st_size);
  if (s.h.frame_bytes > file_size || s.h.units_bytes > file_size - s.h.frame_bytes ||
      sizeof s.h + s.h.frame_bytes + s.h.units_bytes != file_size)
    throw CacheError(path + ": truncated or padded shard (the header says " + std::to_string(s.h.frame_bytes) + " + " +
                     std::to_string(s.h.units_bytes) + " bytes after it, the file has " + std::to_string(file_size) + ")");
  if (s.h.count == 0 || s.h.count > 4096 || s.h.index >= s.h.count)
    throw CacheError(path + ": shard " + std::to_string(s.h.index) + " of " + std::to_string(s.h.count) +
                     " (need index < count <= 4096)");
  s.map(fd, static_cast<std::size_t>(file_size), path);
  if (checksum_releasing(s, s.bytes(), s.h.frame_bytes + s.h.units_bytes) != s.h.checksum)
    throw CacheError(path + ": shard checksum mismatch (the file is corrupt)");
  s.frame = decode_frame(s.bytes(), static_cast<std::size_t>(s.h.frame_bytes), path);
  if (s.frame.shard_index != s.h.index || s.frame.shard_count != s.h.count || s.frame.input_hash != s.h.input_hash)
    throw CacheError(path + ": the shard's header and its frame disagree (the file is corrupt)");
  return s;
}

}  // namespace

std::pair<int, int> shard_operations(int operations, int index, int count) {
  const auto b = static_cast<int>(static_cast<long long>(operations) * index / count);
  const auto e = static_cast<int>(static_cast<long long>(operations) * (index + 1) / count);
  return {b, e};
}

DatabaseReport precompute_shard(const formats::Problem& pb, const DatabaseOptions& opt, int index, int count,
                                const std::string& path) {
  if (count < 1 || index < 0 || index >= count)
    throw std::invalid_argument("shard " + std::to_string(index) + "/" + std::to_string(count) + ": need 0 <= I < K");
  DatabaseReport rep;
  Frame f = begin_database(pb, opt, rep);
  f.shard_index = static_cast<std::uint32_t>(index);
  f.shard_count = static_cast<std::uint32_t>(count);
  const auto [ob, oe] = shard_operations(static_cast<int>(pb.operations.size()), index, count);
  auto mine = [&, ob = ob, oe = oe](int o) { return o >= ob && o < oe; };
  const std::size_t V = f.vars.size();
  std::vector<char> own(V, 0), need(V, 0), graphs(pb.transfers.size(), 0);
  for (std::size_t v = 0; v < V; ++v) own[v] = need[v] = mine(static_cast<int>(f.vars[v].operation));
  if (!opt.skip_regrasp)
    for (std::size_t t = 0; t < pb.transfers.size(); ++t) {
      const auto& tr = pb.transfers[t];
      if (!mine(tr.producer)) continue;
      graphs[t] = 1;
      for (std::size_t v = 0; v < V; ++v)  // the consumer's input, perhaps in a later shard: computed here too
        if (pb.variables[v].operation == tr.consumer && pb.variables[v].input == tr.consumer_input) need[v] = 1;
    }
  run_value_stage(pb, opt.pre, rep.res, need);
  rep.res.skipped = payload_skips(pb);

  ShardWriter w(path);
  const auto frame = encode(f);
  w.put(frame.data(), frame.size());
  std::uint64_t units = 0;
  auto put_unit = [&](const std::vector<std::uint8_t>& u) {
    w.put(u.data(), u.size());
    units += u.size();
  };
  for (std::size_t v = 0; v < V; ++v)
    if (own[v]) {
      std::vector<std::uint8_t> u;
      put_tag(u, kValuesUnit, static_cast<std::uint32_t>(v));
      encode(u, ValuesUnit{rep.res.values[v], rep.res.stats[v], rep.res.type_stats[v], false});
      put_unit(u);
    }
  const auto tp = Clock::now();
  if (opt.pre.meter) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < f.tables.size(); ++i) n += mine(static_cast<int>(f.tables[i][0]));
    opt.pre.meter->stage("pair tables", static_cast<double>(n), std::to_string(n) + " tables of this shard");
  }
  TableFeed feed(pb, rep.res, f, opt);
  for (std::size_t i = 0; i < f.tables.size(); ++i)
    if (mine(static_cast<int>(f.tables[i][0]))) {
      const PairTable t = feed.next(i);
      if (opt.pre.meter) opt.pre.meter->add(1);
      rep.tables.push_back(TableSummary::of(t, false));
      std::vector<std::uint8_t> u;
      put_tag(u, kTableUnit, static_cast<std::uint32_t>(i));
      encode(u, t);
      put_unit(u);
    }
  rep.pair_seconds = since(tp);
  const auto tr = Clock::now();
  if (std::find(graphs.begin(), graphs.end(), 1) != graphs.end()) {
    if (opt.pre.progress) opt.pre.progress("regrasp graphs");
    const auto built = build_regrasp_graphs(pb, rep.res, opt.pre, graphs);
    for (std::size_t t = 0; t < pb.transfers.size(); ++t)
      if (graphs[t]) {
        const GraphData g = GraphData::from(built[t]);
        rep.graphs.push_back(GraphSummary::of(g, false));
        std::vector<std::uint8_t> u;
        put_tag(u, kGraphUnit, static_cast<std::uint32_t>(t));
        encode(u, g);
        put_unit(u);
      }
  }
  rep.regrasp_seconds = since(tr);
  // Values computed only for a graph belong to a later shard: not reported as this one's.
  for (std::size_t v = 0; v < V; ++v)
    if (!own[v]) {
      rep.res.values[v] = VariableValues{};
      rep.res.stats[v] = VariableStats{};
    }
  ShardHeader h{};
  std::memcpy(h.magic, kShardMagic, 8);
  h.version = kVersion;
  h.index = static_cast<std::uint32_t>(index);
  h.count = static_cast<std::uint32_t>(count);
  h.input_hash = f.input_hash;
  h.frame_bytes = frame.size();
  h.units_bytes = units;
  w.finish(h);
  rep.file_size = sizeof h + frame.size() + units;
  return rep;
}

MergeReport merge_shards(const std::vector<std::string>& paths, const std::string& path) {
  if (paths.empty()) throw std::invalid_argument("merge: no shard given");
  std::vector<ShardFile> shards;
  for (const auto& p : paths) shards.push_back(read_shard(p));
  const ShardFile& s0 = shards[0];
  const std::uint32_t K = s0.h.count;
  std::vector<int> seen(K, -1);
  for (std::size_t i = 0; i < shards.size(); ++i) {
    const auto& s = shards[i];
    if (s.h.count != K)
      throw CacheError(paths[i] + ": shard " + std::to_string(s.h.index) + " of " + std::to_string(s.h.count) + ", but " +
                       paths[0] + " is shard " + std::to_string(s0.h.index) + " of " + std::to_string(K) +
                       ": shards of one cache have one count");
    if (s.h.input_hash != s0.h.input_hash)
      throw CacheError(paths[i] + ": made from other inputs, seed or parameters than " + paths[0] + " (input hash " +
                       formats::hex64(s.h.input_hash) + " against " + formats::hex64(s0.h.input_hash) + ")");
    if (s.h.index >= K) throw CacheError(paths[i] + ": shard index " + std::to_string(s.h.index) + " of " + std::to_string(K));
    if (seen[s.h.index] >= 0)
      throw CacheError(paths[i] + ": shard " + std::to_string(s.h.index) + " of " + std::to_string(K) + " given twice (also " +
                       paths[seen[s.h.index]] + ")");
    seen[s.h.index] = static_cast<int>(i);
    // Everything but the shard's number must be the same bytes.
    Frame a = s.frame, b = s0.frame;
    a.shard_index = b.shard_index = 0;
    if (encode(a) != encode(b))
      throw CacheError(paths[i] + ": its frame differs from " + paths[0] + "'s with the same input hash (a problem path spelt "
                       "otherwise, --skip-regrasp on one and not the other, or another program version)");
  }
  for (std::uint32_t k = 0; k < K; ++k)
    if (seen[k] < 0)
      throw CacheError(path + ": shard " + std::to_string(k) + " of " + std::to_string(K) +
                       " is missing (give every shard made with --shard I/" + std::to_string(K) + ")");
  const Frame& f = s0.frame;
  const std::size_t V = f.vars.size();
  std::vector<VariableValues> values(V);
  std::vector<char> have_value(V, 0), have_graph(f.graphs.size(), 0);
  std::vector<std::pair<std::size_t, std::size_t>> table_at(f.tables.size(), {SIZE_MAX, 0});  // shard, byte offset
  std::vector<GraphData> graphs(f.graphs.size());
  const auto type_count = static_cast<int>(decode_names(f.names.data(), f.names.size(), paths[0]).types.size());
  for (std::size_t i = 0; i < shards.size(); ++i) {
    const auto& s = shards[i];
    UnitReader r(s.units(), static_cast<std::size_t>(s.h.units_bytes), paths[i]);
    while (!r.done()) {
      const std::size_t unit_at = r.offset();
      const std::uint8_t tag = r.tag();
      const std::uint32_t idx = r.index();
      if (tag == kValuesUnit) {
        if (idx >= V || have_value[idx]) throw CacheError(paths[i] + ": values of variable " + std::to_string(idx) + " out of range or repeated");
        values[idx] = r.values(type_count).values;
        if (values[idx].joints.size() != values[idx].size() * f.dof)
          throw CacheError(paths[i] + ": values of variable " + std::to_string(idx) + " of another joint stride");
        have_value[idx] = 1;
      } else if (tag == kTableUnit) {
        if (idx >= f.tables.size() || table_at[idx].first != SIZE_MAX)
          throw CacheError(paths[i] + ": pair table " + std::to_string(idx) + " out of range or repeated");
        table_at[idx] = {i, unit_at};
        r.table();  // checked now, read again when it is written (one table in memory at a time)
      } else if (tag == kGraphUnit) {
        if (idx >= f.graphs.size() || have_graph[idx]) throw CacheError(paths[i] + ": regrasp graph " + std::to_string(idx) + " out of range or repeated");
        graphs[idx] = r.graph();
        if (graphs[idx].producer != f.graphs[idx] ||
            (graphs[idx].incidences && graphs[idx].inc_witness.size() != std::uint64_t{graphs[idx].incidences} * (3 + f.dof)))
          throw CacheError(paths[i] + ": regrasp graph " + std::to_string(idx) + " is not the frame's (producer or joint stride)");
        have_graph[idx] = 1;
      } else {
        throw CacheError(paths[i] + ": unknown unit tag " + std::to_string(tag));
      }
      s.release(unit_at, r.offset());
    }
  }
  for (std::size_t v = 0; v < V; ++v)
    if (!have_value[v]) throw CacheError(path + ": no shard holds the values of variable " + std::to_string(v));
  for (std::size_t t = 0; t < f.tables.size(); ++t)
    if (table_at[t].first == SIZE_MAX) throw CacheError(path + ": no shard holds pair table " + std::to_string(t));
  for (std::size_t g = 0; g < f.graphs.size(); ++g)
    if (!have_graph[g]) throw CacheError(path + ": no shard holds regrasp graph " + std::to_string(g));
  // Tables in order, read again from their shards one at a time, each
  // handed back once copied out.
  auto table = [&](std::size_t want) -> PairTable {
    const auto [i, at] = table_at[want];
    const ShardFile& s = shards[i];
    UnitReader r(s.units() + at, static_cast<std::size_t>(s.h.units_bytes - at), paths[i]);
    r.tag();
    r.index();
    PairTable t = r.table();
    s.release(at, at + r.offset());
    if (t.operation == static_cast<int>(f.tables[want][0]) && t.var_a == static_cast<int>(f.tables[want][1]) &&
        t.var_b == static_cast<int>(f.tables[want][2]) && t.rows == values[t.var_a].size() && t.cols == values[t.var_b].size() &&
        t.row_words == padded_words(t.cols) && t.col_words == padded_words(t.rows))
      return t;
    throw CacheError(paths[i] + ": pair table " + std::to_string(want) + " is not the frame's (variables or sizes)");
  };
  MergeReport rep;
  rep.input_hash = f.input_hash;
  rep.shards = shards.size();
  rep.values = V;
  rep.tables = f.tables.size();
  rep.graphs = f.graphs.size();
  // Nothing in the shards is trusted: the cache is read back and checked (as plan would) before it takes the name.
  rep.file_size = write_database(f, values, table, graphs, path, true);
  return rep;
}

}  // namespace teamgrasp::precompute
