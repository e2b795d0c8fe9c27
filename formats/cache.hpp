#pragma once
/// \file The cache file ("robot-part database"): a versioned, checksummed,
/// 64-byte-aligned little-endian container of typed sections, documented byte
/// for byte in formats/README.md.
///
/// This header and cache.cpp depend on the standard library only, so that the
/// online planner can link the reader alone. A CacheReader reads the whole
/// file into read-only memory on 2 MB pages (transparent huge pages where the
/// kernel has them); the views it hands out live as long as the reader. A reader is
/// immutable after open() and safe to share between threads.
#include <cstddef>
#include <cstring>
#include <functional>
#include <memory>
#include <stdexcept>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace teamgrasp::formats {

class TemporaryFile;

namespace cache {

inline constexpr char kMagic[8] = {'T', 'G', 'C', 'A', 'C', 'H', 'E', '\0'};
inline constexpr std::uint32_t kVersion = 8;
inline constexpr std::size_t kAlignment = 64;
/// Most operations and variables a cache may hold. The planner's table index
/// is block-diagonal by operation (planner/csp.hpp), so its memory grows with
/// the pair tables a file holds, not with the square of the variables; these
/// bound the header's counts before any record is read, above the problem
/// loader's limits (formats/input_file.hpp).
inline constexpr std::uint64_t kMaxOperations = 100000;
inline constexpr std::uint64_t kMaxVariables = 1000000;

/// Section kinds. Numbers are part of the format; never reuse one.
enum class Section : std::uint32_t {
  Meta = 1,          ///< UTF-8 text, one "key=value" per line
  Operations = 2,    ///< OperationRecord[operations]
  Variables = 3,     ///< VariableRecord[variables]
  GraspPart = 4,     ///< u32[grasps]: part index of each grasp (ids type-major, then by part)
  GraspPose = 5,     ///< f64[grasps][12]: tool frame in the part frame, R row-major then t
  GraspWidth = 6,    ///< f64[grasps]: jaw width (m)
  GraspQuality = 7,  ///< f64[grasps]
  ValuePart = 8,     ///< u32[values]: part grasped
  ValueGrasp = 9,    ///< u32[values]: global grasp id
  ValueBase = 10,    ///< f64[3][values]: all x, then all y, then all yaw
  ValueJoints = 11,  ///< f64[values][joint_stride]: arm joints of the value's type, zero-padded, value-major
  ValueOpening = 12, ///< f64[values]: gripper opening (m)
  ValueQuality = 13, ///< f64[values]
  PairTables = 14,   ///< PairTablesHeader, PairTableRecord[], then the bit matrices
  TransferKeys = 15, ///< TransferKeysHeader, KeyIndexRecord[V], TransferLinkRecord[], then arrays
  RegraspGraphs = 16,///< RegraspHeader, RegraspGraphRecord[], then arrays
  GraspType = 17,    ///< u32[grasps]: robot type index of each grasp
  Names = 18,        ///< length-prefixed UTF-8 name lists (CacheNames)
  Keys = 19,         ///< KeysHeader, then u64 dependency keys of the values, the pair tables and the regrasp graphs
  Geometry = 20,     ///< the robots' kinematic trees and collision hulls, each variable's parts (cell_geometry.hpp)
  ValueBoxes = 21,   ///< f32[values][6]: world bounds of each value's robot (lo xyz, hi xyz)
};
/// u64 words per row of a pair table over n values: ceil(n / 512) * 8 (64-byte rows).
inline std::uint32_t padded_words(std::uint64_t n) { return static_cast<std::uint32_t>((n + 511) / 512 * 8); }

/// The largest section kind this version knows.
inline constexpr std::uint32_t kLastSection = 21;
const char* to_string(Section s);

#pragma pack(push, 1)
struct Header {
  char magic[8];
  std::uint32_t version;
  std::uint32_t section_count;
  std::uint64_t input_hash;      ///< hash of the canonical inputs
  std::uint64_t file_size;
  std::uint64_t table_checksum;  ///< checksum of the section table
  std::uint64_t header_checksum; ///< checksum of these 64 bytes with this field zero (version 4)
  std::uint8_t reserved[16];
};
/// The checksum a header must hold in header_checksum.
std::uint64_t header_checksum(const Header& h);
struct SectionEntry {
  std::uint32_t kind;
  std::uint32_t flags;  ///< 0
  std::uint64_t offset; ///< from the start of the file, multiple of 64
  std::uint64_t size;   ///< bytes, without padding
  std::uint64_t checksum;
};
struct OperationRecord {
  std::uint32_t first_variable;
  std::uint32_t variable_count;
  std::int32_t consumer_operation;  ///< operation that consumes the output, -1 for the last
  std::int32_t consumer_input;      ///< its input index, -1 for the last
};
struct VariableRecord {
  std::uint32_t operation;
  std::uint32_t input;
  std::uint64_t first_value;         ///< index into the value arrays
  std::uint64_t value_count;
  std::int32_t producer_operation;   ///< operation whose output this input is, -1 for a part
  std::uint32_t reserved;
};
/// Offsets in the records below are in bytes from the start of their section
/// and multiples of 64.
struct PairTablesHeader {
  std::uint32_t table_count;
  std::uint32_t reserved[15];
};
struct PairTableRecord {
  std::uint32_t operation, var_a, var_b;  ///< variable indices (problem order)
  std::uint32_t rows, cols;               ///< values of var_a, of var_b
  std::uint32_t row_words, col_words;     ///< u64 words per row of ab, of ba (multiples of 8)
  std::uint32_t reserved;
  std::uint64_t ab_offset;                ///< rows x row_words u64: bit j of row i = (i, j) compatible
  std::uint64_t ba_offset;                ///< cols x col_words u64: the transpose
  std::uint64_t compatible;               ///< number of compatible pairs
  std::uint64_t reserved2;
};
struct TransferKeysHeader {
  std::uint32_t variable_count, link_count;
  std::uint32_t reserved[14];
};
struct KeyIndexRecord {
  std::uint64_t keys_offset;    ///< u32[key_count]: distinct grasp ids of the variable's values, ascending
  std::uint64_t ranges_offset;  ///< u32[key_count + 1]: values with keys[k] are [ranges[k], ranges[k+1]) (variable-relative)
  std::uint32_t key_count, reserved;
  std::uint64_t reserved2;
};
struct TransferLinkRecord {
  std::uint32_t producer_variable;  ///< a variable of the producing operation
  std::uint32_t consumer_variable;  ///< the consumer's input that is the producer's output
  std::uint64_t first_offset;       ///< u32[producer values]: first matching consumer value (variable-relative)
  std::uint64_t count_offset;       ///< u32[producer values]: number of matching consumer values (0: none)
  std::uint64_t reserved;
};
struct RegraspHeader {
  std::uint32_t graph_count, dof;  ///< dof: the joint stride (largest dof over the types)
  std::uint32_t reserved[14];
};
struct RegraspGraphRecord {
  std::uint32_t producer_operation;
  std::uint32_t nodes, placements, components, unreachable, incidences;
  std::uint64_t edges;                 ///< grasp pairs that share a placement
  std::uint64_t placements_offset;     ///< f64[placements][13]: assembly pose in the world (R row-major, t), stability (m)
  std::uint64_t node_grasp_offset;     ///< u32[nodes]: global grasp id, ascending
  std::uint64_t node_first_offset;     ///< u32[nodes + 1]: CSR into the incidences
  std::uint64_t inc_placement_offset;  ///< u32[incidences]: placement index
  std::uint64_t inc_witness_offset;    ///< f64[incidences][3 + dof]: base x, y, yaw and joints (of the grasp's type, zero-padded) that hold the grasp there
  std::uint64_t component_offset;      ///< u32[nodes]: component id, 0xFFFFFFFF when no placement reaches the node
  std::uint64_t reserved[2];
};
/// Section Keys: what `precompute --reuse` compares. Each key is a hash of
/// exactly the inputs its item depends on (formats/README.md, "Keys").
struct KeysHeader {
  std::uint32_t value_keys;   ///< = variables
  std::uint32_t table_keys;   ///< = pair tables, in their order
  std::uint32_t graph_keys;   ///< = regrasp graphs, in their order
  std::uint32_t reserved;
  std::uint64_t values_offset, tables_offset, graphs_offset;  ///< u64 arrays, bytes from the section start
  std::uint64_t reserved2[3];
};
#pragma pack(pop)
static_assert(sizeof(KeysHeader) == 64);
static_assert(sizeof(PairTablesHeader) == 64);
static_assert(sizeof(PairTableRecord) == 64);
static_assert(sizeof(TransferKeysHeader) == 64);
static_assert(sizeof(KeyIndexRecord) == 32);
static_assert(sizeof(TransferLinkRecord) == 32);
static_assert(sizeof(RegraspHeader) == 64);
static_assert(sizeof(RegraspGraphRecord) == 96);
static_assert(sizeof(Header) == 64);
static_assert(sizeof(SectionEntry) == 32);
static_assert(sizeof(OperationRecord) == 16);
static_assert(sizeof(VariableRecord) == 32);

/// The names a cache stores (section Names), any UTF-8 (commas, '=',
/// newlines included). Encoded as u32 list_count (= 5 + types), then per list
/// u32 count and per name u32 byte length + bytes, no padding; lists in the
/// order parts, operations, outputs, variables, types, then the arm joint
/// names of each type.
struct Names {
  std::vector<std::string> parts, operations, outputs, variables, types;
  std::vector<std::vector<std::string>> joints;  ///< per type, arm joints in order
};
std::vector<std::uint8_t> encode_names(const Names& n);
/// Decodes a Names section; throws CacheError naming `path` when a count or a
/// length runs past the end of the section, the lists do not match
/// (one joint list per type) or bytes are left over.
Names decode_names(const std::uint8_t* data, std::size_t size, const std::string& path);

/// The format's 64-bit checksum (documented in formats/README.md): XXH3-64,
/// computed with AVX2 where the build and the processor have it.
std::uint64_t checksum(const void* data, std::size_t size, std::uint64_t seed = 0);
/// The same value computed with the build target's instructions only (tests
/// compare the two).
std::uint64_t checksum_portable(const void* data, std::size_t size, std::uint64_t seed = 0);

}  // namespace cache

