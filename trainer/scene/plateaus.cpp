// The reconstruction's plateaus: a square per terrain edge of the feet and the seat, similar neighbours merged
// (stages.hpp).
#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>

#include "stages.hpp"

namespace scenebot::scene::stages {

using Eigen::Vector2d;
using Eigen::Vector3d;

void build_plateaus(Context& x) {
  const SceneConfig& c = x.c;
  Reconstruction& r = x.r;
  // Plateaus come from feet and seats; a hand's height depends on arm proportions the retarget
  // cannot match, so a hand only labels a contact on a plateau the feet or pelvis built.
  std::vector<int> terrain_edges;
  for (int i = 0; i < static_cast<int>(r.edges.size()); ++i) {
    const Edge& e = r.edges[static_cast<std::size_t>(i)];
    if (e.scene == kTerrain && !e.pruned && !is_hand(e.link)) terrain_edges.push_back(i);
  }
  std::vector<int> parent(terrain_edges.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> root = [&](int i) {
    return parent[static_cast<std::size_t>(i)] == i
               ? i
               : parent[static_cast<std::size_t>(i)] = root(parent[static_cast<std::size_t>(i)]);
  };
  for (std::size_t i = 0; i < terrain_edges.size(); ++i) {
    for (std::size_t j = i + 1; j < terrain_edges.size(); ++j) {
      const Edge& a = r.edges[static_cast<std::size_t>(terrain_edges[i])];
      const Edge& b = r.edges[static_cast<std::size_t>(terrain_edges[j])];
      if ((a.link == kPelvisLink) != (b.link == kPelvisLink)) continue;  // a seat is its own box
      const double gap =
          (a.position_w.head<2>() - b.position_w.head<2>()).cwiseAbs().maxCoeff() - 0.5 * (x.patch(a) + x.patch(b));
      if (std::abs(a.position_w.z() - b.position_w.z()) < c.merge_height_m && gap < c.merge_gap_m) {
        parent[static_cast<std::size_t>(root(static_cast<int>(i)))] = root(static_cast<int>(j));
      }
    }
  }
  std::vector<int> box_of(terrain_edges.size(), -1);
  for (std::size_t i = 0; i < terrain_edges.size(); ++i) {
    const int rt = root(static_cast<int>(i));
    if (box_of[static_cast<std::size_t>(rt)] < 0) {
      box_of[static_cast<std::size_t>(rt)] = static_cast<int>(r.terrain.size());
      r.terrain.emplace_back();
      r.terrain.back().min = Vector2d::Constant(1e9);
      r.terrain.back().max = Vector2d::Constant(-1e9);
    }
    TerrainBox& box = r.terrain[static_cast<std::size_t>(box_of[static_cast<std::size_t>(rt)])];
    const Edge& e = r.edges[static_cast<std::size_t>(terrain_edges[i])];
    const double half = 0.5 * x.patch(e);
    box.min = box.min.cwiseMin(e.position_w.head<2>() - Vector2d::Constant(half));
    box.max = box.max.cwiseMax(e.position_w.head<2>() + Vector2d::Constant(half));
    box.seat = e.link == kPelvisLink;
    box.edges.push_back(terrain_edges[i]);
  }
  for (std::size_t b = 0; b < r.terrain.size(); ++b) {
    TerrainBox& box = r.terrain[b];
    std::vector<double> tops;
    for (int ei : box.edges) tops.push_back(r.edges[static_cast<std::size_t>(ei)].position_w.z());
    std::nth_element(tops.begin(), tops.begin() + static_cast<long>(tops.size() / 2), tops.end());
    box.top_m = tops[tops.size() / 2];
    for (int ei : box.edges) r.edges[static_cast<std::size_t>(ei)].support = static_cast<int>(b);
  }
}

}  // namespace scenebot::scene::stages
