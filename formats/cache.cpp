#include "formats/cache.hpp"
#include "formats/cell_geometry.hpp"
#include "formats/temporaries.hpp"

#define XXH_INLINE_ALL
#include <xxhash.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <unordered_set>

namespace teamgrasp::formats {

namespace cache {

const char* to_string(Section s) {
  switch (s) {
    case Section::Meta: return "meta";
    case Section::Operations: return "operations";
    case Section::Variables: return "variables";
    case Section::GraspPart: return "grasp_part";
    case Section::GraspPose: return "grasp_pose";
    case Section::GraspWidth: return "grasp_width";
    case Section::GraspQuality: return "grasp_quality";
    case Section::ValuePart: return "value_part";
    case Section::ValueGrasp: return "value_grasp";
    case Section::ValueBase: return "value_base";
    case Section::ValueJoints: return "value_joints";
    case Section::ValueOpening: return "value_opening";
    case Section::ValueQuality: return "value_quality";
    case Section::PairTables: return "pair_tables";
    case Section::TransferKeys: return "transfer_keys";
    case Section::RegraspGraphs: return "regrasp_graphs";
    case Section::GraspType: return "grasp_type";
    case Section::Names: return "names";
    case Section::Keys: return "keys";
    case Section::Geometry: return "geometry";
    case Section::ValueBoxes: return "value_boxes";
  }
  return "unknown";
}

#if defined(TEAMGRASP_CHECKSUM_AVX2)
namespace detail {
std::uint64_t checksum_avx2(const void* data, std::size_t size, std::uint64_t seed);  // checksum_avx2.cpp
}
#endif

std::uint64_t checksum_portable(const void* data, std::size_t size, std::uint64_t seed) {
  // XXH3-64 (Debian's libxxhash, header-only here: no library to load), with
  // the instructions of the build's target (SSE2 on x86-64).
  return XXH3_64bits_withSeed(data, size, seed);
}

std::uint64_t checksum(const void* data, std::size_t size, std::uint64_t seed) {
#if defined(TEAMGRASP_CHECKSUM_AVX2)
  // The same XXH3-64 with AVX2 where the processor has it (about twice as
  // fast on a cache's megabytes); short inputs are not worth the branch.
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2 && size >= 1024) return detail::checksum_avx2(data, size, seed);
#endif
  return checksum_portable(data, size, seed);
}

std::uint64_t header_checksum(const Header& h) {
  Header c = h;
  c.header_checksum = 0;
  return checksum(&c, sizeof c);
}

namespace {
void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
}
void put_list(std::vector<std::uint8_t>& out, const std::vector<std::string>& list) {
  put_u32(out, static_cast<std::uint32_t>(list.size()));
  for (const auto& s : list) {
    put_u32(out, static_cast<std::uint32_t>(s.size()));
    out.insert(out.end(), s.begin(), s.end());
  }
}
}  // namespace

std::vector<std::uint8_t> encode_names(const Names& n) {
  std::vector<std::uint8_t> out;
  put_u32(out, static_cast<std::uint32_t>(5 + n.joints.size()));
  for (const auto* l : {&n.parts, &n.operations, &n.outputs, &n.variables, &n.types}) put_list(out, *l);
  for (const auto& j : n.joints) put_list(out, j);
  return out;
}

Names decode_names(const std::uint8_t* data, std::size_t size, const std::string& path) {
  std::size_t at = 0;
  auto fail = [&](const std::string& what) -> void {
    throw CacheError(path + ": section names: " + what + " (the file is corrupt or not from this program)");
  };
  auto u32 = [&](const char* what) {
    if (size - at < 4) fail(std::string("the ") + what + " at byte " + std::to_string(at) + " runs past the end of the section (" + std::to_string(size) + " bytes)");
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= static_cast<std::uint32_t>(data[at + k]) << (8 * k);
    at += 4;
    return v;
  };
  auto list = [&](std::vector<std::string>& out) {
    const std::uint32_t count = u32("name count");
    if (count > (size - at) / 4)
      fail("a list of " + std::to_string(count) + " names at byte " + std::to_string(at - 4) + " runs past the end of the section");
    out.reserve(count);
    for (std::uint32_t i = 0; i < count; ++i) {
      const std::uint32_t len = u32("name length");
      if (len > size - at)
        fail("a name of " + std::to_string(len) + " bytes at byte " + std::to_string(at - 4) + " runs past the end of the section (" +
             std::to_string(size) + " bytes)");
      out.emplace_back(reinterpret_cast<const char*>(data + at), len);
      at += len;
    }
  };
  Names n;
  const std::uint32_t lists = u32("list count");
  if (lists < 5) fail("holds " + std::to_string(lists) + " name lists, expected at least 5");
  for (auto* l : {&n.parts, &n.operations, &n.outputs, &n.variables, &n.types}) list(*l);
  if (lists - 5 != n.types.size())
    fail("holds " + std::to_string(lists - 5) + " joint name lists for " + std::to_string(n.types.size()) + " robot types");
  n.joints.resize(n.types.size());
  for (auto& j : n.joints) list(j);
  if (at != size) fail(std::to_string(size - at) + " bytes follow the last name list");
  if (n.outputs.size() != n.operations.size())
    fail(std::to_string(n.outputs.size()) + " output names for " + std::to_string(n.operations.size()) + " operations");
  return n;
}

}  // namespace cache

using namespace cache;

namespace {
std::size_t align_up(std::size_t n) { return (n + kAlignment - 1) / kAlignment * kAlignment; }
}  // namespace

std::uint64_t SectionBuilder::append(const void* data, std::size_t size) {
  const std::size_t at = align_up(bytes_.size());
  bytes_.resize(at + size, 0);
  if (size) std::memcpy(bytes_.data() + at, data, size);
  return at;
}

void SectionBuilder::patch(std::uint64_t offset, const void* data, std::size_t size) {
  if (offset + size > bytes_.size()) throw std::out_of_range("SectionBuilder::patch beyond the section");
  std::memcpy(bytes_.data() + offset, data, size);
}

void CacheWriter::add(Section kind, std::vector<std::uint8_t> bytes) { sections_.emplace_back(kind, std::move(bytes)); }

void CacheWriter::add_text(Section kind, const std::string& text) {
  add(kind, std::vector<std::uint8_t>(text.begin(), text.end()));
}

namespace {

// TemporaryFile's failures as the cache writer's.
template <class F>
void as_cache_error(F&& f) {
  try {
    f();
  } catch (const WriteError& e) {
    throw CacheError(e.what());
  }
}

}  // namespace

CacheFileWriter::CacheFileWriter(std::string path, std::uint32_t section_count)
    : path_(std::move(path)), tmp_(TemporaryFile::name_for(path_)), count_(section_count) {
  as_cache_error([&] { file_ = std::make_unique<TemporaryFile>(path_, true); });
  at_ = align_up(sizeof(Header) + std::size_t{count_} * sizeof(SectionEntry));
}

CacheFileWriter::~CacheFileWriter() = default;

void CacheFileWriter::pwrite_all(const void* data, std::size_t size, std::uint64_t offset) {
  as_cache_error([&] { file_->write_at(data, size, offset); });
}

void CacheFileWriter::flush() {
  if (!buf_.empty()) pwrite_all(buf_.data(), buf_.size(), buf_start_);
  buf_start_ += buf_.size();
  buf_.clear();
}

void CacheFileWriter::write_at(const void* data, std::size_t size, std::uint64_t offset) {
  // Sections are written front to back: appends gather in an 8 MB buffer
  // that goes to the file in one write, so that every byte is written once
  // and in large writes. A patch of bytes still in the buffer goes there;
  // one of bytes already written (a record table patched after its
  // section) goes to the file.
  constexpr std::size_t kBuffer = std::size_t{8} << 20;
  const std::uint64_t end = buf_start_ + buf_.size();
  if (offset >= end) {
    if (buf_.size() + (offset - end) + size > kBuffer) flush();
    const std::uint64_t e2 = buf_start_ + buf_.size();
    if (offset - e2 + size > kBuffer) {  // larger than the buffer: straight to the file
      pwrite_all(data, size, offset);
      buf_start_ = offset + size;
      return;
    }
    buf_.resize(static_cast<std::size_t>(offset - buf_start_), 0);  // a gap reads as zeros
    const char* p = static_cast<const char*>(data);
    buf_.insert(buf_.end(), p, p + size);
    return;
  }
  if (offset >= buf_start_ && offset + size <= end) {
    if (size) std::memcpy(buf_.data() + (offset - buf_start_), data, size);
    return;
  }
  flush();
  pwrite_all(data, size, offset);
}

