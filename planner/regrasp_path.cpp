#include "planner/regrasp_path.hpp"

#include <algorithm>
#include <deque>

namespace teamgrasp::planner {

std::optional<RegraspGraphView> RegraspGraphView::find(const formats::CacheReader& r, std::uint32_t producer) {
  return find(formats::CacheView(r), producer);
}

std::optional<RegraspGraphView> RegraspGraphView::find(const formats::CacheView& view, std::uint32_t producer) {
  const auto* g = view.graph(producer);  // offsets, CSR order, indices: checked by the reader and the view
  if (!g) return std::nullopt;
  RegraspGraphView v;
  v.rec_ = *g->record;
  v.placements_ = g->placements;
  v.node_grasp_ = g->node_grasp;
  v.node_first_ = g->node_first;
  v.inc_placement_ = g->inc_placement;
  return v;
}

std::optional<std::vector<RegraspStep>> RegraspGraphView::path(std::uint32_t from, std::uint32_t to) const {
  if (from == to) return std::vector<RegraspStep>{};
  const auto* end = node_grasp_ + rec_.nodes;
  const auto* fi = std::lower_bound(node_grasp_, end, from);
  const auto* ti = std::lower_bound(node_grasp_, end, to);
  if (fi == end || *fi != from || ti == end || *ti != to) return std::nullopt;
  const std::uint32_t src = static_cast<std::uint32_t>(fi - node_grasp_), dst = static_cast<std::uint32_t>(ti - node_grasp_);
  // The reader checked the CSR (monotone, ending at the incidences) and the
  // placements; checked again here, cheaply, so that no view can be misread.
  if (node_first_[0] != 0 || node_first_[rec_.nodes] != rec_.incidences) return std::nullopt;
  for (std::uint32_t n = 0; n < rec_.nodes; ++n)
    if (node_first_[n + 1] < node_first_[n]) return std::nullopt;
  for (std::uint32_t i = 0; i < rec_.incidences; ++i)
    if (inc_placement_[i] >= rec_.placements) return std::nullopt;
  // Breadth-first over the bipartite graph: grasp -> placement -> grasp.
  std::vector<std::uint32_t> placement_nodes_first(rec_.placements + 1, 0);
  std::vector<std::uint32_t> members;
  {
    std::vector<std::vector<std::uint32_t>> by(rec_.placements);
    for (std::uint32_t n = 0; n < rec_.nodes; ++n)
      for (std::uint32_t i = node_first_[n]; i < node_first_[n + 1]; ++i) by[inc_placement_[i]].push_back(n);
    for (std::uint32_t p = 0; p < rec_.placements; ++p) {
      placement_nodes_first[p + 1] = placement_nodes_first[p] + static_cast<std::uint32_t>(by[p].size());
      members.insert(members.end(), by[p].begin(), by[p].end());
    }
  }
  std::vector<std::int64_t> prev_node(rec_.nodes, -1), via(rec_.nodes, -1);
  std::vector<char> seen_p(rec_.placements, 0);
  std::deque<std::uint32_t> q{src};
  prev_node[src] = src;
  while (!q.empty()) {
    const std::uint32_t n = q.front();
    q.pop_front();
    if (n == dst) break;
    for (std::uint32_t i = node_first_[n]; i < node_first_[n + 1]; ++i) {
      const std::uint32_t p = inc_placement_[i];
      if (seen_p[p]) continue;
      seen_p[p] = 1;
      for (std::uint32_t k = placement_nodes_first[p]; k < placement_nodes_first[p + 1]; ++k) {
        const std::uint32_t m = members[k];
        if (prev_node[m] >= 0) continue;
        prev_node[m] = n;
        via[m] = p;
        q.push_back(m);
      }
    }
  }
  if (prev_node[dst] < 0) return std::nullopt;
  std::vector<RegraspStep> steps;
  for (std::uint32_t n = dst; n != src; n = static_cast<std::uint32_t>(prev_node[n]))
    steps.push_back({static_cast<std::uint32_t>(via[n]), node_grasp_[prev_node[n]], node_grasp_[n]});
  std::reverse(steps.begin(), steps.end());
  return steps;
}

}  // namespace teamgrasp::planner
