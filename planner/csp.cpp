#include "planner/csp.hpp"

#include <algorithm>
#include <stdexcept>

namespace teamgrasp::planner {

using formats::CacheError;
namespace fc = formats::cache;

std::uint32_t padded_words(std::uint32_t n) { return formats::cache::padded_words(n); }

std::pair<std::uint32_t, std::uint32_t> Csp::grasp_range(int v, std::uint32_t g) const {
  const auto& var = vars_[v];
  const auto r = std::equal_range(var.grasp, var.grasp + var.size, g);
  return {static_cast<std::uint32_t>(r.first - var.grasp), static_cast<std::uint32_t>(r.second - var.grasp)};
}

std::vector<TransferConstraint> Csp::transfer_options(int consumer_variable) const {
  std::vector<TransferConstraint> out;
  const int p = vars_[consumer_variable].producer;
  if (p < 0) return out;
  for (int k = 0; k < ops_[p].variable_count; ++k) out.push_back({ops_[p].first_variable + k, consumer_variable});
  return out;
}

int Csp::team_size() const {
  int n = 0;
  for (const auto& t : team_) n += t.count;
  return n;
}

void Csp::make_index() {
  const std::size_t V = vars_.size();
  row_block_.assign(V, 0);
  local_.assign(V, 0);
  std::vector<char> seen(V, 0);
  std::size_t at = 0;
  for (std::size_t o = 0; o < ops_.size(); ++o) {
    const auto& op = ops_[o];
    if (op.first_variable < 0 || op.variable_count < 0 || static_cast<std::size_t>(op.first_variable) > V ||
        static_cast<std::size_t>(op.variable_count) > V - static_cast<std::size_t>(op.first_variable))
      throw std::invalid_argument("Csp: operation " + std::to_string(o) + " refers to variables beyond the table");
    const auto k = static_cast<std::size_t>(op.variable_count);
    for (std::size_t l = 0; l < k; ++l) {
      const std::size_t v = static_cast<std::size_t>(op.first_variable) + l;
      if (seen[v] || vars_[v].operation != static_cast<int>(o))
        throw std::invalid_argument("Csp: variable " + std::to_string(v) + " is not operation " + std::to_string(o) +
                                    "'s alone (its operation is " + std::to_string(vars_[v].operation) + ")");
      seen[v] = 1;
      local_[v] = static_cast<std::uint32_t>(l);
      row_block_[v] = at + l * k;
    }
    at += k * k;
  }
  for (std::size_t v = 0; v < V; ++v)
    if (!seen[v]) throw std::invalid_argument("Csp: variable " + std::to_string(v) + " belongs to no operation's range");
  tables_.assign(at, Table{});
}

void Csp::finish() {
  // Producers, operations and types come from a file or a Spec: an index out
  // of range is refused here, whatever checked them before.
  for (std::size_t v = 0; v < vars_.size(); ++v) {
    const auto& x = vars_[v];
    if (x.operation < 0 || x.operation >= operation_count() || x.producer < -1 || x.producer >= x.operation)
      throw std::invalid_argument("Csp: variable " + std::to_string(v) + " has operation " + std::to_string(x.operation) +
                                  " and producer " + std::to_string(x.producer) + " (a producer must be an earlier operation)");
    for (std::uint32_t i = 0; i < x.size; ++i)
      if (x.type[i] >= team_.size()) throw std::invalid_argument("Csp: a value of variable " + std::to_string(v) + " has a type beyond the team");
  }
  for (std::size_t o = 0; o < ops_.size(); ++o)
    if (ops_[o].first_variable < 0 || ops_[o].variable_count < 0 || ops_[o].first_variable > variable_count() ||
        ops_[o].variable_count > variable_count() - ops_[o].first_variable)
      throw std::invalid_argument("Csp: operation " + std::to_string(o) + " refers to variables beyond the table");
  targets_.clear();
  for (int v = 0; v < variable_count(); ++v)
    if (vars_[v].producer >= 0) targets_.push_back(v);
  for (auto& op : ops_) op.consumer_variable = -1;
  for (int v : targets_) {
    if (ops_[vars_[v].producer].consumer_variable >= 0)
      throw std::invalid_argument("Csp: the output of operation " + std::to_string(vars_[v].producer) + " feeds two variables");
    ops_[vars_[v].producer].consumer = vars_[v].operation;
    ops_[vars_[v].producer].consumer_variable = v;
  }
  const std::size_t T = team_.size();
  masks_.assign(vars_.size() * T, Bitset());
  for (std::size_t v = 0; v < vars_.size(); ++v) {
    for (std::size_t t = 0; t < T; ++t) masks_[v * T + t] = Bitset(vars_[v].size);
    for (std::uint32_t i = 0; i < vars_[v].size; ++i) masks_[v * T + vars_[v].type[i]].set(i);
  }
  spanning_.assign(ops_.size(), {});
  for (int x : targets_)
    for (int o = vars_[x].producer + 1; o < vars_[x].operation; ++o) spanning_[o].push_back(x);
}

std::vector<TeamType> read_team(const formats::CacheReader& r) { return read_team(formats::CacheView(r)); }

std::vector<TeamType> read_team(const formats::CacheView& view) {
  std::vector<TeamType> team;
  for (const auto& t : view.team()) team.push_back({t.name, t.count, t.first_index, {}, t.first_index});
  return team;
}

Csp Csp::from_cache(const formats::CacheReader& r) { return from_cache(formats::CacheView(r)); }

Csp Csp::from_cache(const formats::CacheView& view) {
  // Every index, count and size below was checked by the view (and the
  // reader's validate() before it).
  Csp csp;
  const auto ops = view.operations();
  const auto vars = view.variables();
  const auto grasp = view.value_grasps();
  csp.team_ = read_team(view);
  // The robot type of every value, through its grasp (grasps are per type).
  csp.owned_types_ = std::make_shared<std::vector<std::vector<std::uint32_t>>>();
  std::vector<std::uint32_t>& value_type = csp.owned_types_->emplace_back(grasp.size(), 0u);
  for (std::size_t i = 0; i < grasp.size(); ++i) value_type[i] = view.value_type(i);
  const auto& names = view.names();
  for (std::size_t o = 0; o < ops.size(); ++o) {
    CspOperation op;
    op.first_variable = static_cast<int>(ops[o].first_variable);
    op.variable_count = static_cast<int>(ops[o].variable_count);
    op.name = names.operations[o];
    csp.ops_.push_back(op);
  }
  for (std::size_t v = 0; v < vars.size(); ++v) {
    const auto& rec = vars[v];
    CspVariable var;
    var.operation = static_cast<int>(rec.operation);
    var.input = static_cast<int>(rec.input);
    var.size = static_cast<std::uint32_t>(rec.value_count);
    var.grasp = grasp.data() + rec.first_value;
    var.type = value_type.data() + rec.first_value;
    var.producer = rec.producer_operation;
    var.name = names.variables[v];
    csp.vars_.push_back(var);
  }
  try {
    csp.make_index();
    for (const auto& t : view.pair_tables()) {
      csp.table(t.record->var_a, t.record->var_b) = {t.ab, t.record->row_words};
      csp.table(t.record->var_b, t.record->var_a) = {t.ba, t.record->col_words};
    }
    csp.finish();
  } catch (const std::invalid_argument& e) {
    throw CacheError(view.path() + ": " + e.what());
  }
  return csp;
}

namespace {

std::uint64_t pext_portable(std::uint64_t word, std::uint64_t mask) {
  std::uint64_t out = 0;
  for (std::uint64_t bit = 1; mask; bit <<= 1, mask &= mask - 1)
    if (word & mask & (~mask + 1)) out |= bit;
  return out;
}

// Packs the bits of `row` at the columns `keep` into `out` (zeroed, long
// enough): the bits of each word at its keep mask, packed low, appended.
void pack_row_portable(const std::uint64_t* row, const std::vector<std::uint64_t>& keep, std::uint64_t* out) {
  std::size_t at = 0;  // bits written
  for (std::size_t w = 0; w < keep.size(); ++w) {
    const std::uint64_t m = keep[w];
    if (!m) continue;
    const std::uint64_t bits = m == ~std::uint64_t{0} ? row[w] : pext_portable(row[w], m);
    const int n = __builtin_popcountll(m);
    out[at / 64] |= bits << (at % 64);
    if (at % 64 && at % 64 + n > 64) out[at / 64 + 1] |= bits >> (64 - at % 64);
    at += static_cast<std::size_t>(n);
  }
}

// The same with BMI2's PEXT and the POPCNT instruction (picked at run time).
__attribute__((target("bmi2,popcnt"))) void pack_row_bmi2(const std::uint64_t* row, const std::vector<std::uint64_t>& keep,
                                                          std::uint64_t* out) {
  std::size_t at = 0;
  for (std::size_t w = 0; w < keep.size(); ++w) {
    const std::uint64_t m = keep[w];
    if (!m) continue;
    const std::uint64_t bits = __builtin_ia32_pext_di(row[w], m);
    const int n = __builtin_popcountll(m);
    out[at / 64] |= bits << (at % 64);
    if (at % 64 && at % 64 + n > 64) out[at / 64 + 1] |= bits >> (64 - at % 64);
    at += static_cast<std::size_t>(n);
  }
}

// The team of a restricted CSP (`out`, a copy of `team`): the unavailable
// numbers left out, the types renumbered after them.
void restrict_team(const std::vector<TeamType>& team, const std::vector<std::vector<int>>& unavailable,
                   std::vector<TeamType>& out) {
  int first = 0;
  for (std::size_t t = 0; t < team.size(); ++t) {
    TeamType& ty = out[t];
    std::vector<int> numbers;
    for (int k = 0; k < team[t].count; ++k) numbers.push_back(team[t].number(k));
    if (t < unavailable.size())
      for (int n : unavailable[t]) {
        const auto it = std::find(numbers.begin(), numbers.end(), n);
        if (it == numbers.end())
          throw std::invalid_argument("Csp::restricted: type \"" + ty.name + "\" has no robot number " + std::to_string(n) + " left");
        numbers.erase(it);
      }
    ty.count = static_cast<int>(numbers.size());
    ty.numbers = std::move(numbers);
    ty.first_index = first;
    first += ty.count;
  }
}

// Per variable: whether its keep set takes a value out (checked against its size).
std::vector<char> cut_variables(const std::vector<Bitset>& keep, const std::vector<CspVariable>& vars) {
  const std::size_t V = vars.size();
  for (std::size_t v = 0; v < V; ++v)
    if (!keep.empty() && keep[v].size() != 0 && keep[v].size() != vars[v].size)
      throw std::invalid_argument("Csp::restricted: the keep set of variable " + std::to_string(v) + " has the wrong size");
  std::vector<char> cut(V, 0);
  for (std::size_t v = 0; v < V; ++v) cut[v] = !keep.empty() && keep[v].size() != 0 && keep[v].count() != vars[v].size;
  return cut;
}

// The pairs (a, b) of one operation's variables, a != b, with a cut side.
template <class F>
void for_each_cut_pair(const std::vector<CspOperation>& ops, const std::vector<char>& cut, F&& f) {
  for (const auto& op : ops)
    for (int a = op.first_variable; a < op.first_variable + op.variable_count; ++a)
      for (int b = op.first_variable; b < op.first_variable + op.variable_count; ++b)
        if (a != b && (cut[static_cast<std::size_t>(a)] || cut[static_cast<std::size_t>(b)]))
          f(static_cast<std::size_t>(a), static_cast<std::size_t>(b));
}

// Copies the tables of a CSP (`from`) with the rows and columns of the
// values its restriction (`to`) leaves out taken out.
class TablePacker {
 public:
  TablePacker(const Csp& from, const Csp& to, const std::vector<Bitset>& keep,
              const std::vector<std::vector<std::uint64_t>>& keep_words, const std::vector<char>& cut)
      : from_(from), to_(to), keep_(keep), keep_words_(keep_words), cut_(cut), bmi2_(__builtin_cpu_supports("bmi2")) {}