void CacheFileWriter::add(Section kind, const void* data, std::size_t size) {
  if (streaming_) throw CacheError(tmp_ + ": section added while another is streamed");
  if (table_.size() >= count_) throw CacheError(tmp_ + ": more sections than the table holds");
  table_.push_back(SectionEntry{static_cast<std::uint32_t>(kind), 0, at_, size, checksum(data, size)});
  if (size) write_at(data, size, at_);
  at_ = align_up(at_ + size);
}

void CacheFileWriter::begin(Section kind) {
  if (streaming_) throw CacheError(tmp_ + ": section begun while another is streamed");
  if (table_.size() >= count_) throw CacheError(tmp_ + ": more sections than the table holds");
  streaming_ = true;
  section_start_ = at_;
  section_size_ = 0;
  table_.push_back(SectionEntry{static_cast<std::uint32_t>(kind), 0, at_, 0, 0});
}

std::uint64_t CacheFileWriter::append(const void* data, std::size_t size) {
  if (!streaming_) throw CacheError(tmp_ + ": append outside a streamed section");
  const std::uint64_t at = align_up(section_size_);
  if (at > section_size_) {  // the padding, written so that the bytes do not depend on the file system
    static const char zeros[kAlignment] = {};
    write_at(zeros, at - section_size_, section_start_ + section_size_);
  }
  if (size) write_at(data, size, section_start_ + at);
  section_size_ = at + size;
  return at;
}

void CacheFileWriter::extend(const void* data, std::size_t size) {
  if (!streaming_) throw CacheError(tmp_ + ": extend outside a streamed section");
  if (size) write_at(data, size, section_start_ + section_size_);
  section_size_ += size;
}

void CacheFileWriter::patch(std::uint64_t offset, const void* data, std::size_t size) {
  if (!streaming_ || offset + size > section_size_) throw CacheError(tmp_ + ": patch beyond the streamed section");
  write_at(data, size, section_start_ + offset);
}

void CacheFileWriter::end() {
  if (!streaming_) throw CacheError(tmp_ + ": end outside a streamed section");
  flush();
  // The checksum, reading the section back (from the page cache, as a rule).
  XXH3_state_t* st = XXH3_createState();
  XXH3_64bits_reset_withSeed(st, 0);
  std::vector<char> buf(std::size_t{4} << 20);
  for (std::uint64_t off = 0; off < section_size_;) {
    const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(buf.size(), section_size_ - off));
    std::size_t got = 0;
    while (got < want) {
      const ssize_t n = ::pread(file_->fd(), buf.data() + got, want - got, static_cast<off_t>(section_start_ + off + got));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int e = n < 0 ? errno : EIO;
        XXH3_freeState(st);
        throw CacheError(tmp_ + ": cannot read back: " + std::strerror(e));
      }
      got += static_cast<std::size_t>(n);
    }
    XXH3_64bits_update(st, buf.data(), want);
    off += want;
  }
  table_.back().size = section_size_;
  table_.back().checksum = XXH3_64bits_digest(st);
  XXH3_freeState(st);
  at_ = align_up(section_start_ + section_size_);
  streaming_ = false;
}

void CacheFileWriter::commit(std::uint64_t input_hash, const std::function<void(const std::string&)>& check) {
  if (streaming_) throw CacheError(tmp_ + ": commit while a section is streamed");
  if (table_.size() != count_)
    throw CacheError(tmp_ + ": " + std::to_string(table_.size()) + " sections written, " + std::to_string(count_) +
                     " announced");
  Header h{};
  std::memcpy(h.magic, kMagic, 8);
  h.version = kVersion;
  h.section_count = count_;
  h.input_hash = input_hash;
  h.file_size = at_;
  h.table_checksum = checksum(table_.data(), table_.size() * sizeof(SectionEntry));
  h.header_checksum = header_checksum(h);
  // The padding after the last section and after the table, as zeros.
  const std::uint64_t table_end = sizeof(Header) + std::uint64_t{count_} * sizeof(SectionEntry);
  static const char zeros[kAlignment] = {};
  const std::uint64_t first = align_up(table_end);
  if (first > table_end) write_at(zeros, first - table_end, table_end);
  write_at(table_.data(), table_.size() * sizeof(SectionEntry), sizeof(Header));
  write_at(&h, sizeof h, 0);
  flush();
  // The padding after the last section, as zeros.
  as_cache_error([&] {
    file_->truncate(at_);
    file_->commit(Flush::ToDisk, check);  // check throws to refuse it; the file is removed
  });
}

void CacheWriter::write(const std::string& path, std::uint64_t input_hash) const {
  CacheFileWriter w(path, static_cast<std::uint32_t>(sections_.size()));
  for (const auto& [kind, bytes] : sections_) w.add(kind, bytes.data(), bytes.size());
  w.commit(input_hash);
}

namespace {
// The reader holds the file in anonymous memory of whole 2 MB pages (see open).
constexpr std::size_t kHugePage = std::size_t{2} << 20;
std::size_t held_length(std::size_t size) { return (size + kHugePage - 1) / kHugePage * kHugePage; }
}  // namespace

CacheReader::~CacheReader() {
  if (base_) ::munmap(const_cast<std::uint8_t*>(base_), held_);
}

CacheReader::CacheReader(CacheReader&& o) noexcept
    : path_(std::move(o.path_)),
      validated_(o.validated_),
      mapped_(o.mapped_),
      base_(o.base_),
      size_(o.size_),
      held_(o.held_),
      sections_(std::move(o.sections_)) {
  o.base_ = nullptr;
  o.size_ = 0;
}

CacheReader& CacheReader::operator=(CacheReader&& o) noexcept {
  if (this != &o) {
    if (base_) ::munmap(const_cast<std::uint8_t*>(base_), held_);
    path_ = std::move(o.path_);
    validated_ = o.validated_;
    mapped_ = o.mapped_;
    base_ = o.base_;
    size_ = o.size_;
    held_ = o.held_;
    sections_ = std::move(o.sections_);
    o.base_ = nullptr;
    o.size_ = 0;
  }
  return *this;
}