/// Bad or unreadable cache file: the message names the file and what is wrong.
class CacheError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Builds one section out of 64-byte-aligned blobs.
class SectionBuilder {
 public:
  /// Appends bytes at the next 64-byte boundary and returns their offset.
  std::uint64_t append(const void* data, std::size_t size);
  template <class T>
  std::uint64_t append(const std::vector<T>& v) {
    return append(v.data(), v.size() * sizeof(T));
  }
  /// Overwrites bytes at an offset already appended (for headers written first).
  void patch(std::uint64_t offset, const void* data, std::size_t size);
  std::vector<std::uint8_t> take() { return std::move(bytes_); }

 private:
  std::vector<std::uint8_t> bytes_;
};

/// Writes a cache file section by section, straight to PATH.tmp.PID (a
/// TemporaryFile, formats/temporaries.hpp), then renames it over PATH (commit). Sections are written in the order they are
/// added; a section may be streamed (begin, append/patch, end) so that its
/// bytes never have to be in memory at once: its checksum is computed by
/// reading it back from the file. The number of sections is fixed up front
/// (the section table precedes them). Throws CacheError naming the file and
/// the reason for every failed call; the destructor removes the temporary file
/// unless commit() succeeded. Not thread-safe.
class CacheFileWriter {
 public:
  CacheFileWriter(std::string path, std::uint32_t section_count);
  ~CacheFileWriter();
  CacheFileWriter(const CacheFileWriter&) = delete;
  CacheFileWriter& operator=(const CacheFileWriter&) = delete;