  // The table of (a, b) into t; returns its stride (words per row).
  std::uint32_t pack(std::size_t a, std::size_t b, std::vector<std::uint64_t>& t) {
    const std::uint32_t stride = padded_words(to_.variable(static_cast<int>(b)).size);
    t.assign(static_cast<std::size_t>(to_.variable(static_cast<int>(a)).size) * stride, 0);
    const std::vector<std::uint64_t>* cols = &keep_words_[b];
    if (!cut_[b]) {
      const std::uint32_t n = from_.variable(static_cast<int>(b)).size;
      all_.assign(padded_words(n), 0);
      for (std::uint32_t j = 0; j < n; ++j) all_[j / 64] |= std::uint64_t{1} << (j % 64);
      cols = &all_;
    }
    std::uint32_t r = 0;
    for (std::uint32_t i = 0; i < from_.variable(static_cast<int>(a)).size; ++i) {
      if (cut_[a] && !keep_[a].test(i)) continue;
      std::uint64_t* dst = t.data() + static_cast<std::size_t>(r++) * stride;
      if (bmi2_) pack_row_bmi2(from_.row(static_cast<int>(a), static_cast<int>(b), i), *cols, dst);
      else pack_row_portable(from_.row(static_cast<int>(a), static_cast<int>(b), i), *cols, dst);
    }
    return stride;
  }

