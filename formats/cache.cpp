#include "formats/cache.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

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
  }
  return "unknown";
}

std::uint64_t checksum(const void* data, std::size_t size, std::uint64_t seed) {
  // FNV-1a over little-endian 64-bit words (the tail zero-padded), then a
  // SplitMix64 finaliser; the length is mixed in first.
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::uint64_t h = 0xcbf29ce484222325ULL ^ seed ^ (static_cast<std::uint64_t>(size) * 0x9e3779b97f4a7c15ULL);
  std::size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, p + i, 8);
    h = (h ^ w) * 0x100000001b3ULL;
  }
  if (i < size) {
    std::uint64_t w = 0;
    std::memcpy(&w, p + i, size - i);
    h = (h ^ w) * 0x100000001b3ULL;
  }
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ULL;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebULL;
  h ^= h >> 31;
  return h;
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

void CacheWriter::write(const std::string& path, std::uint64_t input_hash) const {
  std::vector<SectionEntry> table(sections_.size());
  std::size_t offset = align_up(sizeof(Header) + table.size() * sizeof(SectionEntry));
  for (std::size_t i = 0; i < sections_.size(); ++i) {
    const auto& [kind, bytes] = sections_[i];
    table[i] = SectionEntry{static_cast<std::uint32_t>(kind), 0, offset, bytes.size(),
                            checksum(bytes.data(), bytes.size())};
    offset = align_up(offset + bytes.size());
  }
  Header h{};
  std::memcpy(h.magic, kMagic, 8);
  h.version = kVersion;
  h.section_count = static_cast<std::uint32_t>(table.size());
  h.input_hash = input_hash;
  h.file_size = offset;
  h.table_checksum = checksum(table.data(), table.size() * sizeof(SectionEntry));

  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw CacheError(tmp + ": cannot create file: " + std::strerror(errno));
    std::vector<char> zeros(kAlignment, 0);
    std::size_t at = 0;
    auto put = [&](const void* p, std::size_t n) {
      out.write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
      at += n;
    };
    auto pad = [&] {
      const std::size_t n = align_up(at) - at;
      put(zeros.data(), n);
    };
    put(&h, sizeof h);
    put(table.data(), table.size() * sizeof(SectionEntry));
    pad();
    for (const auto& [kind, bytes] : sections_) {
      put(bytes.data(), bytes.size());
      pad();
    }
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw CacheError(tmp + ": write failed: " + std::strerror(errno));
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw CacheError(path + ": cannot rename the temporary file into place: " + why);
  }
}

CacheReader::~CacheReader() {
  if (base_) ::munmap(const_cast<std::uint8_t*>(base_), size_);
}

CacheReader::CacheReader(CacheReader&& o) noexcept
    : path_(std::move(o.path_)), base_(o.base_), size_(o.size_), sections_(std::move(o.sections_)) {
  o.base_ = nullptr;
  o.size_ = 0;
}

CacheReader& CacheReader::operator=(CacheReader&& o) noexcept {
  if (this != &o) {
    if (base_) ::munmap(const_cast<std::uint8_t*>(base_), size_);
    path_ = std::move(o.path_);
    base_ = o.base_;
    size_ = o.size_;
    sections_ = std::move(o.sections_);
    o.base_ = nullptr;
    o.size_ = 0;
  }
  return *this;
}

CacheReader CacheReader::open(const std::string& path, bool verify) {
  CacheReader r;
  r.path_ = path;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw CacheError(path + ": cannot open cache file: " + std::strerror(errno));
  struct stat st;
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    throw CacheError(path + ": cannot stat cache file");
  }
  const std::size_t size = static_cast<std::size_t>(st.st_size);
  if (size < sizeof(Header)) {
    ::close(fd);
    throw CacheError(path + ": not a teamgrasp cache (file of " + std::to_string(size) + " bytes is shorter than the header)");
  }
  void* m = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (m == MAP_FAILED) throw CacheError(path + ": cannot map cache file: " + std::strerror(errno));
  r.base_ = static_cast<const std::uint8_t*>(m);
  r.size_ = size;
  const Header& h = r.header();
  if (std::memcmp(h.magic, kMagic, 8) != 0) throw CacheError(path + ": not a teamgrasp cache (wrong magic)");
  if (h.version < kVersion)
    throw CacheError(path + ": cache format version " + std::to_string(h.version) +
                     " is older than this program's (version " + std::to_string(kVersion) +
                     ": names length-prefixed); make a new cache: run teamgrasp precompute again");
  if (h.version != kVersion)
    throw CacheError(path + ": cache format version " + std::to_string(h.version) + ", this program reads version " +
                     std::to_string(kVersion) + "; run teamgrasp precompute again");
  if (h.file_size != size)
    throw CacheError(path + ": truncated or padded: header says " + std::to_string(h.file_size) + " bytes, file has " +
                     std::to_string(size));
  const std::size_t table_bytes = static_cast<std::size_t>(h.section_count) * sizeof(SectionEntry);
  if (h.section_count > 4096 || sizeof(Header) + table_bytes > size)
    throw CacheError(path + ": section table does not fit the file");
  const auto* table = reinterpret_cast<const SectionEntry*>(r.base_ + sizeof(Header));
  if (checksum(table, table_bytes) != h.table_checksum) throw CacheError(path + ": section table checksum mismatch");
  for (std::uint32_t i = 0; i < h.section_count; ++i) {
    const SectionEntry& e = table[i];
    const std::string name = to_string(static_cast<Section>(e.kind));
    if (e.offset % kAlignment != 0)
      throw CacheError(path + ": section " + name + " is not 64-byte aligned");
    if (e.offset < sizeof(Header) + table_bytes || e.offset > size || e.size > size - e.offset)
      throw CacheError(path + ": section " + name + " lies outside the file");
    r.sections_.push_back({static_cast<Section>(e.kind), e.offset, e.size, e.checksum, r.base_ + e.offset});
  }
  if (verify) {
    const auto bad = r.failed_checksums();
    if (!bad.empty()) {
      std::string list;
      for (const auto& b : bad) list += (list.empty() ? "" : ", ") + b;
      throw CacheError(path + ": checksum mismatch in section(s) " + list + " (the file is corrupt)");
    }
  }
  return r;
}

std::vector<std::string> CacheReader::failed_checksums() const {
  std::vector<std::string> bad;
  for (const auto& s : sections_)
    if (checksum(s.data, s.size) != s.checksum) bad.push_back(to_string(s.kind));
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