namespace {

// The file's descriptor, closed on every way out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

CacheReader CacheReader::open(const std::string& path, bool verify) { return open_as(path, verify, false); }

void CacheReader::check_file(const std::string& path) { open_as(path, true, true); }

CacheReader CacheReader::open_as(const std::string& path, bool verify, bool mapped) {
  CacheReader r;
  r.path_ = path;
  r.hold(mapped);
  r.check_container();
  if (verify) {
    const auto bad = r.failed_checksums();
    if (!bad.empty()) {
      std::string list;
      for (const auto& b : bad) list += (list.empty() ? "" : ", ") + b;
      throw CacheError(path + ": checksum mismatch in section(s) " + list + " (the file is corrupt)");
    }
    r.validate();
    r.validated_ = true;
  }
  return r;
}

void CacheReader::hold(bool mapped) {
  const Fd f{::open(path_.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK)};  // a FIFO must not block
  if (f.fd < 0) throw CacheError(path_ + ": cannot open cache file: " + std::strerror(errno));
  struct stat st;
  if (::fstat(f.fd, &st) != 0) throw CacheError(path_ + ": cannot stat cache file");
  if (!S_ISREG(st.st_mode))
    throw CacheError(path_ + ": not a regular file (" + (S_ISDIR(st.st_mode) ? "a directory" : "a device, pipe or socket") +
                     "); expected a cache file from teamgrasp precompute");
  const std::size_t size = static_cast<std::size_t>(st.st_size);
  if (size < sizeof(Header))
    throw CacheError(path_ + ": not a teamgrasp cache (file of " + std::to_string(size) + " bytes is shorter than the header)");
  if (mapped) {
    // check_file: the file's own pages, handed back as the check goes (release).
    void* m = ::mmap(nullptr, size, PROT_READ, MAP_SHARED, f.fd, 0);
    if (m == MAP_FAILED) {
      const int e = errno;
      throw CacheError(path_ + ": cannot map the cache file: " + std::strerror(e));
    }
    base_ = static_cast<const std::uint8_t*>(m);
    size_ = held_ = size;
    mapped_ = true;
    return;
  }
  // The file is read into anonymous memory on 2 MB pages (transparent huge
  // pages, where the kernel gives them) instead of being mapped: the
  // checksums read every byte and the planner's rows lie all over the pair
  // tables, so what costs is the TLB, one entry (and, on a virtual machine
  // with shadow page tables, often an exit) per 4 kB page of a mapped file.
  // On this project's 2-core VM, hashing an 18 MB cache took 30-80 ms mapped
  // and 1.3 ms after a read into huge pages (bench/README.md, "online").
  const std::size_t len = held_length(size);
  void* m = ::mmap(nullptr, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (m == MAP_FAILED) {
    const int e = errno;
    throw CacheError(path_ + ": cannot allocate " + std::to_string(size) + " bytes to read the cache into: " + std::strerror(e));
  }
#ifdef MADV_HUGEPAGE
  ::madvise(m, len, MADV_HUGEPAGE);
#endif
  for (std::size_t got = 0; got < size;) {
    const ssize_t n = ::read(f.fd, static_cast<char*>(m) + got, size - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n < 0 ? std::strerror(errno) : "the file shrank while it was read";
      ::munmap(m, len);
      throw CacheError(path_ + ": cannot read the cache file: " + why);
    }
    got += static_cast<std::size_t>(n);
  }
  ::mprotect(m, len, PROT_READ);  // read-only from here on, as a mapping of the file was
  base_ = static_cast<const std::uint8_t*>(m);
  size_ = size;
  held_ = len;
}

void CacheReader::check_container() {
  const std::string& path = path_;
  const std::size_t size = size_;
  const Header& h = header();
  if (std::memcmp(h.magic, "TGSHARD", 8) == 0)
    throw CacheError(path + ": a shard of a cache (teamgrasp precompute --shard I/K), not a cache: merge the shards with "
                            "teamgrasp merge first");
  if (std::memcmp(h.magic, kMagic, 8) != 0) throw CacheError(path + ": not a teamgrasp cache (wrong magic)");
  if (h.version < kVersion)
    throw CacheError(path + ": cache format version " + std::to_string(h.version) +
                     " is older than this program's (version " + std::to_string(kVersion) +
                     ": the parts' geometry stored once per part, placed per variable, for long sequences); make a new cache: run teamgrasp precompute again");
  if (h.version != kVersion)
    throw CacheError(path + ": cache format version " + std::to_string(h.version) + ", this program reads version " +
                     std::to_string(kVersion) + "; run teamgrasp precompute again");
  if (header_checksum(h) != h.header_checksum)
    throw CacheError(path + ": header checksum mismatch (the file is corrupt)");
  if (h.file_size != size)
    throw CacheError(path + ": truncated or padded: header says " + std::to_string(h.file_size) + " bytes, file has " +
                     std::to_string(size));
  if (h.section_count > 4096 || sizeof(Header) + std::size_t{h.section_count} * sizeof(SectionEntry) > size)
    throw CacheError(path + ": section table: " + std::to_string(h.section_count) + " entries do not fit the file (" +
                     std::to_string(size) + " bytes)");
  const std::size_t table_bytes = static_cast<std::size_t>(h.section_count) * sizeof(SectionEntry);
  const auto* table = reinterpret_cast<const SectionEntry*>(base_ + sizeof(Header));
  if (checksum(table, table_bytes) != h.table_checksum) throw CacheError(path + ": section table checksum mismatch");
  std::uint64_t seen = 0;  // bit k: kind k
  for (std::uint32_t i = 0; i < h.section_count; ++i) {
    const SectionEntry& e = table[i];
    if (e.kind < 1 || e.kind > kLastSection)
      throw CacheError(path + ": section table: entry " + std::to_string(i) + " has unknown kind " + std::to_string(e.kind));
    const std::string name = to_string(static_cast<Section>(e.kind));
    if (seen >> e.kind & 1) throw CacheError(path + ": section " + name + " appears twice in the section table");
    seen |= std::uint64_t{1} << e.kind;
    if (e.flags != 0) throw CacheError(path + ": section " + name + " has flags " + std::to_string(e.flags) + " (must be 0)");
    if (e.offset % kAlignment != 0)
      throw CacheError(path + ": section " + name + " is not 64-byte aligned");
    if (e.offset < sizeof(Header) + table_bytes || e.offset > size || e.size > size - e.offset)
      throw CacheError(path + ": section " + name + " lies outside the file");
    sections_.push_back({static_cast<Section>(e.kind), e.offset, e.size, e.checksum, base_ + e.offset});
  }
  std::vector<SectionView> by_offset = sections_;
  std::sort(by_offset.begin(), by_offset.end(), [](const SectionView& a, const SectionView& b) { return a.offset != b.offset ? a.offset < b.offset : a.size < b.size; });
  for (std::size_t i = 1; i < by_offset.size(); ++i)
    if (by_offset[i].offset - by_offset[i - 1].offset < by_offset[i - 1].size)
      throw CacheError(path + ": sections " + to_string(by_offset[i - 1].kind) + " and " + to_string(by_offset[i].kind) +
                       " overlap");
}

void CacheReader::release(const void* p, std::size_t n) const {
  if (!mapped_ || n == 0) return;
  static const std::uintptr_t page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const auto lo = reinterpret_cast<std::uintptr_t>(p) & ~(page - 1);
  const auto hi = reinterpret_cast<std::uintptr_t>(p) + n;
  // A shared read-only mapping of the file: the pages leave this process and
  // stay in the page cache; a later read faults them back.
  ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_DONTNEED);
}

std::uint64_t CacheReader::section_checksum(const SectionView& s) const {
  if (!mapped_) return checksum(s.data, s.size);
  // The same XXH3-64, streamed, each stretch handed back once hashed.
  constexpr std::size_t kStretch = std::size_t{8} << 20;
  XXH3_state_t* st = XXH3_createState();
  XXH3_64bits_reset_withSeed(st, 0);
  for (std::uint64_t off = 0; off < s.size; off += kStretch) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kStretch, s.size - off));
    XXH3_64bits_update(st, s.data + off, n);
    release(s.data + off, n);
  }
  const std::uint64_t c = XXH3_64bits_digest(st);
  XXH3_freeState(st);
  return c;
}

std::vector<std::string> CacheReader::failed_checksums() const {
  std::vector<std::string> bad;
  for (const auto& s : sections_)
    if (section_checksum(s) != s.checksum) bad.push_back(to_string(s.kind));
  return bad;
}

bool CacheReader::has(Section kind) const {
  for (const auto& s : sections_)
    if (s.kind == kind) return true;
  return false;
}

const SectionView& CacheReader::section(Section kind) const {
  for (const auto& s : sections_)
    if (s.kind == kind) return s;
  throw CacheError(path_ + ": missing section " + std::string(to_string(kind)));
}

void CacheReader::fail_size(Section kind, std::size_t elem) const {
  throw CacheError(path_ + ": section " + std::string(to_string(kind)) + " has " + std::to_string(section(kind).size) +
                   " bytes, not a multiple of " + std::to_string(elem));
}

void CacheReader::fail_range(Section kind, std::uint64_t offset) const {
  throw CacheError(path_ + ": section " + std::string(to_string(kind)) + ": an array at offset " + std::to_string(offset) +
                   " runs past the end of the section or is misaligned");
}

std::string_view CacheReader::text(Section kind) const {
  const SectionView& s = section(kind);
  return {reinterpret_cast<const char*>(s.data), static_cast<std::size_t>(s.size)};
}

Names CacheReader::names() const {
  const SectionView& s = section(Section::Names);
  return decode_names(s.data, static_cast<std::size_t>(s.size), path_);
}