 private:
  const Csp& from_;
  const Csp& to_;
  const std::vector<Bitset>& keep_;
  const std::vector<std::vector<std::uint64_t>>& keep_words_;  // per cut variable: keep as words of its table rows
  const std::vector<char>& cut_;
  const bool bmi2_;
  std::vector<std::uint64_t> all_;  // every column of a variable that keeps its values
};

}  // namespace

std::shared_ptr<TablePool::Tables> TablePool::take() {
  std::unique_ptr<Tables> t;
  {
    std::lock_guard lock(mu_);
    if (!free_.empty()) {
      t = std::move(free_.back());
      free_.pop_back();
    }
  }
  if (!t) t = std::make_unique<Tables>();
  return std::shared_ptr<Tables>(t.release(), [this](Tables* p) {
    std::lock_guard lock(mu_);
    free_.emplace_back(p);
  });
}

Csp Csp::restricted(const std::vector<Bitset>& keep, const std::vector<std::vector<int>>& unavailable, TablePool* pool) const {
  const std::size_t V = vars_.size();
  if (keep.size() != V && !keep.empty()) throw std::invalid_argument("Csp::restricted: one keep set per variable");
  if (unavailable.size() > team_.size()) throw std::invalid_argument("Csp::restricted: more unavailable lists than robot types");
  Csp out = *this;
  restrict_team(team_, unavailable, out.team_);
  // The values.
  const std::vector<char> cut = cut_variables(keep, vars_);
  if (std::none_of(cut.begin(), cut.end(), [](char c) { return c != 0; })) {
    out.finish();
    return out;
  }
  auto keys = std::make_shared<std::vector<std::vector<std::uint32_t>>>(V);
  auto types = std::make_shared<std::vector<std::vector<std::uint32_t>>>(V);
  auto origin = std::make_shared<std::vector<std::vector<std::uint32_t>>>(V);
  auto tables = pool ? pool->take() : std::make_shared<std::vector<std::vector<std::uint64_t>>>();
  std::vector<std::vector<std::uint64_t>> keep_words(V);  // per cut variable: keep as words of its table rows
  for (std::size_t v = 0; v < V; ++v) {
    if (!cut[v]) continue;
    const CspVariable& x = vars_[v];
    keep_words[v].assign(padded_words(x.size), 0);
    for (std::uint32_t i = 0; i < x.size; ++i)
      if (keep[v].test(i)) {
        (*keys)[v].push_back(x.grasp[i]);
        (*types)[v].push_back(x.type[i]);
        (*origin)[v].push_back(cache_value(static_cast<int>(v), i));
        keep_words[v][i / 64] |= std::uint64_t{1} << (i % 64);
      }
    out.vars_[v].size = static_cast<std::uint32_t>((*keys)[v].size());
    out.vars_[v].grasp = (*keys)[v].data();
    out.vars_[v].type = (*types)[v].data();
  }
  for (std::size_t v = 0; v < V; ++v)
    if (!cut[v] && origin_ && !(*origin_)[v].empty()) (*origin)[v] = (*origin_)[v];
  // Tables with a cut variable on either side.
  std::size_t count = 0;
  for_each_cut_pair(ops_, cut, [&](std::size_t, std::size_t) { ++count; });
  if (tables->size() < count) tables->resize(count);  // vectors already there keep their memory
  TablePacker packer(*this, out, keep, keep_words, cut);
  std::size_t next = 0;
  for_each_cut_pair(ops_, cut, [&](std::size_t a, std::size_t b) {
    std::vector<std::uint64_t>& t = (*tables)[next++];
    const std::uint32_t stride = packer.pack(a, b, t);
    out.table(a, b) = {t.data(), stride};
  });
  out.keep_alive_.push_back(keys);
  out.keep_alive_.push_back(types);
  out.keep_alive_.push_back(tables);
  out.origin_ = origin;
  out.finish();
  return out;
}

Csp Csp::from_spec(const Spec& spec) {
  Csp csp;
  csp.owned_tables_ = std::make_shared<std::vector<std::vector<std::uint64_t>>>();
  csp.owned_keys_ = std::make_shared<std::vector<std::vector<std::uint32_t>>>();
  csp.owned_types_ = std::make_shared<std::vector<std::vector<std::uint32_t>>>();
  if (spec.team.empty()) csp.team_.push_back({"robot", 64, 0, {}, 0});
  for (std::size_t t = 0; t < spec.team.size(); ++t) {
    if (spec.team[t] < 1) throw std::invalid_argument("Csp::from_spec: every type needs at least one robot");
    const int first = t ? csp.team_.back().first_index + csp.team_.back().count : 0;
    csp.team_.push_back({"type" + std::to_string(t), spec.team[t], first, {}, first});
  }
  for (std::size_t o = 0; o < spec.ops.size(); ++o) {
    CspOperation op;
    op.first_variable = static_cast<int>(csp.vars_.size());
    op.variable_count = static_cast<int>(spec.ops[o].grasps.size());
    op.name = "op" + std::to_string(o);
    csp.ops_.push_back(op);
    for (std::size_t k = 0; k < spec.ops[o].grasps.size(); ++k) {
      csp.owned_keys_->push_back(spec.ops[o].grasps[k]);
      if (spec.types.empty()) {
        csp.owned_types_->emplace_back(spec.ops[o].grasps[k].size(), 0u);
      } else {
        csp.owned_types_->push_back(spec.types.at(o).at(k));
        if (csp.owned_types_->back().size() != spec.ops[o].grasps[k].size())
          throw std::invalid_argument("Csp::from_spec: one type per value");
        for (auto t : csp.owned_types_->back())
          if (t >= csp.team_.size()) throw std::invalid_argument("Csp::from_spec: type beyond the team");
      }
      if (!std::is_sorted(csp.owned_keys_->back().begin(), csp.owned_keys_->back().end()))
        throw std::invalid_argument("Csp::from_spec: grasp keys must be ascending");
      CspVariable v;
      v.operation = static_cast<int>(o);
      v.input = static_cast<int>(k);
      v.size = static_cast<std::uint32_t>(spec.ops[o].grasps[k].size());
      v.producer = spec.ops[o].producer[k];
      v.name = op.name + "/" + std::to_string(k);
      csp.vars_.push_back(v);
    }
  }
  for (std::size_t v = 0; v < csp.vars_.size(); ++v) {
    csp.vars_[v].grasp = (*csp.owned_keys_)[v].data();
    csp.vars_[v].type = (*csp.owned_types_)[v].data();
  }
  csp.make_index();
  for (const auto& op : csp.ops_) {
    const auto first = static_cast<std::size_t>(op.first_variable), end = first + static_cast<std::size_t>(op.variable_count);
    for (std::size_t a = first; a < end; ++a)
      for (std::size_t b = first; b < end; ++b) {
        if (a == b) continue;
        const auto& va = csp.vars_[a];
        const auto& vb = csp.vars_[b];
        const std::uint32_t stride = padded_words(vb.size);
        std::vector<std::uint64_t> t(static_cast<std::size_t>(va.size) * stride, 0);
        for (std::uint32_t i = 0; i < va.size; ++i)
          for (std::uint32_t j = 0; j < vb.size; ++j) {
            const bool ok = va.input < vb.input ? spec.compatible(va.operation, va.input, i, vb.input, j)
                                                : spec.compatible(va.operation, vb.input, j, va.input, i);
            if (ok) t[i * stride + j / 64] |= std::uint64_t{1} << (j % 64);
          }
        csp.owned_tables_->push_back(std::move(t));
        csp.table(a, b) = {csp.owned_tables_->back().data(), stride};
      }
  }
  csp.finish();
  return csp;
}

}  // namespace teamgrasp::planner
