#include "formats/convex_hull.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <unordered_map>

// Last: Qhull's headers define macros (True, False, ...).
extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace teamgrasp::formats {

namespace {

// Whether every point lies within round-off of one plane (or line).
bool flat(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  double extent = 0;
  for (const auto& p : pts) {
    C += (p - mean) * (p - mean).transpose();
    extent = std::max(extent, (p - mean).norm());
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  const Eigen::Vector3d thin = es.eigenvectors().col(0);
  double thickness = 0;
  for (const auto& p : pts) thickness = std::max(thickness, std::abs(thin.dot(p - mean)));
  return thickness <= 1e-9 * std::max(extent, 1e-3);
}

}  // namespace

ConvexHull convex_hull(const std::vector<Eigen::Vector3d>& pts, bool triangulated) {
  ConvexHull out;
  if (pts.size() < 4) {
    out.degenerate = true;
    return out;
  }
  std::vector<coordT> coords(3 * pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (int a = 0; a < 3; ++a) coords[3 * i + a] = pts[i][a];
  // Qhull's state and its message file (quoted in errors), freed on every path.
  struct Qh {
    qhT qh;
    FILE* err = nullptr;
    bool ran = false;
    ~Qh() {
      if (ran) {
        int curlong = 0, totlong = 0;
        qh_freeqhull(&qh, !qh_ALL);
        qh_memfreeshort(&qh, &curlong, &totlong);
      }
      if (err) std::fclose(err);
    }
  };
  auto holder = std::make_unique<Qh>();
  qhT* qh = &holder->qh;
  holder->err = std::tmpfile();
  qh_zero(qh, holder->err);
  char plain[] = "qhull", tri[] = "qhull Qt";
  holder->ran = true;
  const int code =
      qh_new_qhull(qh, 3, static_cast<int>(pts.size()), coords.data(), False, triangulated ? tri : plain, nullptr, holder->err);
  if (code != 0) {
    if (flat(pts)) {
      out.degenerate = true;
      return out;
    }
    std::string msg;
    if (holder->err) {
      std::rewind(holder->err);
      char buf[512];
      while (msg.size() < 2000 && std::fgets(buf, sizeof buf, holder->err)) msg += buf;
    }
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
    throw std::runtime_error("convex hull of " + std::to_string(pts.size()) + " points failed (Qhull exit code " +
                             std::to_string(code) + "): " + msg);
  }
  std::unordered_map<const facetT*, std::size_t> index;
  {
    facetT* facet;
    FORALLfacets {
      index.emplace(facet, out.facets.size());
      out.facets.emplace_back();
    }
  }
  facetT* facet;
  FORALLfacets {
    const auto it = index.find(facet);
    if (it == index.end()) continue;
    ConvexHull::Facet& f = out.facets[it->second];
    f.normal = Eigen::Vector3d(facet->normal[0], facet->normal[1], facet->normal[2]);
    f.offset = -facet->offset;
    vertexT *vertex, **vertexp;
    FOREACHvertex_(facet->vertices) f.vertices.push_back(static_cast<std::size_t>(qh_pointid(qh, vertex->point)));
    facetT *neighbor, **neighborp;
    FOREACHneighbor_(facet) {
      const auto n = index.find(neighbor);
      if (n != index.end()) f.neighbours.push_back(n->second);
    }
  }
  out.vertex_count = static_cast<std::size_t>(qh->num_vertices);
  return out;
}

}  // namespace teamgrasp::formats