std::string CacheReader::meta(const std::string& key) const {
  const std::string_view t = text(Section::Meta);
  std::size_t pos = 0;
  while (pos < t.size()) {
    std::size_t end = t.find('\n', pos);
    if (end == std::string_view::npos) end = t.size();
    const std::string_view line = t.substr(pos, end - pos);
    if (line.size() > key.size() && line.substr(0, key.size()) == key && line[key.size()] == '=')
      return std::string(line.substr(key.size() + 1));
    pos = end + 1;
  }
  return "";
}

}  // namespace teamgrasp::formats

// ---- contents ----------------------------------------------------------------

namespace teamgrasp::formats {

namespace {

using namespace cache;

/// Whether [p, p + n) is valid UTF-8 (no overlong forms, no surrogates, at most U+10FFFF).
bool valid_utf8(const unsigned char* p, std::size_t n) {
  std::size_t i = 0;
  while (i < n) {
    const unsigned c = p[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len;
    std::uint32_t cp;
    if (c >= 0xC2 && c <= 0xDF) len = 2, cp = c & 0x1F;
    else if (c >= 0xE0 && c <= 0xEF) len = 3, cp = c & 0x0F;
    else if (c >= 0xF0 && c <= 0xF4) len = 4, cp = c & 0x07;
    else return false;
    if (n - i < len) return false;
    for (std::size_t k = 1; k < len; ++k) {
      if ((p[i + k] & 0xC0) != 0x80) return false;
      cp = cp << 6 | (p[i + k] & 0x3F);
    }
    if ((len == 3 && cp < 0x800) || (len == 4 && (cp < 0x10000 || cp > 0x10FFFF)) || (cp >= 0xD800 && cp <= 0xDFFF))
      return false;
    i += len;
  }
  return true;
}

/// The checks of CacheReader::validate(), section by section.
class Validator {
 public:
  explicit Validator(const CacheReader& r) : r_(r) {}

  void run() {
    // Each step's pages handed back after it (check_file; a no-op otherwise).
    for (auto step : {&Validator::meta, &Validator::names, &Validator::operations_and_variables, &Validator::grasps,
                      &Validator::values, &Validator::pair_tables, &Validator::transfer_keys, &Validator::regrasp_graphs,
                      &Validator::keys, &Validator::geometry}) {
      (this->*step)();
      r_.release_all();
    }
  }

 private:
  static constexpr std::uint64_t kUnknown = UINT64_MAX;

  [[noreturn]] void fail(Section s, const std::string& what) const {
    throw CacheError(r_.path() + ": section " + to_string(s) + ": " + what + " (the file is corrupt or not from this program)");
  }
  const SectionView* find(Section s) const {
    for (const auto& v : r_.sections())
      if (v.kind == s) return &v;
    return nullptr;
  }
  /// Element count of a present section of elements of `elem` bytes (kUnknown when absent).
  std::uint64_t count_of(Section s, std::uint64_t elem) const {
    const SectionView* v = find(s);
    if (!v) return kUnknown;
    if (v->size % elem != 0)
      fail(s, std::to_string(v->size) + " bytes, not a multiple of " + std::to_string(elem));
    return v->size / elem;
  }
  template <class T>
  const T* data(Section s) const {
    return reinterpret_cast<const T*>(find(s)->data);
  }
  /// Sets `n` from a section that defines it, or checks it against one that must agree.
  void agree(std::uint64_t& n, std::uint64_t got, const char* what, Section s) {
    if (got == kUnknown) return;
    if (n == kUnknown) {
      n = got;
      n_from_[what] = s;
    } else if (got != n) {
      fail(s, "holds " + std::to_string(got) + " " + what + ", section " + to_string(n_from_[what]) + " " + std::to_string(n));
    }
  }
  /// `count` elements of `elem` bytes at byte `offset` of a section: aligned
  /// to 64 and inside it (division-based: no wrap-around).
  void span(Section s, std::uint64_t offset, std::uint64_t count, std::uint64_t elem, const std::string& what) const {
    const SectionView& v = *find(s);
    if (offset % kAlignment != 0) fail(s, what + " at offset " + std::to_string(offset) + " is not 64-byte aligned");
    if (offset > v.size || count > (v.size - offset) / elem)
      fail(s, what + " (" + std::to_string(count) + " x " + std::to_string(elem) + " bytes at offset " +
                  std::to_string(offset) + ") runs past the end of the section (" + std::to_string(v.size) + " bytes)");
  }
  void finite(Section s, const double* d, std::uint64_t n, const std::string& what) const {
    for (std::uint64_t i = 0; i < n; ++i)
      if (!std::isfinite(d[i])) fail(s, what + ": entry " + std::to_string(i) + " is not a finite number");
  }
  /// n numbers, `stride` apart, finite and within [lo, hi] (the problem's ranges:
  /// positions within 1e4 m, angles and joints within 1e3, openings 0-10 m).
  void within(Section s, const double* d, std::uint64_t n, std::uint64_t stride, double lo, double hi,
              const std::string& what) const {
    for (std::uint64_t i = 0; i < n; ++i) {
      const double x = d[i * stride];
      if (!(x >= lo && x <= hi))  // NaN fails too
        fail(s, what + " " + std::to_string(i) + " is " + std::to_string(x) + ", outside [" + std::to_string(lo) + ", " +
                    std::to_string(hi) + "]");
    }
  }
  /// A rotation, row-major, as the plan file's reader takes it: |R^T R - I| <= 1e-6, det >= 0.
  /// `what` names the matrix in the message; it is made only on a failure.
  template <class What>
  void rotation(Section s, const double* R, const What& what) const {
    double err = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double dot = 0;
        for (int k = 0; k < 3; ++k) dot += R[3 * k + i] * R[3 * k + j];
        const double e = dot - (i == j ? 1.0 : 0.0);
        err += e * e;
      }
    const double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) + R[2] * (R[3] * R[7] - R[4] * R[6]);
    if (!(std::sqrt(err) <= 1e-6) || !(det >= 0)) fail(s, what() + " is not a rotation matrix");
  }
  /// An integer "key=value" of meta within [lo, hi]; `dflt` when absent.
  std::int64_t meta_int(const std::string& key, std::int64_t lo, std::int64_t hi, std::int64_t dflt) const {
    const auto it = meta_.find(key);
    if (it == meta_.end()) return dflt;
    const std::string& v = it->second;
    std::int64_t x = 0;
    bool ok = !v.empty() && v.size() <= 18;
    for (char c : v) ok = ok && c >= '0' && c <= '9';
    if (ok)
      for (char c : v) x = x * 10 + (c - '0');
    if (!ok || x < lo || x > hi)
      fail(Section::Meta, "\"" + key + "\" must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                              "], got \"" + v.substr(0, 40) + "\"");
    return x;
  }

  void meta() {
    const SectionView* m = find(Section::Meta);
    if (!m) return;
    const auto* p = m->data;
    if (!valid_utf8(p, m->size)) fail(Section::Meta, "not valid UTF-8");
    std::size_t pos = 0, line = 1;
    while (pos < m->size) {
      std::size_t end = pos;
      while (end < m->size && p[end] != '\n') ++end;
      const std::string l(reinterpret_cast<const char*>(p + pos), end - pos);
      if (!l.empty()) {
        const auto eq = l.find('=');
        if (eq == std::string::npos || eq == 0)
          fail(Section::Meta, "line " + std::to_string(line) + " is not key=value");
        if (l.find('\0') != std::string::npos) fail(Section::Meta, "line " + std::to_string(line) + " holds a NUL byte");
        // The first occurrence wins (as CacheReader::meta reads it).
        meta_.emplace(l.substr(0, eq), l.substr(eq + 1));
      }
      pos = end + 1;
      ++line;
    }
    stride_ = meta_.count("joint_stride") ? static_cast<std::uint64_t>(meta_int("joint_stride", 0, 64, 0)) : kUnknown;
    meta_int("robot_count", 1, 64, 1);
    if (meta_.count("type_count")) {
      types_ = static_cast<std::uint64_t>(meta_int("type_count", 1, 64, 1));
      std::int64_t first = 0;
      for (std::uint64_t t = 0; t < types_; ++t) {
        const std::string k = "type." + std::to_string(t) + ".";
        const std::int64_t count = meta_int(k + "count", 1, 64, -1);
        if (count < 0) fail(Section::Meta, "\"" + k + "count\" is missing for type " + std::to_string(t));
        if (meta_.count(k + "first_index") && meta_int(k + "first_index", 0, 63, 0) != first)
          fail(Section::Meta, "\"" + k + "first_index\" does not follow the counts of the types before it");
        first += count;
        if (meta_.count(k + "dof")) {
          const auto dof = static_cast<std::uint64_t>(meta_int(k + "dof", 0, 64, 0));
          if (stride_ != kUnknown && dof > stride_)
            fail(Section::Meta, "\"" + k + "dof\" is " + std::to_string(dof) + ", more than joint_stride " + std::to_string(stride_));
          dofs_.push_back(dof);
        } else {
          dofs_.push_back(kUnknown);
        }
      }
      if (first > 64) fail(Section::Meta, "the team has " + std::to_string(first) + " robots (at most 64)");
    }
  }

