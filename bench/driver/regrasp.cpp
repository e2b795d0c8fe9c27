// teamgrasp-bench regrasp: the regrasp stage against the mesh size. The
// blocks problem (one block held, then set on a plate; the block is the
// transferred assembly) with its block replaced by a closed rounded-box mesh
// of about N triangles (flat faces of many coplanar triangles, rounded edges
// and corners), for N = 1k, 10k, 100k: the time of stable_placements (Qhull
// plus the face merge and the placements) and of the whole regrasp stage
// (build_regrasp_graphs: placements, scenes, witness search) per size, as the
// median (min..max) of --repetitions runs.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>

#include "bench.hpp"
#include "formats/problem.hpp"
#include "precompute/pipeline.hpp"
#include "precompute/regrasp.hpp"

namespace teamgrasp::bench {

using Clock = std::chrono::steady_clock;

namespace {

double secs(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// A box of half-extents h with edges and corners rounded by r, from a g x g
// grid on each face of the box pushed onto the rounded surface: 12 g^2
// triangles, closed, outward-oriented.
std::shared_ptr<formats::TriangleMesh> rounded_box(const Eigen::Vector3d& h, double r, int g) {
  auto m = std::make_shared<formats::TriangleMesh>();
  const Eigen::Vector3d inner = h - Eigen::Vector3d::Constant(r);
  auto push = [&](const Eigen::Vector3d& q) {
    const Eigen::Vector3d c = q.cwiseMax(-inner).cwiseMin(inner);
    const Eigen::Vector3d d = q - c;
    return Eigen::Vector3d(c + r * d.normalized());
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = -1; side <= 1; side += 2) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const auto base = static_cast<std::uint32_t>(m->vertices.size());
      for (int i = 0; i <= g; ++i)
        for (int j = 0; j <= g; ++j) {
          // Grid spacing denser near the edges, where the surface bends.
          auto s = [&](int k) { return -std::cos(M_PI * k / g); };
          Eigen::Vector3d q;
          q[axis] = side * h[axis];
          q[u] = h[u] * s(i);
          q[v] = h[v] * s(j);
          m->vertices.push_back(push(q));
        }
      for (int i = 0; i < g; ++i)
        for (int j = 0; j < g; ++j) {
          const std::uint32_t a = base + i * (g + 1) + j, b = a + (g + 1), c = b + 1, d = a + 1;
          if (side > 0) {
            m->triangles.push_back({a, b, c});
            m->triangles.push_back({a, c, d});
          } else {
            m->triangles.push_back({a, c, b});
            m->triangles.push_back({a, d, c});
          }
        }
    }
  // Weld the shared face borders (same grid points on both faces).
  std::map<std::array<long long, 3>, std::uint32_t> weld;
  std::vector<std::uint32_t> id(m->vertices.size());
  std::vector<Eigen::Vector3d> verts;
  for (std::size_t i = 0; i < m->vertices.size(); ++i) {
    const auto& p = m->vertices[i];
    const std::array<long long, 3> k{std::llround(p.x() * 1e9), std::llround(p.y() * 1e9), std::llround(p.z() * 1e9)};
    const auto [it, fresh] = weld.emplace(k, static_cast<std::uint32_t>(verts.size()));
    if (fresh) verts.push_back(p);
    id[i] = it->second;
  }
  m->vertices = verts;
  for (auto& t : m->triangles)
    for (auto& x : t) x = id[x];
  return m;
}

}  // namespace

int run_regrasp(const RegraspArgs& a) {
  formats::Problem pb = formats::load_problem(TEAMGRASP_SOURCE_DIR "/tests/data/blocks/problem.json");
  nlohmann::json j{{"bench", "regrasp"}, {"context", context()}, {"repetitions", a.repetitions},
                   {"resolution", a.resolution}};
  std::printf("regrasp stage of the blocks problem, the block a rounded-box mesh (%s resolution, %d repetitions)\n",
              a.resolution.c_str(), a.repetitions);
  std::printf("%10s %8s %7s %6s %11s  %-34s %-34s\n", "triangles", "points", "facets", "faces", "placements",
              "stable_placements", "regrasp stage");
  for (const int target : a.triangles) {
    const int g = std::max(2, static_cast<int>(std::lround(std::sqrt(target / 12.0))));
    const auto mesh = rounded_box({0.02, 0.025, 0.06}, 0.006, g);
    formats::Shape s;
    s.kind = formats::Shape::Kind::Mesh;
    s.mesh = mesh;
    pb.parts[0].shapes = {s};
    const auto parts = pb.output_parts(0);
    const Eigen::Vector2d station = pb.operations[0].pose.translation().head<2>();
    std::vector<double> tp, tr;
    precompute::HullStats hs;
    for (int rep = 0; rep < a.repetitions; ++rep) {
      const auto t0 = Clock::now();
      const auto P = precompute::stable_placements(pb, parts, station, 0.002, &hs);
      tp.push_back(secs(t0));
    }
    precompute::PrecomputeOptions opt;
    opt.resolution = precompute::parse_resolution(a.resolution);
    const auto t1 = Clock::now();
    const auto res = precompute::run_precompute(pb, opt);
    const double pre_s = secs(t1);
    std::size_t nodes = 0;
    for (int rep = 0; rep < a.repetitions; ++rep) {
      const auto t0 = Clock::now();
      const auto graphs = precompute::build_regrasp_graphs(pb, res, opt);
      tr.push_back(secs(t0));
      nodes = graphs.empty() ? 0 : graphs[0].node_grasp.size();
    }
    const Summary sp = summarize(tp), sr = summarize(tr);
    std::printf("%10zu %8zu %7zu %6zu %11zu  %-34s %-34s\n", mesh->triangles.size(), hs.points, hs.hull_facets,
                hs.faces, hs.placements, show(sp).c_str(), show(sr).c_str());
    j["sizes"].push_back({{"triangles", mesh->triangles.size()}, {"points", hs.points},
                          {"hull_vertices", hs.hull_vertices}, {"hull_facets", hs.hull_facets}, {"faces", hs.faces},
                          {"placements", hs.placements}, {"graph_nodes", nodes},
                          {"stable_placements_s", to_json(sp)}, {"regrasp_stage_s", to_json(sr)},
                          {"precompute_before_s", pre_s}, {"grasps_s", res.grasp_seconds},
                          {"values_s", res.values_seconds}});
    std::printf("%10s (grasps and values before it: %.2f s, of which grasps %.2f s, values %.2f s)\n", "",
                pre_s, res.grasp_seconds, res.values_seconds);
  }
  write_json(a.out + "/regrasp.json", j);
  std::printf("wrote %s/regrasp.json\n", a.out.c_str());
  return 0;
}

}  // namespace teamgrasp::bench
