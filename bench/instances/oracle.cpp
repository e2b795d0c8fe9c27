#include "oracle.hpp"

#include <functional>

namespace teamgrasp::instances {

namespace {

// consumer[p] and the input of it p feeds, from the inputs' producers.
void consumers(const Instance& in, std::vector<int>& consumer, std::vector<int>& slot) {
  const int O = in.operation_count();
  consumer.assign(O, -1);
  slot.assign(O, -1);
  for (int o = 0; o < O; ++o)
    for (std::size_t k = 0; k < in.ops[o].size(); ++k)
      if (in.ops[o][k].producer >= 0) {
        consumer[in.ops[o][k].producer] = o;
        slot[in.ops[o][k].producer] = static_cast<int>(k);
      }
}

int type_count(const Instance& in) {
  int T = static_cast<int>(in.team.size());
  for (const auto& op : in.ops)
    for (const auto& x : op)
      for (std::uint32_t t : x.type) T = std::max(T, static_cast<int>(t) + 1);
  return std::max(T, 1);
}

}  // namespace

std::vector<std::vector<int>> usage(const Instance& in, const Values& values, const Choice& choice) {
  const int O = in.operation_count(), T = type_count(in);
  std::vector<int> consumer, slot;
  consumers(in, consumer, slot);
  std::vector<std::vector<int>> u(O, std::vector<int>(T, 0));
  for (int o = 0; o < O; ++o)
    for (std::size_t k = 0; k < in.ops[o].size(); ++k) ++u[o][in.ops[o][k].type[values[o][k]]];
  for (int p = 0; p < O; ++p) {
    if (choice[p] < 0 || consumer[p] < 0) continue;
    const int t = static_cast<int>(in.ops[p][choice[p]].type[values[p][choice[p]]]);
    for (int o = p + 1; o < consumer[p]; ++o) ++u[o][t];  // busy carrying through o
  }
  return u;
}

bool team_fits(const Instance& in, const Values& values, const Choice& choice, std::string* why) {
  if (in.team.empty()) return true;
  const auto u = usage(in, values, choice);
  for (std::size_t o = 0; o < u.size(); ++o)
    for (std::size_t t = 0; t < u[o].size(); ++t)
      if (u[o][t] > (t < in.team.size() ? in.team[t] : 0)) {
        if (why) *why = "operation " + std::to_string(o) + " needs " + std::to_string(u[o][t]) + " robots of type " + std::to_string(t);
        return false;
      }
  return true;
}

OracleResult brute_force(const Instance& in, std::uint64_t max_nodes) {
  const int O = in.operation_count(), K = in.transfer_count();
  std::vector<int> consumer, slot;
  consumers(in, consumer, slot);
  OracleResult res;
  Values val(O);
  for (int o = 0; o < O; ++o) val[o].assign(in.ops[o].size(), -1);
  Choice choice(O, -1);
  int best = K + 1;
  bool aborted = false;
  const int T = type_count(in);
  // Robots of each type at o: its inputs and the carriers waiting through it.
  auto fits_at = [&](int o) {
    if (in.team.empty()) return true;
    std::vector<int> u(T, 0);
    for (std::size_t k = 0; k < in.ops[o].size(); ++k) ++u[in.ops[o][k].type[val[o][k]]];
    for (int p = 0; p < o; ++p)
      if (choice[p] >= 0 && consumer[p] > o) ++u[in.ops[p][choice[p]].type[val[p][choice[p]]]];
    for (int t = 0; t < T; ++t)
      if (u[t] > (t < static_cast<int>(in.team.size()) ? in.team[t] : 0)) return false;
    return true;
  };
  std::function<void(int, int, int)> go = [&](int o, int k, int regrasps) {
    if (aborted || regrasps >= best) return;
    if (o == O) {
      best = regrasps;
      res.values = val;
      res.choice = choice;
      return;
    }
    const int n = static_cast<int>(in.ops[o].size());
    if (k == n) {
      if (!fits_at(o)) return;
      if (consumer[o] < 0) return go(o + 1, 0, regrasps);
      for (int s = 0; s < n; ++s) {  // a robot of o keeps its grasp into the consumer
        choice[o] = s;
        go(o + 1, 0, regrasps);
      }
      choice[o] = -1;
      go(o + 1, 0, regrasps + 1);  // or the output is regrasped
      return;
    }
    const Input& x = in.ops[o][k];
    for (std::uint32_t i = 0; i < x.key.size(); ++i) {
      if (++res.nodes > max_nodes) {
        aborted = true;
        return;
      }
      bool ok = true;
      for (int j = 0; j < k && ok; ++j) ok = in.compatible(o, j, static_cast<std::uint32_t>(val[o][j]), k, i);
      if (ok && x.producer >= 0 && choice[x.producer] >= 0) {
        const int p = x.producer, s = choice[p];
        ok = in.transfer_allowed(p, s, static_cast<std::uint32_t>(val[p][s]), o, k, i);
      }
      if (!ok) continue;
      val[o][k] = static_cast<int>(i);
      go(o, k + 1, regrasps);
      if (aborted) return;
    }
    val[o][k] = -1;
  };
  go(0, 0, 0);
  res.finished = !aborted;
  res.optimum = best <= K && res.finished ? best : -1;
  return res;
}

bool check(const Instance& in, const std::vector<std::int32_t>& values, const std::vector<std::pair<int, int>>& transfers,
           int regrasps, std::string* why) {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  const int O = in.operation_count();
  std::vector<std::pair<int, int>> where;  // variable -> (operation, input)
  for (int o = 0; o < O; ++o)
    for (std::size_t k = 0; k < in.ops[o].size(); ++k) where.emplace_back(o, static_cast<int>(k));
  if (values.size() != where.size()) return fail("wrong number of values");
  Values val(O);
  for (int o = 0; o < O; ++o) val[o].assign(in.ops[o].size(), -1);
  for (std::size_t v = 0; v < where.size(); ++v) {
    const auto [o, k] = where[v];
    if (values[v] < 0 || values[v] >= static_cast<int>(in.ops[o][k].key.size()))
      return fail("variable " + std::to_string(v) + " has no value");
    val[o][k] = values[v];
  }
  Choice choice(O, -1);
  for (const auto& [s, c] : transfers) {
    if (s < 0 || c < 0 || s >= static_cast<int>(where.size()) || c >= static_cast<int>(where.size()))
      return fail("transfer names no variable");
    const auto [so, sk] = where[s];
    const auto [co, ck] = where[c];
    if (in.ops[co][ck].producer != so) return fail("transfer from an operation that does not feed the input");
    if (choice[so] >= 0) return fail("two transfers of one output");
    choice[so] = sk;
    if (!in.transfer_allowed(so, sk, static_cast<std::uint32_t>(val[so][sk]), co, ck, static_cast<std::uint32_t>(val[co][ck])))
      return fail("transfer into operation " + std::to_string(co) + " input " + std::to_string(ck) + " changes the grasp");
  }
  for (int o = 0; o < O; ++o)
    for (std::size_t a = 0; a < in.ops[o].size(); ++a)
      for (std::size_t b = a + 1; b < in.ops[o].size(); ++b)
        if (!in.compatible(o, static_cast<int>(a), static_cast<std::uint32_t>(val[o][a]), static_cast<int>(b),
                           static_cast<std::uint32_t>(val[o][b])))
          return fail("collision in operation " + std::to_string(o) + " between inputs " + std::to_string(a) + " and " +
                      std::to_string(b));
  const int r = in.transfer_count() - static_cast<int>(transfers.size());
  if (r != regrasps) return fail("claims " + std::to_string(regrasps) + " regrasps, has " + std::to_string(r));
  return team_fits(in, val, choice, why);
}

}  // namespace teamgrasp::instances
