// The database written as a cache file, and the offline stage from a
// problem to it, with --reuse of an older cache.
#include "precompute/database.hpp"
#include "precompute/database_internal.hpp"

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
using namespace detail;

// ---- the cache file --------------------------------------------------------------

namespace {

using Values = std::vector<VariableValues>;

void write_variables(formats::CacheFileWriter& w, const Frame& f, const Values& values) {
  std::vector<VariableRecord> vars;
  std::uint64_t first = 0;
  for (std::size_t v = 0; v < f.vars.size(); ++v) {
    const auto n = values[v].size();
    vars.push_back({f.vars[v].operation, f.vars[v].input, first, n, f.vars[v].producer_operation, 0});
    first += n;
  }
  w.add(Section::Variables, vars.data(), vars.size() * sizeof(VariableRecord));
}

// One value section: each variable's array, in variable order, written as it
// lies (no copy of the whole column).
template <class Member>
void write_value_column(formats::CacheFileWriter& w, Section kind, const Values& values, Member m) {
  w.begin(kind);
  for (const auto& v : values) w.extend(v.*m);
  w.end();
}

void write_values(formats::CacheFileWriter& w, const Frame& f, const Values& values, const std::string& path) {
  for (const auto& v : values)
    if (v.joints.size() != v.size() * f.dof) throw CacheError(path + ": a value set of another joint stride");
  write_value_column(w, Section::ValuePart, values, &VariableValues::part);
  write_value_column(w, Section::ValueGrasp, values, &VariableValues::grasp);
  // Bases: every x, then every y, then every yaw.
  w.begin(Section::ValueBase);
  for (auto m : {&VariableValues::x, &VariableValues::y, &VariableValues::yaw})
    for (const auto& v : values) w.extend(v.*m);
  w.end();
  write_value_column(w, Section::ValueJoints, values, &VariableValues::joints);
  write_value_column(w, Section::ValueOpening, values, &VariableValues::opening);
  write_value_column(w, Section::ValueQuality, values, &VariableValues::quality);
}

// Transfer keys: per variable, its distinct grasp ids and their value
// ranges; per transfer and producer variable, each value's matching range in
// the consumer variable.
void write_transfer_keys(formats::CacheFileWriter& w, const Frame& f, const Values& values) {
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

void write_keys(formats::CacheFileWriter& w, const Frame& f) {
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
void write_pair_tables(formats::CacheFileWriter& w, const Frame& f, const Values& values,
                       const std::function<PairTable(std::size_t)>& table, const std::string& path) {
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

void write_graphs(formats::CacheFileWriter& w, const Frame& f, const std::vector<GraphData>& graphs, const std::string& path) {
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

// What obstacle boxes are tested against online: the frame's geometry and
// each value's bounds from it.
void write_geometry(formats::CacheFileWriter& w, const Frame& f, const Values& values, const std::string& path) {
  w.add(Section::Geometry, f.geometry.data(), f.geometry.size());
  const auto geo = formats::cell::decode_geometry(f.geometry.data(), f.geometry.size(), path);
  const auto boxes = value_boxes(geo, values, f.dof);
  w.add(Section::ValueBoxes, boxes.data(), boxes.size() * sizeof(float));
}

}  // namespace

std::uint64_t write_database(const Frame& f, const std::vector<VariableValues>& values,
                             const std::function<PairTable(std::size_t)>& table, const std::vector<GraphData>& graphs,
                             const std::string& path, bool verify) {
  if (values.size() != f.vars.size()) throw std::logic_error("write_database: one value set per variable");
  formats::CacheFileWriter w(path, 21);
  w.add(Section::Meta, f.meta.data(), f.meta.size());
  w.add(Section::Names, f.names.data(), f.names.size());
  w.add(Section::Operations, f.ops.data(), f.ops.size() * sizeof(OperationRecord));
  write_variables(w, f, values);
  auto add = [&](Section k, const auto& vec) { w.add(k, vec.data(), vec.size() * sizeof(vec[0])); };
  add(Section::GraspPart, f.grasp_part);
  add(Section::GraspPose, f.grasp_pose);
  add(Section::GraspWidth, f.grasp_width);
  add(Section::GraspQuality, f.grasp_quality);
  add(Section::GraspType, f.grasp_type);
  write_values(w, f, values, path);
  write_transfer_keys(w, f, values);
  write_keys(w, f);
  write_pair_tables(w, f, values, table, path);
  write_graphs(w, f, graphs, path);
  write_geometry(w, f, values, path);
  // A check that maps the written file and hands its pages back as it goes:
  // the read-back does not add the cache's size to the writer's peak.
  if (verify) w.commit(f.input_hash, [](const std::string& tmp) { formats::CacheReader::check_file(tmp); });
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

}  // namespace teamgrasp::precompute
