#include "formats/cell_geometry.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "formats/cache.hpp"

namespace teamgrasp::formats::cell {

namespace {

// Section Geometry: GeometryHeader, then per type a TypeRecord, its
// JointRecords, HullRecords and vertices; then per part a u64 triangle count
// and its triangles (part frame); then per variable a u64 placement count and
// its PlacementRecords. Every block starts at a multiple of 8 bytes.
struct GeometryHeader {
  char magic[8];  // "TGGEOM2\0"
  std::uint32_t type_count, variable_count;
  std::uint32_t part_count, reserved;
};
struct PlacementRecord {
  std::uint32_t part, reserved;
  double pose[12];
};
struct TypeRecord {
  std::uint32_t links, joints, hulls, reserved;
};
struct JointRecord {
  std::int32_t parent_link, child_link;
  std::uint32_t motion;
  std::int32_t arm_index;
  double constant, opening_gain;
  double origin[12];
  double axis[3];
};
struct HullRecord {
  std::uint32_t link, vertex_count;
};
static_assert(sizeof(PlacementRecord) == 104);
static_assert(sizeof(GeometryHeader) == 24 && sizeof(TypeRecord) == 16 && sizeof(JointRecord) == 152 && sizeof(HullRecord) == 8);

template <class T>
void put(std::vector<std::uint8_t>& out, const T& v) {
  const auto at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &v, sizeof(T));
}
void put_doubles(std::vector<std::uint8_t>& out, const std::vector<double>& v) {
  const auto at = out.size();
  out.resize(at + v.size() * sizeof(double));
  if (!v.empty()) std::memcpy(out.data() + at, v.data(), v.size() * sizeof(double));
}

class Reader {
 public:
  Reader(const std::uint8_t* d, std::size_t n, const std::string& path) : d_(d), n_(n), path_(path) {}
  template <class T>
  T get() {
    if (n_ - at_ < sizeof(T)) fail("the section ends early");
    T v;
    std::memcpy(&v, d_ + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::vector<double> doubles(std::uint64_t count) {
    if (count > (n_ - at_) / sizeof(double)) fail("the section ends early");
    std::vector<double> v(static_cast<std::size_t>(count));
    if (count) std::memcpy(v.data(), d_ + at_, static_cast<std::size_t>(count) * sizeof(double));
    at_ += static_cast<std::size_t>(count) * sizeof(double);
    for (double x : v)
      if (!std::isfinite(x) || std::abs(x) > 1e7) fail("a coordinate is not finite or beyond 1e7 m");
    return v;
  }
  bool done() const { return at_ == n_; }
  std::size_t left() const { return n_ - at_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw CacheError(path_ + ": section geometry: " + what + " (the file is corrupt or not from this program)");
  }

 private:
  const std::uint8_t* d_;
  std::size_t n_, at_ = 0;
  const std::string& path_;
};

// Limits that keep a hostile section from asking for unbounded work.
constexpr std::uint32_t kMaxTypes = 64, kMaxLinks = 4096, kMaxHulls = 4096;
constexpr std::uint64_t kMaxVertices = 1u << 22;

}  // namespace

Pose12 identity12() { return {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0}; }

Pose12 compose(const Pose12& a, const Pose12& b) {
  Pose12 c{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    c[9 + i] = a[3 * i] * b[9] + a[3 * i + 1] * b[10] + a[3 * i + 2] * b[11] + a[9 + i];
  }
  return c;
}

std::array<double, 3> apply(const Pose12& p, const std::array<double, 3>& x) {
  return {p[0] * x[0] + p[1] * x[1] + p[2] * x[2] + p[9], p[3] * x[0] + p[4] * x[1] + p[5] * x[2] + p[10],
          p[6] * x[0] + p[7] * x[1] + p[8] * x[2] + p[11]};
}

std::vector<std::uint8_t> encode_geometry(const Geometry& g) {
  std::vector<std::uint8_t> out;
  GeometryHeader h{};
  std::memcpy(h.magic, "TGGEOM2", 8);
  h.type_count = static_cast<std::uint32_t>(g.types.size());
  h.variable_count = static_cast<std::uint32_t>(g.placements.size());
  h.part_count = static_cast<std::uint32_t>(g.part_triangles.size());
  put(out, h);
  for (const auto& t : g.types) {
    put(out, TypeRecord{t.links, static_cast<std::uint32_t>(t.joints.size()), static_cast<std::uint32_t>(t.hulls.size()), 0});
    for (const auto& j : t.joints) {
      JointRecord r{};
      r.parent_link = j.parent_link;
      r.child_link = j.child_link;
      r.motion = j.motion;
      r.arm_index = j.arm_index;
      r.constant = j.constant;
      r.opening_gain = j.opening_gain;
      std::memcpy(r.origin, j.origin.data(), sizeof r.origin);
      std::memcpy(r.axis, j.axis.data(), sizeof r.axis);
      put(out, r);
    }
    for (const auto& hull : t.hulls) put(out, HullRecord{hull.link, static_cast<std::uint32_t>(hull.vertices.size() / 3)});
    for (const auto& hull : t.hulls) put_doubles(out, hull.vertices);
  }
  for (const auto& tri : g.part_triangles) {
    put(out, static_cast<std::uint64_t>(tri.size() / 9));
    put_doubles(out, tri);
  }
  for (const auto& list : g.placements) {
    put(out, static_cast<std::uint64_t>(list.size()));
    for (const auto& pl : list) {
      PlacementRecord r{};
      r.part = pl.part;
      std::memcpy(r.pose, pl.pose.data(), sizeof r.pose);
      put(out, r);
    }
  }
  return out;
}

Geometry decode_geometry(const std::uint8_t* data, std::size_t size, const std::string& path) {
  Reader r(data, size, path);
  const auto h = r.get<GeometryHeader>();
  if (std::memcmp(h.magic, "TGGEOM2", 8) != 0) r.fail("bad magic");
  if (h.type_count < 1 || h.type_count > kMaxTypes) r.fail("type count " + std::to_string(h.type_count));
  if (h.variable_count > cache::kMaxVariables) r.fail("variable count " + std::to_string(h.variable_count));
  if (h.part_count > kMaxParts || h.reserved != 0) r.fail("part count " + std::to_string(h.part_count));
  Geometry g;
  std::uint64_t vertices = 0, triangles = 0;
  for (std::uint32_t k = 0; k < h.type_count; ++k) {
    const auto tr = r.get<TypeRecord>();
    if (tr.links < 1 || tr.links > kMaxLinks || tr.joints != tr.links - 1 || tr.hulls > kMaxHulls)
      r.fail("type " + std::to_string(k) + ": " + std::to_string(tr.links) + " links, " + std::to_string(tr.joints) +
             " joints, " + std::to_string(tr.hulls) + " hulls");
    TypeGeometry t;
    t.links = tr.links;
    std::vector<char> placed(tr.links, 0);
    placed[0] = 1;
    for (std::uint32_t j = 0; j < tr.joints; ++j) {
      const auto jr = r.get<JointRecord>();
      Joint J;
      J.parent_link = jr.parent_link;
      J.child_link = jr.child_link;
      J.motion = jr.motion;
      J.arm_index = jr.arm_index;
      J.constant = jr.constant;
      J.opening_gain = jr.opening_gain;
      std::memcpy(J.origin.data(), jr.origin, sizeof jr.origin);
      std::memcpy(J.axis.data(), jr.axis, sizeof jr.axis);
      const bool links_ok = J.parent_link >= 0 && static_cast<std::uint32_t>(J.parent_link) < tr.links && J.child_link > 0 &&
                            static_cast<std::uint32_t>(J.child_link) < tr.links && placed[J.parent_link] && !placed[J.child_link];
      bool finite = std::isfinite(J.constant) && std::isfinite(J.opening_gain);
      for (double x : J.origin) finite = finite && std::isfinite(x) && std::abs(x) <= 1e7;
      const double n = std::sqrt(J.axis[0] * J.axis[0] + J.axis[1] * J.axis[1] + J.axis[2] * J.axis[2]);
      if (!links_ok || !finite || J.motion > 2 || J.arm_index < -1 || J.arm_index >= 64 || !(std::abs(n - 1) < 1e-6))
        r.fail("type " + std::to_string(k) + ", joint " + std::to_string(j) + " does not fit its tree");
      placed[J.child_link] = 1;
      t.joints.push_back(J);
    }
    std::vector<HullRecord> hulls;
    for (std::uint32_t s = 0; s < tr.hulls; ++s) {
      hulls.push_back(r.get<HullRecord>());
      if (hulls.back().link >= tr.links || hulls.back().vertex_count < 1) r.fail("type " + std::to_string(k) + ", hull " + std::to_string(s));
      vertices += hulls.back().vertex_count;
      if (vertices > kMaxVertices) r.fail("more than " + std::to_string(kMaxVertices) + " hull vertices");
    }
    for (const auto& hr : hulls) t.hulls.push_back({hr.link, r.doubles(3ull * hr.vertex_count)});
    g.types.push_back(std::move(t));
  }
  for (std::uint32_t p = 0; p < h.part_count; ++p) {
    const auto n = r.get<std::uint64_t>();
    triangles += n;
    if (n > kMaxTriangles || triangles > kMaxTriangles) r.fail("more than " + std::to_string(kMaxTriangles) + " part triangles");
    g.part_triangles.push_back(r.doubles(9 * n));
  }
  std::uint64_t placements = 0;
  for (std::uint32_t v = 0; v < h.variable_count; ++v) {
    const auto n = r.get<std::uint64_t>();
    placements += n;
    if (n > kMaxPlacements || placements > kMaxPlacements)
      r.fail("more than " + std::to_string(kMaxPlacements) + " part placements");
    auto& list = g.placements.emplace_back();
    list.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(n, r.left() / sizeof(PlacementRecord))));
    for (std::uint64_t k = 0; k < n; ++k) {
      const auto rec = r.get<PlacementRecord>();
      Placement pl;
      pl.part = rec.part;
      std::memcpy(pl.pose.data(), rec.pose, sizeof rec.pose);
      bool finite = rec.reserved == 0 && rec.part < h.part_count;
      for (double x : pl.pose) finite = finite && std::isfinite(x) && std::abs(x) <= 1e7;
      if (!finite) r.fail("variable " + std::to_string(v) + ", placement " + std::to_string(k) + " (part or pose)");
      list.push_back(pl);
    }
  }
  if (!r.done()) r.fail("bytes follow its end");
  return g;
}