  /// One whole section.
  void add(cache::Section kind, const void* data, std::size_t size);
  /// A streamed section: bytes appended at 64-byte boundaries (offsets from
  /// the section's start, as SectionBuilder gives them), patched in place.
  void begin(cache::Section kind);
  std::uint64_t append(const void* data, std::size_t size);
  template <class T>
  std::uint64_t append(const std::vector<T>& v) {
    return append(v.data(), v.size() * sizeof(T));
  }
  /// Bytes right after the streamed section's last ones, unaligned: a
  /// section of one array written in pieces, the same bytes as one add().
  void extend(const void* data, std::size_t size);
  template <class T>
  void extend(const std::vector<T>& v) {
    extend(v.data(), v.size() * sizeof(T));
  }
  void patch(std::uint64_t offset, const void* data, std::size_t size);
  void end();
  /// Writes the section table and the header, syncs, calls `check` on the
  /// finished temporary file (when given: it throws to refuse it, and the
  /// file is removed) and renames it into place.
  void commit(std::uint64_t input_hash, const std::function<void(const std::string&)>& check = {});
  const std::string& temporary() const { return tmp_; }

 private:
  void write_at(const void* data, std::size_t size, std::uint64_t offset);
  void pwrite_all(const void* data, std::size_t size, std::uint64_t offset);
  void flush();
  std::string path_, tmp_;
  std::unique_ptr<TemporaryFile> file_;  // formats/temporaries.hpp
  std::uint32_t count_ = 0;
  std::vector<cache::SectionEntry> table_;
  std::uint64_t at_ = 0;             // end of what is written, file offset
  std::vector<char> buf_;            // bytes not yet written, from file offset buf_start_ (write_at)
  std::uint64_t buf_start_ = 0;
  bool streaming_ = false;
  std::uint64_t section_start_ = 0, section_size_ = 0;
};

/// Collects sections and writes them atomically (temporary file + rename).
class CacheWriter {
 public:
  void add(cache::Section kind, std::vector<std::uint8_t> bytes);
  template <class T>
  void add_array(cache::Section kind, const std::vector<T>& v) {
    std::vector<std::uint8_t> b(v.size() * sizeof(T));
    if (!b.empty()) std::memcpy(b.data(), v.data(), b.size());
    add(kind, std::move(b));
  }
  void add_text(cache::Section kind, const std::string& text);
  /// Writes `path` (via `path`.tmp.PID, then rename). Throws CacheError.
  void write(const std::string& path, std::uint64_t input_hash) const;

