#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "formats/geometry.hpp"
#include "formats/mesh.hpp"

#include "formats/convex_hull.hpp"
#include "formats/input_file.hpp"

namespace teamgrasp::formats {

Shape Shape::box(const Eigen::Vector3d& size, const Pose& pose) {
  Shape s;
  s.kind = Kind::Box;
  s.size = size;
  s.pose = pose;
  return s;
}

Shape Shape::cylinder(double radius, double length, const Pose& pose) {
  Shape s;
  s.kind = Kind::Cylinder;
  s.radius = radius;
  s.length = length;
  s.pose = pose;
  return s;
}

Shape Shape::sphere(double radius, const Pose& pose) {
  Shape s;
  s.kind = Kind::Sphere;
  s.radius = radius;
  s.pose = pose;
  return s;
}

const char* to_string(Shape::Kind k) {
  switch (k) {
    case Shape::Kind::Box: return "box";
    case Shape::Kind::Cylinder: return "cylinder";
    case Shape::Kind::Sphere: return "sphere";
    case Shape::Kind::Mesh: return "mesh";
  }
  return "?";
}

void shape_bounds(const Shape& s, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  const Eigen::Matrix3d R = s.pose.linear();
  const Eigen::Vector3d t = s.pose.translation();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  switch (s.kind) {
    case Shape::Kind::Box: half = 0.5 * s.size; break;
    case Shape::Kind::Cylinder: half = Eigen::Vector3d(s.radius, s.radius, 0.5 * s.length); break;
    case Shape::Kind::Sphere: half = Eigen::Vector3d::Constant(s.radius); break;
    case Shape::Kind::Mesh: {
      lo = Eigen::Vector3d::Constant(1e300);
      hi = Eigen::Vector3d::Constant(-1e300);
      for (const auto& v : s.mesh->vertices) {
        const Eigen::Vector3d w = s.pose * v;
        lo = lo.cwiseMin(w);
        hi = hi.cwiseMax(w);
      }
      return;
    }
  }
  const Eigen::Vector3d ext = R.cwiseAbs() * half;
  lo = t - ext;
  hi = t + ext;
}

namespace {
std::shared_ptr<TriangleMesh> read_mesh_file(const std::string& path, const Eigen::Vector3d& scale, bool join) {
  if (auto why = input_file_problem(path, limits::kMeshFileBytes, "a mesh file")) throw std::runtime_error("the path " + *why);
  Assimp::Importer importer;
  // A mesh is read in its file's own coordinates, as RViz and MoveIt read it
  // (formats/README.md, "Mesh files"): assimp would turn a Z_UP (or X_UP)
  // COLLADA file into its own y-up convention at the root node, and
  // aiProcess_PreTransformVertices would bake that rotation in. The file's
  // <unit> is still applied (its scale to metres), and so are the node
  // transforms inside the file.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_PreTransformVertices | (join ? static_cast<unsigned>(aiProcess_JoinIdenticalVertices) : 0u));
  if (!scene || !scene->mRootNode) throw std::runtime_error(importer.GetErrorString());
  auto mesh = std::make_shared<TriangleMesh>();
  mesh->source = path;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    const auto base = static_cast<std::uint32_t>(mesh->vertices.size());
    if (mesh->triangles.size() + am->mNumFaces > limits::kMeshTriangles)
      throw std::runtime_error("more than " + std::to_string(limits::kMeshTriangles) + " triangles (the limit per mesh file)");
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& p = am->mVertices[v];
      const Eigen::Vector3d w(p.x * scale.x(), p.y * scale.y(), p.z * scale.z());
      if (!w.allFinite()) throw std::runtime_error("vertex " + std::to_string(v) + " is not finite (NaN or infinity)");
      if (w.cwiseAbs().maxCoeff() > limits::kMaxCoordinate)
        throw std::runtime_error("vertex " + std::to_string(v) + " lies beyond +-1e4 m (after the scale)");
      mesh->vertices.emplace_back(w);
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      if (face.mIndices[0] >= am->mNumVertices || face.mIndices[1] >= am->mNumVertices || face.mIndices[2] >= am->mNumVertices)
        throw std::runtime_error("a triangle refers to a vertex that does not exist");
      mesh->triangles.push_back({base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
    }
  }
  if (mesh->triangles.empty()) throw std::runtime_error("the file holds no triangles");
  // The first mesh's material, unless it is assimp's stand-in for "none".
  if (scene->mNumMeshes > 0 && scene->mMeshes[0]->mMaterialIndex < scene->mNumMaterials) {
    const aiMaterial* mat = scene->mMaterials[scene->mMeshes[0]->mMaterialIndex];
    aiString name;
    aiColor4D c;
    const bool stand_in = mat->Get(AI_MATKEY_NAME, name) == AI_SUCCESS && std::string(name.C_Str()) == AI_DEFAULT_MATERIAL_NAME;
    if (!stand_in && mat->Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS) {
      auto unit = [](float v) { return std::isfinite(v) ? std::clamp(static_cast<double>(v), 0.0, 1.0) : 1.0; };
      mesh->has_colour = true;
      mesh->colour = Eigen::Vector4d(unit(c.r), unit(c.g), unit(c.b), unit(c.a));
    }
  }
  return mesh;
}
}  // namespace

std::shared_ptr<const TriangleMesh> load_mesh(const std::string& path, const Eigen::Vector3d& scale) {
  return read_mesh_file(path, scale, true);
}

// ---- checks, repairs and the convex hull -----------------------------------

namespace {

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) { return (static_cast<std::uint64_t>(a) << 32) | b; }

struct CellHash {
  std::size_t operator()(const std::array<long long, 3>& k) const {
    std::uint64_t h = 0x9e3779b97f4a7c15ULL;
    for (long long v : k) h = (h ^ static_cast<std::uint64_t>(v)) * 0x100000001b3ULL;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

std::string plural(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

double signed_volume(const TriangleMesh& m) {
  double v = 0;
  for (const auto& t : m.triangles)
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]]));
  return v / 6.0;
}

