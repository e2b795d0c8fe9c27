// A catalogue of hostile caches and plan files (issue 12): caches whose
// checksums are all consistent (recomputed after every change) but whose
// contents are not, and plan files that are truncated, mistyped or out of
// range. Each must give exit 2 from `teamgrasp plan` (and `inspect --verify`)
// with a message naming the file and the section, within the time limit, and
// never crash or exit 3. Caches changed within range may give another plan,
// or none, but never a crash or a hang, and `validate` refuses what is wrong.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "formats/cache.hpp"
#include "planner/solver.hpp"
#include "precompute/chair_cache.hpp"
#include "testutil.hpp"

namespace fs = std::filesystem;
namespace fc = teamgrasp::formats::cache;
using fc::Section;
using teamgrasp::test::run_cli;

namespace {

std::vector<std::uint8_t> slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void spit(const std::string& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

/// A cache file's bytes with helpers to change them and to make every
/// checksum consistent again (sections', table's, header's).
struct Image {
  std::vector<std::uint8_t> b;

  fc::Header& header() { return *reinterpret_cast<fc::Header*>(b.data()); }
  fc::SectionEntry* table() { return reinterpret_cast<fc::SectionEntry*>(b.data() + sizeof(fc::Header)); }
  fc::SectionEntry& entry(Section k) {
    for (std::uint32_t i = 0; i < header().section_count; ++i)
      if (table()[i].kind == static_cast<std::uint32_t>(k)) return table()[i];
    throw std::runtime_error("no section " + std::string(fc::to_string(k)));
  }
  std::uint8_t* at(Section k, std::uint64_t off = 0) { return b.data() + entry(k).offset + off; }
  template <class T>
  T& get(Section k, std::uint64_t off) {
    return *reinterpret_cast<T*>(at(k, off));
  }
  template <class T>
  T& elem(Section k, std::uint64_t i) {
    return get<T>(k, i * sizeof(T));
  }
  template <class T>
  std::uint64_t count(Section k) {
    return entry(k).size / sizeof(T);
  }
  /// Replaces a section's bytes (any size): the file is laid out again.
  void set_section(Section k, const std::vector<std::uint8_t>& bytes) {
    std::vector<std::pair<std::uint32_t, std::vector<std::uint8_t>>> secs;
    for (std::uint32_t i = 0; i < header().section_count; ++i) {
      const auto& e = table()[i];
      if (e.kind == static_cast<std::uint32_t>(k)) secs.emplace_back(e.kind, bytes);
      else secs.emplace_back(e.kind, std::vector<std::uint8_t>(b.begin() + e.offset, b.begin() + e.offset + e.size));
    }
    relayout(secs);
  }
  void drop_section(Section k) {
    std::vector<std::pair<std::uint32_t, std::vector<std::uint8_t>>> secs;
    for (std::uint32_t i = 0; i < header().section_count; ++i) {
      const auto& e = table()[i];
      if (e.kind != static_cast<std::uint32_t>(k))
        secs.emplace_back(e.kind, std::vector<std::uint8_t>(b.begin() + e.offset, b.begin() + e.offset + e.size));
    }
    relayout(secs);
  }
  std::vector<std::uint8_t> section(Section k) {
    const auto& e = entry(k);
    return {b.begin() + e.offset, b.begin() + e.offset + e.size};
  }
  void relayout(const std::vector<std::pair<std::uint32_t, std::vector<std::uint8_t>>>& secs) {
    fc::Header h = header();
    auto up = [](std::uint64_t n) { return (n + 63) / 64 * 64; };
    std::vector<fc::SectionEntry> t(secs.size());
    std::uint64_t off = up(sizeof h + t.size() * sizeof(fc::SectionEntry));
    for (std::size_t i = 0; i < secs.size(); ++i) {
      t[i] = {secs[i].first, 0, off, secs[i].second.size(), 0};
      off = up(off + secs[i].second.size());
    }
    std::vector<std::uint8_t> nb(off, 0);
    h.section_count = static_cast<std::uint32_t>(t.size());
    h.file_size = off;
    std::memcpy(nb.data(), &h, sizeof h);
    std::memcpy(nb.data() + sizeof h, t.data(), t.size() * sizeof(fc::SectionEntry));
    for (std::size_t i = 0; i < secs.size(); ++i)
      if (!secs[i].second.empty()) std::memcpy(nb.data() + t[i].offset, secs[i].second.data(), secs[i].second.size());
    b = std::move(nb);
  }
  /// Every checksum recomputed (where the table still lies in the file).
  void fix() {
    fc::Header& h = header();
    const std::uint64_t n = h.section_count;
    if (n <= 4096 && sizeof h + n * sizeof(fc::SectionEntry) <= b.size()) {
      for (std::uint64_t i = 0; i < n; ++i) {
        auto& e = table()[i];
        if (e.offset <= b.size() && e.size <= b.size() - e.offset) e.checksum = fc::checksum(b.data() + e.offset, e.size);
      }
      h.table_checksum = fc::checksum(table(), n * sizeof(fc::SectionEntry));
    }
    h.header_checksum = fc::header_checksum(h);
  }
};

std::vector<std::uint8_t> bytes_of(const std::string& s) { return {s.begin(), s.end()}; }

struct Case {
  std::string name;    ///< also the file name
  std::string expect;  ///< a part of the message (the section or what is wrong)
  std::function<void(Image&)> change;
  bool fix = true;      ///< recompute the checksums afterwards
  bool inspect = true;  ///< inspect --verify must refuse it too
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The bytes of a names section with one list changed.
std::vector<std::uint8_t> names_with(const Image& im0, const std::function<void(fc::Names&)>& f) {
  Image im = im0;
  const auto raw = im.section(Section::Names);
  fc::Names n = fc::decode_names(raw.data(), raw.size(), "x");
  f(n);
  return fc::encode_names(n);
}

std::vector<Case> cache_cases() {
  std::vector<Case> c;
  const auto u64max = std::numeric_limits<std::uint64_t>::max();
  // ---- the container ----
  c.push_back({"truncated", "truncated", [](Image& im) { im.b.resize(im.b.size() - 100); }, false});
  c.push_back({"truncated_in_header", "shorter than the header", [](Image& im) { im.b.resize(10); }, false});
  c.push_back({"empty_file", "shorter than the header", [](Image& im) { im.b.clear(); }, false});
  c.push_back({"truncated_in_table", "section table", [](Image& im) {
                 im.b.resize(64 + 32 * 3);
                 im.header().file_size = im.b.size();
               }});
  c.push_back({"wrong_magic", "wrong magic", [](Image& im) { im.b[0] = 'X'; }});
  c.push_back({"old_version_5", "make a new cache", [](Image& im) { im.header().version = 5; }});
  c.push_back({"old_version_4", "make a new cache", [](Image& im) { im.header().version = 4; }});
  c.push_back({"old_version_3", "make a new cache", [](Image& im) { im.header().version = 3; }});
  c.push_back({"old_version_1", "make a new cache", [](Image& im) { im.header().version = 1; }});
  c.push_back({"future_version", "format version " + std::to_string(fc::kVersion + 1), [](Image& im) { im.header().version = fc::kVersion + 1; }});
  c.push_back({"old_version_6", "make a new cache", [](Image& im) { im.header().version = 6; }});
  c.push_back({"old_version_7", "make a new cache", [](Image& im) { im.header().version = 7; }});
  c.push_back({"input_hash_changed_unchecked", "header checksum mismatch", [](Image& im) { im.header().input_hash ^= 1; }, false});
  c.push_back({"reserved_header_byte_unchecked", "header checksum mismatch", [](Image& im) { im.header().reserved[3] = 7; }, false});
  c.push_back({"file_size_field", "truncated or padded", [](Image& im) { im.header().file_size += 64; }});
  c.push_back({"padded_file", "truncated or padded", [](Image& im) { im.b.resize(im.b.size() + 64, 0); }});
  c.push_back({"huge_section_count", "section table", [](Image& im) { im.header().section_count = 0xFFFFFFFFu; }});
  c.push_back({"section_count_past_file", "lies outside the file", [](Image& im) { im.header().section_count = 4000; }});
  c.push_back({"table_checksum_unchecked", "section table checksum mismatch", [](Image& im) { im.table()[0].size ^= 8; }, false});
  c.push_back({"unknown_section_kind", "unknown kind", [](Image& im) { im.table()[2].kind = 99; }});
  c.push_back({"duplicate_section_kind", "appears twice", [](Image& im) { im.table()[3].kind = im.table()[2].kind; }});
  c.push_back({"section_flags", "flags", [](Image& im) { im.entry(Section::ValueBase).flags = 1; }});
  c.push_back({"section_misaligned", "not 64-byte aligned", [](Image& im) { im.entry(Section::ValueGrasp).offset += 4; }});
  c.push_back({"section_past_end", "lies outside the file", [](Image& im) { im.entry(Section::PairTables).size += 1u << 20; }});
  c.push_back({"section_offset_wraps", "lies outside the file", [u64max](Image& im) { im.entry(Section::ValueJoints).offset = u64max - 63; }});
  c.push_back({"section_size_wraps", "lies outside the file", [u64max](Image& im) { im.entry(Section::ValueJoints).size = u64max - 7; }});
  c.push_back({"section_in_table", "lies outside the file", [](Image& im) { im.entry(Section::Meta).offset = 0; }});
  c.push_back({"sections_overlap", "overlap", [](Image& im) { im.entry(Section::ValuePart).offset = im.entry(Section::ValueGrasp).offset; }});
  c.push_back({"section_checksum_unchecked", "checksum mismatch in section(s) value_base", [](Image& im) {
                 im.get<double>(Section::ValueBase, 0) += 1;
               }, false});
  // Every section a plan needs, dropped in turn: refused by plan and by
  // inspect --verify alike (both read the cache through CacheView).
  for (const Section k : {Section::Meta, Section::Names, Section::Operations, Section::Variables, Section::GraspPart,
                          Section::GraspPose, Section::GraspWidth, Section::ValuePart, Section::ValueGrasp,
                          Section::ValueBase, Section::ValueJoints, Section::ValueOpening, Section::ValueQuality,
                          Section::PairTables})
    c.push_back({std::string("missing_") + fc::to_string(k), fc::to_string(k),
                 [k](Image& im) { im.drop_section(k); }});
  // The geometry of obstacle boxes: the two sections come together and decode.
  c.push_back({"missing_value_boxes", "without section value_boxes", [](Image& im) { im.drop_section(Section::ValueBoxes); }});
  c.push_back({"missing_geometry", "without section geometry", [](Image& im) { im.drop_section(Section::Geometry); }});
  c.push_back({"geometry_bad_magic", "section geometry: bad magic", [](Image& im) { im.at(Section::Geometry)[0] ^= 0xFF; }});
  c.push_back({"geometry_hull_link_out_of_range", "section geometry", [](Image& im) {
                 // The first type's first joint: its child link beyond the tree.
                 im.get<std::int32_t>(Section::Geometry, 24 + 16 + 4) = 1 << 20;
               }});
  c.push_back({"geometry_placement_part_out_of_range", "section geometry", [](Image& im) {
                 // The last variable's last part placement (the section's last 104 bytes) names a part beyond the parts.
                 im.get<std::uint32_t>(Section::Geometry, im.entry(Section::Geometry).size - 104) = 1 << 20;
               }});
  // ---- meta ----
  auto meta_edit = [](const std::string& from, const std::string& to) {
    return [from, to](Image& im) {
      const auto raw = im.section(Section::Meta);
      std::string t(raw.begin(), raw.end());
      const auto at = t.find(from);
      if (at == std::string::npos) throw std::runtime_error("meta has no " + from);
      t.replace(at, from.size(), to);
      im.set_section(Section::Meta, bytes_of(t));
    };
  };
  c.push_back({"meta_joint_stride_not_a_number", "section meta", meta_edit("\njoint_stride=", "\njoint_stride=x")});
  c.push_back({"meta_joint_stride_huge", "section meta", meta_edit("\njoint_stride=", "\njoint_stride=99999999999999999999")});
  c.push_back({"meta_type_count_zero", "section meta", meta_edit("\ntype_count=1", "\ntype_count=0")});
  c.push_back({"meta_type_count_two", "type_count", meta_edit("\ntype_count=1", "\ntype_count=2\ntype.1.count=1")});
  c.push_back({"meta_type_robots_65", "section meta", meta_edit("\ntype.0.count=4", "\ntype.0.count=65")});
  c.push_back({"meta_type_count_not_robot_count", "add up to", meta_edit("\ntype.0.count=4", "\ntype.0.count=3")});
  c.push_back({"meta_first_index_wrong", "section meta", meta_edit("\ntype.0.first_index=0", "\ntype.0.first_index=3")});
  c.push_back({"meta_not_utf8", "section meta", meta_edit("\nseed=", "\nseed=\xff\xfe")});
  c.push_back({"meta_line_without_equals", "section meta", meta_edit("\nseed=", "\njunk\nseed=")});
  c.push_back({"meta_dof_beyond_stride", "section meta", meta_edit("\ntype.0.dof=5", "\ntype.0.dof=9")});
  // ---- names ----
  c.push_back({"names_count_past_end", "section names", [](Image& im) { im.get<std::uint32_t>(Section::Names, 4) = 0x7FFFFFFF; }});
  c.push_back({"names_length_past_end", "section names", [](Image& im) { im.get<std::uint32_t>(Section::Names, 8) = 0xFFFFFFF0u; }});
  c.push_back({"names_list_count", "section names", [](Image& im) { im.get<std::uint32_t>(Section::Names, 0) = 9; }});
  c.push_back({"names_trailing_bytes", "section names", [](Image& im) {
                 auto n = im.section(Section::Names);
                 n.push_back(0);
                 im.set_section(Section::Names, n);
               }});
  c.push_back({"names_not_utf8", "section names", [](Image& im) {
                 im.set_section(Section::Names, names_with(im, [](fc::Names& n) { n.parts[0] = "bad\xc3\x28"; }));
               }});
  c.push_back({"names_one_variable_short", "section variables", [](Image& im) {
                 im.set_section(Section::Names, names_with(im, [](fc::Names& n) { n.variables.pop_back(); }));
               }});
  c.push_back({"names_one_operation_more", "section operations", [](Image& im) {
                 im.set_section(Section::Names, names_with(im, [](fc::Names& n) {
                   n.operations.push_back("extra");
                   n.outputs.push_back("extra");
                 }));
               }});
  c.push_back({"names_joints_missing", "section names", [](Image& im) {
                 im.set_section(Section::Names, names_with(im, [](fc::Names& n) { n.joints[0].pop_back(); }));
               }});
  c.push_back({"names_types_two", "section names", [](Image& im) {
                 im.set_section(Section::Names, names_with(im, [](fc::Names& n) {
                   n.types.push_back("extra");
                   n.joints.push_back({});
                 }));
               }});
  c.push_back({"names_part_index_beyond", "section grasp_part", [](Image& im) {
                 im.set_section(Section::Names, names_with(im, [](fc::Names& n) { n.parts.resize(2); }));
               }});
  // ---- operations and variables ----
  using Op = fc::OperationRecord;
  using Var = fc::VariableRecord;
  c.push_back({"operation_first_variable_beyond", "section operations", [](Image& im) { im.elem<Op>(Section::Operations, 2).first_variable = 1000; }});
  c.push_back({"operation_variable_count_wraps", "section operations", [](Image& im) { im.elem<Op>(Section::Operations, 2).variable_count = 0xFFFFFFFFu; }});
  c.push_back({"operation_no_inputs", "section operations", [](Image& im) { im.elem<Op>(Section::Operations, 0).variable_count = 0; }});
  c.push_back({"operation_consumer_beyond", "section operations", [](Image& im) { im.elem<Op>(Section::Operations, 0).consumer_operation = 77; }});
  c.push_back({"operation_consumer_wrong", "section operations", [](Image& im) { im.elem<Op>(Section::Operations, 0).consumer_operation = 2; }});
  c.push_back({"operation_consumer_input_negative", "section operations", [](Image& im) { im.elem<Op>(Section::Operations, 0).consumer_input = -5; }});
  c.push_back({"operations_size_not_multiple", "section operations", [](Image& im) {
                 auto s = im.section(Section::Operations);
                 s.resize(s.size() - 4);
                 im.set_section(Section::Operations, s);
               }});
  c.push_back({"variable_first_value_wraps", "section variables", [u64max](Image& im) { im.elem<Var>(Section::Variables, 1).first_value = u64max - 5; }});
  c.push_back({"variable_value_count_huge", "section variables", [](Image& im) { im.elem<Var>(Section::Variables, 0).value_count = 1ull << 40; }});
  c.push_back({"variable_value_count_wraps", "section variables", [u64max](Image& im) { im.elem<Var>(Section::Variables, 0).value_count = u64max; }});
  c.push_back({"variable_producer_beyond", "section variables", [](Image& im) {
                 for (std::uint64_t v = 0; v < im.count<Var>(Section::Variables); ++v)
                   if (im.elem<Var>(Section::Variables, v).producer_operation >= 0) {
                     im.elem<Var>(Section::Variables, v).producer_operation = 1000;
                     return;
                   }
               }});
  c.push_back({"variable_producer_itself", "section variables", [](Image& im) {
                 for (std::uint64_t v = 0; v < im.count<Var>(Section::Variables); ++v)
                   if (im.elem<Var>(Section::Variables, v).producer_operation >= 0) {
                     auto& r = im.elem<Var>(Section::Variables, v);
                     r.producer_operation = static_cast<std::int32_t>(r.operation);
                     return;
                   }
               }});
  c.push_back({"variable_producer_twice", "section variables", [](Image& im) {
                 // The first input of operation 2 (a part) made a second consumer of operation 0's output.
                 const auto& o2 = im.elem<Op>(Section::Operations, 2);
                 for (std::uint32_t k = 0; k < o2.variable_count; ++k) {
                   auto& r = im.elem<Var>(Section::Variables, o2.first_variable + k);
                   if (r.producer_operation < 0) {
                     r.producer_operation = 0;
                     return;
                   }
                 }
               }});
  c.push_back({"variable_operation_wrong", "section variables", [](Image& im) { im.elem<Var>(Section::Variables, 0).operation = 1; }});
  c.push_back({"variable_operation_beyond", "section variables", [](Image& im) { im.elem<Var>(Section::Variables, 0).operation = 500; }});
  c.push_back({"variables_too_many", "section variables", [](Image& im) {
                 im.set_section(Section::Variables, std::vector<std::uint8_t>(sizeof(Var) * 5000, 0));
               }});
  // ---- grasps ----
  c.push_back({"grasp_part_beyond", "section grasp_part", [](Image& im) { im.elem<std::uint32_t>(Section::GraspPart, 5) = 1000; }});
  c.push_back({"grasp_type_beyond", "section grasp_type", [](Image& im) { im.elem<std::uint32_t>(Section::GraspType, 0) = 3; }});
  c.push_back({"grasp_pose_nan", "section grasp_pose", [](Image& im) { im.elem<double>(Section::GraspPose, 7) = std::nan(""); }});
  c.push_back({"grasp_pose_not_a_rotation", "section grasp_pose", [](Image& im) { im.elem<double>(Section::GraspPose, 12 * 3 + 1) += 0.5; }});
  c.push_back({"grasp_pose_mirrored", "section grasp_pose", [](Image& im) {
                 for (int k = 0; k < 3; ++k) im.elem<double>(Section::GraspPose, 12 * 4 + k) *= -1;  // det -1
               }});
  c.push_back({"grasp_width_negative", "section grasp_width", [](Image& im) { im.elem<double>(Section::GraspWidth, 2) = -0.01; }});
  c.push_back({"grasp_width_short", "section grasp_width", [](Image& im) {
                 auto s = im.section(Section::GraspWidth);
                 s.resize(s.size() - 8);
                 im.set_section(Section::GraspWidth, s);
               }});
  c.push_back({"grasp_pose_not_12", "section grasp_pose", [](Image& im) {
                 auto s = im.section(Section::GraspPose);
                 s.resize(s.size() - 8);
                 im.set_section(Section::GraspPose, s);
               }});
  // ---- values ----
  c.push_back({"value_grasp_beyond", "section value_grasp", [](Image& im) { im.elem<std::uint32_t>(Section::ValueGrasp, 3) = 0xFFFFFF00u; }});
  c.push_back({"value_grasp_unsorted", "section value_grasp", [](Image& im) {
                 const auto& v = im.elem<Var>(Section::Variables, 0);
                 auto* g = &im.elem<std::uint32_t>(Section::ValueGrasp, v.first_value);
                 for (std::uint64_t i = 1; i < v.value_count; ++i)
                   if (g[i] != g[0]) {
                     std::swap(g[0], g[i]);  // same part (one input), other grasp: out of order
                     return;
                   }
               }});
  c.push_back({"value_part_beyond", "section value_part", [](Image& im) { im.elem<std::uint32_t>(Section::ValuePart, 2) = 1000; }});
  c.push_back({"value_part_not_its_grasps", "section value_part", [](Image& im) {
                 auto& p = im.elem<std::uint32_t>(Section::ValuePart, 0);
                 p = p == 0 ? 1 : 0;
               }});
  c.push_back({"value_base_short", "section value_base", [](Image& im) {
                 auto s = im.section(Section::ValueBase);
                 s.resize(s.size() - 24);
                 im.set_section(Section::ValueBase, s);
               }});
  c.push_back({"value_joints_stride", "section value_joints", [](Image& im) {
                 auto s = im.section(Section::ValueJoints);
                 s.resize(s.size() - 8 * im.count<std::uint32_t>(Section::ValueGrasp));
                 im.set_section(Section::ValueJoints, s);
               }});
  c.push_back({"value_opening_infinite", "section value_opening", [](Image& im) {
                 im.elem<double>(Section::ValueOpening, 1) = std::numeric_limits<double>::infinity();
               }});
  c.push_back({"value_base_far_away", "section value_base", [](Image& im) { im.elem<double>(Section::ValueBase, 5) = 2e4; }});
  c.push_back({"value_yaw_huge", "section value_base", [](Image& im) {
                 im.elem<double>(Section::ValueBase, 2 * im.count<std::uint32_t>(Section::ValueGrasp) + 1) = 5e3;
               }});
  c.push_back({"value_joint_huge", "section value_joints", [](Image& im) { im.elem<double>(Section::ValueJoints, 3) = -1e300; }});
  c.push_back({"value_joints_nan", "section value_joints", [](Image& im) { im.elem<double>(Section::ValueJoints, 11) = std::nan(""); }});
  c.push_back({"values_one_short", "section value_quality", [](Image& im) {
                 auto s = im.section(Section::ValueQuality);
                 s.resize(s.size() - 8);
                 im.set_section(Section::ValueQuality, s);
               }});
  // ---- pair tables ----
  using PT = fc::PairTableRecord;
  auto pt = [](Image& im, std::uint32_t i) -> PT& { return im.get<PT>(Section::PairTables, 64 + 64ull * i); };
  c.push_back({"pair_table_count_huge", "section pair_tables", [](Image& im) { im.get<std::uint32_t>(Section::PairTables, 0) = 0xFFFFFFFFu; }});
  c.push_back({"pair_table_one_missing", "section pair_tables", [](Image& im) { im.get<std::uint32_t>(Section::PairTables, 0) -= 1; }});
  c.push_back({"pair_table_var_beyond", "section pair_tables", [pt](Image& im) { pt(im, 0).var_b = 999; }});
  c.push_back({"pair_table_vars_swapped", "section pair_tables", [pt](Image& im) { std::swap(pt(im, 0).var_a, pt(im, 0).var_b); }});
  c.push_back({"pair_table_across_operations", "section pair_tables", [pt](Image& im) {
                 const auto n = im.get<std::uint32_t>(Section::PairTables, 0);
                 pt(im, 0).var_b = pt(im, n - 1).var_b;
               }});
  c.push_back({"pair_table_rows_wrong", "section pair_tables", [pt](Image& im) { pt(im, 1).rows += 1; }});
  c.push_back({"pair_table_words_wrong", "section pair_tables", [pt](Image& im) { pt(im, 1).row_words = 1; }});
  c.push_back({"pair_table_ab_beyond", "section pair_tables", [pt](Image& im) { pt(im, 0).ab_offset = im.entry(Section::PairTables).size; }});
  c.push_back({"pair_table_ba_wraps", "section pair_tables", [pt, u64max](Image& im) { pt(im, 0).ba_offset = u64max - 63; }});
  c.push_back({"pair_table_misaligned", "section pair_tables", [pt](Image& im) { pt(im, 2).ab_offset += 8; }});
  c.push_back({"pair_table_repeated", "section pair_tables", [pt](Image& im) { pt(im, 1) = pt(im, 0); }});
  c.push_back({"pair_table_padding_bits", "section pair_tables", [pt](Image& im) {
                 const PT t = pt(im, 0);
                 im.get<std::uint64_t>(Section::PairTables, t.ab_offset + 8 * (t.row_words - 1)) |= 1ull << 63;
               }});
  // ---- transfer keys ----
  using KI = fc::KeyIndexRecord;
  using TL = fc::TransferLinkRecord;
  auto ki = [](Image& im, std::uint32_t v) -> KI& { return im.get<KI>(Section::TransferKeys, 64 + 32ull * v); };
  auto tl = [](Image& im, std::uint32_t l) -> TL& {
    const auto V = im.get<std::uint32_t>(Section::TransferKeys, 0);
    return im.get<TL>(Section::TransferKeys, 64 + (32ull * V + 63) / 64 * 64 + 32ull * l);
  };
  c.push_back({"transfer_keys_unsorted", "section transfer_keys", [ki](Image& im) {
                 const KI k = ki(im, 0);
                 auto* keys = &im.get<std::uint32_t>(Section::TransferKeys, k.keys_offset);
                 std::swap(keys[0], keys[1]);
               }});
  c.push_back({"transfer_key_beyond", "section transfer_keys", [ki](Image& im) {
                 const KI k = ki(im, 1);
                 im.get<std::uint32_t>(Section::TransferKeys, k.keys_offset + 4ull * (k.key_count - 1)) = 0xFFFFFFF0u;
               }});
  c.push_back({"transfer_ranges_not_monotone", "section transfer_keys", [ki](Image& im) {
                 const KI k = ki(im, 0);
                 im.get<std::uint32_t>(Section::TransferKeys, k.ranges_offset + 4) = 0xFFFFu;
               }});
  c.push_back({"transfer_key_count_huge", "section transfer_keys", [ki](Image& im) { ki(im, 0).key_count = 0x7FFFFFFF; }});
  c.push_back({"transfer_variable_count", "section transfer_keys", [](Image& im) { im.get<std::uint32_t>(Section::TransferKeys, 0) += 1; }});
  c.push_back({"transfer_link_beyond", "section transfer_keys", [tl](Image& im) { tl(im, 0).producer_variable = 4000; }});
  c.push_back({"transfer_link_range_beyond", "section transfer_keys", [tl](Image& im) {
                 const TL l = tl(im, 0);
                 im.get<std::uint32_t>(Section::TransferKeys, l.count_offset) = 0xFFFFFFFFu;
               }});
  // ---- dependency keys (--reuse) ----
  using KH = fc::KeysHeader;
  auto kh = [](Image& im) -> KH& { return im.get<KH>(Section::Keys, 0); };
  c.push_back({"keys_value_count", "section keys", [kh](Image& im) { kh(im).value_keys += 1; }});
  c.push_back({"keys_table_count", "section keys", [kh](Image& im) { kh(im).table_keys += 1; }});
  c.push_back({"keys_graph_count", "section keys", [kh](Image& im) { kh(im).graph_keys = 0x7FFFFFFF; }});
  c.push_back({"keys_offset_beyond", "section keys", [kh](Image& im) { kh(im).tables_offset = 1ull << 40; }});
  c.push_back({"keys_offset_misaligned", "section keys", [kh](Image& im) { kh(im).values_offset += 8; }});
  // ---- regrasp graphs ----
  using RG = fc::RegraspGraphRecord;
  auto rg = [](Image& im, std::uint32_t g) -> RG& { return im.get<RG>(Section::RegraspGraphs, 64 + 96ull * g); };
  c.push_back({"regrasp_graph_count_huge", "section regrasp_graphs", [](Image& im) { im.get<std::uint32_t>(Section::RegraspGraphs, 0) = 1u << 30; }});
  c.push_back({"regrasp_dof_wrong", "section regrasp_graphs", [](Image& im) { im.get<std::uint32_t>(Section::RegraspGraphs, 4) += 1; }});
  c.push_back({"regrasp_producer_beyond", "section regrasp_graphs", [rg](Image& im) { rg(im, 0).producer_operation = 50; }});
  c.push_back({"regrasp_producer_repeated", "section regrasp_graphs", [rg](Image& im) { rg(im, 1).producer_operation = rg(im, 0).producer_operation; }});
  c.push_back({"regrasp_csr_not_monotone", "section regrasp_graphs", [rg](Image& im) {
                 const RG g = rg(im, 0);
                 auto* nf = &im.get<std::uint32_t>(Section::RegraspGraphs, g.node_first_offset);
                 nf[1] = g.incidences + 5;
               }});
  c.push_back({"regrasp_csr_end_wrong", "section regrasp_graphs", [rg](Image& im) {
                 const RG g = rg(im, 0);
                 im.get<std::uint32_t>(Section::RegraspGraphs, g.node_first_offset + 4ull * g.nodes) += 1;
               }});
  c.push_back({"regrasp_incidence_beyond", "section regrasp_graphs", [rg](Image& im) {
                 const RG g = rg(im, 0);
                 im.get<std::uint32_t>(Section::RegraspGraphs, g.inc_placement_offset) = g.placements + 3;
               }});
  c.push_back({"regrasp_node_grasps_unsorted", "section regrasp_graphs", [rg](Image& im) {
                 const RG g = rg(im, 0);
                 auto* ng = &im.get<std::uint32_t>(Section::RegraspGraphs, g.node_grasp_offset);
                 std::swap(ng[0], ng[1]);
               }});
  c.push_back({"regrasp_node_grasp_beyond", "section regrasp_graphs", [rg](Image& im) {
                 const RG g = rg(im, 0);
                 im.get<std::uint32_t>(Section::RegraspGraphs, g.node_grasp_offset + 4ull * (g.nodes - 1)) = 0xFFFFFFF0u;
               }});
  c.push_back({"regrasp_nodes_huge", "section regrasp_graphs", [rg](Image& im) { rg(im, 0).nodes = 0xFFFFFFFFu; }});
  c.push_back({"regrasp_offset_wraps", "section regrasp_graphs", [rg, u64max](Image& im) { rg(im, 0).inc_witness_offset = u64max - 63; }});
  c.push_back({"regrasp_component_beyond", "section regrasp_graphs", [rg](Image& im) {
                 const RG g = rg(im, 0);
                 im.get<std::uint32_t>(Section::RegraspGraphs, g.component_offset) = g.components + 1;
               }});
  c.push_back({"regrasp_placement_not_a_rotation", "section regrasp_graphs", [rg](Image& im) {
                 const RG g = rg(im, 0);
                 im.get<double>(Section::RegraspGraphs, g.placements_offset) = 3;
               }});
  c.push_back({"regrasp_placement_nan", "section regrasp_graphs", [rg](Image& im) {
                 const RG g = rg(im, 0);
                 im.get<double>(Section::RegraspGraphs, g.placements_offset + 8 * 3) = std::nan("");
               }});
  return c;
}

}  // namespace

// What `f` throws ("" when it returns).
template <class F>
std::string refusal(F f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(CacheCatalogue, ConsistentChecksumsInconsistentContentsExitTwo) {
  const std::string& good = teamgrasp::test::coarse_chair_cache();
  ASSERT_TRUE(fs::exists(good));
  ASSERT_EQ(run_cli("inspect --verify " + good).exit_code, 0);
  EXPECT_NO_THROW(teamgrasp::formats::CacheReader::check_file(good));
  const std::string dir = teamgrasp::test::make_temp_dir("cache_catalogue");
  const auto cases = cache_cases();
  EXPECT_GE(cases.size(), 40u);
  int refused = 0;
  for (const auto& k : cases) {
    SCOPED_TRACE(k.name);
    Image im{slurp(good)};
    try {
      k.change(im);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "cannot make the case: " << e.what();
      continue;
    }
    if (k.fix && im.b.size() >= sizeof(fc::Header)) im.fix();
    const std::string path = dir + "/" + k.name + ".tgc";
    spit(path, im.b);
    // merge's read-back (the file mapped, its pages handed back as it goes)
    // refuses what the reader refuses, with the same words.
    EXPECT_EQ(refusal([&] { teamgrasp::formats::CacheReader::open(path); }),
              refusal([&] { teamgrasp::formats::CacheReader::check_file(path); }));
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = run_cli("plan " + path + " -o " + dir + "/" + k.name + ".plan.json --time-limit 5");
    const double s = seconds_since(t0);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_LT(s, 30.0);
    EXPECT_NE(r.output.find(path), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(k.expect), std::string::npos) << "expected \"" << k.expect << "\" in: " << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir + "/" + k.name + ".plan.json"));
    if (k.inspect) {
      const auto v = run_cli("inspect --verify " + path);
      EXPECT_EQ(v.exit_code, 2) << v.output;
      EXPECT_NE(v.output.find(path), std::string::npos) << v.output;
      EXPECT_NE(v.output.find(k.expect), std::string::npos) << "inspect: expected \"" << k.expect << "\" in: " << v.output;
      if (k.fix) {  // without --verify, inspect checks the contents but no section checksum
        const auto j = run_cli("inspect --json " + path);
        EXPECT_EQ(j.exit_code, 2) << j.output.substr(0, 2000);
      }
    }
    refused += r.exit_code == 2;
  }
  std::cout << "cache catalogue: " << refused << " of " << cases.size() << " refused with exit 2\n";
}

TEST(CacheCatalogue, PathsThatAreNotCacheFiles) {
  const std::string dir = teamgrasp::test::make_temp_dir("cache_paths");
  fs::create_directories(dir + "/folder.tgc");
  for (const std::string& p : {dir + "/folder.tgc", std::string("/dev/null"), dir + "/missing.tgc"}) {
    SCOPED_TRACE(p);
    const auto r = run_cli("plan " + p + " -o " + dir + "/out.json --time-limit 5");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(p), std::string::npos) << r.output;
  }
  EXPECT_NE(run_cli("plan " + dir + "/folder.tgc -o " + dir + "/out.json").output.find("a directory"), std::string::npos);
}

