#include "formats/cache_view.hpp"

#include <algorithm>
#include <stdexcept>
#include <unordered_set>

namespace teamgrasp::formats {

using namespace cache;

namespace {

int meta_int(const CacheReader& r, const std::string& key, int lo, int hi) {
  const std::string s = r.meta(key);
  std::size_t used = 0;
  int v = 0;
  try {
    v = std::stoi(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (s.empty() || used != s.size() || v < lo || v > hi)
    throw CacheError(r.path() + ": metadata \"" + key + "\" must be an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "], got \"" + s + "\"");
  return v;
}

}  // namespace

void CacheView::fail(const std::string& what) const { throw CacheError(r_->path() + ": " + what); }

CacheView::CacheView(const CacheReader& r) : r_(&r) {
  r.require_valid();
  read_arrays(r);
  read_team(r);
  read_joint_stride(r);
  check_arrays();
  read_pair_tables(r);
  read_graphs(r);
  read_keys(r);
  read_geometry(r);
}

void CacheView::read_arrays(const CacheReader& r) {
  for (const Section k : {Section::Meta, Section::Names, Section::Operations, Section::Variables, Section::GraspPart,
                          Section::GraspPose, Section::GraspWidth, Section::ValuePart, Section::ValueGrasp,
                          Section::ValueBase, Section::ValueJoints, Section::ValueOpening, Section::ValueQuality,
                          Section::PairTables})
    if (!r.has(k)) fail(std::string("missing section ") + to_string(k) + " (the file is corrupt or not from this program)");
  names_ = r.names();
  ops_ = r.array<OperationRecord>(Section::Operations);
  vars_ = r.array<VariableRecord>(Section::Variables);
  grasp_part_ = r.array<std::uint32_t>(Section::GraspPart);
  grasp_pose_ = r.array<double>(Section::GraspPose);
  grasp_width_ = r.array<double>(Section::GraspWidth);
  if (r.has(Section::GraspType)) grasp_type_ = r.array<std::uint32_t>(Section::GraspType);
  value_part_ = r.array<std::uint32_t>(Section::ValuePart);
  value_grasp_ = r.array<std::uint32_t>(Section::ValueGrasp);
  base_ = r.array<double>(Section::ValueBase);
  joints_ = r.array<double>(Section::ValueJoints);
  opening_ = r.array<double>(Section::ValueOpening);
  quality_ = r.array<double>(Section::ValueQuality);
}

// The team: meta type.* (or one type of robot_count robots).
void CacheView::read_team(const CacheReader& r) {
  if (r.meta("type_count").empty()) {
    team_.push_back({r.meta("robot").empty() ? "robot" : r.meta("robot"), meta_int(r, "robot_count", 1, 64), 0, 0});
    return;
  }
  const int n = meta_int(r, "type_count", 1, 64);
  if (names_.types.size() != static_cast<std::size_t>(n))
    fail("section names lists " + std::to_string(names_.types.size()) + " robot types, metadata \"type_count\" says " + std::to_string(n));
  int first = 0;
  for (int k = 0; k < n; ++k) {
    const std::string p = "type." + std::to_string(k) + ".";
    Type t{names_.types[k], meta_int(r, p + "count", 1, 64), first, 0};
    if (!r.meta(p + "first_index").empty() && meta_int(r, p + "first_index", 0, 63) != first)
      fail("metadata \"" + p + "first_index\" does not follow the counts of the types before it");
    if (t.name.empty()) t.name = "type" + std::to_string(k);
    first += t.count;
    team_.push_back(t);
  }
  if (first > 64) fail("the team has " + std::to_string(first) + " robots (at most 64)");
  if (!r.meta("robot_count").empty() && meta_int(r, "robot_count", 1, 64) != first)
    fail("metadata \"robot_count\" is " + r.meta("robot_count") + ", the types' counts add up to " + std::to_string(first));
}

void CacheView::read_joint_stride(const CacheReader& r) {
  if (names_.joints.size() != team_.size())
    fail("section names holds the joints of " + std::to_string(names_.joints.size()) + " robot types, not " + std::to_string(team_.size()));
  stride_ = 0;
  for (std::size_t t = 0; t < team_.size(); ++t) {
    team_[t].dof = static_cast<std::uint32_t>(names_.joints[t].size());
    stride_ = std::max(stride_, team_[t].dof);
  }
  if (!r.meta("joint_stride").empty()) {
    const auto s = static_cast<std::uint32_t>(meta_int(r, "joint_stride", 0, 64));
    if (s < stride_) fail("metadata \"joint_stride\" " + std::to_string(s) + " is below a type's " + std::to_string(stride_) + " joints");
    stride_ = s;
  }
}

// The arrays against each other.
void CacheView::check_arrays() const {
  const std::uint64_t N = value_part_.size(), G = grasp_part_.size();
  if (value_grasp_.size() != N || base_.size() != 3 * N || joints_.size() != N * stride_ || opening_.size() != N ||
      quality_.size() != N)
    fail("the value arrays have inconsistent sizes (" + std::to_string(N) + " values, joint stride " + std::to_string(stride_) + ")");
  if (grasp_pose_.size() != 12 * G || grasp_width_.size() != G || (!grasp_type_.empty() && grasp_type_.size() != G))
    fail("the grasp arrays have inconsistent sizes (" + std::to_string(G) + " grasps)");
  if (grasp_type_.empty() && team_.size() != 1) fail("a team of several robot types needs section grasp_type");
  for (std::uint64_t g = 0; g < grasp_type_.size(); ++g)
    if (grasp_type_[g] >= team_.size()) fail("grasp " + std::to_string(g) + " is of a robot type beyond the team");
  for (std::uint64_t i = 0; i < N; ++i)
    if (value_grasp_[i] >= G) fail("value " + std::to_string(i) + " refers to grasp " + std::to_string(value_grasp_[i]) + " of " + std::to_string(G));
  if (names_.operations.size() != ops_.size() || names_.variables.size() != vars_.size() || names_.outputs.size() != ops_.size())
    fail("section names holds " + std::to_string(names_.operations.size()) + " operation and " +
         std::to_string(names_.variables.size()) + " variable names for " + std::to_string(ops_.size()) + " operations and " +
         std::to_string(vars_.size()) + " variables");
  for (std::size_t o = 0; o < ops_.size(); ++o)
    if (ops_[o].first_variable > vars_.size() || ops_[o].variable_count > vars_.size() - ops_[o].first_variable)
      fail("operation " + std::to_string(o) + " refers to variables beyond the table");
  for (std::size_t v = 0; v < vars_.size(); ++v) {
    const auto& rec = vars_[v];
    if (rec.first_value > N || rec.value_count > N - rec.first_value || rec.operation >= ops_.size() || rec.producer_operation < -1 ||
        (rec.producer_operation >= 0 && static_cast<std::uint32_t>(rec.producer_operation) >= rec.operation))
      fail("variable " + std::to_string(v) + " refers to values or operations beyond the arrays");
    if (!std::is_sorted(value_grasp_.begin() + static_cast<std::ptrdiff_t>(rec.first_value),
                        value_grasp_.begin() + static_cast<std::ptrdiff_t>(rec.first_value + rec.value_count)))
      fail("values of variable " + std::to_string(v) + " are not sorted by grasp");
  }
}

// The pair tables: one per ordered pair a < b of an operation's variables.
void CacheView::read_pair_tables(const CacheReader& r) {
  const std::size_t V = vars_.size();
  const auto h = r.at<PairTablesHeader>(Section::PairTables, 0, 1)[0];
  const auto recs = r.at<PairTableRecord>(Section::PairTables, sizeof(PairTablesHeader), h.table_count);
  // Unordered pairs seen, and tables per operation: an operation of n
  // variables needs n (n - 1) / 2 distinct tables (no index of V x V).
  std::unordered_set<std::uint64_t> have;
  have.reserve(recs.size());
  auto pair_key = [](std::uint64_t a, std::uint64_t b) { return a < b ? a << 32 | b : b << 32 | a; };
  std::vector<std::uint64_t> per_op(ops_.size(), 0), vars_of(ops_.size(), 0);
  for (const auto& rec : vars_) ++vars_of[rec.operation];
  for (const auto& t : recs) {
    if (t.var_a >= V || t.var_b >= V || t.var_a == t.var_b || vars_[t.var_a].operation != vars_[t.var_b].operation ||
        t.rows != vars_[t.var_a].value_count || t.cols != vars_[t.var_b].value_count || t.row_words != padded_words(t.cols) ||
        t.col_words != padded_words(t.rows))
      fail("pair table " + std::to_string(t.var_a) + " x " + std::to_string(t.var_b) + " does not match its variables");
    if (!have.insert(pair_key(t.var_a, t.var_b)).second)
      fail("pair table " + std::to_string(t.var_a) + " x " + std::to_string(t.var_b) + " appears twice");
    ++per_op[vars_[t.var_a].operation];
    PairTable pt;
    pt.record = &t;
    pt.ab = r.at<std::uint64_t>(Section::PairTables, t.ab_offset, std::uint64_t{t.rows} * t.row_words).data();
    pt.ba = r.at<std::uint64_t>(Section::PairTables, t.ba_offset, std::uint64_t{t.cols} * t.col_words).data();
    tables_.push_back(pt);
  }
  for (std::size_t o = 0; o < ops_.size(); ++o) {
    if (per_op[o] == vars_of[o] * (vars_of[o] - (vars_of[o] > 0)) / 2) continue;
    for (std::size_t a = 0; a < V; ++a)
      for (std::size_t b = a + 1; b < V && vars_[a].operation == o; ++b)
        if (vars_[b].operation == o && !have.count(pair_key(a, b)))
          fail("no pair table for variables " + std::to_string(a) + " and " + std::to_string(b));
  }
}

// The regrasp graphs (offsets, CSR and indices were checked by validate()).
void CacheView::read_graphs(const CacheReader& r) {
  if (r.has(Section::RegraspGraphs)) {
    const auto gh = r.at<RegraspHeader>(Section::RegraspGraphs, 0, 1)[0];
    if (gh.dof != stride_) fail("section regrasp_graphs: dof " + std::to_string(gh.dof) + " differs from the joint stride " + std::to_string(stride_));
    const auto grecs = r.at<RegraspGraphRecord>(Section::RegraspGraphs, sizeof(RegraspHeader), gh.graph_count);
    for (const auto& g : grecs) {
      Graph v;
      v.record = &g;
      v.placements = r.at<double>(Section::RegraspGraphs, g.placements_offset, 13ull * g.placements).data();
      v.node_grasp = r.at<std::uint32_t>(Section::RegraspGraphs, g.node_grasp_offset, g.nodes).data();
      v.node_first = r.at<std::uint32_t>(Section::RegraspGraphs, g.node_first_offset, g.nodes + 1ull).data();
      v.inc_placement = r.at<std::uint32_t>(Section::RegraspGraphs, g.inc_placement_offset, g.incidences).data();
      v.component = r.at<std::uint32_t>(Section::RegraspGraphs, g.component_offset, g.nodes).data();
      v.witness = r.at<double>(Section::RegraspGraphs, g.inc_witness_offset, std::uint64_t{g.incidences} * (3 + stride_)).data();
      if (g.producer_operation >= ops_.size()) fail("regrasp graph of operation " + std::to_string(g.producer_operation) + " beyond the operations");
      graphs_.push_back(v);
    }
  }
}

void CacheView::read_keys(const CacheReader& r) {
  const std::size_t V = vars_.size();
  if (r.has(Section::Keys)) {
    const auto kh = r.at<KeysHeader>(Section::Keys, 0, 1)[0];
    value_keys_ = r.at<std::uint64_t>(Section::Keys, kh.values_offset, kh.value_keys);
    table_keys_ = r.at<std::uint64_t>(Section::Keys, kh.tables_offset, kh.table_keys);
    graph_keys_ = r.at<std::uint64_t>(Section::Keys, kh.graphs_offset, kh.graph_keys);
    // Keys that do not match what is there (a section dropped since) are not
    // used: --reuse then computes everything.
    has_keys_ = value_keys_.size() == V && table_keys_.size() == tables_.size() && graph_keys_.size() == graphs_.size();
    if (!has_keys_) value_keys_ = table_keys_ = graph_keys_ = {};
  }
}

void CacheView::read_geometry(const CacheReader& r) {
  const std::size_t V = vars_.size();
  const std::uint64_t N = value_part_.size();
  if (r.has(Section::Geometry)) {
    const auto& sec = r.section(Section::Geometry);
    auto geo = std::make_shared<cell::Geometry>(cell::decode_geometry(sec.data, sec.size, r.path()));
    if (geo->types.size() != team_.size() || geo->placements.size() != V)
      fail("section geometry does not match the team and the variables");
    value_boxes_ = r.array<float>(Section::ValueBoxes);  // validate(): present with geometry, 6 per value
    if (value_boxes_.size() != 6 * N) fail("section value_boxes does not match the values");
    geometry_ = std::move(geo);
  }
}

const CacheView::Graph* CacheView::graph(std::uint32_t producer) const {
  for (const auto& g : graphs_)
    if (g.record->producer_operation == producer) return &g;
  return nullptr;
}

}  // namespace teamgrasp::formats
