// Shards of a database (precompute --shard I/K) and their merge.
#include "precompute/database.hpp"
#include "precompute/database_internal.hpp"

#define XXH_INLINE_ALL
#include <xxhash.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <memory>

#include "formats/cache.hpp"
#include "formats/temporaries.hpp"
#include "precompute/progress.hpp"
#include "precompute/regrasp.hpp"

namespace teamgrasp::precompute {

using formats::CacheError;
using namespace formats::cache;
using namespace detail;

// ---- shards ----------------------------------------------------------------------

namespace {

constexpr char kShardMagic[8] = {'T', 'G', 'S', 'H', 'A', 'R', 'D', '\0'};

#pragma pack(push, 1)
struct ShardHeader {
  char magic[8];
  std::uint32_t version;  // = the cache format version
  std::uint32_t index, count;
  std::uint32_t reserved;
  std::uint64_t input_hash;
  std::uint64_t frame_bytes, units_bytes;
  std::uint64_t checksum;  // XXH3 of everything after the header
  std::uint64_t header_checksum;
};
#pragma pack(pop)
static_assert(sizeof(ShardHeader) == 64);

std::uint64_t shard_header_checksum(ShardHeader h) {
  h.header_checksum = 0;
  return checksum(&h, sizeof h);
}

// Appends bytes to a shard file (a TemporaryFile) as they come, hashing them in order.
class ShardWriter {
 public:
  explicit ShardWriter(const std::string& path) {
    try {
      file_ = std::make_unique<formats::TemporaryFile>(path);
    } catch (const formats::WriteError& e) {
      throw CacheError(e.what());
    }
    ShardHeader h{};
    put(&h, sizeof h, false);  // the header, unhashed, before the state exists
    st_ = XXH3_createState();
    XXH3_64bits_reset_withSeed(st_, 0);
  }
  ~ShardWriter() {
    if (st_) XXH3_freeState(st_);
  }
  ShardWriter(const ShardWriter&) = delete;
  ShardWriter& operator=(const ShardWriter&) = delete;
  void put(const void* p, std::size_t n, bool hashed = true) {
    if (hashed) XXH3_64bits_update(st_, p, n);
    io([&] { file_->write(p, n); });
  }
  void finish(ShardHeader h) {
    h.checksum = XXH3_64bits_digest(st_);
    h.header_checksum = shard_header_checksum(h);
    io([&] {
      file_->write_at(&h, sizeof h, 0);
      file_->commit(formats::Flush::ToDisk);
    });
  }

 private:
  template <class F>
  static void io(F&& f) {
    try {
      f();
    } catch (const formats::WriteError& e) {
      throw CacheError(e.what());
    }
  }
  std::unique_ptr<formats::TemporaryFile> file_;
  XXH3_state_t* st_ = nullptr;
};

// A shard file mapped read-only: its bytes are read where they lie, and the
// pages of what has been read are handed back as the merge goes (release), so
// that the merge's memory holds one table at a time, not the shards.
class ShardFile {
 public:
  ShardFile() = default;
  ShardFile(ShardFile&& o) noexcept { *this = std::move(o); }
  ShardFile& operator=(ShardFile&& o) noexcept {
    std::swap(map_, o.map_);
    std::swap(map_size_, o.map_size_);
    h = o.h;
    frame = std::move(o.frame);
    return *this;
  }
  ~ShardFile() {
    if (map_) ::munmap(map_, map_size_);
  }
  ShardHeader h{};
  Frame frame;
  // The frame, then the units (after the header).
  const std::uint8_t* bytes() const { return static_cast<const std::uint8_t*>(map_) + sizeof(ShardHeader); }
  const std::uint8_t* units() const { return bytes() + h.frame_bytes; }
  // Drops the pages of bytes [from, to) of the units from this process's
  // memory (they stay in the page cache; a later read faults them back).
  void release(std::uint64_t from, std::uint64_t to) const {
    const std::uint64_t base = sizeof(ShardHeader) + h.frame_bytes;
    drop(base + from, base + to);
  }
  // The same for the frame's bytes.
  void release_frame() const { drop(sizeof(ShardHeader), sizeof(ShardHeader) + h.frame_bytes); }
  void map(int fd, std::size_t size, const std::string& path) {
    map_size_ = size;
    map_ = ::mmap(nullptr, size, PROT_READ, MAP_SHARED, fd, 0);
    if (map_ == MAP_FAILED) {
      map_ = nullptr;
      throw CacheError(path + ": cannot map the shard file: " + std::strerror(errno));
    }
  }