std::vector<std::string> MeshReport::repairs() const {
  std::vector<std::string> out;
  if (merged_vertices) out.push_back("merged " + plural(merged_vertices, "duplicate vertex", "duplicate vertices"));
  if (degenerate_triangles)
    out.push_back("dropped " + plural(degenerate_triangles, "degenerate (zero-area) triangle", "degenerate (zero-area) triangles"));
  if (duplicate_triangles) out.push_back("dropped " + plural(duplicate_triangles, "repeated triangle", "repeated triangles"));
  if (flipped) out.push_back("reversed every triangle (the surface faced inwards)");
  return out;
}

std::string MeshReport::defects() const {
  std::string s;
  auto add = [&](const std::string& t) { s += (s.empty() ? "" : ", ") + t; };
  if (boundary_edges) add(plural(boundary_edges, "boundary edge (used by one triangle: a hole)", "boundary edges (used by one triangle: holes)"));
  if (nonmanifold_edges) add(plural(nonmanifold_edges, "edge shared by more than two triangles", "edges shared by more than two triangles"));
  if (inconsistent_edges)
    add(plural(inconsistent_edges, "edge whose two triangles have the same direction (inconsistent orientation)",
               "edges whose two triangles have the same direction (inconsistent orientation)"));
  return s;
}

namespace {

// The bounds of the vertices the triangles use.
void used_bounds(const TriangleMesh& in, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  lo = Eigen::Vector3d::Constant(1e300);
  hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& t : in.triangles)
    for (auto i : t) {
      lo = lo.cwiseMin(in.vertices.at(i));
      hi = hi.cwiseMax(in.vertices.at(i));
    }
}

// Vertices at the same position (the same cell of side `cell`, from lo)
// become one: the used vertices of `in` copied into `out` once per cell, remap
// from the old index to the new. Returns the number of vertices the triangles use.
std::size_t merge_vertices(const TriangleMesh& in, const Eigen::Vector3d& lo, double cell, TriangleMesh& out,
                           std::vector<std::uint32_t>& remap) {
  std::unordered_map<std::array<long long, 3>, std::uint32_t, CellHash> cells;
  std::size_t referenced = 0;
  std::vector<char> used(in.vertices.size(), 0);
  for (const auto& t : in.triangles)
    for (auto i : t) used[i] = 1;
  for (std::size_t i = 0; i < in.vertices.size(); ++i) {
    if (!used[i]) continue;
    ++referenced;
    const Eigen::Vector3d& p = in.vertices[i];
    const std::array<long long, 3> k{std::llround((p.x() - lo.x()) / cell), std::llround((p.y() - lo.y()) / cell),
                                     std::llround((p.z() - lo.z()) / cell)};
    auto [it, fresh] = cells.emplace(k, static_cast<std::uint32_t>(out.vertices.size()));
    if (fresh) out.vertices.push_back(p);
    remap[i] = it->second;
  }
  return referenced;
}

// The triangles of `in`, renumbered, into `out`: zero-area (at most
// area_tol) and repeated triangles dropped and counted in rep.
void keep_triangles(const TriangleMesh& in, const std::vector<std::uint32_t>& remap, double area_tol, TriangleMesh& out,
                    MeshReport& rep) {
  std::unordered_set<std::string> seen;
  for (const auto& t0 : in.triangles) {
    const std::array<std::uint32_t, 3> t{remap[t0[0]], remap[t0[1]], remap[t0[2]]};
    const auto& a = out.vertices[t[0]];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] ||
        (out.vertices[t[1]] - a).cross(out.vertices[t[2]] - a).norm() <= area_tol) {
      ++rep.degenerate_triangles;
      continue;
    }
    std::array<std::uint32_t, 3> s = t;
    std::sort(s.begin(), s.end());
    std::string key(reinterpret_cast<const char*>(s.data()), sizeof s);
    if (!seen.insert(std::move(key)).second) {
      ++rep.duplicate_triangles;
      continue;
    }
    out.triangles.push_back(t);
  }
}