// Caches changed within range: consistent, so `plan` reads them; it may find
// another plan or none, but never crashes or hangs, and `validate` refuses
// every plan that the change made wrong.
TEST(CacheCatalogue, ChangedWithinRangeNeverCrashesAndValidateCatches) {
  const std::string& good = teamgrasp::test::coarse_chair_cache();
  const std::string problem = teamgrasp::test::source_path("examples/chair/problem.json");
  const std::string dir = teamgrasp::test::make_temp_dir("cache_within");
  struct Within {
    std::string name;
    bool plan_must_be_invalid;  ///< any plan it yields is wrong: validate must refuse it
    std::function<void(Image&)> change;
  };
  using PT = fc::PairTableRecord;
  auto each_table = [](Image& im, const std::function<void(std::uint64_t* m, std::uint32_t rows, std::uint32_t cols, std::uint32_t words)>& f) {
    const auto n = im.get<std::uint32_t>(Section::PairTables, 0);
    for (std::uint32_t i = 0; i < n; ++i) {
      const PT t = im.get<PT>(Section::PairTables, 64 + 64ull * i);
      f(&im.get<std::uint64_t>(Section::PairTables, t.ab_offset), t.rows, t.cols, t.row_words);
      f(&im.get<std::uint64_t>(Section::PairTables, t.ba_offset), t.cols, t.rows, t.col_words);
    }
  };
  std::vector<Within> cases = {
      {"bases_moved", true, [](Image& im) {
         const auto n = im.count<double>(Section::ValueBase) / 3;
         for (std::uint64_t i = 0; i < n; ++i) im.elem<double>(Section::ValueBase, i) += 0.4;
       }},
      {"joints_zeroed", true, [](Image& im) {
         for (std::uint64_t i = 0; i < im.count<double>(Section::ValueJoints); ++i) im.elem<double>(Section::ValueJoints, i) = 0;
       }},
      {"grasp_poses_shifted", false, [](Image& im) {
         for (std::uint64_t g = 0; g < im.count<double>(Section::GraspPose) / 12; ++g) im.elem<double>(Section::GraspPose, 12 * g + 9) += 0.2;
       }},
      {"everything_compatible", false, [each_table](Image& im) {
         each_table(im, [](std::uint64_t* m, std::uint32_t rows, std::uint32_t cols, std::uint32_t words) {
           for (std::uint32_t i = 0; i < rows; ++i)
             for (std::uint32_t j = 0; j < cols; ++j) m[std::uint64_t{i} * words + j / 64] |= 1ull << (j % 64);
         });
       }},
      {"nothing_compatible", false, [each_table](Image& im) {
         each_table(im, [](std::uint64_t* m, std::uint32_t rows, std::uint32_t, std::uint32_t words) {
           std::fill(m, m + std::uint64_t{rows} * words, 0);
         });
       }},
      {"rows_and_columns_disagree", false, [](Image& im) {
         const PT t = im.get<PT>(Section::PairTables, 64);
         auto* ab = &im.get<std::uint64_t>(Section::PairTables, t.ab_offset);
         for (std::uint32_t i = 0; i < t.rows; ++i)
           for (std::uint32_t j = 0; j < t.cols; ++j) ab[std::uint64_t{i} * t.row_words + j / 64] ^= 1ull << (j % 64);
       }},
      {"one_robot_type_fewer_robots", false, [](Image& im) {
         const auto raw = im.section(Section::Meta);
         std::string m(raw.begin(), raw.end());
         const auto a = m.find("\ntype.0.count=4");
         if (a != std::string::npos) m.replace(a, 15, "\ntype.0.count=3");
         const auto b = m.find("\nrobot_count=4");
         if (b != std::string::npos) m.replace(b, 14, "\nrobot_count=3");
         im.set_section(Section::Meta, bytes_of(m));
       }},
      {"operation_renamed", true, [](Image& im) {
         im.set_section(Section::Names, names_with(im, [](fc::Names& n) {
           n.operations[0] = "not_in_the_problem";
           for (auto& v : n.variables)
             if (v.rfind("back_to_left_side/", 0) == 0) v = "not_in_the_problem/" + v.substr(18);
         }));
       }},
      {"regrasp_graphs_dropped", false, [](Image& im) { im.drop_section(Section::RegraspGraphs); }},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.name);
    Image im{slurp(good)};
    k.change(im);
    im.fix();
    const std::string path = dir + "/" + k.name + ".tgc";
    const std::string plan = dir + "/" + k.name + ".plan.json";
    spit(path, im.b);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = run_cli("plan " + path + " -o " + plan + " --time-limit 5");
    EXPECT_LT(seconds_since(t0), 30.0);
    EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.output;
    if (r.exit_code != 0) {
      std::cout << "within range: " << k.name << ": plan exit " << r.exit_code << "\n";
      continue;
    }
    const auto v = run_cli("validate " + problem + " " + plan);
    std::cout << "within range: " << k.name << ": plan exit 0, validate exit " << v.exit_code << "\n";
    EXPECT_TRUE(v.exit_code == 0 || v.exit_code == 1) << v.output;
    if (k.plan_must_be_invalid) {
      EXPECT_EQ(v.exit_code, 1) << "validate accepted a plan from a changed cache: " << v.output;
    }
  }
}