 private:
  // The whole pages within file bytes [from, to).
  void drop(std::uint64_t from, std::uint64_t to) const {
    const auto page = static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
    const std::uint64_t a = (from + page - 1) / page * page, b = to / page * page;
    if (b > a) ::madvise(static_cast<char*>(map_) + a, static_cast<std::size_t>(b - a), MADV_DONTNEED);
  }
  void* map_ = nullptr;
  std::size_t map_size_ = 0;
};

// XXH3 of `size` bytes at `p`, handing each 64 MiB back once hashed.
std::uint64_t checksum_releasing(const ShardFile& s, const std::uint8_t* p, std::uint64_t size) {
  XXH3_state_t* st = XXH3_createState();
  XXH3_64bits_reset_withSeed(st, 0);
  constexpr std::uint64_t kChunk = std::uint64_t{64} << 20;
  for (std::uint64_t at = 0; at < size; at += kChunk) {
    const std::uint64_t n = std::min(kChunk, size - at);
    XXH3_64bits_update(st, p + at, static_cast<std::size_t>(n));
    if (at + n > s.h.frame_bytes) s.release(at > s.h.frame_bytes ? at - s.h.frame_bytes : 0, at + n - s.h.frame_bytes);
  }
  const std::uint64_t h = XXH3_64bits_digest(st);
  XXH3_freeState(st);
  return h;
}

ShardFile read_shard(const std::string& path) {
  ShardFile s;
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) throw CacheError(path + ": cannot open shard file: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode))
    throw CacheError(path + ": not a regular file (" + (S_ISDIR(st.st_mode) ? "a directory" : "a device, pipe or socket") +
                     "); expected a shard file from teamgrasp precompute --shard I/K");
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw CacheError(path + ": cannot open shard file: " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) throw CacheError(path + ": cannot open shard file: not a regular file");
  if (::pread(fd, &s.h, sizeof s.h, 0) != static_cast<ssize_t>(sizeof s.h) || std::memcmp(s.h.magic, kShardMagic, 8) != 0)
    throw CacheError(path + ": not a teamgrasp shard (wrong magic or shorter than the header); shards come from teamgrasp precompute --shard I/K");
  if (shard_header_checksum(s.h) != s.h.header_checksum) throw CacheError(path + ": shard header checksum mismatch (the file is corrupt)");
  if (s.h.version != kVersion)
    throw CacheError(path + ": shard of cache format version " + std::to_string(s.h.version) + ", this program writes version " +
                     std::to_string(kVersion) + "; make the shards again with this program");
  const auto file_size = static_cast<std::uint64_t>(st.st_size);
  if (s.h.frame_bytes > file_size || s.h.units_bytes > file_size - s.h.frame_bytes ||
      sizeof s.h + s.h.frame_bytes + s.h.units_bytes != file_size)
    throw CacheError(path + ": truncated or padded shard (the header says " + std::to_string(s.h.frame_bytes) + " + " +
                     std::to_string(s.h.units_bytes) + " bytes after it, the file has " + std::to_string(file_size) + ")");
  if (s.h.count == 0 || s.h.count > 4096 || s.h.index >= s.h.count)
    throw CacheError(path + ": shard " + std::to_string(s.h.index) + " of " + std::to_string(s.h.count) +
                     " (need index < count <= 4096)");
  s.map(fd, static_cast<std::size_t>(file_size), path);
  if (checksum_releasing(s, s.bytes(), s.h.frame_bytes + s.h.units_bytes) != s.h.checksum)
    throw CacheError(path + ": shard checksum mismatch (the file is corrupt)");
  s.release_frame();
  return s;
}

// The first shard's frame, decoded (the others' are compared byte for byte
// with it: check_shards_agree).
void decode_first_frame(ShardFile& s, const std::string& path) {
  s.frame = decode_frame(s.bytes(), static_cast<std::size_t>(s.h.frame_bytes), path);
  if (s.frame.shard_index != s.h.index || s.frame.shard_count != s.h.count || s.frame.input_hash != s.h.input_hash)
    throw CacheError(path + ": the shard's header and its frame disagree (the file is corrupt)");
  s.release_frame();
}

}  // namespace

std::pair<int, int> shard_operations(int operations, int index, int count) {
  const auto b = static_cast<int>(static_cast<long long>(operations) * index / count);
  const auto e = static_cast<int>(static_cast<long long>(operations) * (index + 1) / count);
  return {b, e};
}

namespace {

// What one shard computes: its operations' variables (own) and the inputs of
// the transfers it produces (need, perhaps a later shard's), and the graphs
// of those transfers.
struct ShardPart {
  int ob, oe;  // its operations, [ob, oe)
  std::vector<char> own, need, graphs;
  bool mine(int o) const { return o >= ob && o < oe; }
};

ShardPart shard_part(const formats::Problem& pb, const DatabaseOptions& opt, const Frame& f, int index, int count) {
  const auto [ob, oe] = shard_operations(static_cast<int>(pb.operations.size()), index, count);
  const std::size_t V = f.vars.size();
  ShardPart s{ob, oe, std::vector<char>(V, 0), std::vector<char>(V, 0), std::vector<char>(pb.transfers.size(), 0)};
  for (std::size_t v = 0; v < V; ++v) s.own[v] = s.need[v] = s.mine(static_cast<int>(f.vars[v].operation));
  if (!opt.skip_regrasp)
    for (std::size_t t = 0; t < pb.transfers.size(); ++t) {
      const auto& tr = pb.transfers[t];
      if (!s.mine(tr.producer)) continue;
      s.graphs[t] = 1;
      for (std::size_t v = 0; v < V; ++v)  // the consumer's input, perhaps in a later shard: computed here too
        if (pb.variables[v].operation == tr.consumer && pb.variables[v].input == tr.consumer_input) s.need[v] = 1;
    }
  return s;
}

// A shard's units, written one at a time after its frame.
struct UnitSink {
  ShardWriter& w;
  std::uint64_t bytes = 0;
  template <class T>
  void put(UnitTag tag, std::size_t index, const T& what) {
    std::vector<std::uint8_t> u;
    put_tag(u, tag, static_cast<std::uint32_t>(index));
    encode(u, what);
    w.put(u.data(), u.size());
    bytes += u.size();
  }
};

void put_shard_tables(const formats::Problem& pb, const DatabaseOptions& opt, const Frame& f, const ShardPart& part,
                      DatabaseReport& rep, UnitSink& sink) {
  const auto tp = Clock::now();
  if (opt.pre.meter) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < f.tables.size(); ++i) n += part.mine(static_cast<int>(f.tables[i][0]));
    opt.pre.meter->stage("pair tables", static_cast<double>(n), std::to_string(n) + " tables of this shard");
  }
  TableFeed feed(pb, rep.res, f, opt);
  for (std::size_t i = 0; i < f.tables.size(); ++i)
    if (part.mine(static_cast<int>(f.tables[i][0]))) {
      const PairTable t = feed.next(i);
      if (opt.pre.meter) opt.pre.meter->add(1);
      rep.tables.push_back(TableSummary::of(t, false));
      sink.put(kTableUnit, i, t);
    }
  rep.pair_seconds = since(tp);
}