// Vertices only degenerate triangles used go too (they would widen the
// bounds): the rest renumbered in order of first use.
void drop_unused_vertices(TriangleMesh& out) {
  std::vector<std::uint32_t> keep(out.vertices.size(), 0xFFFFFFFFu);
  std::vector<Eigen::Vector3d> vs;
  for (auto& t : out.triangles)
    for (auto& i : t) {
      if (keep[i] == 0xFFFFFFFFu) {
        keep[i] = static_cast<std::uint32_t>(vs.size());
        vs.push_back(out.vertices[i]);
      }
      i = keep[i];
    }
  out.vertices = std::move(vs);
}

// The largest side of the vertices' bounds (0 without vertices).
double vertex_extent(const TriangleMesh& out) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300);
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& v : out.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return out.vertices.empty() ? 0.0 : (hi - lo).maxCoeff();
}

// Every edge should have two triangles, of opposite directions: the edges
// that do not are counted in rep (boundary, non-manifold, inconsistent).
void check_edges(const TriangleMesh& out, MeshReport& rep) {
  struct Use {
    std::uint32_t forward = 0, backward = 0;  // a -> b with a < b, and b -> a
  };
  std::unordered_map<std::uint64_t, Use> edges;
  edges.reserve(out.triangles.size() * 2);
  for (const auto& t : out.triangles)
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = t[e], b = t[(e + 1) % 3];
      Use& u = edges[edge_key(std::min(a, b), std::max(a, b))];
      (a < b ? u.forward : u.backward) += 1;
    }
  for (const auto& [k, u] : edges) {
    const std::uint32_t n = u.forward + u.backward;
    if (n == 1) ++rep.boundary_edges;
    else if (n > 2) ++rep.nonmanifold_edges;
    else if (u.forward != 1) ++rep.inconsistent_edges;
  }
}

}  // namespace

std::shared_ptr<TriangleMesh> repair_mesh(const TriangleMesh& in, MeshReport& rep) {
  rep = MeshReport{};
  auto out = std::make_shared<TriangleMesh>();
  out->source = in.source;
  Eigen::Vector3d lo, hi;
  used_bounds(in, lo, hi);
  if (in.triangles.empty()) return out;
  const double diag = std::max((hi - lo).norm(), 1e-300);
  // 1. Vertices at the same position (to 1e-6 of the size: files store
  // floats) become one.
  std::vector<std::uint32_t> remap(in.vertices.size(), 0xFFFFFFFFu);
  const std::size_t referenced = merge_vertices(in, lo, diag * 1e-6, *out, remap);
  rep.merged_vertices = referenced - out->vertices.size();
  // 2. Zero-area and repeated triangles are dropped.
  keep_triangles(in, remap, 1e-14 * diag * diag, *out, rep);
  drop_unused_vertices(*out);
  rep.extent = vertex_extent(*out);
  // 3. Every edge: two triangles, opposite directions.
  check_edges(*out, rep);
  if (rep.closed() && signed_volume(*out) < 0) {
    for (auto& t : out->triangles) std::swap(t[1], t[2]);
    rep.flipped = true;
  }
  return out;
}

std::shared_ptr<TriangleMesh> convex_hull_mesh(const std::vector<Eigen::Vector3d>& pts) {
  if (pts.size() < 4) throw std::runtime_error("a convex hull needs at least 4 points, got " + std::to_string(pts.size()));
  // Qhull's triangulated hull (formats/convex_hull.hpp); each triangle turned
  // to face along its facet's outward normal, its vertices renumbered in
  // order of first use.
  const ConvexHull hull = convex_hull(pts, true);
  if (hull.degenerate) throw std::runtime_error("the points are coplanar or collinear: no convex hull");
  auto out = std::make_shared<TriangleMesh>();
  std::unordered_map<std::size_t, std::uint32_t> index;
  auto vertex = [&](std::size_t id) {
    const auto [it, fresh] = index.emplace(id, static_cast<std::uint32_t>(out->vertices.size()));
    if (fresh) out->vertices.push_back(pts[id]);
    return it->second;
  };
  for (const auto& f : hull.facets) {
    if (f.vertices.size() != 3) throw std::runtime_error("convex hull: a facet of " + std::to_string(f.vertices.size()) + " vertices after triangulation");
    std::array<std::uint32_t, 3> t{vertex(f.vertices[0]), vertex(f.vertices[1]), vertex(f.vertices[2])};
    const Eigen::Vector3d& a = out->vertices[t[0]];
    if ((out->vertices[t[1]] - a).cross(out->vertices[t[2]] - a).dot(f.normal) < 0) std::swap(t[1], t[2]);
    out->triangles.push_back(t);
  }
  return out;
}

}  // namespace teamgrasp::formats