// Plan files that are truncated, of the wrong types or out of range: exit 2
// from `validate` and `render`, naming the plan file, never a crash or exit 3.
TEST(CacheCatalogue, BadPlanFilesExitTwo) {
  const std::string& cache = teamgrasp::test::coarse_chair_cache();
  const std::string problem = teamgrasp::test::source_path("examples/chair/problem.json");
  const std::string dir = teamgrasp::test::make_temp_dir("plan_catalogue");
  const std::string good = dir + "/good.plan.json";
  ASSERT_EQ(run_cli("plan " + cache + " -o " + good + " --algorithm exact --time-limit 30").exit_code, 0);
  ASSERT_EQ(run_cli("validate " + problem + " " + good).exit_code, 0);
  std::ifstream in(good);
  const std::string text{std::istreambuf_iterator<char>(in), {}};
  const nlohmann::json j = nlohmann::json::parse(text);
  ASSERT_TRUE(j.contains("operations"));
  struct PlanCase {
    std::string name;
    std::function<std::string()> make;
    /// Well-formed but wrong (a robot or grasp that does not exist, a base
    /// far away): the reader takes it, `validate` must find it INVALID
    /// (exit 1) and `render` must not crash (exit 0 or 2).
    bool well_formed = false;
  };
  auto edit = [&j](const std::function<void(nlohmann::json&)>& f) {
    return [&j, f] {
      nlohmann::json k = j;
      f(k);
      return k.dump(1);
    };
  };
  auto first_input = [](nlohmann::json& k) -> nlohmann::json& { return k["operations"][0]["inputs"][0]; };
  std::vector<PlanCase> cases = {
      {"empty", [] { return std::string(); }},
      {"truncated_half", [&text] { return text.substr(0, text.size() / 2); }},
      {"truncated_one_byte", [&text] { return text.substr(0, text.size() - 2); }},
      {"not_json", [] { return std::string("plan: yes\n"); }},
      {"array_not_object", [] { return std::string("[1, 2, 3]"); }},
      {"not_utf8", [&text] { return text.substr(0, 20) + "\xff\xfe" + text.substr(20); }},
      {"operations_a_string", edit([](nlohmann::json& k) { k["operations"] = "all of them"; })},
      {"inputs_a_number", edit([](nlohmann::json& k) { k["operations"][0]["inputs"] = 3; })},
      {"robot_a_string", edit([first_input](nlohmann::json& k) { first_input(k)["robot"] = "zero"; })},
      {"robot_index_huge", edit([first_input](nlohmann::json& k) { first_input(k)["robot"] = 1e18; })},
      {"robot_index_negative", edit([first_input](nlohmann::json& k) { first_input(k)["robot"] = -7; }), true},
      {"robot_index_beyond_team", edit([first_input](nlohmann::json& k) { first_input(k)["robot"] = 4000000000ll; })},
      // A grasp id only names a grasp for the transfers, so the one edited is a transfer's source.
      {"grasp_index_huge", edit([](nlohmann::json& k) {
         const std::string src = k["transfers"].at(0)["source"];
         for (auto& op : k["operations"])
           for (auto& in : op["inputs"])
             if (in["variable"] == src) in["grasp"] = 1ll << 40;
       }), true},
      {"grasp_a_bool", edit([first_input](nlohmann::json& k) { first_input(k)["grasp"] = true; })},
      {"base_a_string", edit([first_input](nlohmann::json& k) { first_input(k)["base"] = "here"; })},
      {"base_too_short", edit([first_input](nlohmann::json& k) { first_input(k)["base"] = {1.0}; })},
      {"base_huge", edit([first_input](nlohmann::json& k) { first_input(k)["base"] = {1e300, 0.0, 0.0}; }), true},
      {"joints_an_object_of_strings", edit([first_input](nlohmann::json& k) { first_input(k)["joints"] = {{"arm_joint_1", "x"}}; })},
      {"version_a_string", edit([](nlohmann::json& k) { k["version"] = "new"; })},
      {"version_huge", edit([](nlohmann::json& k) { k["version"] = 1e300; })},
      {"deeply_nested", [] { return std::string(100000, '[') + std::string(100000, ']'); }},
  };
  int refused = 0, invalid = 0;
  for (const auto& k : cases) {
    SCOPED_TRACE(k.name);
    const std::string path = dir + "/" + k.name + ".plan.json";
    teamgrasp::test::write_text(path, k.make());
    const auto t0 = std::chrono::steady_clock::now();
    const auto v = run_cli("validate " + problem + " " + path);
    EXPECT_NE(v.output.find(path), std::string::npos) << v.output;
    EXPECT_EQ(v.output.find("internal error"), std::string::npos) << v.output;
    const auto r = run_cli("render " + problem + " " + path + " -o " + dir + "/pics_" + k.name + " --size 64x48");
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
    EXPECT_LT(seconds_since(t0), 30.0);
    if (k.well_formed) {
      EXPECT_EQ(v.exit_code, 1) << v.output;
      EXPECT_NE(v.output.find("INVALID"), std::string::npos) << v.output;
      EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 2) << r.output;
      ++invalid;
      continue;
    }
    EXPECT_EQ(v.exit_code, 2) << v.output;
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(path), std::string::npos) << r.output;
    refused += v.exit_code == 2 && r.exit_code == 2;
  }
  std::cout << "plan catalogue: " << refused << " of " << cases.size() - invalid
            << " refused with exit 2 by validate and render; " << invalid << " well-formed but wrong, INVALID\n";
}

