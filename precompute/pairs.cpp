#include "precompute/pairs.hpp"

#include "formats/cache.hpp"

#include <tbb/parallel_for.h>

#include <array>
#include <chrono>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <stdexcept>

#include "precompute/kinematics.hpp"

namespace teamgrasp::precompute {

namespace {
// Rounds outward so that the float boxes contain the double ones.
float down(double v) { return std::nextafter(static_cast<float>(v), -INFINITY); }
float up(double v) { return std::nextafter(static_cast<float>(v), INFINITY); }

inline bool aabb_overlap(const float* alo, const float* ahi, const float* blo, const float* bhi) {
  return alo[0] <= bhi[0] && blo[0] <= ahi[0] && alo[1] <= bhi[1] && blo[1] <= ahi[1] && alo[2] <= bhi[2] &&
         blo[2] <= ahi[2];
}
}  // namespace

namespace {

// Per type: its box order (the base group, then the arm from the gripper
// back: distal boxes reach into other robots most often, so colliding pairs
// exit early; the arm's first half is the distal group) and group sizes; and
// one layout for every type, each group as large as the largest type's.
struct BoxLayout {
  static constexpr int G = ValueGeometry::kGroups;
  std::vector<std::vector<std::size_t>> order;
  std::vector<std::array<std::size_t, G>> count;
  std::array<std::size_t, G> layout{0, 0, 0};

  BoxLayout(const std::vector<const RobotShapes*>& shapes, std::size_t types) : order(types), count(types) {
    for (std::size_t t = 0; t < types; ++t) {
      const RobotShapes& sh = *shapes[t];
      const std::size_t nb = sh.boxes.size();
      for (std::size_t b = 0; b < nb; ++b)
        if (sh.on_base[b]) order[t].push_back(b);
      const std::size_t base_boxes = order[t].size();
      for (std::size_t b = nb; b-- > 0;)
        if (!sh.on_base[b]) order[t].push_back(b);
      const std::size_t distal = (nb - base_boxes + 1) / 2;
      count[t] = {base_boxes, distal, nb - base_boxes - distal};
      for (int k = 0; k < G; ++k) layout[k] = std::max(layout[k], count[t][k]);
    }
  }
};

// Value v's boxes of type t (`placed`, in the type's link order) written in
// the layout: each box's OBB and padded AABB, then each group's AABB.
void write_value_boxes(ValueGeometry& g, const BoxLayout& L, std::size_t v, std::size_t t, const std::vector<Obb>& placed,
                       double margin) {
  constexpr int G = ValueGeometry::kGroups;
  float* out = &g.aabb[g.stride * v];
  Eigen::Vector3d glo[1 + G], ghi[1 + G];
  for (int k = 0; k <= G; ++k) {
    glo[k] = Eigen::Vector3d::Constant(1e300);
    ghi[k] = Eigen::Vector3d::Constant(-1e300);
  }
  std::size_t src = 0;  // index into L.order[t]
  for (int grp = 0; grp < G; ++grp)
    for (std::size_t i = 0; i < L.layout[grp]; ++i) {
      const std::size_t b = g.group_first[grp] + i;
      float* slot = out + 6 * (1 + G + b);
      if (i >= L.count[t][grp]) {  // padding: an inverted AABB, which overlaps nothing
        for (int k = 0; k < 3; ++k) {
          slot[k] = INFINITY;
          slot[3 + k] = -INFINITY;
        }
        continue;
      }
      const std::size_t box_index = L.order[t][src++];
      const Obb box = margin > 0 ? placed[box_index].inflated(0.5 * margin) : placed[box_index];
      g.obb[v * g.boxes + b] = box;
      Eigen::Vector3d lo, hi;
      box.aabb(lo, hi);
      for (int k = 0; k < 3; ++k) {
        slot[k] = down(lo[k] - kContactMargin);
        slot[3 + k] = up(hi[k] + kContactMargin);
      }
      for (int k : {0, grp + 1}) {
        glo[k] = glo[k].cwiseMin(lo);
        ghi[k] = ghi[k].cwiseMax(hi);
      }
    }
  for (int grp = 0; grp <= G; ++grp)
    for (int k = 0; k < 3; ++k) {
      // An empty group gets an empty box, which overlaps nothing.
      out[6 * grp + k] = glo[grp][k] > 1e299 ? INFINITY : down(glo[grp][k] - kContactMargin);
      out[6 * grp + 3 + k] = ghi[grp][k] < -1e299 ? -INFINITY : up(ghi[grp][k] + kContactMargin);
    }
}

}  // namespace

ValueGeometry make_value_geometry(const std::vector<const formats::RobotModel*>& robots,
                                  const std::vector<const RobotShapes*>& shapes, const VariableValues& values,
                                  int stride, double margin) {
  ValueGeometry g;
  g.values = values.size();
  constexpr int G = ValueGeometry::kGroups;
  const BoxLayout L(shapes, robots.size());
  g.group_first[0] = 0;
  for (int k = 0; k < G; ++k) g.group_first[k + 1] = g.group_first[k] + L.layout[k];
  g.boxes = g.group_first[G];
  g.stride = 6 * (1 + G + g.boxes);
  g.aabb.assign(g.stride * g.values, 0.0f);
  g.obb.resize(g.values * g.boxes);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, g.values, 64), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Obb> placed;
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      const std::size_t t = values.type.empty() ? 0 : values.type[v];
      const formats::RobotModel& robot = *robots.at(t);
      shapes[t]->place(link_poses(robot, values.x[v], values.y[v], values.yaw[v],
                                  &values.joints[v * static_cast<std::size_t>(stride)], values.opening[v]),
                       placed);
      write_value_boxes(g, L, v, t, placed, margin);
    }
  });
  return g;
}

