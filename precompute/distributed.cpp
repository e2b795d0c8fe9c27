#include "precompute/distributed.hpp"

#include <algorithm>
#include <functional>
#include <chrono>
#include <cstring>

#include "formats/cache.hpp"
#include "formats/error.hpp"
#include "precompute/collision.hpp"
#include "precompute/progress.hpp"

namespace teamgrasp::precompute {

namespace {

using Clock = std::chrono::steady_clock;
using Bytes = std::vector<std::uint8_t>;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A blob between ranks: a status byte (0: ok, else the exit code of the
// error), then either the error's text or the units.
Bytes ok_blob() { return Bytes{0}; }
Bytes error_blob(int code, const std::string& what) {
  Bytes b(1 + what.size());
  b[0] = static_cast<std::uint8_t>(code);
  if (!what.empty()) std::memcpy(b.data() + 1, what.data(), what.size());
  return b;
}
// Runs f, turning its exception into an error blob.
template <class F>
Bytes guarded(F&& f) {
  try {
    return f();
  } catch (const NoValuesError& e) {
    return error_blob(1, std::string("no solution: ") + e.what());
  } catch (const formats::InputError& e) {
    return error_blob(2, e.what());
  } catch (const formats::CacheError& e) {
    return error_blob(2, e.what());
  } catch (const std::exception& e) {
    return error_blob(3, std::string("internal error: ") + e.what());
  }
}
void check_blob(const Bytes& b, int rank, bool collective) {
  if (b.empty()) {
    RankError e(rank, 3, "internal error: an empty message");
    e.collective = collective;
    throw e;
  }
  if (b[0] != 0) {
    RankError e(rank, b[0], std::string(b.begin() + 1, b.end()));
    e.collective = collective;
    throw e;
  }
}

constexpr std::size_t kChunk = std::size_t{1} << 30;  // MPI counts are int: at most 1 GiB a call

// A blob of any size to one rank: its length (64 bits), then chunks.
void send_blob(const Bytes& b, int to, int tag, MPI_Comm comm) {
  unsigned long long n = b.size();
  MPI_Send(&n, 1, MPI_UNSIGNED_LONG_LONG, to, tag, comm);
  for (std::size_t at = 0; at < b.size(); at += kChunk)
    MPI_Send(b.data() + at, static_cast<int>(std::min(kChunk, b.size() - at)), MPI_BYTE, to, tag, comm);
}
Bytes receive_blob(int from, int tag, MPI_Comm comm) {
  unsigned long long n = 0;
  MPI_Recv(&n, 1, MPI_UNSIGNED_LONG_LONG, from, tag, comm, MPI_STATUS_IGNORE);
  Bytes b(static_cast<std::size_t>(n));
  for (std::size_t at = 0; at < b.size(); at += kChunk)
    MPI_Recv(b.data() + at, static_cast<int>(std::min(kChunk, b.size() - at)), MPI_BYTE, from, tag, comm, MPI_STATUS_IGNORE);
  return b;
}

// Every rank's blob to every rank (rank order).
std::vector<Bytes> all_gather(const Bytes& mine, MPI_Comm comm) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  std::vector<Bytes> all(size);
  for (int r = 0; r < size; ++r) {
    unsigned long long n = r == rank ? mine.size() : 0;
    MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, r, comm);
    Bytes& b = all[r];
    if (r == rank) b = mine;
    else b.resize(static_cast<std::size_t>(n));
    for (std::size_t at = 0; at < b.size(); at += kChunk) {
      const int len = static_cast<int>(std::min(kChunk, b.size() - at));
      MPI_Bcast(b.data() + at, len, MPI_BYTE, r, comm);
    }
  }
  return all;
}

}  // namespace

