#include "planner/regrasp_path.hpp"

#include <algorithm>
#include <deque>

namespace teamgrasp::planner {

namespace fc = formats::cache;

std::optional<RegraspGraphView> RegraspGraphView::find(const formats::CacheReader& r, std::uint32_t producer) {
  r.require_valid();  // offsets, CSR order, indices (CacheReader::validate)
  if (!r.has(fc::Section::RegraspGraphs)) return std::nullopt;
  const auto h = r.at<fc::RegraspHeader>(fc::Section::RegraspGraphs, 0, 1)[0];
  const auto recs = r.at<fc::RegraspGraphRecord>(fc::Section::RegraspGraphs, sizeof(fc::RegraspHeader), h.graph_count);
  for (const auto& g : recs) {
    if (g.producer_operation != producer) continue;
    RegraspGraphView v;
    v.rec_ = g;
    v.placements_ = r.at<double>(fc::Section::RegraspGraphs, g.placements_offset, 13ull * g.placements).data();
    v.node_grasp_ = r.at<std::uint32_t>(fc::Section::RegraspGraphs, g.node_grasp_offset, g.nodes).data();
    v.node_first_ = r.at<std::uint32_t>(fc::Section::RegraspGraphs, g.node_first_offset, g.nodes + 1ull).data();
    v.inc_placement_ = r.at<std::uint32_t>(fc::Section::RegraspGraphs, g.inc_placement_offset, g.incidences).data();
    return v;
  }
  return std::nullopt;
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