void put_shard_graphs(const formats::Problem& pb, const DatabaseOptions& opt, const ShardPart& part, DatabaseReport& rep,
                      UnitSink& sink) {
  const auto tr = Clock::now();
  if (std::find(part.graphs.begin(), part.graphs.end(), 1) != part.graphs.end()) {
    if (opt.pre.progress) opt.pre.progress("regrasp graphs");
    const auto built = build_regrasp_graphs(pb, rep.res, opt.pre, part.graphs);
    for (std::size_t t = 0; t < pb.transfers.size(); ++t)
      if (part.graphs[t]) {
        const GraphData g = GraphData::from(built[t]);
        rep.graphs.push_back(GraphSummary::of(g, false));
        sink.put(kGraphUnit, t, g);
      }
  }
  rep.regrasp_seconds = since(tr);
}

}  // namespace

DatabaseReport precompute_shard(const formats::Problem& pb, const DatabaseOptions& opt, int index, int count,
                                const std::string& path) {
  if (count < 1 || index < 0 || index >= count)
    throw std::invalid_argument("shard " + std::to_string(index) + "/" + std::to_string(count) + ": need 0 <= I < K");
  DatabaseReport rep;
  Frame f = begin_database(pb, opt, rep);
  f.shard_index = static_cast<std::uint32_t>(index);
  f.shard_count = static_cast<std::uint32_t>(count);
  const ShardPart part = shard_part(pb, opt, f, index, count);
  run_value_stage(pb, opt.pre, rep.res, part.need);
  rep.res.skipped = payload_skips(pb);

  ShardWriter w(path);
  const auto frame = encode(f);
  w.put(frame.data(), frame.size());
  UnitSink sink{w};
  const std::size_t V = f.vars.size();
  for (std::size_t v = 0; v < V; ++v)
    if (part.own[v]) sink.put(kValuesUnit, v, ValuesUnit{rep.res.values[v], rep.res.stats[v], rep.res.type_stats[v], false});
  put_shard_tables(pb, opt, f, part, rep, sink);
  put_shard_graphs(pb, opt, part, rep, sink);
  // Values computed only for a graph belong to a later shard: not reported as this one's.
  for (std::size_t v = 0; v < V; ++v)
    if (!part.own[v]) {
      rep.res.values[v] = VariableValues{};
      rep.res.stats[v] = VariableStats{};
    }
  ShardHeader h{};
  std::memcpy(h.magic, kShardMagic, 8);
  h.version = kVersion;
  h.index = static_cast<std::uint32_t>(index);
  h.count = static_cast<std::uint32_t>(count);
  h.input_hash = f.input_hash;
  h.frame_bytes = frame.size();
  h.units_bytes = sink.bytes;
  w.finish(h);
  rep.file_size = sizeof h + frame.size() + sink.bytes;
  return rep;
}