Pose12 base_pose(double x, double y, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c, -s, 0, s, c, 0, 0, 0, 1, x, y, 0};
}

void joint_step(const TypeGeometry& t, std::size_t ji, const double* q, std::size_t dof, double opening, std::vector<Pose12>& out) {
  const Joint& j = t.joints[ji];
  const Pose12 at = compose(out[j.parent_link], j.origin);
  if (j.motion == 0) {
    out[j.child_link] = at;
    return;
  }
  double v = j.constant + j.opening_gain * opening;
  if (j.arm_index >= 0 && static_cast<std::size_t>(j.arm_index) < dof) v += q[j.arm_index];
  Pose12 motion = identity12();
  if (j.motion == 2) {
    motion[9] = j.axis[0] * v;
    motion[10] = j.axis[1] * v;
    motion[11] = j.axis[2] * v;
  } else {
    // Rodrigues: R = I cos + (1 - cos) a a^T + sin [a]x.
    const double cv = std::cos(v), sv = std::sin(v), k = 1 - cv;
    const double ax = j.axis[0], ay = j.axis[1], az = j.axis[2];
    motion = {cv + k * ax * ax,      k * ax * ay - sv * az, k * ax * az + sv * ay,
              k * ay * ax + sv * az, cv + k * ay * ay,      k * ay * az - sv * ax,
              k * az * ax - sv * ay, k * az * ay + sv * ax, cv + k * az * az,
              0, 0, 0};
  }
  out[j.child_link] = compose(at, motion);
}