namespace {

// The same inputs and the same grasps everywhere: a rank that read other
// files, or whose build made other grasps from them, fails the run.
void check_ranks_agree(const Frame& f, MPI_Comm comm, int K) {
  const Bytes frame = encode(f);
  std::vector<unsigned long long> mine = {f.input_hash, formats::cache::checksum(frame.data(), frame.size())};
  std::vector<unsigned long long> all(2 * static_cast<std::size_t>(K));
  MPI_Allgather(mine.data(), 2, MPI_UNSIGNED_LONG_LONG, all.data(), 2, MPI_UNSIGNED_LONG_LONG, comm);
  for (int r = 0; r < K; ++r) {
    std::string why;
    if (all[2 * r] != all[0])
      why = "read other inputs than rank 0 (input hash " + formats::hex64(all[2 * r]) + " against " +
            formats::hex64(all[0]) + "): every rank must see the same problem, robot and mesh files";
    else if (all[2 * r + 1] != all[1])
      why = "made other grasps or names than rank 0 from the same inputs (another build of teamgrasp?): every rank "
            "must run the same program";
    if (!why.empty()) {
      RankError e(r, 2, why);
      e.collective = true;
      throw e;
    }
  }
}

// The job's ranks and the problem they share.
struct Job {
  const formats::Problem& pb;
  const DatabaseOptions& opt;
  const Frame& f;
  MPI_Comm comm;
  int rank, K;
};

// Values: variable v on rank v mod K, then to every rank.
void distribute_values(const Job& j, DatabaseReport& rep) {
  const std::size_t V = j.f.vars.size();
  const int T = static_cast<int>(j.pb.types.size());
  std::vector<char> mine(V, 0);
  for (std::size_t v = 0; v < V; ++v) mine[v] = static_cast<int>(v % j.K) == j.rank;
  const Bytes blob = guarded([&] {
    run_value_stage(j.pb, j.opt.pre, rep.res, mine);
    Bytes b = ok_blob();
    for (std::size_t v = 0; v < V; ++v)
      if (mine[v]) {
        put_tag(b, kValuesUnit, static_cast<std::uint32_t>(v));
        encode(b, ValuesUnit{rep.res.values[v], rep.res.stats[v], rep.res.type_stats[v], false});
      }
    return b;
  });
  const auto all = all_gather(blob, j.comm);
  for (int r = 0; r < j.K; ++r) check_blob(all[r], r, true);
  for (int r = 0; r < j.K; ++r) {
    if (r == j.rank) continue;
    UnitReader u(all[r].data() + 1, all[r].size() - 1, "rank " + std::to_string(r));
    while (!u.done()) {
      u.tag();
      const auto v = u.index();
      if (v >= V) throw std::runtime_error("rank " + std::to_string(r) + " sent values of variable " + std::to_string(v));
      ValuesUnit vu = u.values(T);
      rep.res.values[v] = std::move(vu.values);
      rep.res.stats[v] = vu.stats;
      rep.res.type_stats[v] = std::move(vu.type_stats);
    }
  }
  for (std::size_t v = 0; v < V; ++v)
    for (int t = 0; t < T; ++t) rep.res.type_eligible[v][t] = j.pb.type_can_hold(t, j.f.vars[v].operation, j.f.vars[v].input);
  rep.res.skipped = payload_skips(j.pb);
}

// Regrasp graphs: transfer t on rank t mod K, then to every rank.
std::vector<GraphData> distribute_graphs(const Job& j, DatabaseReport& rep) {
  const Frame& f = j.f;
  std::vector<GraphData> graphs(f.graphs.size());
  const auto tr = Clock::now();
  std::vector<char> mine(j.pb.transfers.size(), 0);
  for (std::size_t t = 0; t < f.graphs.size(); ++t) mine[t] = static_cast<int>(t % j.K) == j.rank;
  const Bytes blob = guarded([&] {
    Bytes b = ok_blob();
    if (std::find(mine.begin(), mine.end(), 1) == mine.end()) return b;
    const auto built = build_regrasp_graphs(j.pb, rep.res, j.opt.pre, mine);
    for (std::size_t t = 0; t < f.graphs.size(); ++t)
      if (mine[t]) {
        put_tag(b, kGraphUnit, static_cast<std::uint32_t>(t));
        encode(b, GraphData::from(built[t]));
      }
    return b;
  });
  const auto all = all_gather(blob, j.comm);
  for (int r = 0; r < j.K; ++r) check_blob(all[r], r, true);
  for (int r = 0; r < j.K; ++r) {
    UnitReader u(all[r].data() + 1, all[r].size() - 1, "rank " + std::to_string(r));
    while (!u.done()) {
      u.tag();
      const auto t = u.index();
      if (t >= graphs.size()) throw std::runtime_error("rank " + std::to_string(r) + " sent graph " + std::to_string(t));
      graphs[t] = u.graph();
    }
  }
  for (const auto& g : graphs) rep.graphs.push_back(GraphSummary::of(g, false));
  rep.regrasp_seconds = since(tr);
  return graphs;
}

// A rank but 0: its operations' tables (o mod K == rank), one operation at a
// time, each sent to rank 0 when it asks.
void send_tables(const Job& j, DatabaseReport& rep, const std::vector<RobotShapes>& shapes, const std::vector<int>& ops) {
  for (const int o : ops) {
    if (o % j.K != j.rank) continue;
    const Bytes blob = guarded([&] {
      Bytes b = ok_blob();
      for (const auto& t : build_operation_tables(j.pb, rep.res, shapes, o, j.opt.pair_margin)) {
        rep.tables.push_back(TableSummary::of(t, false));
        put_tag(b, kTableUnit, static_cast<std::uint32_t>(o));
        encode(b, t);
      }
      return b;
    });
    // Blocks until rank 0 takes it: a rank holds one operation's tables at a time.
    send_blob(blob, 0, o, j.comm);
    if (blob[0] != 0) break;  // rank 0 stops the job
  }
}

// Rank 0: the tables in the frame's order, one operation's batch at a time,
// built here (o mod K == 0) or received from the rank that built them.
class TableSource {
 public:
  TableSource(const Job& j, DatabaseReport& rep, const std::vector<RobotShapes>& shapes) : j_(j), rep_(rep), shapes_(shapes) {}

