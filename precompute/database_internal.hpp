#pragma once
/// \file Internal to the database's files (database.cpp, keys.cpp, frame.cpp,
/// shards.cpp): byte helpers, the keys of the frame, and the pair tables of
/// one operation at a time.
#include <chrono>
#include <cstdint>
#include <iomanip>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "precompute/collision.hpp"
#include "precompute/database.hpp"
#include "precompute/pairs.hpp"

namespace teamgrasp::precompute::detail {

using Clock = std::chrono::steady_clock;

inline double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

template <class T>
void put_pod(std::vector<std::uint8_t>& out, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}
template <class T>
void put_vec(std::vector<std::uint8_t>& out, const std::vector<T>& v) {
  put_pod<std::uint64_t>(out, v.size());
  const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
  out.insert(out.end(), p, p + v.size() * sizeof(T));
}
inline void put_str(std::vector<std::uint8_t>& out, const std::string& s) {
  put_pod<std::uint64_t>(out, s.size());
  out.insert(out.end(), s.begin(), s.end());
}

inline std::string fmt(double v, int prec = 6) {
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}

/// The keys of every value set, pair table and regrasp graph of the frame
/// (formats/README.md, "Keys"; keys.cpp).
void make_keys(const formats::Problem& pb, const DatabaseOptions& opt, Frame& f);

// Tables of one operation at a time, computed when the first is asked for.
struct TableFeed {
  const formats::Problem& pb;
  const PrecomputeResult& res;
  const Frame& f;
  const DatabaseOptions& opt;
  std::vector<RobotShapes> shapes;
  int op = -1;
  std::vector<PairTable> batch;
  TableFeed(const formats::Problem& p, const PrecomputeResult& r, const Frame& fr, const DatabaseOptions& o)
      : pb(p), res(r), f(fr), opt(o) {
    for (const auto& t : pb.types) shapes.push_back(make_robot_shapes(t.model));
  }
  PairTable next(std::size_t i) {
    const int o = static_cast<int>(f.tables[i][0]);
    if (o != op) {
      batch = build_operation_tables(pb, res, shapes, o, opt.pair_margin, opt.pre.progress);
      op = o;
    }
    for (auto& t : batch)
      if (t.var_a == static_cast<int>(f.tables[i][1]) && t.var_b == static_cast<int>(f.tables[i][2])) return std::move(t);
    throw std::logic_error("TableFeed: table not in its operation's batch");
  }
};

}  // namespace teamgrasp::precompute::detail