  void names() {
    const SectionView* n = find(Section::Names);
    if (!n) return;
    const Names names = decode_names(n->data, static_cast<std::size_t>(n->size), r_.path());
    auto check = [&](const std::vector<std::string>& list, const char* what) {
      for (std::size_t i = 0; i < list.size(); ++i)
        if (!valid_utf8(reinterpret_cast<const unsigned char*>(list[i].data()), list[i].size()))
          fail(Section::Names, std::string(what) + " name " + std::to_string(i) + " is not valid UTF-8");
    };
    check(names.parts, "part");
    check(names.operations, "operation");
    check(names.outputs, "output");
    check(names.variables, "variable");
    check(names.types, "robot type");
    for (const auto& j : names.joints) check(j, "joint");
    parts_ = names.parts.size();
    ops_ = names.operations.size();
    vars_ = names.variables.size();
    n_from_["operations"] = n_from_["variables"] = Section::Names;
    if (types_ != kUnknown && names.types.size() != types_)
      fail(Section::Names, "lists " + std::to_string(names.types.size()) + " robot types, meta \"type_count\" says " +
                               std::to_string(types_));
    types_ = names.types.size();
    for (std::size_t t = 0; t < names.joints.size(); ++t) {
      if (t < dofs_.size() && dofs_[t] != kUnknown && names.joints[t].size() != dofs_[t])
        fail(Section::Names, "type " + std::to_string(t) + " has " + std::to_string(names.joints[t].size()) +
                                 " joint names, meta \"type." + std::to_string(t) + ".dof\" says " + std::to_string(dofs_[t]));
      if (stride_ != kUnknown && names.joints[t].size() > stride_)
        fail(Section::Names, "type " + std::to_string(t) + " has " + std::to_string(names.joints[t].size()) +
                                 " joint names, more than joint_stride " + std::to_string(stride_));
    }
  }

  void operations_and_variables() {
    agree(ops_, count_of(Section::Operations, sizeof(OperationRecord)), "operations", Section::Operations);
    agree(vars_, count_of(Section::Variables, sizeof(VariableRecord)), "variables", Section::Variables);
    if (ops_ != kUnknown && ops_ > kMaxOperations)
      fail(n_from_["operations"], std::to_string(ops_) + " operations (at most " + std::to_string(kMaxOperations) + ")");
    if (vars_ != kUnknown && vars_ > kMaxVariables)
      fail(n_from_["variables"], std::to_string(vars_) + " variables (at most " + std::to_string(kMaxVariables) + ")");
    // Values: defined by the variables when present, else by the value arrays.
    if (find(Section::Variables)) {
      const auto* v = data<VariableRecord>(Section::Variables);
      std::uint64_t first = 0;
      for (std::uint64_t i = 0; i < vars_; ++i) {
        if (v[i].first_value != first)
          fail(Section::Variables, "variable " + std::to_string(i) + " starts at value " + std::to_string(v[i].first_value) +
                                       ", expected " + std::to_string(first) + " (values are grouped by variable, in order)");
        if (v[i].value_count > UINT32_MAX || v[i].value_count > UINT64_MAX / 2 - first)
          fail(Section::Variables, "variable " + std::to_string(i) + " has " + std::to_string(v[i].value_count) + " values");
        first += v[i].value_count;
        if (ops_ != kUnknown && v[i].operation >= ops_)
          fail(Section::Variables, "variable " + std::to_string(i) + " belongs to operation " + std::to_string(v[i].operation) +
                                       " of " + std::to_string(ops_));
        if (v[i].producer_operation < -1 || (v[i].producer_operation >= 0 && static_cast<std::uint32_t>(v[i].producer_operation) >= v[i].operation))
          fail(Section::Variables, "variable " + std::to_string(i) + " has producer operation " +
                                       std::to_string(v[i].producer_operation) + " (must be -1 or an earlier operation than its own, " +
                                       std::to_string(v[i].operation) + ")");
      }
      values_ = first;
      n_from_["values"] = Section::Variables;
    }
    if (!find(Section::Operations)) return;
    const auto* o = data<OperationRecord>(Section::Operations);
    std::uint64_t first = 0;
    for (std::uint64_t i = 0; i < ops_; ++i) {
      const std::string op = "operation " + std::to_string(i);
      if (o[i].first_variable != first)
        fail(Section::Operations, op + " starts at variable " + std::to_string(o[i].first_variable) + ", expected " +
                                      std::to_string(first) + " (variables are grouped by operation, in order)");
      if (o[i].variable_count == 0) fail(Section::Operations, op + " has no inputs");
      first += o[i].variable_count;
      if (vars_ != kUnknown && first > vars_)
        fail(Section::Operations, op + " refers to variables beyond the " + std::to_string(vars_) + " variables");
      if (o[i].consumer_operation < -1 || (o[i].consumer_operation >= 0 && static_cast<std::uint64_t>(o[i].consumer_operation) >= ops_))
        fail(Section::Operations, op + " has consumer operation " + std::to_string(o[i].consumer_operation));
      if ((o[i].consumer_operation < 0) != (o[i].consumer_input < 0) || o[i].consumer_input < -1)
        fail(Section::Operations, op + " has consumer input " + std::to_string(o[i].consumer_input) + " for consumer operation " +
                                      std::to_string(o[i].consumer_operation));
    }
    if (vars_ != kUnknown && first != vars_)
      fail(Section::Operations, "the operations hold " + std::to_string(first) + " variables, section variables " + std::to_string(vars_));
    if (!find(Section::Variables)) return;
    const auto* v = data<VariableRecord>(Section::Variables);
    std::vector<std::int64_t> consumed(ops_, -1);  // per operation: the variable its output feeds
    for (std::uint64_t i = 0; i < ops_; ++i)
      for (std::uint32_t k = 0; k < o[i].variable_count; ++k) {
        const std::uint64_t x = o[i].first_variable + std::uint64_t{k};
        if (v[x].operation != i || v[x].input != k)
          fail(Section::Variables, "variable " + std::to_string(x) + " says operation " + std::to_string(v[x].operation) +
                                       " input " + std::to_string(v[x].input) + ", section operations " + std::to_string(i) +
                                       " input " + std::to_string(k));
        if (v[x].producer_operation >= 0) {
          const auto p = static_cast<std::uint64_t>(v[x].producer_operation);
          if (consumed[p] >= 0)
            fail(Section::Variables, "the output of operation " + std::to_string(p) + " feeds both variable " +
                                         std::to_string(consumed[p]) + " and variable " + std::to_string(x));
          consumed[p] = static_cast<std::int64_t>(x);
        }
      }
    for (std::uint64_t p = 0; p < ops_; ++p) {
      const bool fed = consumed[p] >= 0;
      const auto& c = o[p];
      if (fed != (c.consumer_operation >= 0) ||
          (fed && (static_cast<std::uint64_t>(c.consumer_operation) != v[consumed[p]].operation ||
                   static_cast<std::uint64_t>(c.consumer_input) != v[consumed[p]].input)))
        fail(Section::Operations, "operation " + std::to_string(p) + " names consumer " + std::to_string(c.consumer_operation) + "/" +
                                      std::to_string(c.consumer_input) + ", the variables say " +
                                      (fed ? std::to_string(v[consumed[p]].operation) + "/" + std::to_string(v[consumed[p]].input)
                                           : std::string("none")));
    }
  }

