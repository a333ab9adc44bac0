// A reconstruction against the true scene of a capture (see truth.hpp).
#include "scenebot/scene/truth.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace scenebot::scene {
namespace {

bool in_polygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d a = poly[i], b = poly[(i + 1) % poly.size()];
    if ((b - a).x() * (p.y() - a.y()) - (b - a).y() * (p.x() - a.x()) < 0) return false;
  }
  return true;
}

bool in_box(const TerrainBox& b, const Eigen::Vector2d& p) {
  return p.x() > b.min.x() && p.x() < b.max.x() && p.y() > b.min.y() && p.y() < b.max.y();
}

}  // namespace

std::vector<TrueBox> read_true_boxes(const std::string& path, double scale, double floor_m) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::vector<Eigen::Vector3d> v;
  for (std::string tag; in >> tag;) {
    if (tag == "v") {
      Eigen::Vector3d p;
      if (!(in >> p.x() >> p.y() >> p.z())) throw std::runtime_error(path + ": a vertex without 3 numbers");
      p.z() -= floor_m;
      v.push_back(p * scale);
    } else {
      std::string rest;
      std::getline(in, rest);
    }
  }
  if (v.size() < 8 || v.size() % 8)
    throw std::runtime_error(path + ": " + std::to_string(v.size()) + " vertices, not 8 a box");
  std::vector<TrueBox> boxes;
  for (std::size_t b = 0; b < v.size(); b += 8) {
    TrueBox t;
    double bottom = 1e9;
    for (std::size_t i = b; i < b + 8; ++i) bottom = std::min(bottom, v[i].z());
    std::vector<Eigen::Vector2d> pts;
    for (std::size_t i = b; i < b + 8; ++i) {
      t.top_m = std::max(t.top_m, v[i].z());
      if (v[i].z() < bottom + 1e-6) pts.push_back(v[i].head<2>());
    }
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& p : pts) c += p / static_cast<double>(pts.size());
    std::sort(pts.begin(), pts.end(), [&](const auto& a, const auto& b2) {
      return std::atan2(a.y() - c.y(), a.x() - c.x()) < std::atan2(b2.y() - c.y(), b2.x() - c.x());
    });
    t.footprint = pts;
    boxes.push_back(t);
  }
  return boxes;
}

double capture_floor_height(const std::vector<TrueBox>& unscaled,
                            const std::array<std::vector<Eigen::Vector3d>, 2>& planted_ankles_m, double floor_ankle_m) {
  std::vector<double> rest;  // planted ankles' heights over the true top under them
  for (const auto& foot : planted_ankles_m) {
    for (const Eigen::Vector3d& a : foot) {
      for (const TrueBox& b : unscaled) {
        const double over = a.z() - b.top_m;
        if (in_polygon(b.footprint, a.head<2>()) && over > 0 && over < 0.2) rest.push_back(over);
      }
    }
  }
  if (rest.empty()) return 0;
  std::nth_element(rest.begin(), rest.begin() + static_cast<std::ptrdiff_t>(rest.size() / 2), rest.end());
  return floor_ankle_m - rest[rest.size() / 2];
}

std::vector<BoxScore> score_terrain(const Reconstruction& r, const std::vector<TrueBox>& truth, double tol) {
  std::vector<BoxScore> out;
  for (const TrueBox& t : truth) {
    BoxScore s;
    s.true_top_m = t.top_m;
    int stood = 0;
    for (const auto& pts : r.link_points) {
      bool on = false;
      for (int l : {kLeftFoot, kRightFoot}) {
        const Eigen::Vector3d& q = pts[static_cast<std::size_t>(l)];
        on = on || (in_polygon(t.footprint, q.head<2>()) && std::abs(q.z() - t.top_m) < tol);
      }
      stood += on;
    }
    s.stood_s = stood / r.fps;
    // footprint overlap on a 1 cm grid over the true box's bounds
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = Eigen::Vector2d::Constant(-1e9);
    for (const auto& p : t.footprint) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    double best_overlap = 0;
    for (std::size_t b = 0; b < r.terrain.size(); ++b) {
      const TerrainBox& box = r.terrain[b];
      int inter = 0, in_true = 0, in_ours = 0;
      const Eigen::Vector2d a = lo.cwiseMin(box.min), z = hi.cwiseMax(box.max);
      for (double x = a.x() + 0.005; x < z.x(); x += 0.01) {
        for (double y = a.y() + 0.005; y < z.y(); y += 0.01) {
          const bool it = in_polygon(t.footprint, {x, y}), io = in_box(box, {x, y});
          inter += it && io;
          in_true += it;
          in_ours += io;
        }
      }
      // the plateau over this box: most overlap, among those near its height (a low step beside a
      // high box overlaps it when merged)
      const double score = inter * (std::abs(box.top_m - t.top_m) < 0.10 ? 1.0 : 1e-3);
      if (inter > 0 && score > best_overlap) {
        best_overlap = score;
        s.rebuilt = static_cast<int>(b);
        s.top_error_m = box.top_m - t.top_m;
        s.precision = in_ours ? static_cast<double>(inter) / in_ours : 0;
        s.coverage = in_true ? static_cast<double>(inter) / in_true : 0;
      }
    }
    out.push_back(s);
  }
  return out;
}

ObjectScore score_object(const ObjectModel& o, const std::vector<Eigen::Vector3d>& truth) {
  ObjectScore s;
  for (int f = o.grasp_begin;
       f < o.grasp_end && f < static_cast<int>(truth.size()) && f < static_cast<int>(o.pos_w.size()); ++f) {
    const Eigen::Vector3d d = o.pos_w[static_cast<std::size_t>(f)] - truth[static_cast<std::size_t>(f)];
    s.mean_xy_m += d.head<2>().norm();
    s.mean_3d_m += d.norm();
    s.max_xy_m = std::max(s.max_xy_m, d.head<2>().norm());
    ++s.frames;
  }
  if (s.frames) {
    s.mean_xy_m /= s.frames;
    s.mean_3d_m /= s.frames;
  }
  return s;
}

}  // namespace scenebot::scene