void link_poses(const TypeGeometry& t, const double* q, std::size_t dof, double opening, double x, double y, double yaw,
                std::vector<Pose12>& out) {
  out.assign(t.links, identity12());
  out[0] = base_pose(x, y, yaw);
  for (std::size_t j = 0; j < t.joints.size(); ++j) joint_step(t, j, q, dof, opening, out);
}

std::array<float, 6> value_box(const TypeGeometry& t, const std::vector<Pose12>& poses) {
  double lo[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                  std::numeric_limits<double>::infinity()};
  double hi[3] = {-lo[0], -lo[1], -lo[2]};
  for (const Hull& h : t.hulls) {
    const Pose12& p = poses[h.link];
    for (std::size_t i = 0; i + 2 < h.vertices.size(); i += 3) {
      const auto w = apply(p, {h.vertices[i], h.vertices[i + 1], h.vertices[i + 2]});
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], w[k]);
        hi[k] = std::max(hi[k], w[k]);
      }
    }
  }
  std::array<float, 6> b{};
  for (int k = 0; k < 3; ++k) {
    if (lo[k] > hi[k]) lo[k] = hi[k] = 0;  // no hulls: an empty box at the origin
    // Outward to float, plus a micrometre for the rounding of the arithmetic above.
    b[k] = std::nextafter(static_cast<float>(lo[k] - 1e-6), -std::numeric_limits<float>::infinity());
    b[3 + k] = std::nextafter(static_cast<float>(hi[k] + 1e-6), std::numeric_limits<float>::infinity());
  }
  return b;
}

}  // namespace teamgrasp::formats::cell
