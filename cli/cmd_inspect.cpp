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
struct InspectArgs {
  std::string cache;
  bool verify = false, json = false;
};
}  // namespace

std::function<int()> add_inspect(CLI::App& app) {
  auto a = std::make_shared<InspectArgs>();
  auto* cmd = app.add_subcommand("inspect", "Print the header, sections and per-variable value counts of a cache file");
  cmd->add_option("cache", a->cache, "cache file (.tgc)")->required();
  cmd->add_flag("--verify", a->verify, "recompute every section checksum; fail naming each corrupt section (every check plan makes on the contents runs either way)");
  cmd->add_flag("--json", a->json, "print one JSON object");
  return [a]() -> int {
    using namespace formats::cache;
    formats::CacheReader r;
    try {
      r = formats::CacheReader::open(a->cache, false);
    } catch (const formats::CacheError& e) {
      std::cerr << "teamgrasp: error: " << e.what() << "\n";
      return kBadInput;
    }
    std::vector<std::string> bad;
    if (a->verify) bad = r.failed_checksums();
    auto is_bad = [&](Section k) {
      for (const auto& b : bad)
        if (b == to_string(k)) return true;
      return false;
    };
    const auto& h = r.header();
    std::vector<VariableRecord> vars;
    std::string var_error;
    try {
      const auto span = r.array<VariableRecord>(Section::Variables);
      vars.assign(span.begin(), span.end());
    } catch (const formats::CacheError& e) {
      var_error = e.what();
    }
    std::size_t grasps = 0, values = 0;
    if (r.has(Section::GraspPart)) grasps = r.section(Section::GraspPart).size / 4;
    if (r.has(Section::ValuePart)) values = r.section(Section::ValuePart).size / 4;

    // Pair tables and regrasp graphs (when present and readable).
    std::vector<PairTableRecord> tables;
    std::vector<RegraspGraphRecord> graphs;
    try {
      if (r.has(Section::PairTables) && !is_bad(Section::PairTables)) {
        const auto h = r.at<PairTablesHeader>(Section::PairTables, 0, 1)[0];
        const auto recs = r.at<PairTableRecord>(Section::PairTables, sizeof(PairTablesHeader), h.table_count);
        tables.assign(recs.begin(), recs.end());
      }
      if (r.has(Section::RegraspGraphs) && !is_bad(Section::RegraspGraphs)) {
        const auto h = r.at<RegraspHeader>(Section::RegraspGraphs, 0, 1)[0];
        const auto recs = r.at<RegraspGraphRecord>(Section::RegraspGraphs, sizeof(RegraspHeader), h.graph_count);
        graphs.assign(recs.begin(), recs.end());
      }
    } catch (const formats::CacheError& e) {
      var_error = e.what();
    }
    // Names from the length-prefixed Names section (indices when it is missing or bad).
    Names names;
    bool have_names = false;
    try {
      if (!is_bad(Section::Names)) {
        names = r.names();
        have_names = true;
      }
    } catch (const formats::CacheError& e) {
      var_error = e.what();
    }
    // Robot types: values per variable per type (GraspType).
    int type_count = 0;
    try {
      type_count = r.has(Section::Meta) && !r.meta("type_count").empty() ? std::stoi(r.meta("type_count")) : 0;  // may throw: caught
    } catch (const std::exception&) {
      var_error = r.path() + ": metadata \"type_count\" is not a number";
    }
    type_count = std::clamp(type_count, 0, 64);
    std::vector<std::string> type_names;
    for (int t = 0; t < type_count; ++t)
      type_names.push_back(have_names && static_cast<std::size_t>(t) < names.types.size() ? names.types[t]
                                                                                       : "type" + std::to_string(t));
    std::vector<std::vector<std::uint64_t>> by_type(vars.size(), std::vector<std::uint64_t>(std::max(type_count, 1), 0));
    try {
      if (type_count > 0 && r.has(Section::GraspType) && r.has(Section::ValueGrasp) && !is_bad(Section::GraspType) &&
          !is_bad(Section::ValueGrasp)) {
        const auto gtype = r.array<std::uint32_t>(Section::GraspType);
        const auto vgrasp = r.array<std::uint32_t>(Section::ValueGrasp);
        if (gtype.size() != grasps)
          throw formats::CacheError(r.path() + ": section grasp_type has " + std::to_string(gtype.size()) +
                                    " entries for " + std::to_string(grasps) + " grasps");
        for (std::size_t g = 0; g < gtype.size(); ++g)
          if (gtype[g] >= static_cast<std::uint32_t>(type_count) || (g > 0 && gtype[g] < gtype[g - 1]))
            throw formats::CacheError(r.path() + ": section grasp_type: grasp " + std::to_string(g) +
                                      " has type " + std::to_string(gtype[g]) + " (grasp ids must be type-major, types < " +
                                      std::to_string(type_count) + ")");
        for (std::size_t v = 0; v < vars.size(); ++v)
          for (std::uint64_t i = 0; i < vars[v].value_count; ++i) {
            const std::uint64_t k = vars[v].first_value + i;
            if (k >= vgrasp.size() || vgrasp[k] >= gtype.size())
              throw formats::CacheError(r.path() + ": value " + std::to_string(k) + " out of range");
            ++by_type[v][gtype[vgrasp[k]]];
          }
      }
    } catch (const formats::CacheError& e) {
      var_error = e.what();
    }
    auto var_name = [&](std::uint32_t v) {
      return have_names && v < names.variables.size() ? names.variables[v] : std::to_string(v);
    };
    auto op_output = [&](std::uint32_t o) {
      return have_names && o < names.outputs.size() ? names.outputs[o] : std::to_string(o);
    };
    if (a->json) {
      nlohmann::json j;
      j["file"] = r.path();
      j["version"] = h.version;
      j["input_hash"] = hex64(h.input_hash);
      j["file_size"] = r.file_size();
      j["sections"] = nlohmann::json::array();
      for (const auto& s : r.sections()) {
        nlohmann::json e{{"kind", to_string(s.kind)}, {"id", static_cast<std::uint32_t>(s.kind)}, {"offset", s.offset},
                         {"size", s.size}, {"checksum", hex64(s.checksum)}};
        if (a->verify) e["ok"] = !is_bad(s.kind);
        j["sections"].push_back(e);
      }
      j["variables"] = nlohmann::json::array();
      for (std::size_t v = 0; v < vars.size(); ++v) {
        const std::string name = var_name(static_cast<std::uint32_t>(v));
        const bool named = have_names && vars[v].operation < names.operations.size() && v < names.variables.size();
        const std::string op = named ? names.operations[vars[v].operation] : std::to_string(vars[v].operation);
        const std::string input = named && name.size() > op.size() ? name.substr(op.size() + 1) : std::to_string(vars[v].input);
        j["variables"].push_back({{"name", name},
                                  {"operation", op},
                                  {"input", input},
                                  {"operation_index", vars[v].operation},
                                  {"input_index", vars[v].input},
                                  {"values", vars[v].value_count}});
        if (type_count > 0) {
          nlohmann::json bt;
          for (int t = 0; t < type_count; ++t) bt[type_names[t]] = by_type[v][t];
          j["variables"].back()["values_by_type"] = bt;
        }
      }
      j["types"] = nlohmann::json::array();
      for (int t = 0; t < type_count; ++t) {
        const std::string k = "type." + std::to_string(t) + ".";
        const std::string payload = r.meta(k + "payload");
        j["types"].push_back({{"name", type_names[t]},
                              {"count", r.meta(k + "count")},
                              {"first_index", r.meta(k + "first_index")},
                              {"dof", r.meta(k + "dof")},
                              {"model", r.meta(k + "model")},
                              {"payload", payload.empty() ? nlohmann::json(nullptr) : nlohmann::json(payload)}});
      }
      j["grasps"] = grasps;
      j["values"] = values;
      j["pair_tables"] = nlohmann::json::array();
      for (const auto& t : tables)
        j["pair_tables"].push_back({{"operation", t.operation},
                                    {"variable_a", var_name(t.var_a)},
                                    {"variable_b", var_name(t.var_b)},
                                    {"rows", t.rows},
                                    {"columns", t.cols},
                                    {"compatible", t.compatible}});
      j["regrasp_graphs"] = nlohmann::json::array();
      for (const auto& g : graphs)
        j["regrasp_graphs"].push_back({{"assembly", op_output(g.producer_operation)},
                                       {"producer_operation", g.producer_operation},
                                       {"nodes", g.nodes},
                                       {"edges", g.edges},
                                       {"components", g.components},
                                       {"placements", g.placements},
                                       {"unreachable_grasps", g.unreachable}});
      if (a->verify) j["verified"] = bad.empty();
      if (r.has(Section::Meta)) {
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
        j["meta"] = m;
      }
      std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";  // names of a bad file may not be UTF-8
    } else {
      std::cout << "cache       " << r.path() << "\n";
      std::cout << "format      version " << h.version << ", " << r.file_size() << " bytes, input hash "
                << hex64(h.input_hash) << "\n";
      if (r.has(Section::Meta))
        std::cout << "made from   " << r.meta("problem") << " (" << r.meta("resolution") << ", seed " << r.meta("seed")
                  << ")\n";
      if (type_count > 0) {
        std::cout << "team        " << r.meta("robot_count") << " robots:";
        for (int t = 0; t < type_count; ++t) {
          const std::string k = "type." + std::to_string(t) + ".";
          std::cout << (t ? "," : "") << " " << r.meta(k + "count") << " x " << type_names[t];
          if (!r.meta(k + "payload").empty()) std::cout << " (payload " << r.meta(k + "payload") << " kg)";
        }
        std::cout << "\n";
      }
      std::cout << "sections    " << r.sections().size() << "\n";
      for (const auto& s : r.sections()) {
        std::cout << "            " << std::left << std::setw(15) << to_string(s.kind) << std::right << " @"
                  << std::setw(10) << s.offset << std::setw(12) << s.size << " B  " << hex64(s.checksum);
        if (a->verify) std::cout << (is_bad(s.kind) ? "  CORRUPT" : "  ok");
        std::cout << "\n";
      }
      std::cout << "grasps      " << grasps << "\nvalues      " << values << "\n";
      std::cout << "pair tables " << tables.size() << "\n";
      for (const auto& t : tables)
        std::cout << "            " << std::left << std::setw(30) << var_name(t.var_a) << " x " << std::setw(30)
                  << var_name(t.var_b) << std::right << std::setw(6) << t.rows << " x " << std::setw(6) << t.cols
                  << std::setw(10) << t.compatible << " compatible\n";
      std::cout << "regrasp     " << graphs.size() << " graphs\n";
      for (const auto& g : graphs)
        std::cout << "            " << std::left << std::setw(20) << op_output(g.producer_operation)
                  << std::right << std::setw(3) << g.placements << " placements " << std::setw(6) << g.nodes
                  << " grasps " << std::setw(10) << g.edges << " edges " << std::setw(4) << g.components
                  << " components " << std::setw(6) << g.unreachable << " grasps no placement reaches\n";
      std::cout << "variables   " << vars.size() << "\n";
      for (std::size_t v = 0; v < vars.size(); ++v) {
        std::cout << "            " << std::left << std::setw(32)
                  << var_name(static_cast<std::uint32_t>(v)) << std::right
                  << std::setw(8) << vars[v].value_count << " values";
        if (type_count > 1) {
          std::cout << " (";
          for (int t = 0; t < type_count; ++t) std::cout << (t ? ", " : "") << type_names[t] << " " << by_type[v][t];
          std::cout << ")";
        }
        std::cout << "\n";
      }
    }
    if (!bad.empty()) {
      std::string list;
      for (const auto& b : bad) list += (list.empty() ? "" : ", ") + b;
      std::cerr << "teamgrasp: error: " << r.path() << ": checksum mismatch in section(s) " << list
                << " (the file is corrupt)\n";
      return kBadInput;
    }
    // The contents, as `plan` checks them (indices, offsets, counts, key
    // order, names): the file is good only when they hold together. Their
    // message names the section, so it goes before the summary's own.
    try {
      r.validate();
      // Every check `plan` makes: the view across sections (every section
      // plan needs present and agreeing) and the CSP built.
      const formats::CacheView view(r);
      (void)planner::Csp::from_cache(view);
    } catch (const formats::CacheError& e) {
      std::cerr << "teamgrasp: error: " << e.what() << "\n";
      return kBadInput;
    }
    if (!var_error.empty()) {
      std::cerr << "teamgrasp: error: " << var_error << "\n";
      return kBadInput;
    }
    return kOk;
  };
}

}  // namespace teamgrasp::cli