ValueGeometry make_value_geometry(const formats::RobotModel& robot, const RobotShapes& shapes,
                                  const VariableValues& values, double margin) {
  return make_value_geometry({&robot}, {&shapes}, values, robot.dof(), margin);
}

ValueGeometry make_value_geometry(const formats::Problem& pb, const std::vector<RobotShapes>& shapes,
                                  const VariableValues& values, int stride, double margin) {
  std::vector<const formats::RobotModel*> robots;
  std::vector<const RobotShapes*> sh;
  for (std::size_t t = 0; t < pb.types.size(); ++t) {
    robots.push_back(&pb.types[t].model);
    sh.push_back(&shapes.at(t));
  }
  return make_value_geometry(robots, sh, values, stride, margin);
}

bool values_collide(const ValueGeometry& A, std::size_t a, const ValueGeometry& B, std::size_t b,
                    PairCounters* counters) {
  const float* ra = &A.aabb[A.stride * a];
  const float* rb = &B.aabb[B.stride * b];
  if (!aabb_overlap(ra, ra + 3, rb, rb + 3)) {
    if (counters) ++counters->culled_robot;
    return false;
  }
  // Group pairs, then the boxes of overlapping groups.
  constexpr int G = ValueGeometry::kGroups;
  for (int ga = 0; ga < G; ++ga) {
    const float* gA = ra + 6 * (1 + ga);
    if (!aabb_overlap(gA, gA + 3, rb, rb + 3)) continue;
    for (int gb = 0; gb < G; ++gb) {
      const float* gB = rb + 6 * (1 + gb);
      if (!aabb_overlap(gA, gA + 3, gB, gB + 3)) continue;
      for (std::size_t i = A.group_first[ga]; i < A.group_first[ga + 1]; ++i) {
        const float* bi = ra + 6 * (1 + G + i);
        if (!aabb_overlap(bi, bi + 3, gB, gB + 3)) continue;
        for (std::size_t j = B.group_first[gb]; j < B.group_first[gb + 1]; ++j) {
          const float* bj = rb + 6 * (1 + G + j);
          if (!aabb_overlap(bi, bi + 3, bj, bj + 3)) continue;
          if (counters) ++counters->narrow_tests;
          if (obb_overlap(A.obb[a * A.boxes + i], B.obb[b * B.boxes + j])) return true;
        }
      }
    }
  }
  return false;
}

std::uint32_t padded_words(std::uint32_t n) { return formats::cache::padded_words(n); }

