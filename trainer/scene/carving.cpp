// The reconstruction's carving: links not touching a plateau must not be inside it (stages.hpp).
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "stages.hpp"

namespace scenebot::scene::stages {

using Eigen::Vector2d;
using Eigen::Vector3d;

void carve(Context& x) {
  const SceneConfig& c = x.c;
  const std::size_t nn = x.nn;
  const double fps = x.fps;
  const auto& p = x.p;
  const Tracks& t = x.t;
  Reconstruction& r = x.r;
  // A link inside a plateau outside the plateau's contact interval prunes the contacts whose own
  // square holds it (the paper's "would collide outside their interaction interval"); a point
  // inside the merged box but under no contact's square cuts the nearest box side past it.
  auto rebuild = [&](TerrainBox& box) {
    box.min = Vector2d::Constant(1e9);
    box.max = Vector2d::Constant(-1e9);
    std::vector<double> tops;
    for (int ei : box.edges) {
      const Edge& e = r.edges[static_cast<std::size_t>(ei)];
      if (e.pruned) continue;
      const double half = 0.5 * x.patch(e);
      box.min = box.min.cwiseMin(e.position_w.head<2>() - Vector2d::Constant(half));
      box.max = box.max.cwiseMax(e.position_w.head<2>() + Vector2d::Constant(half));
      tops.push_back(e.position_w.z());
    }
    if (tops.empty()) return;
    std::nth_element(tops.begin(), tops.begin() + static_cast<long>(tops.size() / 2), tops.end());
    box.top_m = tops[tops.size() / 2];
  };
  // the hands at rest on a plateau's top touch it: the carving leaves them be
  std::vector<std::vector<int>> hands_on(r.terrain.size());
  for (int i = 0; i < static_cast<int>(r.edges.size()); ++i) {
    const Edge& e = r.edges[static_cast<std::size_t>(i)];
    if (e.scene != kTerrain || e.pruned || !is_hand(e.link)) continue;
    const int b = x.plateau_under_hand(e.position_w);
    if (b >= 0) hands_on[static_cast<std::size_t>(b)].push_back(i);
  }
  // Every live contact of `box` at least `inset` inside it.
  auto holds_all = [&](const TerrainBox& box, double inset) {
    if ((box.max - box.min).minCoeff() <= 0) return false;
    for (int ei : box.edges) {
      const Edge& e = r.edges[static_cast<std::size_t>(ei)];
      if (!e.pruned && !inside_xy(box, e.position_w.head<2>(), -inset)) return false;
    }
    return true;
  };
  // A split part holds a contact when the link's point stays 3 cm inside it all the while it
  // stands still there, and the part is no narrower than a hand's plateau.
  auto supports_all = [&](const TerrainBox& box) {
    if ((box.max - box.min).minCoeff() < c.hand_patch_m) return false;
    for (int ei : box.edges) {
      const Edge& e = r.edges[static_cast<std::size_t>(ei)];
      if (e.pruned) continue;
      for (int f = e.still_begin; f < e.still_end; ++f) {
        if (!inside_xy(box, p[static_cast<std::size_t>(e.link)][static_cast<std::size_t>(f)].head<2>(), -0.03))
          return false;
      }
    }
    return true;
  };
  auto median_top = [&](TerrainBox& box) {
    std::vector<double> tops;
    for (int ei : box.edges) {
      if (!r.edges[static_cast<std::size_t>(ei)].pruned)
        tops.push_back(r.edges[static_cast<std::size_t>(ei)].position_w.z());
    }
    if (tops.empty()) return;
    std::nth_element(tops.begin(), tops.begin() + static_cast<long>(tops.size() / 2), tops.end());
    box.top_m = tops[tops.size() / 2];
  };
  for (std::size_t b = 0; b < r.terrain.size(); ++b) {
    for (int pass = 0; pass < 64; ++pass) {
      bool changed = false;
      for (std::size_t f = 0; f < nn && !changed; ++f) {
        TerrainBox& box = r.terrain[b];  // (a split appends to r.terrain: re-fetched every frame)
        // probes: the sole centres (a toe over a box edge while stepping down is not a collision
        // the 5 cm grid could resolve), hands, seat point (points), knees, elbows and shins (limbs
        // limb_radius_m thick: a standing shin beside a seat)
        std::vector<std::pair<int, Vector3d>> probes;  // (link, or -1 a knee or elbow, -2 a shin; point)
        probes.emplace_back(kLeftFoot, p[kLeftFoot][f]);
        probes.emplace_back(kRightFoot, p[kRightFoot][f]);
        probes.emplace_back(kLeftWrist, p[kLeftWrist][f]);
        probes.emplace_back(kRightWrist, p[kRightWrist][f]);
        probes.emplace_back(kPelvisLink, p[kPelvisLink][f]);
        for (std::size_t e = 0; e < 4; ++e) probes.emplace_back(-1, t.extra[f][e]);  // knees, elbows
        for (std::size_t e = 4; e < 6; ++e) probes.emplace_back(-2, t.extra[f][e]);  // shins (thick)
        const auto probe_name = [](int link) -> std::string {
          return link >= 0 ? link_name(link) : link == -2 ? "a shin" : "a knee or elbow";
        };
        for (const auto& [link, q] : probes) {
          // (a limb whose underside dips no deeper than approach_depth_m rests on the top: a knee on a box)
          const double radius = link == -2 ? c.limb_radius_m : 0.0;
          const double depth = link == -2 ? c.approach_depth_m : c.carve_margin_m;
          if (!inside_xy(box, q.head<2>(), radius) || q.z() - radius > box.top_m - depth) continue;
          // a link landing on or leaving its own contact (within approach_s of it) is touching
          bool touching = false, pruned_one = false;
          const int approach = static_cast<int>(c.approach_s * fps);
          auto touches = [&](int ei) {
            const Edge& e = r.edges[static_cast<std::size_t>(ei)];
            if (e.pruned || e.link != link) return;
            const int fi = static_cast<int>(f);
            if (fi >= e.begin && fi < e.end) touching = true;
            // landing or leaving: only a shallow dip below the top is the same contact
            if (fi >= e.begin - approach && fi < e.end + approach && box.top_m - q.z() < c.approach_depth_m)
              touching = true;
          };
          for (int ei : box.edges) touches(ei);
          // a hand pressing on the top: in its contact, or below the top all the way from it
          // (the frames the labels add to its contact below)
          for (int ei : hands_on[b]) {
            const Edge& e = r.edges[static_cast<std::size_t>(ei)];
            if (e.pruned || e.link != link) continue;
            const int fi = static_cast<int>(f);
            auto below_top = [&](int k) {
              const Vector3d& h = p[static_cast<std::size_t>(link)][static_cast<std::size_t>(k)];
              return inside_xy(box, h.head<2>()) && h.z() < box.top_m;
            };
            bool on = fi >= e.begin && fi < e.end;
            if (!on && fi >= e.end && fi < e.end + approach) {
              on = true;
              for (int k = e.end; k <= fi && on; ++k) on = below_top(k);
            }
            if (!on && fi < e.begin && fi >= e.begin - approach) {
              on = true;
              for (int k = fi; k < e.begin && on; ++k) on = below_top(k);
            }
            touching = touching || on;
          }
          if (touching) continue;
          // Cut the plateau before dropping a contact: first the box side that loses the least
          // area past the point, keeping every live contact 3 cm inside (then just inside) ...
          double best_area = -1;
          TerrainBox best = box;
          for (double inset : {0.03}) {
            for (int side = 0; side < 4; ++side) {
              TerrainBox trial = box;
              const double clear = c.carve_margin_m + radius;
              if (side == 0) trial.min.x() = q.x() + clear;
              if (side == 1) trial.max.x() = q.x() - clear;
              if (side == 2) trial.min.y() = q.y() + clear;
              if (side == 3) trial.max.y() = q.y() - clear;
              const double area = (trial.max - trial.min).cwiseMax(0.0).prod();
              if (holds_all(trial, inset) && area > best_area) {
                best_area = area;
                best = trial;
              }
            }
            if (best_area > 0) break;
          }
          if (best_area > 0) {
            box.min = best.min;
            box.max = best.max;
            changed = true;
            break;
          }
          // ... then a split: the contacts either side of a line through the point, each part cut
          // back to clear it (two plateaus of one box, the point between them)
          std::optional<std::pair<TerrainBox, TerrainBox>> split;
          double split_area = 0;
          for (int axis = 0; axis < 2 && !box.seat; ++axis) {  // (a seat is one sitting: not split)
            TerrainBox lo = box, hi = box;
            lo.edges.clear();
            hi.edges.clear();
            for (int ei : box.edges) {
              const Edge& e = r.edges[static_cast<std::size_t>(ei)];
              if (!e.pruned) (e.position_w[axis] < q[axis] ? lo : hi).edges.push_back(ei);
            }
            if (lo.edges.empty() || hi.edges.empty()) continue;
            lo.max[axis] = std::min(lo.max[axis], q[axis] - c.carve_margin_m - radius);
            hi.min[axis] = std::max(hi.min[axis], q[axis] + c.carve_margin_m + radius);
            if (!supports_all(lo) || !supports_all(hi)) continue;
            const double area = (lo.max - lo.min).prod() + (hi.max - hi.min).prod();
            if (area > split_area) {
              split_area = area;
              split.emplace(std::move(lo), std::move(hi));
            }
          }
          if (split) {
            auto& [lo, hi] = *split;
            median_top(lo);
            median_top(hi);
            box = lo;
            r.terrain.push_back(hi);
            hands_on.push_back(hands_on[b]);
            changed = true;
            break;
          }
          // no plateau holding them clears it: the contacts whose square holds the point collide
          // outside their interval and are dropped
          for (int ei : box.edges) {
            Edge& e = r.edges[static_cast<std::size_t>(ei)];
            if (e.pruned || (q.head<2>() - e.position_w.head<2>()).cwiseAbs().maxCoeff() > 0.5 * x.patch(e)) continue;
            e.pruned = true;
            e.prune_reason = std::string("its plateau would hold ") + probe_name(link) +
                             " inside the terrain at frame " + std::to_string(f) +
                             ", and no smaller or split plateau clears it";
            pruned_one = true;
          }
          if (!pruned_one) {
            // between the contacts' squares, yet no cut keeps them all: give up the nearest contact
            int nearest = -1;
            double best_d = 1e9;
            for (int ei : box.edges) {
              const Edge& e = r.edges[static_cast<std::size_t>(ei)];
              const double dist = (q.head<2>() - e.position_w.head<2>()).norm();
              if (!e.pruned && dist < best_d) {
                best_d = dist;
                nearest = ei;
              }
            }
            if (nearest >= 0) {
              Edge& e = r.edges[static_cast<std::size_t>(nearest)];
              e.pruned = true;
              e.prune_reason = std::string("its merged plateau would hold ") + probe_name(link) +
                               " inside the terrain at frame " + std::to_string(f) +
                               ", and no smaller or split plateau clears it";
              pruned_one = true;
            }
          }
          if (pruned_one) {
            rebuild(box);
            changed = true;
            break;
          }
        }
      }
      if (!changed) break;
    }
  }
  // boxes left without contacts go
  std::vector<TerrainBox> kept;
  for (std::size_t b = 0; b < r.terrain.size(); ++b) {
    TerrainBox box = r.terrain[b];
    std::vector<int> live;
    for (int ei : box.edges) {
      if (!r.edges[static_cast<std::size_t>(ei)].pruned) live.push_back(ei);
    }
    for (int ei : box.edges)
      r.edges[static_cast<std::size_t>(ei)].support = live.empty() ? -1 : static_cast<int>(kept.size());
    if (live.empty() || (box.max - box.min).minCoeff() <= 0) continue;
    box.edges = live;
    kept.push_back(box);
  }
  r.terrain = std::move(kept);

  // hands on the plateaus
  for (Edge& e : r.edges) {
    if (e.scene != kTerrain || e.pruned || !is_hand(e.link)) continue;
    for (std::size_t b = 0; b < r.terrain.size(); ++b) {
      if (inside_xy(r.terrain[b], e.position_w.head<2>(), 0.05) &&
          std::abs(e.position_w.z() - r.terrain[b].top_m) < 0.05)
        e.support = static_cast<int>(b);
    }
    if (e.support < 0) {
      e.pruned = true;
      e.prune_reason = "no plateau under the hand";
    }
  }

  // a link landing on or leaving its plateau below the top (the approach dip the carving allowed)
  // is on it: those frames join its contact, so its label holds while it presses into the surface
  for (Edge& e : r.edges) {
    if (e.scene != kTerrain || e.pruned || e.support < 0) continue;
    const TerrainBox& box = r.terrain[static_cast<std::size_t>(e.support)];
    const auto below_top = [&](int f) {
      const Vector3d& q = t.point[static_cast<std::size_t>(f)][static_cast<std::size_t>(e.link)];
      return inside_xy(box, q.head<2>()) && q.z() < box.top_m;
    };
    while (e.begin > 0 && below_top(e.begin - 1)) --e.begin;
    while (e.end < static_cast<int>(nn) && below_top(e.end)) ++e.end;
  }
}

}  // namespace scenebot::scene::stages