  void grasps() {
    agree(grasps_, count_of(Section::GraspPart, 4), "grasps", Section::GraspPart);
    agree(grasps_, count_of(Section::GraspType, 4), "grasps", Section::GraspType);
    agree(grasps_, count_of(Section::GraspWidth, 8), "grasps", Section::GraspWidth);
    agree(grasps_, count_of(Section::GraspQuality, 8), "grasps", Section::GraspQuality);
    const std::uint64_t poses = count_of(Section::GraspPose, 8);
    if (poses != kUnknown && poses % 12 != 0) fail(Section::GraspPose, std::to_string(poses) + " numbers, not 12 per grasp");
    agree(grasps_, poses == kUnknown ? kUnknown : poses / 12, "grasps", Section::GraspPose);
    if (find(Section::GraspPart) && parts_ != kUnknown) {
      const auto* gp = data<std::uint32_t>(Section::GraspPart);
      for (std::uint64_t g = 0; g < grasps_; ++g)
        if (gp[g] >= parts_)
          fail(Section::GraspPart, "grasp " + std::to_string(g) + " is of part " + std::to_string(gp[g]) + " of " + std::to_string(parts_));
    }
    if (find(Section::GraspType)) {
      const auto* gt = data<std::uint32_t>(Section::GraspType);
      for (std::uint64_t g = 0; g < grasps_; ++g)
        if ((types_ != kUnknown && gt[g] >= types_) || (g > 0 && gt[g] < gt[g - 1]))
          fail(Section::GraspType, "grasp " + std::to_string(g) + " has type " + std::to_string(gt[g]) +
                                       " (grasp ids are type-major, types < " +
                                       (types_ == kUnknown ? std::string("?") : std::to_string(types_)) + ")");
    }
    if (find(Section::GraspPose)) {
      const double* p = data<double>(Section::GraspPose);
      finite(Section::GraspPose, p, grasps_ * 12, "grasp pose");
      for (std::uint64_t g = 0; g < grasps_; ++g) rotation(Section::GraspPose, p + 12 * g, [g] { return "the rotation of grasp " + std::to_string(g); });
      for (int k = 9; k < 12; ++k) within(Section::GraspPose, p + k, grasps_, 12, -1e4, 1e4, "the position of grasp");
    }
    if (find(Section::GraspWidth)) within(Section::GraspWidth, data<double>(Section::GraspWidth), grasps_, 1, 0, 10, "the width of grasp");
    if (find(Section::GraspQuality)) finite(Section::GraspQuality, data<double>(Section::GraspQuality), grasps_, "grasp quality");
  }

  void values() {
    agree(values_, count_of(Section::ValuePart, 4), "values", Section::ValuePart);
    agree(values_, count_of(Section::ValueGrasp, 4), "values", Section::ValueGrasp);
    agree(values_, count_of(Section::ValueOpening, 8), "values", Section::ValueOpening);
    agree(values_, count_of(Section::ValueQuality, 8), "values", Section::ValueQuality);
    const std::uint64_t base = count_of(Section::ValueBase, 8);
    if (base != kUnknown && base % 3 != 0) fail(Section::ValueBase, std::to_string(base) + " numbers, not 3 per value");
    agree(values_, base == kUnknown ? kUnknown : base / 3, "values", Section::ValueBase);
    const std::uint64_t joints = count_of(Section::ValueJoints, 8);
    if (joints != kUnknown && values_ != kUnknown) {
      if (stride_ != kUnknown ? (values_ == 0 ? joints != 0 : joints / values_ != stride_ || joints % values_ != 0)
                              : (values_ == 0 ? joints != 0 : joints % values_ != 0))
        fail(Section::ValueJoints, std::to_string(joints) + " numbers for " + std::to_string(values_) + " values of " +
                                       (stride_ == kUnknown ? std::string("a whole number of") : std::to_string(stride_)) +
                                       " joints (meta joint_stride)");
    }
    const std::uint32_t* vg = find(Section::ValueGrasp) ? data<std::uint32_t>(Section::ValueGrasp) : nullptr;
    const std::uint32_t* vp = find(Section::ValuePart) ? data<std::uint32_t>(Section::ValuePart) : nullptr;
    const std::uint32_t* gp = find(Section::GraspPart) ? data<std::uint32_t>(Section::GraspPart) : nullptr;
    for (std::uint64_t i = 0; vg && i < values_; ++i)
      if (grasps_ != kUnknown && vg[i] >= grasps_)
        fail(Section::ValueGrasp, "value " + std::to_string(i) + " refers to grasp " + std::to_string(vg[i]) + " of " + std::to_string(grasps_));
    for (std::uint64_t i = 0; vp && i < values_; ++i) {
      if (parts_ != kUnknown && vp[i] >= parts_)
        fail(Section::ValuePart, "value " + std::to_string(i) + " refers to part " + std::to_string(vp[i]) + " of " + std::to_string(parts_));
      if (vg && gp && grasps_ != kUnknown && gp[vg[i]] != vp[i])
        fail(Section::ValuePart, "value " + std::to_string(i) + " holds part " + std::to_string(vp[i]) + " with grasp " +
                                     std::to_string(vg[i]) + " of part " + std::to_string(gp[vg[i]]));
    }
    if (vg && find(Section::Variables)) {
      const auto* v = data<VariableRecord>(Section::Variables);
      for (std::uint64_t x = 0; x < vars_; ++x)
        for (std::uint64_t i = 1; i < v[x].value_count; ++i)
          if (vg[v[x].first_value + i] < vg[v[x].first_value + i - 1])
            fail(Section::ValueGrasp, "the values of variable " + std::to_string(x) + " are not sorted by grasp id (value " +
                                          std::to_string(i) + ")");
    }
    if (find(Section::ValueBase)) {
      const double* b = data<double>(Section::ValueBase);
      within(Section::ValueBase, b, 2 * values_, 1, -1e4, 1e4, "base coordinate");
      within(Section::ValueBase, b + 2 * values_, values_, 1, -1e3, 1e3, "the base yaw of value");
    }
    if (find(Section::ValueJoints)) within(Section::ValueJoints, data<double>(Section::ValueJoints), joints, 1, -1e3, 1e3, "joint value");
    if (find(Section::ValueOpening)) within(Section::ValueOpening, data<double>(Section::ValueOpening), values_, 1, 0, 10, "the opening of value");
    if (find(Section::ValueQuality)) finite(Section::ValueQuality, data<double>(Section::ValueQuality), values_, "quality");
  }