PairTable build_pair_table(const ValueGeometry& A, const ValueGeometry& B, int operation, int var_a, int var_b) {
  const auto t0 = std::chrono::steady_clock::now();
  PairTable t;
  t.operation = operation;
  t.var_a = var_a;
  t.var_b = var_b;
  t.rows = static_cast<std::uint32_t>(A.values);
  t.cols = static_cast<std::uint32_t>(B.values);
  t.row_words = padded_words(t.cols);
  t.col_words = padded_words(t.rows);
  t.ab.assign(static_cast<std::size_t>(t.rows) * t.row_words, 0);
  t.ba.assign(static_cast<std::size_t>(t.cols) * t.col_words, 0);
  const std::size_t block = 32;
  const std::size_t nblocks = (t.rows + block - 1) / block;
  std::vector<PairCounters> per_block(nblocks);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nblocks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t blk = r.begin(); blk != r.end(); ++blk) {
      PairCounters& c = per_block[blk];
      const std::size_t end = std::min<std::size_t>(t.rows, (blk + 1) * block);
      for (std::size_t i = blk * block; i < end; ++i) {
        std::uint64_t* row = &t.ab[i * t.row_words];
        for (std::uint32_t j = 0; j < t.cols; ++j) {
          ++c.pairs;
          if (!values_collide(A, i, B, j, &c)) {
            row[j / 64] |= std::uint64_t{1} << (j % 64);
            ++c.compatible;
          }
        }
      }
    }
  });
  // The transpose, by column blocks (each task owns whole rows of ba).
  tbb::parallel_for(tbb::blocked_range<std::uint32_t>(0, t.cols, 64), [&](const tbb::blocked_range<std::uint32_t>& r) {
    for (std::uint32_t j = r.begin(); j != r.end(); ++j) {
      std::uint64_t* row = &t.ba[static_cast<std::size_t>(j) * t.col_words];
      for (std::uint32_t i = 0; i < t.rows; ++i)
        if (t.bit(i, j)) row[i / 64] |= std::uint64_t{1} << (i % 64);
    }
  });
  for (const auto& c : per_block) {
    t.counters.pairs += c.pairs;
    t.counters.culled_robot += c.culled_robot;
    t.counters.narrow_tests += c.narrow_tests;
    t.counters.compatible += c.compatible;
  }
  t.compatible = t.counters.compatible;
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return t;
}

std::vector<std::array<int, 3>> pair_table_list(const formats::Problem& pb) {
  std::vector<std::array<int, 3>> list;
  for (std::size_t o = 0; o < pb.operations.size(); ++o) {
    std::vector<int> vars;
    for (std::size_t v = 0; v < pb.variables.size(); ++v)
      if (pb.variables[v].operation == static_cast<int>(o)) vars.push_back(static_cast<int>(v));
    for (std::size_t a = 0; a < vars.size(); ++a)
      for (std::size_t b = a + 1; b < vars.size(); ++b) list.push_back({static_cast<int>(o), vars[a], vars[b]});
  }
  return list;
}

std::vector<PairTable> build_operation_tables(const formats::Problem& pb, const PrecomputeResult& res,
                                              const std::vector<RobotShapes>& shapes, int operation, double margin,
                                              const std::function<void(const std::string&)>& progress) {
  std::vector<PairTable> tables;
  std::vector<int> vars;
  for (std::size_t v = 0; v < pb.variables.size(); ++v)
    if (pb.variables[v].operation == operation) vars.push_back(static_cast<int>(v));
  if (vars.size() < 2) return tables;
  std::vector<ValueGeometry> geo;
  for (const int v : vars) geo.push_back(make_value_geometry(pb, shapes, res.values[v], res.dof, margin));
  for (std::size_t a = 0; a < vars.size(); ++a)
    for (std::size_t b = a + 1; b < vars.size(); ++b) {
      tables.push_back(build_pair_table(geo[a], geo[b], operation, vars[a], vars[b]));
      if (progress)
        progress("pairs   " + pb.variables[vars[a]].name + " x " + pb.variables[vars[b]].name + ": " +
                 std::to_string(tables.back().counters.pairs) + " pairs");
    }
  return tables;
}

std::vector<PairTable> build_pair_tables(const formats::Problem& pb, const PrecomputeResult& res, double margin,
                                         const std::function<void(const std::string&)>& progress) {
  std::vector<RobotShapes> shapes;
  for (const auto& t : pb.types) shapes.push_back(make_robot_shapes(t.model));
  std::vector<PairTable> tables;
  for (std::size_t o = 0; o < pb.operations.size(); ++o)
    for (auto& t : build_operation_tables(pb, res, shapes, static_cast<int>(o), margin, progress))
      tables.push_back(std::move(t));
  return tables;
}

}  // namespace teamgrasp::precompute