  PairTable operator()(std::size_t i) {
    const Frame& f = j_.f;
    const int o = static_cast<int>(f.tables[i][0]);
    if (o != batch_op_) next_batch(o);
    for (auto& t : batch_)
      if (t.var_a == static_cast<int>(f.tables[i][1]) && t.var_b == static_cast<int>(f.tables[i][2])) {
        rep_.tables.push_back(TableSummary::of(t, false));
        if (j_.opt.pre.meter) j_.opt.pre.meter->add(1);
        return std::move(t);
      }
    throw std::runtime_error("pair table " + std::to_string(i) + " missing from operation " + std::to_string(o) + "'s batch");
  }

 private:
  void next_batch(int o) {
    batch_.clear();
    batch_op_ = o;
    if (o % j_.K == 0) {
      batch_ = build_operation_tables(j_.pb, rep_.res, shapes_, o, j_.opt.pair_margin, j_.opt.pre.progress);
      return;
    }
    const int from = o % j_.K;
    const Bytes b = receive_blob(from, o, j_.comm);
    check_blob(b, from, false);
    UnitReader u(b.data() + 1, b.size() - 1, "rank " + std::to_string(from));
    while (!u.done()) {
      u.tag();
      u.index();
      batch_.push_back(u.table());
    }
    if (j_.opt.pre.progress) j_.opt.pre.progress("pairs   operation " + j_.pb.operations[o].name + " from rank " + std::to_string(from));
  }

  const Job& j_;
  DatabaseReport& rep_;
  const std::vector<RobotShapes>& shapes_;
  int batch_op_ = -1;
  std::vector<PairTable> batch_;
};

}  // namespace

DatabaseReport precompute_distributed(const formats::Problem& pb, const DatabaseOptions& opt, const std::string& path,
                                      MPI_Comm comm) {
  int rank = 0, K = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &K);
  DatabaseReport rep;
  const Frame f = begin_database(pb, opt, rep);
  check_ranks_agree(f, comm, K);
  const Job j{pb, opt, f, comm, rank, K};
  distribute_values(j, rep);
  const std::vector<GraphData> graphs = distribute_graphs(j, rep);
  // Pair tables: operation o on rank o mod K, streamed to rank 0 in order.
  const auto tp = Clock::now();
  std::vector<RobotShapes> shapes;
  for (const auto& t : pb.types) shapes.push_back(make_robot_shapes(t.model));
  std::vector<int> ops_with_tables;
  for (const auto& t : f.tables)
    if (ops_with_tables.empty() || ops_with_tables.back() != static_cast<int>(t[0])) ops_with_tables.push_back(static_cast<int>(t[0]));
  if (rank != 0) {
    send_tables(j, rep, shapes, ops_with_tables);
    rep.pair_seconds = since(tp);
    return rep;
  }
  if (opt.pre.meter)
    opt.pre.meter->stage("pair tables", static_cast<double>(f.tables.size()), std::to_string(f.tables.size()) + " tables");
  TableSource table(j, rep, shapes);
  rep.file_size = write_database(f, rep.res.values, std::ref(table), graphs, path);
  rep.pair_seconds = since(tp);
  return rep;
}

}  // namespace teamgrasp::precompute