 private:
  std::vector<std::pair<cache::Section, std::vector<std::uint8_t>>> sections_;
};

/// One section as the reader sees it.
struct SectionView {
  cache::Section kind;
  std::uint64_t offset, size, checksum;
  const std::uint8_t* data;
};

class CacheReader {
 public:
  CacheReader() = default;
  ~CacheReader();
  CacheReader(const CacheReader&) = delete;
  CacheReader& operator=(const CacheReader&) = delete;
  CacheReader(CacheReader&& o) noexcept;
  CacheReader& operator=(CacheReader&& o) noexcept;

  /// Reads and checks the file: magic, version, the header's checksum, sizes,
  /// offsets, alignment, the section table and, when verify_checksums (the
  /// default, and what every program but `inspect` uses), every section's
  /// checksum and then the contents (validate()). With verify_checksums false
  /// only the container is checked: `inspect` shows what a damaged file holds
  /// through bounds-checked views and calls validate() itself; everything
  /// else must read a reader opened with the default.
  static CacheReader open(const std::string& path, bool verify_checksums = true);
  /// Runs every check open() runs (checksums and validate() included) on the
  /// file while holding a bounded part of it: the file is mapped instead of
  /// read, and the pages of each stretch checked are handed back as the check
  /// goes (they stay in the page cache). For a writer's read-back of what it
  /// wrote before the rename (merge), where open()'s copy of the whole file
  /// would add the cache's size to the writer's peak memory.
  static void check_file(const std::string& path);

  /// Checks every index, offset, count, key order and name of the sections
  /// present against the sizes they refer to (formats/README.md, "What the
  /// reader checks"); throws CacheError naming the file and the section.
  /// Sections that are absent are not required here (a consumer asks for
  /// what it needs through section()).
  void validate() const;
  /// validate() unless open() already ran it.
  void require_valid() const {
    if (!validated_) validate();
  }

  const std::string& path() const { return path_; }
  const cache::Header& header() const { return *reinterpret_cast<const cache::Header*>(base_); }
  const std::vector<SectionView>& sections() const { return sections_; }
  std::uint64_t file_size() const { return size_; }
  /// Names of the sections whose stored checksum does not match their bytes.
  std::vector<std::string> failed_checksums() const;
  /// Hands back the pages of [p, p + n) of a reader of check_file() (a no-op
  /// for one of open()): what is read again later is faulted back in.
  void release(const void* p, std::size_t n) const;
  /// release() of the whole file.
  void release_all() const { release(base_, size_); }

  bool has(cache::Section kind) const;
  const SectionView& section(cache::Section kind) const;  ///< throws CacheError when missing
  /// The section as an array of T; throws CacheError when its size is not a multiple.
  template <class T>
  std::span<const T> array(cache::Section kind) const {
    const SectionView& s = section(kind);
    if (s.size % sizeof(T) != 0) fail_size(kind, sizeof(T));
    return {reinterpret_cast<const T*>(s.data), static_cast<std::size_t>(s.size / sizeof(T))};
  }
  std::string_view text(cache::Section kind) const;
  /// `count` elements of T at `offset` bytes into a section, bounds-checked.
  template <class T>
  std::span<const T> at(cache::Section kind, std::uint64_t offset, std::uint64_t count) const {
    const SectionView& s = section(kind);
    if (offset > s.size || count > (s.size - offset) / sizeof(T) || offset % alignof(T) != 0) fail_range(kind, offset);
    return {reinterpret_cast<const T*>(s.data + offset), static_cast<std::size_t>(count)};
  }
  /// The decoded Names section; throws CacheError when it is missing or malformed.
  cache::Names names() const;
  /// Value of "key=value" in the Meta section, or "" when absent.
  std::string meta(const std::string& key) const;

 private:
  static CacheReader open_as(const std::string& path, bool verify, bool mapped);
  void hold(bool mapped);   // the file's bytes: read into memory, or mapped
  void check_container();   // header, versions, the section table
  std::uint64_t section_checksum(const SectionView& s) const;
  [[noreturn]] void fail_size(cache::Section kind, std::size_t elem) const;
  [[noreturn]] void fail_range(cache::Section kind, std::uint64_t offset) const;
  std::string path_;
  bool validated_ = false;
  bool mapped_ = false;  // check_file: a shared mapping of the file
  const std::uint8_t* base_ = nullptr;
  std::size_t size_ = 0;
  std::size_t held_ = 0;  // bytes mapped
  std::vector<SectionView> sections_;
};

/// "0x%016x": the form caches, plans and the tools print hashes and checksums in.
std::string hex64(std::uint64_t v);

}  // namespace teamgrasp::formats