namespace {

// The shards are of one cache: one count, one input hash, one frame, each
// index once and none missing. Only the first shard's frame is decoded; each
// other's bytes must be the first's encoded with the other's shard number,
// so that the merge holds one frame whatever the number of shards.
void check_shards_agree(std::vector<ShardFile>& shards, const std::vector<std::string>& paths, const std::string& path) {
  ShardFile& s0 = shards[0];
  const std::uint32_t K = s0.h.count;
  std::vector<int> seen(K, -1);
  for (std::size_t i = 0; i < shards.size(); ++i) {
    auto& s = shards[i];
    if (s.h.count != K)
      throw CacheError(paths[i] + ": shard " + std::to_string(s.h.index) + " of " + std::to_string(s.h.count) + ", but " +
                       paths[0] + " is shard " + std::to_string(s0.h.index) + " of " + std::to_string(K) +
                       ": shards of one cache have one count");
    if (s.h.input_hash != s0.h.input_hash)
      throw CacheError(paths[i] + ": made from other inputs, seed or parameters than " + paths[0] + " (input hash " +
                       formats::hex64(s.h.input_hash) + " against " + formats::hex64(s0.h.input_hash) + ")");
    if (s.h.index >= K) throw CacheError(paths[i] + ": shard index " + std::to_string(s.h.index) + " of " + std::to_string(K));
    if (seen[s.h.index] >= 0)
      throw CacheError(paths[i] + ": shard " + std::to_string(s.h.index) + " of " + std::to_string(K) + " given twice (also " +
                       paths[seen[s.h.index]] + ")");
    seen[s.h.index] = static_cast<int>(i);
    if (i == 0) continue;
    // Everything but the shard's number must be the same bytes.
    std::vector<std::uint8_t> want;
    {
      struct Restore {  // shard 0's own number back, whatever happens
        Frame& f;
        std::uint32_t index;
        ~Restore() { f.shard_index = index; }
      } restore{s0.frame, s0.frame.shard_index};
      s0.frame.shard_index = s.h.index;
      want = encode(s0.frame);
    }
    if (want.size() != s.h.frame_bytes || std::memcmp(want.data(), s.bytes(), want.size()) != 0) {
      // Say what is wrong with this shard's frame, as when every frame was decoded.
      const Frame other = decode_frame(s.bytes(), static_cast<std::size_t>(s.h.frame_bytes), paths[i]);
      if (other.shard_index != s.h.index || other.shard_count != s.h.count || other.input_hash != s.h.input_hash)
        throw CacheError(paths[i] + ": the shard's header and its frame disagree (the file is corrupt)");
      throw CacheError(paths[i] + ": its frame differs from " + paths[0] + "'s with the same input hash (a problem path spelt "
                       "otherwise, --skip-regrasp on one and not the other, or another program version)");
    }
    s.release_frame();
  }
  for (std::uint32_t k = 0; k < K; ++k)
    if (seen[k] < 0)
      throw CacheError(path + ": shard " + std::to_string(k) + " of " + std::to_string(K) +
                       " is missing (give every shard made with --shard I/" + std::to_string(K) + ")");
}

// What the shards' units hold: every variable's values and graph in memory,
// and where each pair table lies (read again when it is written).
struct Gathered {
  std::vector<VariableValues> values;
  std::vector<std::pair<std::size_t, std::size_t>> table_at;  // shard, byte offset of the unit
  std::vector<GraphData> graphs;
};

void gather_shard(const ShardFile& s, const std::string& name, const Frame& f, int type_count, Gathered& g,
                  std::vector<char>& have_value, std::vector<char>& have_graph, std::size_t shard) {
  const std::size_t V = f.vars.size();
  UnitReader r(s.units(), static_cast<std::size_t>(s.h.units_bytes), name);
  while (!r.done()) {
    const std::size_t unit_at = r.offset();
    const std::uint8_t tag = r.tag();
    const std::uint32_t idx = r.index();
    if (tag == kValuesUnit) {
      if (idx >= V || have_value[idx]) throw CacheError(name + ": values of variable " + std::to_string(idx) + " out of range or repeated");
      g.values[idx] = r.values(type_count).values;
      if (g.values[idx].joints.size() != g.values[idx].size() * f.dof)
        throw CacheError(name + ": values of variable " + std::to_string(idx) + " of another joint stride");
      have_value[idx] = 1;
    } else if (tag == kTableUnit) {
      if (idx >= f.tables.size() || g.table_at[idx].first != SIZE_MAX)
        throw CacheError(name + ": pair table " + std::to_string(idx) + " out of range or repeated");
      g.table_at[idx] = {shard, unit_at};
      r.table();  // checked now, read again when it is written (one table in memory at a time)
    } else if (tag == kGraphUnit) {
      if (idx >= f.graphs.size() || have_graph[idx]) throw CacheError(name + ": regrasp graph " + std::to_string(idx) + " out of range or repeated");
      GraphData& gr = g.graphs[idx];
      gr = r.graph();
      if (gr.producer != f.graphs[idx] || (gr.incidences && gr.inc_witness.size() != std::uint64_t{gr.incidences} * (3 + f.dof)))
        throw CacheError(name + ": regrasp graph " + std::to_string(idx) + " is not the frame's (producer or joint stride)");
      have_graph[idx] = 1;
    } else {
      throw CacheError(name + ": unknown unit tag " + std::to_string(tag));
    }
    s.release(unit_at, r.offset());
  }
}

Gathered gather_units(const std::vector<ShardFile>& shards, const std::vector<std::string>& paths, const std::string& path) {
  const Frame& f = shards[0].frame;
  const std::size_t V = f.vars.size();
  Gathered g;
  g.values.resize(V);
  g.table_at.assign(f.tables.size(), {SIZE_MAX, 0});
  g.graphs.resize(f.graphs.size());
  std::vector<char> have_value(V, 0), have_graph(f.graphs.size(), 0);
  const auto type_count = static_cast<int>(decode_names(f.names.data(), f.names.size(), paths[0]).types.size());
  for (std::size_t i = 0; i < shards.size(); ++i) gather_shard(shards[i], paths[i], f, type_count, g, have_value, have_graph, i);
  for (std::size_t v = 0; v < V; ++v)
    if (!have_value[v]) throw CacheError(path + ": no shard holds the values of variable " + std::to_string(v));
  for (std::size_t t = 0; t < f.tables.size(); ++t)
    if (g.table_at[t].first == SIZE_MAX) throw CacheError(path + ": no shard holds pair table " + std::to_string(t));
  for (std::size_t k = 0; k < f.graphs.size(); ++k)
    if (!have_graph[k]) throw CacheError(path + ": no shard holds regrasp graph " + std::to_string(k));
  return g;
}

// Table `want`, read again from its shard and handed back once copied out.
PairTable reread_table(const std::vector<ShardFile>& shards, const std::vector<std::string>& paths, const Gathered& g,
                       std::size_t want) {
  const Frame& f = shards[0].frame;
  const auto [i, at] = g.table_at[want];
  const ShardFile& s = shards[i];
  UnitReader r(s.units() + at, static_cast<std::size_t>(s.h.units_bytes - at), paths[i]);
  r.tag();
  r.index();
  PairTable t = r.table();
  s.release(at, at + r.offset());
  if (t.operation == static_cast<int>(f.tables[want][0]) && t.var_a == static_cast<int>(f.tables[want][1]) &&
      t.var_b == static_cast<int>(f.tables[want][2]) && t.rows == g.values[t.var_a].size() &&
      t.cols == g.values[t.var_b].size() && t.row_words == padded_words(t.cols) && t.col_words == padded_words(t.rows))
    return t;
  throw CacheError(paths[i] + ": pair table " + std::to_string(want) + " is not the frame's (variables or sizes)");
}

}  // namespace

MergeReport merge_shards(const std::vector<std::string>& paths, const std::string& path) {
  if (paths.empty()) throw std::invalid_argument("merge: no shard given");
  std::vector<ShardFile> shards;
  for (const auto& p : paths) shards.push_back(read_shard(p));
  decode_first_frame(shards[0], paths[0]);
  check_shards_agree(shards, paths, path);
  const Frame& f = shards[0].frame;
  const Gathered g = gather_units(shards, paths, path);
  MergeReport rep;
  rep.input_hash = f.input_hash;
  rep.shards = shards.size();
  rep.values = f.vars.size();
  rep.tables = f.tables.size();
  rep.graphs = f.graphs.size();
  // Nothing in the shards is trusted: the cache is read back and checked (as plan would) before it takes the name.
  rep.file_size = write_database(f, g.values, [&](std::size_t want) { return reread_table(shards, paths, g, want); },
                                 g.graphs, path, true);
  return rep;
}

}  // namespace teamgrasp::precompute
