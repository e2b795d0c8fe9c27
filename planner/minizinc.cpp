#include "planner/minizinc.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <fstream>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "formats/temporaries.hpp"

namespace teamgrasp::planner {

namespace {

// Appends numbers without a stream (the data of a default-resolution cache
// runs to millions of tuples).
struct Out {
  std::string s;
  Out& operator<<(const std::string& t) {
    s += t;
    return *this;
  }
  Out& operator<<(const char* t) {
    s += t;
    return *this;
  }
  Out& operator<<(char c) {
    s += c;
    return *this;
  }
  template <class I>
  Out& operator<<(I v)
    requires std::is_integral_v<I>
  {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    s.append(buf, r.ptr);
    return *this;
  }
};

// "T12": a table's name in the data file.
std::string table_name(char kind, std::size_t k) {
  std::string s(1, kind);
  s += std::to_string(k);
  return s;
}

// A two- or three-column table literal, [| a, b | c, d |]; an empty one
// as array2d, so that its index sets stay well formed.
void table_rows(Out& d, const std::string& name, int cols, const std::vector<std::uint32_t>& flat) {
  if (flat.empty()) {
    d << name << " = array2d(1..0, 1.." << cols << ", []);\n";
    return;
  }
  d << name << " = [|";
  for (std::size_t i = 0; i < flat.size(); ++i) {
    d << (i == 0 ? " " : i % cols == 0 ? " | " : ", ");
    d << flat[i];
  }
  d << " |];\n";
}

std::vector<std::uint32_t> distinct(std::vector<std::uint32_t> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// The model's opening: what it holds, the values x and the transfer predicate.
void write_model_head(Out& m, int V) {
  m << "% teamgrasp CSP exported from a cache (planner/minizinc.hpp describes the model).\n"
       "% x[v]: the value of variable v, 1..n[v] (cache value index + 1).\n"
       "% Collision constraints: positive tables of allowed pairs T<k>.\n"
       "% Transfers: keep[j] = 1 when option j (a source variable of the producing\n"
       "% operation) keeps its grasp into its consumer variable; g[v] = the grasp key\n"
       "% of x[v] (element G<v>); h[j] = the key kept (0: none); table S<j> over\n"
       "% (source key, h, keep) holds (k, 0, 0) for every key and (k, k, 1) for the\n"
       "% shared keys, table C<j> over (consumer key, h) (k, 0) and (k, k).\n"
       "% t[k] = the option kept for target k\n"
       "% (0 = regrasp). Team: per operation and robot type, inputs plus carriers\n"
       "% within the count (global_cardinality). Minimise the regrasps.\n"
       "include \"table.mzn\";\ninclude \"global_cardinality_low_up.mzn\";\n";
  m << "int: V = " << V << ";\narray[1..V] of int: n;\narray[1..V] of var 1..max(n): x;\n";
  m << "constraint forall(v in 1..V)(x[v] <= n[v]);\n";
  m << "predicate transfer(var int: gs, var int: gc, var int: h, var 0..1: kept, array[int, 1..3] of int: S,\n"
       "                     array[int, 1..2] of int: C) = table([gs, h, kept], S) /\\ table([gc, h], C);\n";
}

// The collision constraints: a table T<k> of the allowed pairs for each pair
// of one operation's variables. `flat` is scratch.
void write_collisions(Out& m, Out& d, const Csp& csp, std::vector<std::uint32_t>& flat, MiniZincStats& stats) {
  const int V = csp.variable_count();
  int table = 0;
  for (int a = 0; a < V; ++a)
    for (int b = a + 1; b < V && csp.linked(a, b); ++b) {  // an operation's variables are contiguous
      ++table;
      m << "array[int, 1..2] of int: T" << table << ";\nconstraint table([x[" << a + 1 << "], x[" << b + 1 << "]], T"
        << table << ");  % " << csp.variable(a).name << " x " << csp.variable(b).name << "\n";
      flat.clear();
      for (std::uint32_t i = 0; i < csp.variable(a).size; ++i)
        for (std::uint32_t j = 0; j < csp.variable(b).size; ++j)
          if (csp.compatible(a, i, b, j)) {
            flat.push_back(i + 1);
            flat.push_back(j + 1);
          }
      stats.collision_tuples += flat.size() / 2;
      table_rows(d, table_name('T', table), 2, flat);
    }
  stats.collision_tables = table;
}

// The grasp key g[v] of each variable's value, the keys renumbered 1..NG in
// ascending order (cache keys are 32-bit unsigned, MiniZinc's integers
// signed). Returns the renumbered key of every value, per variable.
std::vector<std::vector<std::uint32_t>> write_grasp_keys(Out& m, Out& d, const Csp& csp) {
  const int V = csp.variable_count();
  std::vector<std::uint32_t> all_keys;
  for (int v = 0; v < V; ++v) all_keys.insert(all_keys.end(), csp.variable(v).grasp, csp.variable(v).grasp + csp.variable(v).size);
  all_keys = distinct(all_keys);
  std::vector<std::vector<std::uint32_t>> key_of(V);
  m << "int: NG = " << all_keys.size() << ";  % distinct grasp keys\n";
  m << "array[1..V] of var 1..max(1, NG): g;  % the grasp key (index) of x[v]\n";
  for (int v = 0; v < V; ++v) {
    m << "array[int] of int: G" << v + 1 << ";  % grasp key index of each value of " << csp.variable(v).name << "\n";
    m << "constraint g[" << v + 1 << "] = G" << v + 1 << "[x[" << v + 1 << "]];\n";
    d << "G" << v + 1 << " = [";
    for (std::uint32_t i = 0; i < csp.variable(v).size; ++i) {
      const auto id = static_cast<std::uint32_t>(
          std::lower_bound(all_keys.begin(), all_keys.end(), csp.variable(v).grasp[i]) - all_keys.begin() + 1);
      key_of[v].push_back(id);
      d << (i ? "," : "") << id;
    }
    d << "];\n";
  }
  return key_of;
}

// The transfer options: per target k (consumed output, in target order)
// its options, numbered j = first_option[k] + 1 .. first_option[k + 1].
struct TransferOptions {
  std::vector<int> first_option;
  std::vector<std::vector<TransferConstraint>> options;
  int max_options = 0;
};

TransferOptions transfer_options_of(const Csp& csp) {
  const auto& targets = csp.transfer_targets();
  const int NK = static_cast<int>(targets.size());
  TransferOptions to;
  to.first_option.assign(NK + 1, 0);
  to.options.resize(NK);
  for (int k = 0; k < NK; ++k) {
    to.options[k] = csp.transfer_options(targets[k]);
    to.first_option[k + 1] = to.first_option[k] + static_cast<int>(to.options[k].size());
    to.max_options = std::max<int>(to.max_options, static_cast<int>(to.options[k].size()));
  }
  return to;
}

// The tables of option j, from source s's keys into consumer c's.
// h[j] = the key kept (0: none). S<j> over (source key, h, keep): (k, 0, 0)
// for every key of the source, (k, k, 1) for every key the two share; C<j>
// over (consumer key, h): (k, 0) for every key of the consumer, (k, k) for
// every shared key. Linear in the keys, and the constraints x - g - h - g - x
// form a tree, so they prune as one table over (source value, consumer
// value, keep) would.
void write_transfer_tables(Out& d, int j, const std::vector<std::uint32_t>& source_keys,
                           const std::vector<std::uint32_t>& consumer_keys, std::vector<std::uint32_t>& flat,
                           MiniZincStats& stats) {
  const auto ks = distinct(source_keys), kc = distinct(consumer_keys);
  std::vector<std::uint32_t> shared;
  std::set_intersection(ks.begin(), ks.end(), kc.begin(), kc.end(), std::back_inserter(shared));
  flat.clear();
  for (std::uint32_t k : ks) flat.insert(flat.end(), {k, 0u, 0u});
  for (std::uint32_t k : shared) flat.insert(flat.end(), {k, k, 1u});
  stats.transfer_tuples += flat.size() / 3;
  table_rows(d, table_name('S', j), 3, flat);
  flat.clear();
  for (std::uint32_t k : kc) flat.insert(flat.end(), {k, 0u});
  for (std::uint32_t k : shared) flat.insert(flat.end(), {k, k});
  stats.transfer_tuples += flat.size() / 2;
  table_rows(d, table_name('C', j), 2, flat);
}

// The transfers: t[k] the option kept for target k, keep[j] and h[j] per
// option, and each option's tables. `flat` is scratch.
void write_transfers(Out& m, Out& d, const Csp& csp, const TransferOptions& to,
                     const std::vector<std::vector<std::uint32_t>>& key_of, std::vector<std::uint32_t>& flat,
                     MiniZincStats& stats) {
  const auto& targets = csp.transfer_targets();
  const int NK = static_cast<int>(targets.size());
  const int J = to.first_option[NK];
  stats.transfer_options = J;
  m << "int: NK = " << NK << ";  % transfer targets (consumed outputs)\n";
  m << "array[1..NK] of var 0.." << to.max_options << ": t;\n";
  m << "array[1.." << J << "] of var 0..1: keep;\n";
  m << "array[1.." << J << "] of var 0..max(1, NG): h;  % the grasp key option j keeps (0: none)\n";
  for (int k = 0; k < NK; ++k) {
    const int c = targets[k];
    const int mk = static_cast<int>(to.options[k].size());
    m << "constraint t[" << k + 1 << "] <= " << mk << ";  % into " << csp.variable(c).name << "\n";
    for (int i = 0; i < mk; ++i) {
      const int j = to.first_option[k] + i + 1;
      const int s = to.options[k][i].source;
      m << "constraint keep[" << j << "] = bool2int(t[" << k + 1 << "] = " << i + 1 << ");\n";
      m << "array[int, 1..3] of int: S" << j << ";\narray[int, 1..2] of int: C" << j << ";\nconstraint transfer(g[" << s + 1
        << "], g[" << c + 1 << "], h[" << j << "], keep[" << j << "], S" << j << ", C" << j << ");  % "
        << csp.variable(s).name << " keeps its grasp into " << csp.variable(c).name << "\n";
      write_transfer_tables(d, j, key_of[s], key_of[c], flat, stats);
    }
  }
}

// The team's counts and the robot type y[v] of every variable's value.
void write_team(Out& m, Out& d, const Csp& csp) {
  const int V = csp.variable_count();
  const int NT = csp.type_count();
  m << "% Team: " << NT << " robot type(s); Y<v> = the type (1-based) of each value of variable v.\n";
  m << "int: NT = " << NT << ";\narray[1..NT] of int: team;\n";
  d << "team = [";
  for (int t = 0; t < NT; ++t) d << (t ? ", " : "") << csp.team_type(t).count;
  d << "];  % ";
  for (int t = 0; t < NT; ++t) d << (t ? ", " : "") << csp.team_type(t).name;
  d << "\n";
  m << "array[1..V] of var 1..NT: y;  % the robot type of x[v]\n";
  for (int v = 0; v < V; ++v) {
    m << "array[int] of int: Y" << v + 1 << ";\nconstraint y[" << v + 1 << "] = Y" << v + 1 << "[x[" << v + 1 << "]];\n";
    d << "Y" << v + 1 << " = [";
    for (std::uint32_t i = 0; i < csp.variable(v).size; ++i) d << (i ? "," : "") << csp.variable(v).type[i] + 1;
    d << "];\n";
  }
}

// The team limits: w[k] the type of target k's carrier; at every operation,
// per type, its inputs of that type plus the carriers of that type passing
// through it within the count.
void write_team_limits(Out& m, const Csp& csp, const TransferOptions& to) {
  const auto& targets = csp.transfer_targets();
  const int NK = static_cast<int>(targets.size());
  m << "array[1..NK] of var 0..NT: w;  % the type of the robot that carries target k's input (0: regrasp)\n";
  for (int k = 0; k < NK; ++k) {
    m << "constraint w[" << k + 1 << "] = [0";
    for (const auto& o : to.options[k]) m << ", y[" << o.source + 1 << "]";
    m << "][t[" << k + 1 << "] + 1];\n";
  }
  std::vector<int> target_index(csp.variable_count(), -1);
  for (int k = 0; k < NK; ++k) target_index[targets[k]] = k;
  for (int o = 0; o < csp.operation_count(); ++o) {
    m << "constraint global_cardinality_low_up([";
    bool first = true;
    for (int k = 0; k < csp.operation(o).variable_count; ++k) {
      m << (first ? "" : ", ") << "y[" << csp.operation(o).first_variable + k + 1 << "]";
      first = false;
    }
    for (int c : csp.spanning(o)) {
      m << (first ? "" : ", ") << "w[" << target_index[c] + 1 << "]";
      first = false;
    }
    m << "], [r | r in 1..NT], [0 | r in 1..NT], team);  % robots at " << csp.operation(o).name << "\n";
  }
}

// The objective, the search annotation and the output.
void write_objective(Out& m) {
  m << "var 0..NK: regrasps = NK - sum(keep);\n";
  m << "solve :: seq_search([int_search(keep, input_order, indomain_max), int_search(x, first_fail, indomain_min)])\n"
       "  minimize regrasps;\n";
  m << "output [\"regrasps=\\(regrasps)\\n\", \"x=\\(x)\\n\", \"t=\\(t)\\n\"];\n";
}

}  // namespace

MiniZincExport minizinc_export(const Csp& csp) {
  MiniZincExport ex;
  Out m, d;
  const int V = csp.variable_count();
  write_model_head(m, V);
  d << "n = [";
  for (int v = 0; v < V; ++v) d << (v ? ", " : "") << csp.variable(v).size;
  d << "];\n";
  std::vector<std::uint32_t> flat;  // every table's rows, one after the other
  write_collisions(m, d, csp, flat, ex.stats);
  const auto key_of = write_grasp_keys(m, d, csp);
  // Transfers: options j = 1..J in target order.
  const TransferOptions options = transfer_options_of(csp);
  write_transfers(m, d, csp, options, key_of, flat, ex.stats);
  // The team: the type of every value; at every operation, per type, its
  // inputs of that type plus the carriers of that type passing through it.
  write_team(m, d, csp);
  write_team_limits(m, csp, options);
  write_objective(m);
  ex.model = std::move(m.s);
  ex.data = std::move(d.s);
  return ex;
}

MiniZincStats write_minizinc(const Csp& csp, const std::string& dir) {
  const auto ex = minizinc_export(csp);
  // Both files through temporaries (formats/temporaries.hpp), renamed once
  // both are whole; a failure leaves no new file (the data is removed again
  // when the model cannot take its name). Throws formats::WriteError.
  formats::TemporaryFile dzn(dir + "/teamgrasp.dzn"), mzn(dir + "/teamgrasp.mzn");
  dzn.write(ex.data.data(), ex.data.size());
  mzn.write(ex.model.data(), ex.model.size());
  dzn.commit(formats::Flush::Rename);
  try {
    mzn.commit(formats::Flush::Rename);
  } catch (...) {
    std::remove((dir + "/teamgrasp.dzn").c_str());  // not the data of one model beside another's
    throw;
  }
  return ex.stats;
}

MiniZincOutcome parse_solutions(const std::string& output,
                                const std::function<bool(const std::string& line, int& regrasps)>& regrasps_of,
                                int initial) {
  MiniZincOutcome r;
  std::size_t pos = 0;
  int pending = initial;  // the objective of the solution being printed
  while (pos < output.size()) {
    std::size_t end = output.find('\n', pos);
    if (end == std::string::npos) end = output.size();
    std::string line = output.substr(pos, end - pos);
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line == "----------") {
      ++r.solutions;
      r.regrasps = pending;
    } else if (line == "==========") {
      r.optimal = r.solutions > 0;
    } else if (line == "=====UNSATISFIABLE=====") {
      r.unsatisfiable = true;
    } else {
      int v = -1;
      if (regrasps_of(line, v)) pending = v;
    }
  }
  return r;
}

MiniZincOutcome parse_minizinc_output(const std::string& output) {
  return parse_solutions(output, [](const std::string& line, int& v) {
    if (line.rfind("regrasps=", 0) != 0) return false;
    const auto res = std::from_chars(line.data() + 9, line.data() + line.size(), v);
    if (res.ec != std::errc()) v = -1;
    return true;
  });
}

}  // namespace teamgrasp::planner
