#include "cli/common.hpp"

#include <iostream>

#include <unistd.h>

#include <cstdio>
#include <functional>
#include <iomanip>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "formats/cache.hpp"
#include "formats/input_hash.hpp"

namespace teamgrasp::cli {

std::uint64_t input_hash(const formats::Problem& pb, const std::string& parameters) {
  return formats::input_hash(pb, parameters);
}

namespace {
std::string num(double v) {
  std::ostringstream os;
  os << std::setprecision(4) << v;
  return os.str();
}
}  // namespace

std::string team_summary(const formats::Problem& pb) {
  std::string s;
  for (std::size_t t = 0; t < pb.types.size(); ++t) {
    const auto& rt = pb.types[t];
    s += (t ? ", " : "") + std::to_string(rt.count) + " x " + rt.name;
    if (rt.payload) s += " (payload " + num(*rt.payload) + " kg)";
  }
  return s;
}

std::string team_shortfall(const formats::Problem& pb, int op) {
  const auto& o = pb.operations.at(op);
  const int n = static_cast<int>(o.inputs.size());
  const int T = static_cast<int>(pb.types.size());
  // Maximum matching of inputs to robots (types with capacities), by augmenting paths.
  std::vector<std::vector<int>> can(n);
  for (int k = 0; k < n; ++k)
    for (int t = 0; t < T; ++t)
      if (pb.type_can_hold(t, op, k)) can[k].push_back(t);
  std::vector<std::vector<int>> holding(T);  // inputs assigned to each type
  std::function<bool(int, std::vector<char>&)> augment = [&](int k, std::vector<char>& seen) {
    for (int t : can[k]) {
      if (seen[t]) continue;
      seen[t] = 1;
      if (static_cast<int>(holding[t].size()) < pb.types[t].count) {
        holding[t].push_back(k);
        return true;
      }
      for (std::size_t i = 0; i < holding[t].size(); ++i) {
        const int other = holding[t][i];
        if (augment(other, seen)) {
          holding[t][i] = k;
          return true;
        }
      }
    }
    return false;
  };
  int matched = 0;
  for (int k = 0; k < n; ++k) {
    std::vector<char> seen(T, 0);
    matched += augment(k, seen);
  }
  if (matched == n) return "";
  std::string msg = "operation \"" + o.name + "\" needs " + std::to_string(n) + " robots (one per input: ";
  for (int k = 0; k < n; ++k) {
    if (k) msg += ", ";
    msg += '"';
    msg += o.inputs[k];
    msg += '"';
    bool any_payload = false;
    for (const auto& rt : pb.types) any_payload = any_payload || rt.payload.has_value();
    if (any_payload) {
      msg += ' ';
      msg += num(pb.input_mass(op, k));
      msg += " kg";
    }
    if (can[k].empty()) msg += " no type can hold it";
    else if (static_cast<int>(can[k].size()) < T) {
      msg += " by ";
      for (std::size_t i = 0; i < can[k].size(); ++i) msg += (i ? "/" : "") + pb.types[can[k][i]].name;
    }
  }
  msg += ") but the team has " + std::to_string(pb.robot_count) + " robots (" + team_summary(pb) + ")";
  if (matched < n && n <= pb.robot_count) msg += ", of which at most " + std::to_string(matched) + " can hold its inputs";
  return msg;
}


void print_mesh_repairs(const formats::Problem& pb) {
  for (const auto& part : pb.parts)
    for (const auto& r : part.repairs) std::cerr << "teamgrasp: warning: " << pb.path << ": " << r << "\n";
  print_robot_warnings(pb);
}

void print_robot_warnings(const formats::Problem& pb) {
  for (const auto& t : pb.types)
    for (const auto& w : t.model.warnings) std::cerr << "teamgrasp: warning: " << w << "\n";
}

}  // namespace teamgrasp::cli
