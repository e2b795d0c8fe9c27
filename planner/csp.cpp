#include "planner/csp.hpp"

#include <algorithm>
#include <stdexcept>

namespace teamgrasp::planner {

using formats::CacheError;
namespace fc = formats::cache;

std::uint32_t padded_words(std::uint32_t n) { return (n + 511) / 512 * 8; }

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

void Csp::finish() {
  targets_.clear();
  for (int v = 0; v < variable_count(); ++v)
    if (vars_[v].producer >= 0) targets_.push_back(v);
  for (auto& op : ops_) op.consumer_variable = -1;
  for (int v : targets_) {
    ops_[vars_[v].producer].consumer = vars_[v].operation;
    ops_[vars_[v].producer].consumer_variable = v;
  }
}

namespace {
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos <= s.size()) {
    const auto c = s.find(',', pos);
    out.push_back(s.substr(pos, c == std::string::npos ? std::string::npos : c - pos));
    if (c == std::string::npos) break;
    pos = c + 1;
  }
  return out;
}
}  // namespace

Csp Csp::from_cache(const formats::CacheReader& r) {
  Csp csp;
  const auto ops = r.array<fc::OperationRecord>(fc::Section::Operations);
  const auto vars = r.array<fc::VariableRecord>(fc::Section::Variables);
  const auto grasp = r.array<std::uint32_t>(fc::Section::ValueGrasp);
  const auto op_names = split(r.meta("operation_names"));
  for (std::size_t o = 0; o < ops.size(); ++o) {
    CspOperation op;
    op.first_variable = static_cast<int>(ops[o].first_variable);
    op.variable_count = static_cast<int>(ops[o].variable_count);
    op.name = o < op_names.size() ? op_names[o] : std::to_string(o);
    if (ops[o].first_variable + ops[o].variable_count > vars.size())
      throw CacheError(r.path() + ": operation " + std::to_string(o) + " refers to variables beyond the table");
    csp.ops_.push_back(op);
  }
  for (std::size_t v = 0; v < vars.size(); ++v) {
    const auto& rec = vars[v];
    if (rec.first_value + rec.value_count > grasp.size() || rec.operation >= ops.size())
      throw CacheError(r.path() + ": variable " + std::to_string(v) + " refers to values beyond the arrays");
    CspVariable var;
    var.operation = static_cast<int>(rec.operation);
    var.input = static_cast<int>(rec.input);
    var.size = static_cast<std::uint32_t>(rec.value_count);
    var.grasp = grasp.data() + rec.first_value;
    var.producer = rec.producer_operation;
    var.name = r.meta("variable." + std::to_string(v));
    if (!std::is_sorted(var.grasp, var.grasp + var.size))
      throw CacheError(r.path() + ": values of variable " + std::to_string(v) + " are not sorted by grasp");
    csp.vars_.push_back(var);
  }
  const std::size_t V = vars.size();
  csp.tables_.assign(V * V, Table{});
  const auto h = r.at<fc::PairTablesHeader>(fc::Section::PairTables, 0, 1)[0];
  const auto recs = r.at<fc::PairTableRecord>(fc::Section::PairTables, sizeof(fc::PairTablesHeader), h.table_count);
  for (const auto& t : recs) {
    if (t.var_a >= V || t.var_b >= V || t.rows != vars[t.var_a].value_count || t.cols != vars[t.var_b].value_count ||
        t.row_words != padded_words(t.cols) || t.col_words != padded_words(t.rows))
      throw CacheError(r.path() + ": pair table " + std::to_string(t.var_a) + " x " + std::to_string(t.var_b) +
                       " does not match its variables");
    const auto ab = r.at<std::uint64_t>(fc::Section::PairTables, t.ab_offset, std::uint64_t{t.rows} * t.row_words);
    const auto ba = r.at<std::uint64_t>(fc::Section::PairTables, t.ba_offset, std::uint64_t{t.cols} * t.col_words);
    csp.tables_[t.var_a * V + t.var_b] = {ab.data(), t.row_words};
    csp.tables_[t.var_b * V + t.var_a] = {ba.data(), t.col_words};
  }
  for (std::size_t a = 0; a < V; ++a)
    for (std::size_t b = 0; b < V; ++b)
      if (csp.linked(static_cast<int>(a), static_cast<int>(b)) && !csp.tables_[a * V + b].base)
        throw CacheError(r.path() + ": no pair table for variables " + std::to_string(a) + " and " + std::to_string(b));
  csp.finish();
  return csp;
}

Csp Csp::from_spec(const Spec& spec) {
  Csp csp;
  csp.owned_tables_ = std::make_shared<std::vector<std::vector<std::uint64_t>>>();
  csp.owned_keys_ = std::make_shared<std::vector<std::vector<std::uint32_t>>>();
  for (std::size_t o = 0; o < spec.ops.size(); ++o) {
    CspOperation op;
    op.first_variable = static_cast<int>(csp.vars_.size());
    op.variable_count = static_cast<int>(spec.ops[o].grasps.size());
    op.name = "op" + std::to_string(o);
    csp.ops_.push_back(op);
    for (std::size_t k = 0; k < spec.ops[o].grasps.size(); ++k) {
      csp.owned_keys_->push_back(spec.ops[o].grasps[k]);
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
  for (std::size_t v = 0; v < csp.vars_.size(); ++v) csp.vars_[v].grasp = (*csp.owned_keys_)[v].data();
  const std::size_t V = csp.vars_.size();
  csp.tables_.assign(V * V, Table{});
  csp.owned_tables_->reserve(V * V);
  for (std::size_t a = 0; a < V; ++a)
    for (std::size_t b = 0; b < V; ++b) {
      if (!csp.linked(static_cast<int>(a), static_cast<int>(b))) continue;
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
      csp.tables_[a * V + b] = {csp.owned_tables_->back().data(), stride};
    }
  csp.finish();
  return csp;
}

}  // namespace teamgrasp::planner