// --time-limit holds on any cache: an operation fed by 60 earlier operations,
// none of whose grasps it can take, makes the exact search walk every split of
// up to 60 regrasps among the 60 (2^60), each ending before any search (whose
// clock checks would stop it); the naive search tries every set of transfers.
// Every search must stop at the time limit.
TEST(TimeLimit, EverySearchStopsOnAWideInfeasibleOperation) {
  namespace pl = teamgrasp::planner;
  pl::Csp::Spec spec;
  const int kids = 60;
  for (int i = 0; i < kids; ++i) spec.ops.push_back({{{static_cast<std::uint32_t>(2 * i), static_cast<std::uint32_t>(2 * i + 1)}}, {-1}});
  pl::Csp::Spec::Op last;
  for (int i = 0; i < kids; ++i) {
    // Grasps the producers never hold: every value of a child costs a regrasp,
    // so every split but one leaves some child without values (no search at all).
    last.grasps.push_back({static_cast<std::uint32_t>(1000 + 2 * i), static_cast<std::uint32_t>(1001 + 2 * i)});
    last.producer.push_back(i);
  }
  spec.ops.push_back(last);
  spec.compatible = [](int, int, std::uint32_t, int, std::uint32_t) { return false; };
  const pl::Csp csp = pl::Csp::from_spec(spec);
  for (const std::string algorithm : {"exact", "naive", "portfolio", "anytime"}) {
    SCOPED_TRACE(algorithm);
    pl::PlanOptions opt;
    opt.time_limit = 0.5;
    const auto t0 = std::chrono::steady_clock::now();
    const auto res = pl::plan(csp, algorithm, opt);
    EXPECT_LT(seconds_since(t0), 5.0) << res.termination;
    EXPECT_TRUE(res.status == pl::PlanStatus::NoPlan || res.status == pl::PlanStatus::Infeasible) << res.termination;
  }
}
