// `teamgrasp inspect CACHE.tgc [--verify] [--json]`: what a cache file holds.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "formats/cache.hpp"
#include "formats/cache_view.hpp"
#include "planner/csp.hpp"

namespace teamgrasp::cli {

namespace {

using namespace formats::cache;

struct InspectArgs {
  std::string cache;
  bool verify = false, json = false;
};

// What inspect reads of a cache, through bounds-checked views: the first
// thing that does not hold together is kept in `error` (the summary still
// prints what could be read).
struct Summary {
  explicit Summary(const formats::CacheReader& reader) : r(reader) {}
  const formats::CacheReader& r;
  std::vector<std::string> bad;  // sections whose checksum failed (--verify)
  std::vector<VariableRecord> vars;
  std::size_t grasps = 0, values = 0;
  std::vector<PairTableRecord> tables;
  std::vector<RegraspGraphRecord> graphs;
  Names names;
  bool have_names = false;
  int type_count = 0;
  std::vector<std::string> type_names;
  std::vector<std::vector<std::uint64_t>> by_type;  // values per variable per type
  std::string error;

  bool is_bad(Section k) const {
    for (const auto& b : bad)
      if (b == to_string(k)) return true;
    return false;
  }
  std::string var_name(std::uint32_t v) const {
    return have_names && v < names.variables.size() ? names.variables[v] : std::to_string(v);
  }
  std::string op_output(std::uint32_t o) const {
    return have_names && o < names.outputs.size() ? names.outputs[o] : std::to_string(o);
  }
};

void read_records(Summary& s) {
  const auto& r = s.r;
  try {
    const auto span = r.array<VariableRecord>(Section::Variables);
    s.vars.assign(span.begin(), span.end());
  } catch (const formats::CacheError& e) {
    s.error = e.what();
  }
  if (r.has(Section::GraspPart)) s.grasps = r.section(Section::GraspPart).size / 4;
  if (r.has(Section::ValuePart)) s.values = r.section(Section::ValuePart).size / 4;
  // Pair tables and regrasp graphs (when present and readable).
  try {
    if (r.has(Section::PairTables) && !s.is_bad(Section::PairTables)) {
      const auto h = r.at<PairTablesHeader>(Section::PairTables, 0, 1)[0];
      const auto recs = r.at<PairTableRecord>(Section::PairTables, sizeof(PairTablesHeader), h.table_count);
      s.tables.assign(recs.begin(), recs.end());
    }
    if (r.has(Section::RegraspGraphs) && !s.is_bad(Section::RegraspGraphs)) {
      const auto h = r.at<RegraspHeader>(Section::RegraspGraphs, 0, 1)[0];
      const auto recs = r.at<RegraspGraphRecord>(Section::RegraspGraphs, sizeof(RegraspHeader), h.graph_count);
      s.graphs.assign(recs.begin(), recs.end());
    }
  } catch (const formats::CacheError& e) {
    s.error = e.what();
  }
  // Names from the length-prefixed Names section (indices when it is missing or bad).
  try {
    if (!s.is_bad(Section::Names)) {
      s.names = r.names();
      s.have_names = true;
    }
  } catch (const formats::CacheError& e) {
    s.error = e.what();
  }
}

void count_by_type(Summary& s);

// Robot types: their names and the values per variable per type (GraspType).
void read_types(Summary& s) {
  const auto& r = s.r;
  try {
    s.type_count = r.has(Section::Meta) && !r.meta("type_count").empty() ? std::stoi(r.meta("type_count")) : 0;  // may throw: caught
  } catch (const std::exception&) {
    s.error = r.path() + ": metadata \"type_count\" is not a number";
  }
  s.type_count = std::clamp(s.type_count, 0, 64);
  for (int t = 0; t < s.type_count; ++t)
    s.type_names.push_back(s.have_names && static_cast<std::size_t>(t) < s.names.types.size() ? s.names.types[t]
                                                                                          : "type" + std::to_string(t));
  s.by_type.assign(s.vars.size(), std::vector<std::uint64_t>(std::max(s.type_count, 1), 0));
  try {
    if (s.type_count > 0 && r.has(Section::GraspType) && r.has(Section::ValueGrasp) && !s.is_bad(Section::GraspType) &&
        !s.is_bad(Section::ValueGrasp))
      count_by_type(s);
  } catch (const formats::CacheError& e) {
    s.error = e.what();
  }
}

void count_by_type(Summary& s) {
  const auto& r = s.r;
  const auto gtype = r.array<std::uint32_t>(Section::GraspType);
  const auto vgrasp = r.array<std::uint32_t>(Section::ValueGrasp);
  if (gtype.size() != s.grasps)
    throw formats::CacheError(r.path() + ": section grasp_type has " + std::to_string(gtype.size()) + " entries for " +
                              std::to_string(s.grasps) + " grasps");
  for (std::size_t g = 0; g < gtype.size(); ++g)
    if (gtype[g] >= static_cast<std::uint32_t>(s.type_count) || (g > 0 && gtype[g] < gtype[g - 1]))
      throw formats::CacheError(r.path() + ": section grasp_type: grasp " + std::to_string(g) + " has type " +
                                std::to_string(gtype[g]) + " (grasp ids must be type-major, types < " +
                                std::to_string(s.type_count) + ")");
  for (std::size_t v = 0; v < s.vars.size(); ++v)
    for (std::uint64_t i = 0; i < s.vars[v].value_count; ++i) {
      const std::uint64_t k = s.vars[v].first_value + i;
      if (k >= vgrasp.size() || vgrasp[k] >= gtype.size())
        throw formats::CacheError(r.path() + ": value " + std::to_string(k) + " out of range");
      ++s.by_type[v][gtype[vgrasp[k]]];
    }
}

nlohmann::json variables_json(const Summary& s) {
  auto out = nlohmann::json::array();
  for (std::size_t v = 0; v < s.vars.size(); ++v) {
    const auto& rec = s.vars[v];
    const std::string name = s.var_name(static_cast<std::uint32_t>(v));
    const bool named = s.have_names && rec.operation < s.names.operations.size() && v < s.names.variables.size();
    const std::string op = named ? s.names.operations[rec.operation] : std::to_string(rec.operation);
    const std::string input = named && name.size() > op.size() ? name.substr(op.size() + 1) : std::to_string(rec.input);
    out.push_back({{"name", name},
                   {"operation", op},
                   {"input", input},
                   {"operation_index", rec.operation},
                   {"input_index", rec.input},
                   {"values", rec.value_count}});
    if (s.type_count > 0) {
      nlohmann::json bt;
      for (int t = 0; t < s.type_count; ++t) bt[s.type_names[t]] = s.by_type[v][t];
      out.back()["values_by_type"] = bt;
    }
  }
  return out;
}

nlohmann::json types_json(const Summary& s) {
  auto out = nlohmann::json::array();
  for (int t = 0; t < s.type_count; ++t) {
    const std::string k = "type." + std::to_string(t) + ".";
    const std::string payload = s.r.meta(k + "payload");
    out.push_back({{"name", s.type_names[t]},
                   {"count", s.r.meta(k + "count")},
                   {"first_index", s.r.meta(k + "first_index")},
                   {"dof", s.r.meta(k + "dof")},
                   {"model", s.r.meta(k + "model")},
                   {"payload", payload.empty() ? nlohmann::json(nullptr) : nlohmann::json(payload)}});
  }
  return out;
}

void tables_and_graphs_json(const Summary& s, nlohmann::json& j) {
  j["pair_tables"] = nlohmann::json::array();
  for (const auto& t : s.tables)
    j["pair_tables"].push_back({{"operation", t.operation},
                                {"variable_a", s.var_name(t.var_a)},
                                {"variable_b", s.var_name(t.var_b)},
                                {"rows", t.rows},
                                {"columns", t.cols},
                                {"compatible", t.compatible}});
  j["regrasp_graphs"] = nlohmann::json::array();
  for (const auto& g : s.graphs)
    j["regrasp_graphs"].push_back({{"assembly", s.op_output(g.producer_operation)},
                                   {"producer_operation", g.producer_operation},
                                   {"nodes", g.nodes},
                                   {"edges", g.edges},
                                   {"components", g.components},
                                   {"placements", g.placements},
                                   {"unreachable_grasps", g.unreachable}});
}

// The Meta section's key=value lines but the per-variable ones.
nlohmann::json meta_json(const formats::CacheReader& r) {
  nlohmann::json m;
  std::string_view t = r.text(Section::Meta);
  std::size_t pos = 0;
  while (pos < t.size()) {
    std::size_t end = t.find('\n', pos);
    if (end == std::string_view::npos) end = t.size();
    const std::string line(t.substr(pos, end - pos));
    const auto eq = line.find('=');
    if (eq != std::string::npos && line.rfind("variable.", 0) != 0) m[line.substr(0, eq)] = line.substr(eq + 1);
    pos = end + 1;
  }
  return m;
}

void print_json(const Summary& s, bool verify) {
  const auto& r = s.r;
  const auto& h = r.header();
  nlohmann::json j;
  j["file"] = r.path();
  j["version"] = h.version;
  j["input_hash"] = hex64(h.input_hash);
  j["file_size"] = r.file_size();
  j["sections"] = nlohmann::json::array();
  for (const auto& sec : r.sections()) {
    nlohmann::json e{{"kind", to_string(sec.kind)}, {"id", static_cast<std::uint32_t>(sec.kind)}, {"offset", sec.offset},
                     {"size", sec.size}, {"checksum", hex64(sec.checksum)}};
    if (verify) e["ok"] = !s.is_bad(sec.kind);
    j["sections"].push_back(e);
  }
  j["variables"] = variables_json(s);
  j["types"] = types_json(s);
  j["grasps"] = s.grasps;
  j["values"] = s.values;
  tables_and_graphs_json(s, j);
  if (verify) j["verified"] = s.bad.empty();
  if (r.has(Section::Meta)) j["meta"] = meta_json(r);
  std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";  // names of a bad file may not be UTF-8
}

void print_header_text(const Summary& s, bool verify) {
  const auto& r = s.r;
  const auto& h = r.header();
  std::cout << "cache       " << r.path() << "\n";
  std::cout << "format      version " << h.version << ", " << r.file_size() << " bytes, input hash " << hex64(h.input_hash)
            << "\n";
  if (r.has(Section::Meta))
    std::cout << "made from   " << r.meta("problem") << " (" << r.meta("resolution") << ", seed " << r.meta("seed") << ")\n";
  if (s.type_count > 0) {
    std::cout << "team        " << r.meta("robot_count") << " robots:";
    for (int t = 0; t < s.type_count; ++t) {
      const std::string k = "type." + std::to_string(t) + ".";
      std::cout << (t ? "," : "") << " " << r.meta(k + "count") << " x " << s.type_names[t];
      if (!r.meta(k + "payload").empty()) std::cout << " (payload " << r.meta(k + "payload") << " kg)";
    }
    std::cout << "\n";
  }
  std::cout << "sections    " << r.sections().size() << "\n";
  for (const auto& sec : r.sections()) {
    std::cout << "            " << std::left << std::setw(15) << to_string(sec.kind) << std::right << " @" << std::setw(10)
              << sec.offset << std::setw(12) << sec.size << " B  " << hex64(sec.checksum);
    if (verify) std::cout << (s.is_bad(sec.kind) ? "  CORRUPT" : "  ok");
    std::cout << "\n";
  }
}

void print_text(const Summary& s, bool verify) {
  print_header_text(s, verify);
  std::cout << "grasps      " << s.grasps << "\nvalues      " << s.values << "\n";
  std::cout << "pair tables " << s.tables.size() << "\n";
  for (const auto& t : s.tables)
    std::cout << "            " << std::left << std::setw(30) << s.var_name(t.var_a) << " x " << std::setw(30)
              << s.var_name(t.var_b) << std::right << std::setw(6) << t.rows << " x " << std::setw(6) << t.cols
              << std::setw(10) << t.compatible << " compatible\n";
  std::cout << "regrasp     " << s.graphs.size() << " graphs\n";
  for (const auto& g : s.graphs)
    std::cout << "            " << std::left << std::setw(20) << s.op_output(g.producer_operation) << std::right
              << std::setw(3) << g.placements << " placements " << std::setw(6) << g.nodes << " grasps " << std::setw(10)
              << g.edges << " edges " << std::setw(4) << g.components << " components " << std::setw(6) << g.unreachable
              << " grasps no placement reaches\n";
  std::cout << "variables   " << s.vars.size() << "\n";
  for (std::size_t v = 0; v < s.vars.size(); ++v) {
    std::cout << "            " << std::left << std::setw(32) << s.var_name(static_cast<std::uint32_t>(v)) << std::right
              << std::setw(8) << s.vars[v].value_count << " values";
    if (s.type_count > 1) {
      std::cout << " (";
      for (int t = 0; t < s.type_count; ++t) std::cout << (t ? ", " : "") << s.type_names[t] << " " << s.by_type[v][t];
      std::cout << ")";
    }
    std::cout << "\n";
  }
}

// The verdict after the summary: checksums, then the contents as `plan`
// checks them (indices, offsets, counts, key order, names): the file is good
// only when they hold together. Their message names the section, so it goes
// before the summary's own.
int verdict(const Summary& s) {
  if (!s.bad.empty()) {
    std::string list;
    for (const auto& b : s.bad) list += (list.empty() ? "" : ", ") + b;
    std::cerr << "teamgrasp: error: " << s.r.path() << ": checksum mismatch in section(s) " << list
              << " (the file is corrupt)\n";
    return kBadInput;
  }
  try {
    s.r.validate();
    // Every check `plan` makes: the view across sections (every section
    // plan needs present and agreeing) and the CSP built.
    const formats::CacheView view(s.r);
    (void)planner::Csp::from_cache(view);
  } catch (const formats::CacheError& e) {
    std::cerr << "teamgrasp: error: " << e.what() << "\n";
    return kBadInput;
  }
  if (!s.error.empty()) {
    std::cerr << "teamgrasp: error: " << s.error << "\n";
    return kBadInput;
  }
  return kOk;
}

int run_inspect(const InspectArgs& a) {
  formats::CacheReader r;
  try {
    r = formats::CacheReader::open(a.cache, false);
  } catch (const formats::CacheError& e) {
    std::cerr << "teamgrasp: error: " << e.what() << "\n";
    return kBadInput;
  }
  Summary s(r);
  if (a.verify) s.bad = r.failed_checksums();
  read_records(s);
  read_types(s);
  if (a.json) print_json(s, a.verify);
  else print_text(s, a.verify);
  return verdict(s);
}

}  // namespace

std::function<int()> add_inspect(CLI::App& app) {
  auto a = std::make_shared<InspectArgs>();
  auto* cmd = app.add_subcommand("inspect", "Print the header, sections and per-variable value counts of a cache file");
  cmd->add_option("cache", a->cache, "cache file (.tgc)")->required();
  cmd->add_flag("--verify", a->verify, "recompute every section checksum; fail naming each corrupt section (every check plan makes on the contents runs either way)");
  cmd->add_flag("--json", a->json, "print one JSON object");
  return [a]() -> int { return run_inspect(*a); };
}

}  // namespace teamgrasp::cli
