// The database's frame (everything of a cache but the values, tables and
// graphs) and the units of shards and MPI messages, encoded and decoded.
#include "precompute/database.hpp"
#include "precompute/database_internal.hpp"

#include <cstring>
#include <stdexcept>

#include "formats/cache.hpp"
#include "formats/input_hash.hpp"
#include "precompute/cell.hpp"

namespace teamgrasp::precompute {

using formats::CacheError;
using namespace formats::cache;
using namespace detail;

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

namespace {

// Names in meta are for people reading the file: percent-escaped ('%', ',',
// CR and LF). Programs read them from the length-prefixed Names section.
std::string escape_name(const std::string& n) {
  std::string o;
  for (const char c : n) {
    if (c == '%') o += "%25";
    else if (c == ',') o += "%2C";
    else if (c == '\n') o += "%0A";
    else if (c == '\r') o += "%0D";
    else o += c;
  }
  return o;
}

// Each robot type in meta (name, count, joints, model, payload) and its names.
void write_types(const formats::Problem& pb, std::ostringstream& meta, Names& names) {
  for (std::size_t t = 0; t < pb.types.size(); ++t) {
    const auto& rt = pb.types[t];
    const std::string k = "type." + std::to_string(t) + ".";
    names.types.push_back(rt.name);
    names.joints.emplace_back();
    meta << k << "name=" << escape_name(rt.name) << "\n" << k << "count=" << rt.count << "\n" << k << "first_index="
         << rt.first_index << "\n" << k << "dof=" << rt.model.dof() << "\n" << k << "joint_names=";
    for (int j = 0; j < rt.model.dof(); ++j) {
      const std::string& jn = rt.model.joints[rt.model.arm_joints[j]].name;
      names.joints.back().push_back(jn);
      meta << (j ? "," : "") << escape_name(jn);
    }
    meta << "\n" << k << "model=" << rt.model.urdf_path << "\n" << k << "payload=";
    if (rt.payload) meta << fmt(*rt.payload, 17);
    meta << "\n";
  }
}

// The names of the parts, operations, outputs and variables, in meta and in names.
void write_names(const formats::Problem& pb, std::ostringstream& meta, Names& names) {
  meta << "part_names=";
  for (std::size_t p = 0; p < pb.parts.size(); ++p) {
    meta << (p ? "," : "") << escape_name(pb.parts[p].name);
    names.parts.push_back(pb.parts[p].name);
  }
  meta << "\noperation_names=";
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    meta << (o ? "," : "") << escape_name(pb.operations[o].name);
    names.operations.push_back(pb.operations[o].name);
  }
  meta << "\noutput_names=";
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    meta << (o ? "," : "") << escape_name(pb.operations[o].output);
    names.outputs.push_back(pb.operations[o].output);
  }
  meta << "\n";
  for (std::size_t v = 0; v < pb.variables.size(); ++v) {
    meta << "variable." << v << "=" << escape_name(pb.variables[v].name) << "\n";
    names.variables.push_back(pb.variables[v].name);
  }
}

// The sampling and tolerance parameters and the input hash, in meta.
void write_parameters(const PrecomputeResult& res, const DatabaseOptions& opt, const std::string& params,
                      std::uint64_t input_hash, std::ostringstream& meta) {
  const auto& es = res.sampling;
  meta << "seed=" << opt.pre.seed << "\nresolution=" << to_string(opt.pre.resolution)
       << "\ngrasp_spacing=" << fmt(es.grasp_spacing, 17) << "\napproach_step_deg=" << fmt(es.approach_step_deg, 17)
       << "\nbase_spacing=" << fmt(es.base_spacing, 17) << "\nbase_yaw_step_deg=" << fmt(es.base_yaw_step_deg, 17)
       << "\nfriction_coefficient=" << fmt(es.friction, 17) << "\ncap_per_variable=" << es.cap_per_variable
       << "\nenv_resolution=" << fmt(es.env_resolution, 17)
       << "\nposition_tolerance=" << fmt(opt.pre.position_tolerance, 17)
       << "\nrotation_tolerance=" << fmt(opt.pre.rotation_tolerance, 17)
       << "\npad_tolerance=" << fmt(opt.pre.pad_tolerance, 17) << "\npair_margin=" << fmt(opt.pair_margin, 17)
       << "\ninput_hash=" << formats::hex64(input_hash) << "\nhash_parameters=" << params << "\n";
}

// The meta text (for people) and the Names section (for programs).
void add_meta(const formats::Problem& pb, const PrecomputeResult& res, const DatabaseOptions& opt,
              const std::string& params, Frame& f) {
  std::ostringstream meta;
  meta << "format=teamgrasp-cache\nprogram_version=0.1.0\n";
  meta << "problem=" << pb.path << "\nunits=" << pb.units << "\nrobot_count=" << pb.robot_count
       << "\ntype_count=" << pb.types.size() << "\njoint_stride=" << res.dof << "\n";
  Names names;
  write_types(pb, meta, names);
  write_names(pb, meta, names);
  write_parameters(res, opt, params, f.input_hash, meta);
  f.meta = meta.str();
  f.names = encode_names(names);
}

// Operations and their variables, then each transfer's consumer and the links
// of the producer's variables to the consumer's input.
void add_operations(const formats::Problem& pb, Frame& f) {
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
}

// Every grasp: its part, type, pose (rotation row by row, then translation), width and quality.
void add_grasps(const PrecomputeResult& res, Frame& f) {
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
}

}  // namespace

Frame make_frame(const formats::Problem& pb, const PrecomputeResult& res, const DatabaseOptions& opt) {
  Frame f;
  const std::string params = hash_parameters(pb, opt);
  f.input_hash = formats::input_hash(pb, params);
  f.dof = static_cast<std::uint32_t>(res.dof);
  f.skip_regrasp = opt.skip_regrasp;
  f.geometry = formats::cell::encode_geometry(make_cell_geometry(pb));
  add_meta(pb, res, opt, params, f);
  add_operations(pb, f);
  for (const auto& t : pair_table_list(pb))
    f.tables.push_back({static_cast<std::uint32_t>(t[0]), static_cast<std::uint32_t>(t[1]), static_cast<std::uint32_t>(t[2])});
  if (!opt.skip_regrasp)
    for (const auto& t : pb.transfers) f.graphs.push_back(static_cast<std::uint32_t>(t.producer));
  add_grasps(res, f);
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

}  // namespace teamgrasp::precompute