  void pair_tables() {
    const SectionView* s = find(Section::PairTables);
    if (!s) return;
    const Section k = Section::PairTables;
    if (s->size < sizeof(PairTablesHeader)) fail(k, "shorter than its 64-byte header");
    PairTablesHeader h;
    std::memcpy(&h, s->data, sizeof h);
    span(k, sizeof h, h.table_count, sizeof(PairTableRecord), std::to_string(h.table_count) + " table records");
    if (!find(Section::Variables)) fail(k, "present without section variables");
    const auto* v = data<VariableRecord>(Section::Variables);
    const auto* recs = reinterpret_cast<const PairTableRecord*>(s->data + sizeof h);
    // Pairs (a < b) of one operation seen, as a << 32 | b (no V x V array).
    std::unordered_set<std::uint64_t> have;
    have.reserve(h.table_count);
    for (std::uint32_t i = 0; i < h.table_count; ++i) {
      const auto& t = recs[i];
      const std::string what = "table " + std::to_string(i);
      if (t.var_a >= vars_ || t.var_b >= vars_ || t.var_a >= t.var_b)
        fail(k, what + " joins variables " + std::to_string(t.var_a) + " and " + std::to_string(t.var_b) + " (need a < b < " +
                    std::to_string(vars_) + ")");
      if (v[t.var_a].operation != t.operation || v[t.var_b].operation != t.operation)
        fail(k, what + " is of operation " + std::to_string(t.operation) + ", its variables of operations " +
                    std::to_string(v[t.var_a].operation) + " and " + std::to_string(v[t.var_b].operation));
      if (t.rows != v[t.var_a].value_count || t.cols != v[t.var_b].value_count || t.row_words != padded_words(t.cols) ||
          t.col_words != padded_words(t.rows))
        fail(k, what + " (" + std::to_string(t.rows) + " x " + std::to_string(t.cols) + ", " + std::to_string(t.row_words) + "/" +
                    std::to_string(t.col_words) + " words a row) does not match its variables' " +
                    std::to_string(v[t.var_a].value_count) + " and " + std::to_string(v[t.var_b].value_count) + " values");
      if (!have.insert(std::uint64_t{t.var_a} << 32 | t.var_b).second)
        fail(k, what + " repeats the table of variables " + std::to_string(t.var_a) + " and " + std::to_string(t.var_b));
      span(k, t.ab_offset, std::uint64_t{t.rows} * t.row_words, 8, what + "'s rows");
      span(k, t.ba_offset, std::uint64_t{t.cols} * t.col_words, 8, what + "'s columns");
      padding(reinterpret_cast<const std::uint64_t*>(s->data + t.ab_offset), t.rows, t.cols, t.row_words, what + "'s rows");
      padding(reinterpret_cast<const std::uint64_t*>(s->data + t.ba_offset), t.cols, t.rows, t.col_words, what + "'s columns");
      r_.release(s->data + t.ab_offset, std::uint64_t{t.rows} * t.row_words * 8);
      r_.release(s->data + t.ba_offset, std::uint64_t{t.cols} * t.col_words * 8);
    }
    for (std::uint64_t a = 0; a < vars_; ++a)
      for (std::uint64_t b = a + 1; b < vars_ && v[b].operation == v[a].operation; ++b)
        if (!have.count(a << 32 | b))
          fail(k, "no table for variables " + std::to_string(a) + " and " + std::to_string(b) + " of operation " +
                      std::to_string(v[a].operation));
  }
  void padding(const std::uint64_t* m, std::uint64_t rows, std::uint64_t cols, std::uint64_t words, const std::string& what) const {
    const std::uint64_t full = cols / 64, rest = cols % 64;
    for (std::uint64_t i = 0; i < rows; ++i) {
      const std::uint64_t* row = m + i * words;
      if (rest && (row[full] >> rest) != 0) fail(Section::PairTables, what + ": row " + std::to_string(i) + " has padding bits set");
      for (std::uint64_t w = full + (rest ? 1 : 0); w < words; ++w)
        if (row[w]) fail(Section::PairTables, what + ": row " + std::to_string(i) + " has padding bits set");
    }
  }

  void transfer_keys() {
    const SectionView* s = find(Section::TransferKeys);
    if (!s) return;
    const Section k = Section::TransferKeys;
    if (s->size < sizeof(TransferKeysHeader)) fail(k, "shorter than its 64-byte header");
    TransferKeysHeader h;
    std::memcpy(&h, s->data, sizeof h);
    if (vars_ != kUnknown && h.variable_count != vars_)
      fail(k, "indexes " + std::to_string(h.variable_count) + " variables of " + std::to_string(vars_));
    if (!find(Section::Variables)) fail(k, "present without section variables");
    span(k, sizeof h, h.variable_count, sizeof(KeyIndexRecord), "the key records");
    const std::uint64_t links_at = sizeof h + (std::uint64_t{h.variable_count} * sizeof(KeyIndexRecord) + 63) / 64 * 64;
    span(k, links_at, h.link_count, sizeof(TransferLinkRecord), "the link records");
    const auto* v = data<VariableRecord>(Section::Variables);
    const std::uint32_t* vg = find(Section::ValueGrasp) ? data<std::uint32_t>(Section::ValueGrasp) : nullptr;
    const auto* idx = reinterpret_cast<const KeyIndexRecord*>(s->data + sizeof h);
    for (std::uint32_t x = 0; x < h.variable_count; ++x) {
      const auto& e = idx[x];
      const std::string what = "variable " + std::to_string(x);
      span(k, e.keys_offset, e.key_count, 4, what + "'s keys");
      span(k, e.ranges_offset, e.key_count + std::uint64_t{1}, 4, what + "'s ranges");
      const auto* keys = reinterpret_cast<const std::uint32_t*>(s->data + e.keys_offset);
      const auto* ranges = reinterpret_cast<const std::uint32_t*>(s->data + e.ranges_offset);
      if (ranges[0] != 0 || ranges[e.key_count] != v[x].value_count)
        fail(k, what + "'s ranges run from " + std::to_string(ranges[0]) + " to " + std::to_string(ranges[e.key_count]) +
                    ", not over its " + std::to_string(v[x].value_count) + " values");
      for (std::uint32_t j = 0; j < e.key_count; ++j) {
        if (j > 0 && keys[j] <= keys[j - 1]) fail(k, what + "'s keys are not strictly ascending (key " + std::to_string(j) + ")");
        if (grasps_ != kUnknown && keys[j] >= grasps_)
          fail(k, what + "'s key " + std::to_string(j) + " is grasp " + std::to_string(keys[j]) + " of " + std::to_string(grasps_));
        if (ranges[j + 1] <= ranges[j] || ranges[j + 1] > v[x].value_count)
          fail(k, what + "'s ranges are not increasing within its values (range " + std::to_string(j) + ")");
        if (vg)
          for (std::uint32_t i = ranges[j]; i < ranges[j + 1]; ++i)
            if (vg[v[x].first_value + i] != keys[j])
              fail(k, what + "'s value " + std::to_string(i) + " is not of key " + std::to_string(keys[j]));
      }
    }
    const auto* links = reinterpret_cast<const TransferLinkRecord*>(s->data + links_at);
    for (std::uint32_t l = 0; l < h.link_count; ++l) {
      const auto& e = links[l];
      const std::string what = "link " + std::to_string(l);
      if (e.producer_variable >= h.variable_count || e.consumer_variable >= h.variable_count)
        fail(k, what + " joins variables " + std::to_string(e.producer_variable) + " and " + std::to_string(e.consumer_variable) +
                    " of " + std::to_string(h.variable_count));
      const auto& pv = v[e.producer_variable];
      const auto& cv = v[e.consumer_variable];
      if (cv.producer_operation < 0 || static_cast<std::uint32_t>(cv.producer_operation) != pv.operation)
        fail(k, what + ": variable " + std::to_string(e.consumer_variable) + " does not consume the output of operation " +
                    std::to_string(pv.operation));
      span(k, e.first_offset, pv.value_count, 4, what + "'s first values");
      span(k, e.count_offset, pv.value_count, 4, what + "'s value counts");
      const auto* first = reinterpret_cast<const std::uint32_t*>(s->data + e.first_offset);
      const auto* count = reinterpret_cast<const std::uint32_t*>(s->data + e.count_offset);
      for (std::uint64_t i = 0; i < pv.value_count; ++i)
        if (first[i] > cv.value_count || count[i] > cv.value_count - first[i])
          fail(k, what + ": value " + std::to_string(i) + " matches consumer values " + std::to_string(first[i]) + " + " +
                      std::to_string(count[i]) + " of " + std::to_string(cv.value_count));
    }
  }

