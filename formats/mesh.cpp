#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <filesystem>
#include <stdexcept>

#include "formats/geometry.hpp"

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

std::shared_ptr<const TriangleMesh> load_mesh(const std::string& path,
                                              const Eigen::Vector3d& scale) {
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error("no such file");
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices);
  if (!scene || !scene->mRootNode) throw std::runtime_error(importer.GetErrorString());
  auto mesh = std::make_shared<TriangleMesh>();
  mesh->source = path;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    const auto base = static_cast<std::uint32_t>(mesh->vertices.size());
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& p = am->mVertices[v];
      mesh->vertices.emplace_back(p.x * scale.x(), p.y * scale.y(), p.z * scale.z());
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      mesh->triangles.push_back({base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
    }
  }
  if (mesh->triangles.empty()) throw std::runtime_error("the file holds no triangles");
  return mesh;
}

}  // namespace teamgrasp::formats
