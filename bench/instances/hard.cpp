#include "hard.hpp"

#include <algorithm>
#include <random>
#include <set>
#include <stdexcept>

#include "oracle.hpp"

namespace teamgrasp::instances {

namespace {

std::uint64_t hash6(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d, std::uint64_t e, std::uint64_t f) {
  std::uint64_t h = 1469598103934665603ULL;
  for (std::uint64_t v : {a, b, c, d, e, f}) {
    h = (h ^ v) * 1099511628211ULL;
    h ^= h >> 29;
  }
  h *= 0xbf58476d1ce4e5b9ULL;
  return h ^ (h >> 31);
}

// A key implies its type: the type sits in the top bits.
std::uint32_t make_key(int type, std::uint32_t local) { return (static_cast<std::uint32_t>(type) << 24) | local; }

// What the collision predicate reads (shared by the Instance's std::function).
struct Tables {
  std::uint64_t seed = 0;
  std::uint32_t threshold = 0;                    // out of 1 << 20
  std::vector<int> gadget_in;                     // per operation: the gadget's fed input, or -1
  std::vector<std::vector<std::vector<char>>> in_key, out_key;  // [o][k][i]: key of the producer / of the consumer's input
  std::vector<std::vector<int>> planted;
  bool forbidden(int o, int a, std::uint32_t i, int b, std::uint32_t j) const {
    const int g = gadget_in[o];
    if (g < 0) return false;
    if (a == g && b != g) return in_key[o][a][i] && out_key[o][b][j];
    if (b == g && a != g) return in_key[o][b][j] && out_key[o][a][i];
    return false;
  }
  bool compatible(int o, int a, std::uint32_t i, int b, std::uint32_t j) const {
    if (a > b) return compatible(o, b, j, a, i);
    if (forbidden(o, a, i, b, j)) return false;
    if (planted[o][a] == static_cast<int>(i) && planted[o][b] == static_cast<int>(j)) return true;
    return (hash6(seed, o, a, i, b, j) & ((1u << 20) - 1)) < threshold;
  }
};

struct Structure {
  std::vector<std::vector<int>> fed;  // per operation: its producers, ascending (its first inputs)
  std::vector<int> slot;              // per operation: the input of its consumer it feeds
};

Structure structure_of(const Blueprint& b) {
  const int O = static_cast<int>(b.consumer.size());
  if (static_cast<int>(b.parts.size()) != O) throw std::logic_error(b.name + ": parts per operation");
  Structure s;
  s.fed.resize(O);
  s.slot.assign(O, -1);
  for (int p = 0; p < O; ++p) {
    const int c = b.consumer[p];
    if (c < 0) continue;
    if (c <= p || c >= O) throw std::logic_error(b.name + ": a consumer must come after its producer");
    s.slot[p] = static_cast<int>(s.fed[c].size());
    s.fed[c].push_back(p);
  }
  return s;
}

std::vector<int> types_or_zero(const std::vector<std::vector<int>>& v, int o) {
  if (o < static_cast<int>(v.size()) && !v[o].empty()) return v[o];
  return {0};
}

std::set<std::uint32_t> keys_of_operation(const Instance& in, int o) {
  std::set<std::uint32_t> s;
  for (const auto& x : in.ops[o]) s.insert(x.key.begin(), x.key.end());
  return s;
}

// Planted transfer decisions: per producer, whether the planted plan keeps
// its output's grasp (a gadget or a team pair keeps exactly one of its two).
std::vector<char> planted_kept(const Blueprint& b, std::mt19937_64& rng) {
  const int O = static_cast<int>(b.consumer.size());
  std::vector<char> kept(O, 0);
  for (int p = 0; p < O; ++p) kept[p] = b.consumer[p] >= 0;
  for (int p : b.forced) kept[p] = 0;
  for (const auto& [p, o] : b.gadgets) {
    const bool keep_in = rng() % 2;
    kept[p] = keep_in;
    kept[o] = !keep_in;
  }
  for (const auto& [p1, p2] : b.team_pairs) {
    const bool first = rng() % 2;
    kept[p1] = first;
    kept[p2] = !first;
  }
  return kept;
}

int inputs_of(const Blueprint& b, const Structure& st, int o) { return static_cast<int>(st.fed[o].size()) + b.parts[o]; }

// Per kept transfer: the producer's input whose grasp it keeps (-1: none).
std::vector<int> planted_sources(const Blueprint& b, const Structure& st, const std::vector<char>& kept,
                                 std::mt19937_64& rng) {
  const int O = static_cast<int>(b.consumer.size());
  std::vector<int> src(O, -1);
  for (int p = 0; p < O; ++p)
    if (kept[p]) src[p] = static_cast<int>(rng() % inputs_of(b, st, p));
  return src;
}

// A value being drawn: its key, and whether the planted plan takes it.
struct Value {
  std::uint32_t key;
  bool planted;
};

// A part input's values: own keys of its operation's part types, one planted.
std::vector<Value> part_values(const Blueprint& b, int o, std::uint32_t own, std::mt19937_64& rng) {
  const std::uint32_t G = static_cast<std::uint32_t>(b.keys);
  std::vector<Value> vals;
  const auto types = types_or_zero(b.part_types, o);
  for (int i = 0; i < b.values; ++i) {
    const std::uint32_t r = static_cast<std::uint32_t>(rng() % G);
    vals.push_back({make_key(types[r % types.size()], own + r), false});
  }
  vals[rng() % vals.size()].planted = true;
  return vals;
}

// Keys of producer p that an input it feeds may not copy: when p holds a
// gadget, its fed input c's producer keys, and (when the planted plan keeps
// c's transfer) the planted keys of p's other inputs.
std::set<std::uint32_t> gadget_exclusions(const Instance& in, const Tables& tab, const std::vector<char>& kept, int p) {
  std::set<std::uint32_t> exclude;
  if (tab.gadget_in[p] >= 0) {
    const int c = tab.gadget_in[p];
    const auto pk = keys_of_operation(in, in.ops[p][c].producer);
    for (std::uint32_t key : in.ops[p][c].key)
      if (pk.count(key)) exclude.insert(key);
    if (kept[in.ops[p][c].producer])
      for (int s = 0; s < static_cast<int>(in.ops[p].size()); ++s)
        if (s != c) exclude.insert(in.ops[p][s].key[in.planted_value[p][s]]);
  }
  return exclude;
}

// What one draw decides before the values: the planted transfers and sources.
struct Planted {
  std::vector<char> kept;
  std::vector<int> src;
};

// Input k of operation o, fed by its producer: the planted value (the kept
// source's planted key, or an own key), then copies of the producer's keys
// (a fraction b.match) and own keys. False when the planted source conflicts
// with a gadget (the draw must start again).
bool fed_values(const Blueprint& b, const Structure& st, int o, int k, std::uint32_t own, const Planted& pl,
                std::mt19937_64& rng, Instance& in, const Tables& tab, std::vector<Value>& vals) {
  const std::uint32_t G = static_cast<std::uint32_t>(b.keys);
  const int p = st.fed[o][k];
  in.ops[o][k].producer = p;
  const auto types = types_or_zero(b.fresh_types, o);
  auto fresh = [&]() {
    const std::uint32_t r = static_cast<std::uint32_t>(rng() % G);
    return make_key(types[r % types.size()], own + r);
  };
  // Keys of p this input may copy.
  const std::set<std::uint32_t> exclude = gadget_exclusions(in, tab, pl.kept, p);
  std::vector<std::uint32_t> E;
  for (std::uint32_t key : keys_of_operation(in, p))
    if (!exclude.count(key)) E.push_back(key);
  if (pl.kept[p]) {
    const std::uint32_t key = in.ops[p][pl.src[p]].key[in.planted_value[p][pl.src[p]]];
    if (exclude.count(key)) return false;  // the planted source conflicts with the gadget: draw again
    vals.push_back({key, true});
    in.planted_source[o][k] = pl.src[p];
  } else {
    vals.push_back({fresh(), true});
  }
  for (int i = 1; i < b.values; ++i) {
    const bool copy = !E.empty() && std::uniform_real_distribution<>(0, 1)(rng) < b.match;
    vals.push_back({copy ? E[rng() % E.size()] : fresh(), false});
  }
  return true;
}

// The values in key order (ties in draw order) into input k of operation o.
void store_values(std::vector<Value> vals, Instance& in, int o, int k) {
  std::stable_sort(vals.begin(), vals.end(), [](const Value& x, const Value& y) { return x.key < y.key; });
  auto& x = in.ops[o][k];
  for (std::size_t i = 0; i < vals.size(); ++i) {
    x.key.push_back(vals[i].key);
    x.type.push_back(vals[i].key >> 24);
    if (vals[i].planted) in.planted_value[o][k] = static_cast<int>(i);
  }
}

// One draw; returns false when the planted plan does not fit the team.
bool draw(const Blueprint& b, const Structure& st, std::uint64_t attempt, Instance& in, Tables& tab) {
  const int O = static_cast<int>(b.consumer.size());
  std::mt19937_64 rng(b.seed * 0x9E3779B97F4A7C15ULL + attempt * 7919 + 17);
  const std::uint32_t G = static_cast<std::uint32_t>(b.keys);
  Planted pl;
  pl.kept = planted_kept(b, rng);
  pl.src = planted_sources(b, st, pl.kept, rng);

  in.ops.assign(O, {});
  in.planted_value.assign(O, {});
  in.planted_source.assign(O, {});
  tab.gadget_in.assign(O, -1);
  for (const auto& [p, o] : b.gadgets) tab.gadget_in[o] = st.slot[p];
  std::uint32_t uid = 0;
  for (int o = 0; o < O; ++o) {
    const int n = inputs_of(b, st, o);
    in.ops[o].resize(n);
    in.planted_value[o].assign(n, -1);
    in.planted_source[o].assign(n, -1);
    for (int k = 0; k < n; ++k) {
      const std::uint32_t own = (uid++) * G;
      std::vector<Value> vals;
      const bool fed = k < static_cast<int>(st.fed[o].size());
      if (!fed) vals = part_values(b, o, own, rng);
      else if (!fed_values(b, st, o, k, own, pl, rng, in, tab, vals)) return false;
      store_values(std::move(vals), in, o, k);
    }
  }
  // Team: the planted plan must fit, else draw again.
  Choice choice(O, -1);
  for (int p = 0; p < O; ++p) choice[p] = pl.src[p];
  return team_fits(in, in.planted_value, choice);
}

}  // namespace

int Instance::variable_count() const {
  int n = 0;
  for (const auto& op : ops) n += static_cast<int>(op.size());
  return n;
}

int Instance::transfer_count() const {
  int n = 0;
  for (const auto& op : ops)
    for (const auto& x : op) n += x.producer >= 0;
  return n;
}

int Instance::variable(int o, int k) const {
  int v = 0;
  for (int q = 0; q < o; ++q) v += static_cast<int>(ops[q].size());
  return v + k;
}

planner::Csp::Spec Instance::spec() const {
  planner::Csp::Spec s;
  s.team = team;
  s.ops.resize(ops.size());
  s.types.resize(ops.size());
  for (std::size_t o = 0; o < ops.size(); ++o)
    for (const auto& x : ops[o]) {
      s.ops[o].grasps.push_back(x.key);
      s.ops[o].producer.push_back(x.producer);
      s.types[o].push_back(x.type);
    }
  s.compatible = compatible;
  return s;
}

namespace {

// Certificates are disjoint sets of transfers (named by their producer).
void check_certificates_disjoint(const Blueprint& b) {
  const int O = static_cast<int>(b.consumer.size());
  std::vector<int> used(O, 0);
  auto use = [&](int p) {
    if (p < 0 || p >= O || b.consumer[p] < 0) throw std::logic_error(b.name + ": a certificate names no transfer");
    if (used[p]++) throw std::logic_error(b.name + ": certificates overlap");
  };
  for (const auto& [p, o] : b.gadgets) {
    if (b.consumer[p] != o) throw std::logic_error(b.name + ": a gadget's producer must feed its operation");
    use(p);
    use(o);
  }
  for (int p : b.forced) use(p);
  for (const auto& [p1, p2] : b.team_pairs) {
    use(p1);
    use(p2);
  }
}

// The instance's values and planted plan: draws until the planted plan fits the team.
void draw_until_fits(const Blueprint& b, const Structure& st, Instance& in, Tables& tab) {
  bool ok = false;
  for (std::uint64_t attempt = 0; attempt < 200 && !ok; ++attempt) ok = draw(b, st, attempt, in, tab);
  if (!ok) throw std::logic_error(b.name + ": no planted plan fits the team in 200 draws");
}

// Which values carry their producer's keys, and which their consumer's input's.
void mark_key_origins(const Blueprint& b, const Structure& st, const Instance& in, Tables& tab) {
  const int O = static_cast<int>(b.consumer.size());
  tab.in_key.assign(O, {});
  tab.out_key.assign(O, {});
  for (int o = 0; o < O; ++o) {
    tab.in_key[o].resize(in.ops[o].size());
    tab.out_key[o].resize(in.ops[o].size());
    std::set<std::uint32_t> out;
    if (b.consumer[o] >= 0) {
      const auto& x = in.ops[b.consumer[o]][st.slot[o]];
      out.insert(x.key.begin(), x.key.end());
    }
    for (std::size_t k = 0; k < in.ops[o].size(); ++k) {
      const auto& x = in.ops[o][k];
      std::set<std::uint32_t> pk;
      if (x.producer >= 0) pk = keys_of_operation(in, x.producer);
      for (std::uint32_t key : x.key) {
        tab.in_key[o][k].push_back(pk.count(key) > 0);
        tab.out_key[o][k].push_back(out.count(key) > 0);
      }
    }
  }
}

// The gadgets' structure: the fed input's producer keys are never the
// consumer's, so one robot cannot keep both grasps.
void check_gadgets(const Blueprint& b, const Structure& st, const Instance& in, const Tables& tab) {
  for (const auto& [p, o] : b.gadgets) {
    const int c = st.slot[p];
    for (std::size_t i = 0; i < in.ops[o][c].key.size(); ++i)
      if (tab.in_key[o][c][i] && tab.out_key[o][c][i]) throw std::logic_error(b.name + ": gadget key overlap");
  }
}

// The operations a carrier of producer p's output waits through.
std::vector<int> through(const Blueprint& b, int p) {
  std::vector<int> t;
  for (int o = p + 1; o < b.consumer[p]; ++o) t.push_back(o);
  return t;
}

// Team certificates hold by structure: a forced transfer's carrier, of any
// type its target may have, waits through an operation needing every robot of it.
void check_forced(const Blueprint& b, const Structure& st, const Instance& in) {
  for (int p : b.forced) {
    if (b.team.empty()) throw std::logic_error(b.name + ": a forced transfer needs a team");
    const auto& target = in.ops[b.consumer[p]][st.slot[p]];
    for (std::uint32_t t : std::set<std::uint32_t>(target.type.begin(), target.type.end())) {
      bool full = false;
      for (int o : through(b, p)) {
        int must = 0;  // inputs of o that only type t can hold
        for (const auto& x : in.ops[o])
          must += std::all_of(x.type.begin(), x.type.end(), [&](std::uint32_t y) { return y == t; });
        full = full || must >= b.team[t];
      }
      if (!full) throw std::logic_error(b.name + ": transfer from operation " + std::to_string(p) + " is not forced");
    }
  }
}

// A team pair's two carriers wait through one operation that leaves one robot free.
void check_team_pairs(const Blueprint& b, const Instance& in) {
  for (const auto& [p1, p2] : b.team_pairs) {
    if (b.team.size() != 1) throw std::logic_error(b.name + ": team pairs need one robot type");
    bool full = false;
    for (int o : through(b, p1))
      for (int q : through(b, p2)) full = full || (o == q && static_cast<int>(in.ops[o].size()) + 2 > b.team[0]);
    if (!full) throw std::logic_error(b.name + ": team pair is not one robot short");
  }
}

// The planted plan satisfies the generating predicates, with optimum regrasps.
void check_planted_plan(const Blueprint& b, const Instance& in) {
  const int O = static_cast<int>(b.consumer.size());
  std::vector<std::int32_t> values;
  std::vector<std::pair<int, int>> transfers;
  for (int o = 0; o < O; ++o)
    for (std::size_t k = 0; k < in.ops[o].size(); ++k) {
      values.push_back(in.planted_value[o][k]);
      const int s = in.planted_source[o][k];
      if (s >= 0) transfers.emplace_back(in.variable(in.ops[o][k].producer, s), in.variable(o, static_cast<int>(k)));
    }
  std::string why;
  if (!check(in, values, transfers, in.optimum, &why)) throw std::logic_error(b.name + ": planted plan: " + why);
}

}  // namespace

Instance generate(const Blueprint& b) {
  const Structure st = structure_of(b);
  check_certificates_disjoint(b);
  auto tab = std::make_shared<Tables>();
  tab->seed = b.seed;
  tab->threshold = static_cast<std::uint32_t>(b.density * (1u << 20));
  Instance in;
  in.name = b.name;
  in.family = b.family;
  in.description = b.description;
  in.team = b.team;
  in.small = b.small;
  draw_until_fits(b, st, in, *tab);
  tab->planted = in.planted_value;
  mark_key_origins(b, st, in, *tab);
  check_gadgets(b, st, in, *tab);
  check_forced(b, st, in);
  check_team_pairs(b, in);
  in.certificates_collision = static_cast<int>(b.gadgets.size());
  in.certificates_team = static_cast<int>(b.forced.size() + b.team_pairs.size());
  in.optimum = in.certificates_collision + in.certificates_team;
  in.compatible = [tab](int o, int a, std::uint32_t i, int b2, std::uint32_t j) { return tab->compatible(o, a, i, b2, j); };
  check_planted_plan(b, in);
  return in;
}

namespace {

Blueprint chain(int n, int parts, int values, int keys, double density, std::vector<std::pair<int, int>> gadgets,
                std::uint64_t seed, bool small) {
  Blueprint b;
  b.family = "chain";
  b.consumer.resize(n);
  b.parts.assign(n, parts);
  b.parts[0] = parts + 1;
  for (int i = 0; i < n; ++i) b.consumer[i] = i + 1 < n ? i + 1 : -1;
  b.values = values;
  b.keys = keys;
  b.density = density;
  b.gadgets = std::move(gadgets);
  b.seed = seed;
  b.small = small;
  b.name = "chain-" + std::to_string(n) + "x" + std::to_string(parts + 1) + "-d" + std::to_string(values) + "-g" +
           std::to_string(b.gadgets.size()) + "-s" + std::to_string(seed);
  b.description = "a chain (the growing assembly plus " + std::to_string(parts) +
                  " parts per operation), every transfer imposed infeasible: " + std::to_string(b.gadgets.size()) +
                  " collision gadgets";
  return b;
}

// Gadgets every third operation of a chain: (o - 1, o) for o = 1, 4, 7, ...
std::vector<std::pair<int, int>> every_third(int n) {
  std::vector<std::pair<int, int>> g;
  for (int o = 1; o + 1 < n; o += 3) g.emplace_back(o - 1, o);
  return g;
}

// A caterpillar: L0 -> A0; then per join j: a leaf L_j -> B_j (leaf[j - 1]
// parts) and J_j (A_{j-1}, B_j, one part) -> A_j. A_{j-1}'s carrier waits
// through L_j: a leaf of `robots` parts forces its regrasp.
Blueprint caterpillar(const std::vector<int>& leaf, int robots, int values, int keys, double density, std::uint64_t seed,
                      bool small) {
  Blueprint b;
  b.family = "tree-team";
  const int J = static_cast<int>(leaf.size());
  const int O = 1 + 2 * J;
  b.consumer.assign(O, -1);
  b.parts.assign(O, 0);
  b.parts[0] = 2;
  b.consumer[0] = 2;
  for (int j = 1; j <= J; ++j) {
    const int l = 2 * j - 1, jo = 2 * j;
    b.parts[l] = leaf[j - 1];
    b.consumer[l] = jo;
    b.parts[jo] = 1;
    if (j < J) b.consumer[jo] = jo + 2;
    if (leaf[j - 1] >= robots) b.forced.push_back(jo - 2);  // A_{j-1} waits through a full leaf
  }
  // Gadgets on transfers no certificate holds yet: A_{j-1} or B_j into J_j,
  // with A_j out of it.
  std::set<int> in_cert(b.forced.begin(), b.forced.end());
  for (int j = 1; j < J; ++j) {
    const int l = 2 * j - 1, jo = 2 * j;
    if (in_cert.count(jo)) continue;
    for (int p : {jo - 2, l})
      if (!in_cert.count(p)) {
        b.gadgets.emplace_back(p, jo);
        in_cert.insert(p);
        in_cert.insert(jo);
        break;
      }
  }
  b.team = {robots};
  b.values = values;
  b.keys = keys;
  b.density = density;
  b.seed = seed;
  b.small = small;
  b.name = "caterpillar-" + std::to_string(O) + "-r" + std::to_string(robots) + "-d" + std::to_string(values) + "-s" +
           std::to_string(seed);
  b.description = "sub-assemblies built while the main one waits (" + std::to_string(robots) +
                  " robots): " + std::to_string(b.forced.size()) + " carriers the team rules out, " +
                  std::to_string(b.gadgets.size()) + " collision gadgets";
  return b;
}

// Two carriers wait through a leaf with one robot free, then a gadget.
Blueprint fork(int values, double density, std::uint64_t seed, bool small) {
  Blueprint b;
  b.family = "tree-team";
  b.consumer = {3, 3, 3, 4, -1};
  b.parts = {2, 1, 2, 0, 1};
  b.team = {3};
  b.team_pairs = {{0, 1}};
  b.gadgets = {{2, 3}};
  b.values = values;
  b.keys = 3;
  b.density = density;
  b.seed = seed;
  b.small = small;
  b.name = "fork-5-r3-d" + std::to_string(values) + "-s" + std::to_string(seed);
  b.description = "A and B both wait through C's leaf, which leaves one of 3 robots free; a collision gadget on C and the join";
  return b;
}

// Two robot types (2 + 2): a carrier of type 0 cannot wait through a leaf of
// two type-0 parts, one that may be either type waits through a type-1 leaf.
Blueprint typed(int values, double density, std::uint64_t seed, bool small) {
  Blueprint b;
  b.family = "tree-types";
  b.consumer = {2, 2, 4, 4, -1};
  b.parts = {2, 2, 1, 2, 0};
  b.part_types = {{0}, {0}, {1}, {1}, {0, 1}};
  b.fresh_types = {{0}, {0}, {0}, {0}, {0, 1}};
  b.team = {2, 2};
  b.forced = {0};
  b.gadgets = {{1, 2}};
  b.values = values;
  b.keys = 3;
  b.density = density;
  b.seed = seed;
  b.small = small;
  b.name = "typed-5-t2x2-d" + std::to_string(values) + "-s" + std::to_string(seed);
  b.description = "2 + 2 robots of two types: a type-0 carrier waits through a type-0 leaf (ruled out), the next one must be type 0";
  return b;
}

// The chair's shape (3 operations of 3, 3 and 4 inputs), about as many
// values per input as a coarse cache, a gadget on both transfers.
Blueprint chair_shaped(int values, double density, std::uint64_t seed) {
  Blueprint b;
  b.family = "chair-shaped";
  b.consumer = {1, 2, -1};
  b.parts = {3, 2, 3};
  b.gadgets = {{0, 1}};
  b.values = values;
  b.keys = values / 3;
  b.density = density;
  b.seed = seed;
  b.name = "chair-shaped-d" + std::to_string(values) + "-s" + std::to_string(seed);
  b.description = "the chair's three operations, a gadget: every transfer imposed is infeasible, the optimum one regrasp";
  return b;
}

}  // namespace

std::vector<Instance> small_instances() {
  std::vector<Instance> v;
  for (std::uint64_t s = 1; s <= 4; ++s) {
    v.push_back(generate(chain(5, 1, 4, 3, 0.55, {{0, 1}, {2, 3}}, s, true)));
    v.push_back(generate(chain(6, 2, 3, 2, 0.6, {{1, 2}}, s, true)));
    v.push_back(generate(chain(7, 1, 3, 2, 0.6, every_third(7), s, true)));
    v.push_back(generate(caterpillar({3, 2}, 3, 3, 2, 0.6, s, true)));
    v.push_back(generate(caterpillar({2, 3, 2}, 3, 3, 2, 0.65, s, true)));
    v.push_back(generate(fork(3, 0.6, s, true)));
    v.push_back(generate(typed(3, 0.6, s, true)));
  }
  return v;
}

std::vector<Instance> bench_instances() {
  std::vector<Instance> v;
  v.push_back(generate(chair_shaped(60, 0.35, 1)));
  v.push_back(generate(chain(5, 2, 8, 3, 0.45, every_third(5), 1, false)));
  v.push_back(generate(chain(6, 2, 8, 3, 0.45, every_third(6), 1, false)));
  for (int n : {6, 7, 8, 10, 12}) v.push_back(generate(chain(n, 2, 12, 4, 0.4, every_third(n), 1, false)));
  v.push_back(generate(caterpillar({3, 2, 3, 2}, 3, 10, 4, 0.45, 1, false)));
  v.push_back(generate(fork(12, 0.4, 1, false)));
  v.push_back(generate(typed(12, 0.4, 1, false)));
  return v;
}

}  // namespace teamgrasp::instances