  void regrasp_graphs() {
    const SectionView* s = find(Section::RegraspGraphs);
    if (!s) return;
    const Section k = Section::RegraspGraphs;
    if (s->size < sizeof(RegraspHeader)) fail(k, "shorter than its 64-byte header");
    RegraspHeader h;
    std::memcpy(&h, s->data, sizeof h);
    if (stride_ != kUnknown && h.dof != stride_)
      fail(k, "dof " + std::to_string(h.dof) + " differs from meta joint_stride " + std::to_string(stride_));
    if (h.dof > 64) fail(k, "dof " + std::to_string(h.dof) + " (at most 64)");
    span(k, sizeof h, h.graph_count, sizeof(RegraspGraphRecord), std::to_string(h.graph_count) + " graph records");
    const auto* recs = reinterpret_cast<const RegraspGraphRecord*>(s->data + sizeof h);
    std::vector<std::uint32_t> producers;
    for (std::uint32_t i = 0; i < h.graph_count; ++i) {
      const auto& g = recs[i];
      const std::string what = "graph " + std::to_string(i);
      if (ops_ != kUnknown && g.producer_operation >= ops_)
        fail(k, what + " is of operation " + std::to_string(g.producer_operation) + " of " + std::to_string(ops_));
      if (std::find(producers.begin(), producers.end(), g.producer_operation) != producers.end())
        fail(k, what + " repeats the graph of operation " + std::to_string(g.producer_operation));
      producers.push_back(g.producer_operation);
      span(k, g.placements_offset, g.placements, 13 * 8, what + "'s placements");
      span(k, g.node_grasp_offset, g.nodes, 4, what + "'s node grasps");
      span(k, g.node_first_offset, g.nodes + std::uint64_t{1}, 4, what + "'s CSR offsets");
      span(k, g.inc_placement_offset, g.incidences, 4, what + "'s incidences");
      span(k, g.inc_witness_offset, g.incidences, (3 + std::uint64_t{h.dof}) * 8, what + "'s witnesses");
      span(k, g.component_offset, g.nodes, 4, what + "'s components");
      const auto* ng = reinterpret_cast<const std::uint32_t*>(s->data + g.node_grasp_offset);
      const auto* nf = reinterpret_cast<const std::uint32_t*>(s->data + g.node_first_offset);
      const auto* ip = reinterpret_cast<const std::uint32_t*>(s->data + g.inc_placement_offset);
      const auto* comp = reinterpret_cast<const std::uint32_t*>(s->data + g.component_offset);
      for (std::uint32_t n = 0; n < g.nodes; ++n) {
        if (n > 0 && ng[n] <= ng[n - 1]) fail(k, what + "'s node grasps are not strictly ascending (node " + std::to_string(n) + ")");
        if (grasps_ != kUnknown && ng[n] >= grasps_)
          fail(k, what + "'s node " + std::to_string(n) + " is grasp " + std::to_string(ng[n]) + " of " + std::to_string(grasps_));
        if (comp[n] != 0xFFFFFFFFu && comp[n] >= g.components)
          fail(k, what + "'s node " + std::to_string(n) + " is in component " + std::to_string(comp[n]) + " of " +
                      std::to_string(g.components));
      }
      if (nf[0] != 0 || nf[g.nodes] != g.incidences)
        fail(k, what + "'s CSR offsets run from " + std::to_string(nf[0]) + " to " + std::to_string(nf[g.nodes]) + ", not over its " +
                    std::to_string(g.incidences) + " incidences");
      for (std::uint32_t n = 0; n < g.nodes; ++n)
        if (nf[n + 1] < nf[n]) fail(k, what + "'s CSR offsets are not monotone (node " + std::to_string(n) + ")");
      for (std::uint32_t j = 0; j < g.incidences; ++j)
        if (ip[j] >= g.placements)
          fail(k, what + "'s incidence " + std::to_string(j) + " is placement " + std::to_string(ip[j]) + " of " +
                      std::to_string(g.placements));
      if (g.unreachable > g.nodes) fail(k, what + " has " + std::to_string(g.unreachable) + " unreachable of " + std::to_string(g.nodes) + " nodes");
      const auto* pl = reinterpret_cast<const double*>(s->data + g.placements_offset);
      finite(k, pl, std::uint64_t{g.placements} * 13, what + "'s placements");
      for (std::uint32_t p = 0; p < g.placements; ++p) rotation(k, pl + 13 * p, [&what, p] { return what + "'s placement " + std::to_string(p); });
      for (int c = 9; c < 12; ++c) within(k, pl + c, g.placements, 13, -1e4, 1e4, what + ": the position of placement");
      const auto* wi = reinterpret_cast<const double*>(s->data + g.inc_witness_offset);
      const std::uint64_t ws = 3 + std::uint64_t{h.dof};
      for (int c = 0; c < 2; ++c) within(k, wi + c, g.incidences, ws, -1e4, 1e4, what + ": the base of witness");
      for (std::uint64_t c = 2; c < ws; ++c) within(k, wi + c, g.incidences, ws, -1e3, 1e3, what + ": the yaw or a joint of witness");
    }
  }

  void keys() {
    const SectionView* s = find(Section::Keys);
    if (!s) return;
    const Section k = Section::Keys;
    if (s->size < sizeof(KeysHeader)) fail(k, "shorter than its 64-byte header");
    KeysHeader h;
    std::memcpy(&h, s->data, sizeof h);
    if (vars_ != kUnknown && h.value_keys != vars_)
      fail(k, std::to_string(h.value_keys) + " value keys for " + std::to_string(vars_) + " variables");
    auto count_in = [&](Section sec) -> std::uint64_t {
      const SectionView* v = find(sec);
      if (!v || v->size < 4) return kUnknown;
      std::uint32_t n;
      std::memcpy(&n, v->data, 4);
      return n;
    };
    const std::uint64_t tables = count_in(Section::PairTables), graphs = count_in(Section::RegraspGraphs);
    if (tables != kUnknown && h.table_keys != tables)
      fail(k, std::to_string(h.table_keys) + " table keys for " + std::to_string(tables) + " pair tables");
    if (graphs != kUnknown && h.graph_keys != graphs)
      fail(k, std::to_string(h.graph_keys) + " graph keys for " + std::to_string(graphs) + " regrasp graphs");
    span(k, h.values_offset, h.value_keys, 8, "the value keys");
    span(k, h.tables_offset, h.table_keys, 8, "the table keys");
    span(k, h.graphs_offset, h.graph_keys, 8, "the graph keys");
  }

  // Geometry and ValueBoxes come together; the geometry's counts match the
  // team and the variables, and every box is finite and ordered.
  void geometry() {
    const SectionView* g = find(Section::Geometry);
    const SectionView* b = find(Section::ValueBoxes);
    if (!g && !b) return;
    if (!g || !b) fail(g ? Section::Geometry : Section::ValueBoxes, "present without section " + std::string(g ? "value_boxes" : "geometry"));
    const auto geo = cell::decode_geometry(g->data, g->size, r_.path());
    if (types_ != kUnknown && geo.types.size() != types_)
      fail(Section::Geometry, std::to_string(geo.types.size()) + " robot types for a team of " + std::to_string(types_));
    if (vars_ != kUnknown && geo.placements.size() != vars_)
      fail(Section::Geometry, "parts of " + std::to_string(geo.placements.size()) + " variables for " + std::to_string(vars_));
    for (std::size_t t = 0; t < geo.types.size(); ++t)
      for (const auto& j : geo.types[t].joints)
        if (j.arm_index >= 0 && t < dofs_.size() && static_cast<std::uint64_t>(j.arm_index) >= dofs_[t])
          fail(Section::Geometry, "a joint of type " + std::to_string(t) + " reads arm joint " + std::to_string(j.arm_index) +
                                      " of " + std::to_string(dofs_[t]));
    if (b->size % 24 != 0 || (values_ != kUnknown && b->size / 24 != values_))
      fail(Section::ValueBoxes, std::to_string(b->size) + " bytes for " + (values_ == kUnknown ? std::string("?") : std::to_string(values_)) + " values of 24 bytes");
    const auto* f = reinterpret_cast<const float*>(b->data);
    for (std::uint64_t i = 0; i < b->size / 24; ++i)
      for (int k = 0; k < 3; ++k)
        if (!(f[6 * i + k] <= f[6 * i + 3 + k]) || !std::isfinite(f[6 * i + k]) || !std::isfinite(f[6 * i + 3 + k]))
          fail(Section::ValueBoxes, "the box of value " + std::to_string(i) + " is not finite and ordered");
  }

  const CacheReader& r_;
  std::map<std::string, std::string> meta_;
  std::map<std::string, Section> n_from_;
  std::vector<std::uint64_t> dofs_;
  std::uint64_t stride_ = kUnknown, types_ = kUnknown, parts_ = kUnknown, ops_ = kUnknown, vars_ = kUnknown,
                grasps_ = kUnknown, values_ = kUnknown;
};

}  // namespace

void CacheReader::validate() const { Validator(*this).run(); }

std::string hex64(std::uint64_t v) {
  static const char* d = "0123456789abcdef";
  std::string s = "0x" + std::string(16, '0');
  for (int i = 17; i >= 2; --i, v >>= 4) s[i] = d[v & 15];
  return s;
}

}  // namespace teamgrasp::formats
