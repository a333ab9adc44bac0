// The ray caster: MuJoCo 2.2's per-primitive ray formulas (engine_ray.c), term for term, so the
// distances agree with mj_ray to the last bit, behind a bounding-volume tree over world boxes.
#include "scenebot/sim/ray_caster.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace scenebot::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kLeafMax = 16;  // geoms per tree leaf, tested in one branch-free sweep
constexpr float kInfF = std::numeric_limits<float>::infinity();

// Four floats at once (GCC/Clang vector extensions: SSE2 on x86-64, NEON on aarch64).
typedef float V4 __attribute__((vector_size(16)));
typedef int V4i __attribute__((vector_size(16)));
inline V4 splat(float x) { return V4{x, x, x, x}; }
inline V4 load(const float* p) {
  V4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
#if defined(__clang__)
inline V4 vmin(V4 a, V4 b) { return __builtin_elementwise_min(a, b); }
inline V4 vmax(V4 a, V4 b) { return __builtin_elementwise_max(a, b); }
#else
inline V4 vmin(V4 a, V4 b) { return a < b ? a : b; }
inline V4 vmax(V4 a, V4 b) { return a > b ? a : b; }
#endif

// lpnt = mat' * (pnt - pos), lvec = mat' * vec (as engine_ray.c's ray_map).
inline void ray_map(const double* pos, const double* mat, const double* pnt, const double* vec, double* lpnt,
                    double* lvec) {
  const double dif[3] = {pnt[0] - pos[0], pnt[1] - pos[1], pnt[2] - pos[2]};
  lpnt[0] = mat[0] * dif[0] + mat[3] * dif[1] + mat[6] * dif[2];
  lpnt[1] = mat[1] * dif[0] + mat[4] * dif[1] + mat[7] * dif[2];
  lpnt[2] = mat[2] * dif[0] + mat[5] * dif[1] + mat[8] * dif[2];
  lvec[0] = mat[0] * vec[0] + mat[3] * vec[1] + mat[6] * vec[2];
  lvec[1] = mat[1] * vec[0] + mat[4] * vec[1] + mat[7] * vec[2];
  lvec[2] = mat[2] * vec[0] + mat[5] * vec[1] + mat[8] * vec[2];
}

// a*x^2 + 2*b*x + c = 0: the smallest non-negative root, or -1.
inline double ray_quad(double a, double b, double c, double* x) {
  double det = b * b - a * c;
  if (det < mjMINVAL) {
    x[0] = -1;
    x[1] = -1;
    return -1;
  }
  det = std::sqrt(det);
  x[0] = (-b - det) / a;
  x[1] = (-b + det) / a;
  if (x[0] >= 0) return x[0];
  if (x[1] >= 0) return x[1];
  return -1;
}

inline double ray_plane(const double* pos, const double* mat, const double* size, const double* pnt,
                        const double* vec) {
  // ray_map's terms, the normal component first: half of all rays leave here.
  const double lvec2 = mat[2] * vec[0] + mat[5] * vec[1] + mat[8] * vec[2];
  if (lvec2 > -mjMINVAL) return -1;  // not towards the front face
  const double dif[3] = {pnt[0] - pos[0], pnt[1] - pos[1], pnt[2] - pos[2]};
  const double lpnt2 = mat[2] * dif[0] + mat[5] * dif[1] + mat[8] * dif[2];
  const double x = -lpnt2 / lvec2;
  if (x < 0) return -1;
  const double lpnt0 = mat[0] * dif[0] + mat[3] * dif[1] + mat[6] * dif[2];
  const double lpnt1 = mat[1] * dif[0] + mat[4] * dif[1] + mat[7] * dif[2];
  const double lvec0 = mat[0] * vec[0] + mat[3] * vec[1] + mat[6] * vec[2];
  const double lvec1 = mat[1] * vec[0] + mat[4] * vec[1] + mat[7] * vec[2];
  const double p0 = lpnt0 + x * lvec0;
  const double p1 = lpnt1 + x * lvec1;
  if ((size[0] <= 0 || std::fabs(p0) <= size[0]) && (size[1] <= 0 || std::fabs(p1) <= size[1])) return x;
  return -1;
}

inline double ray_sphere(const double* pos, double dist_sqr, const double* pnt, const double* vec) {
  const double dif[3] = {pnt[0] - pos[0], pnt[1] - pos[1], pnt[2] - pos[2]};
  const double a = vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2];
  const double b = vec[0] * dif[0] + vec[1] * dif[1] + vec[2] * dif[2];
  const double c = dif[0] * dif[0] + dif[1] * dif[1] + dif[2] * dif[2] - dist_sqr;
  double xx[2];
  return ray_quad(a, b, c, xx);
}

inline double ray_capsule(const double* pos, const double* mat, const double* size, const double* pnt,
                          const double* vec) {
  const double ssz = size[0] + size[1];
  if (ray_sphere(pos, ssz * ssz, pnt, vec) < 0) return -1;
  double lpnt[3], lvec[3];
  ray_map(pos, mat, pnt, vec, lpnt, lvec);
  double x = -1, sol, xx[2];
  double a = lvec[0] * lvec[0] + lvec[1] * lvec[1];
  double b = lvec[0] * lpnt[0] + lvec[1] * lpnt[1];
  double c = lpnt[0] * lpnt[0] + lpnt[1] * lpnt[1] - size[0] * size[0];
  sol = ray_quad(a, b, c, xx);
  if (sol >= 0 && std::fabs(lpnt[2] + sol * lvec[2]) <= size[1]) {
    if (x < 0 || sol < x) x = sol;
  }
  double ldif[3] = {lpnt[0], lpnt[1], lpnt[2] - size[1]};
  a = lvec[0] * lvec[0] + lvec[1] * lvec[1] + lvec[2] * lvec[2];
  b = lvec[0] * ldif[0] + lvec[1] * ldif[1] + lvec[2] * ldif[2];
  c = ldif[0] * ldif[0] + ldif[1] * ldif[1] + ldif[2] * ldif[2] - size[0] * size[0];
  ray_quad(a, b, c, xx);
  for (int i = 0; i < 2; i++) {
    if (xx[i] >= 0 && lpnt[2] + xx[i] * lvec[2] >= size[1]) {
      if (x < 0 || xx[i] < x) x = xx[i];
    }
  }
  ldif[2] = lpnt[2] + size[1];
  b = lvec[0] * ldif[0] + lvec[1] * ldif[1] + lvec[2] * ldif[2];
  c = ldif[0] * ldif[0] + ldif[1] * ldif[1] + ldif[2] * ldif[2] - size[0] * size[0];
  ray_quad(a, b, c, xx);
  for (int i = 0; i < 2; i++) {
    if (xx[i] >= 0 && lpnt[2] + xx[i] * lvec[2] <= -size[1]) {
      if (x < 0 || xx[i] < x) x = xx[i];
    }
  }
  return x;
}

inline double ray_ellipsoid(const double* pos, const double* mat, const double* size, const double* pnt,
                            const double* vec) {
  double lpnt[3], lvec[3];
  ray_map(pos, mat, pnt, vec, lpnt, lvec);
  const double s[3] = {1 / (size[0] * size[0]), 1 / (size[1] * size[1]), 1 / (size[2] * size[2])};
  const double a = s[0] * lvec[0] * lvec[0] + s[1] * lvec[1] * lvec[1] + s[2] * lvec[2] * lvec[2];
  const double b = s[0] * lvec[0] * lpnt[0] + s[1] * lvec[1] * lpnt[1] + s[2] * lvec[2] * lpnt[2];
  const double c = s[0] * lpnt[0] * lpnt[0] + s[1] * lpnt[1] * lpnt[1] + s[2] * lpnt[2] * lpnt[2] - 1;
  double xx[2];
  return ray_quad(a, b, c, xx);
}

inline double ray_cylinder(const double* pos, const double* mat, const double* size, const double* pnt,
                           const double* vec) {
  const double ssz = size[0] * size[0] + size[1] * size[1];
  if (ray_sphere(pos, ssz, pnt, vec) < 0) return -1;
  double lpnt[3], lvec[3];
  ray_map(pos, mat, pnt, vec, lpnt, lvec);
  double x = -1, sol;
  if (std::fabs(lvec[2]) > mjMINVAL) {
    for (int side = -1; side <= 1; side += 2) {
      sol = (side * size[1] - lpnt[2]) / lvec[2];
      if (sol >= 0) {
        const double p0 = lpnt[0] + sol * lvec[0];
        const double p1 = lpnt[1] + sol * lvec[1];
        if (p0 * p0 + p1 * p1 <= size[0] * size[0]) {
          if (x < 0 || sol < x) x = sol;
        }
      }
    }
  }
  const double a = lvec[0] * lvec[0] + lvec[1] * lvec[1];
  const double b = lvec[0] * lpnt[0] + lvec[1] * lpnt[1];
  const double c = lpnt[0] * lpnt[0] + lpnt[1] * lpnt[1] - size[0] * size[0];
  double xx[2];
  sol = ray_quad(a, b, c, xx);
  if (sol >= 0 && std::fabs(lpnt[2] + sol * lvec[2]) <= size[1]) {
    if (x < 0 || sol < x) x = sol;
  }
  return x;
}

inline double ray_box(const double* pos, const double* mat, const double* size, const double* pnt, const double* vec) {
  static constexpr int iface[3][2] = {{1, 2}, {0, 2}, {0, 1}};
  double lpnt[3], lvec[3];
  ray_map(pos, mat, pnt, vec, lpnt, lvec);
  double x = -1, sol;
  for (int i = 0; i < 3; i++) {
    if (std::fabs(lvec[i]) > mjMINVAL) {
      for (int side = -1; side <= 1; side += 2) {
        sol = (side * size[i] - lpnt[i]) / lvec[i];
        if (sol >= 0) {
          const double p0 = lpnt[iface[i][0]] + sol * lvec[iface[i][0]];
          const double p1 = lpnt[iface[i][1]] + sol * lvec[iface[i][1]];
          if (std::fabs(p0) <= size[iface[i][0]] && std::fabs(p1) <= size[iface[i][1]]) {
            if (x < 0 || sol < x) x = sol;
          }
        }
      }
    }
  }
  // MuJoCo tests the bounding sphere first; the result only differs when a face was accepted.
  if (x >= 0) {
    const double ssz = size[0] * size[0] + size[1] * size[1] + size[2] * size[2];
    if (ray_sphere(pos, ssz, pnt, vec) < 0) return -1;
  }
  return x;
}

// Visible as mj_ray sees it with geomgroup=NULL, flg_static=1 (engine_ray.c's ray_eliminate).
bool visible(const mjModel* m, int g) {
  const int mat = m->geom_matid[g];
  if (mat < 0 && m->geom_rgba[4 * g + 3] == 0) return false;
  if (mat >= 0 && m->mat_rgba[4 * mat + 3] == 0) return false;
  return true;
}

bool in_subtree(const mjModel* m, int body, int root) {
  if (root < 0) return false;
  for (int b = body;; b = m->body_parentid[b]) {
    if (b == root) return true;
    if (b == 0) return false;
  }
}

}  // namespace

RayCaster::RayCaster(const mjModel* model, int exclude_body_tree_root) : m_(model) {
  if (!model) throw std::invalid_argument("RayCaster: null model");
  if (exclude_body_tree_root >= model->nbody) throw std::invalid_argument("RayCaster: bad body id");
  for (int g = 0; g < model->ngeom; ++g) {
    if (!visible(model, g) || in_subtree(model, model->geom_bodyid[g], exclude_body_tree_root)) continue;
    ids_.push_back(g);
  }
}

void RayCaster::update(const mjData* data) {
  d_ = data;
  finite_.clear();
  planes_.clear();
  box_.clear();
  for (int id : ids_) {
    Geom g{};
    g.id = id;
    g.type = m_->geom_type[id];
    std::copy_n(data->geom_xpos + 3 * id, 3, g.pos);
    std::copy_n(data->geom_xmat + 9 * id, 9, g.mat);
    std::copy_n(m_->geom_size + 3 * id, 3, g.size);
    if (g.type == mjGEOM_PLANE) {
      planes_.push_back(g);
      continue;
    }
    // Local box: centre c, half extents h.
    double c[3] = {0, 0, 0}, h[3];
    const double* s = g.size;
    switch (g.type) {
      case mjGEOM_SPHERE:
        h[0] = h[1] = h[2] = s[0];
        break;
      case mjGEOM_CAPSULE:
        h[0] = h[1] = s[0];
        h[2] = s[0] + s[1];
        break;
      case mjGEOM_CYLINDER:
        h[0] = h[1] = s[0];
        h[2] = s[1];
        break;
      case mjGEOM_ELLIPSOID:
      case mjGEOM_BOX:
        h[0] = s[0];
        h[1] = s[1];
        h[2] = s[2];
        break;
      case mjGEOM_HFIELD: {
        const double* hs = m_->hfield_size + 4 * m_->geom_dataid[id];
        h[0] = hs[0];
        h[1] = hs[1];
        h[2] = 0.5 * (hs[2] + hs[3]);
        c[2] = 0.5 * (hs[2] - hs[3]);
        break;
      }
      default:
        h[0] = h[1] = h[2] = m_->geom_rbound[id];
        break;  // meshes: the bounding sphere
    }
    finite_.push_back(g);
    for (int i = 0; i < 3; ++i) {
      const double ci = g.pos[i] + g.mat[3 * i] * c[0] + g.mat[3 * i + 1] * c[1] + g.mat[3 * i + 2] * c[2];
      const double hi =
          std::fabs(g.mat[3 * i]) * h[0] + std::fabs(g.mat[3 * i + 1]) * h[1] + std::fabs(g.mat[3 * i + 2]) * h[2];
      const double pad = 1e-7 + 1e-9 * (std::fabs(ci) + hi);  // conservative: never cull a hit
      box_.push_back(ci - hi - pad);
    }
    for (int i = 0; i < 3; ++i) {
      const double ci = g.pos[i] + g.mat[3 * i] * c[0] + g.mat[3 * i + 1] * c[1] + g.mat[3 * i + 2] * c[2];
      const double hi =
          std::fabs(g.mat[3 * i]) * h[0] + std::fabs(g.mat[3 * i + 1]) * h[1] + std::fabs(g.mat[3 * i + 2]) * h[2];
      const double pad = 1e-7 + 1e-9 * (std::fabs(ci) + hi);
      box_.push_back(ci + hi + pad);
    }
  }
  order_.resize(finite_.size());
  for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
  nodes_.clear();
  if (!finite_.empty()) {
    nodes_.reserve(2 * finite_.size());
    nodes_.push_back(Node{});
    build(0, 0, static_cast<int>(finite_.size()));
  }
  // The boxes again in float, padded outwards past float's rounding of them and of ray origins
  // (1e-5 m + 1e-6 relative), plus 4 spare entries so 4-wide loads stay in bounds.
  const std::size_t n = order_.size();
  leaf_.resize(n);
  for (int k = 0; k < 6; ++k) soa_[k].assign(n + 4, 0.0f);
  for (std::size_t j = 0; j < n; ++j) {
    leaf_[j] = finite_[static_cast<std::size_t>(order_[j])];
    for (int k = 0; k < 6; ++k) {
      const double v = box_[6 * static_cast<std::size_t>(order_[j]) + k];
      const double pad = 1e-5 + 1e-6 * std::fabs(v);
      soa_[k][j] = static_cast<float>(k < 3 ? v - pad : v + pad);
    }
  }
}

void RayCaster::build(int index, int begin, int end) {
  Node n{};
  double clo[3] = {kInf, kInf, kInf}, chi[3] = {-kInf, -kInf, -kInf};
  for (int i = 0; i < 3; ++i) {
    n.lo[i] = kInf;
    n.hi[i] = -kInf;
  }
  for (int k = begin; k < end; ++k) {
    const double* b = &box_[6 * static_cast<std::size_t>(order_[k])];
    for (int i = 0; i < 3; ++i) {
      n.lo[i] = std::min(n.lo[i], b[i]);
      n.hi[i] = std::max(n.hi[i], b[3 + i]);
      const double centre = 0.5 * (b[i] + b[3 + i]);
      clo[i] = std::min(clo[i], centre);
      chi[i] = std::max(chi[i], centre);
    }
  }
  if (end - begin <= kLeafMax) {
    n.left = -1;
    n.first = begin;
    n.count = end - begin;
    nodes_[index] = n;
    return;
  }
  int axis = 0;
  for (int i = 1; i < 3; ++i) {
    if (chi[i] - clo[i] > chi[axis] - clo[axis]) axis = i;
  }
  const int mid = (begin + end) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end, [&](int a, int b) {
    const std::size_t ia = 6 * static_cast<std::size_t>(a), ib = 6 * static_cast<std::size_t>(b);
    return box_[ia + axis] + box_[ia + 3 + axis] < box_[ib + axis] + box_[ib + 3 + axis];
  });
  const int left = static_cast<int>(nodes_.size());
  nodes_.push_back(Node{});
  nodes_.push_back(Node{});
  n.left = left;
  nodes_[index] = n;
  build(left, begin, mid);
  build(left + 1, mid, end);
}

double RayCaster::hit_geom(const Geom& g, const double pnt[3], const double vec[3]) const {
  switch (g.type) {
    case mjGEOM_PLANE:
      return ray_plane(g.pos, g.mat, g.size, pnt, vec);
    case mjGEOM_SPHERE:
      return ray_sphere(g.pos, g.size[0] * g.size[0], pnt, vec);
    case mjGEOM_CAPSULE:
      return ray_capsule(g.pos, g.mat, g.size, pnt, vec);
    case mjGEOM_ELLIPSOID:
      return ray_ellipsoid(g.pos, g.mat, g.size, pnt, vec);
    case mjGEOM_CYLINDER:
      return ray_cylinder(g.pos, g.mat, g.size, pnt, vec);
    case mjGEOM_BOX:
      return ray_box(g.pos, g.mat, g.size, pnt, vec);
    case mjGEOM_HFIELD:
      return mj_rayHfield(m_, d_, g.id, pnt, vec);
    case mjGEOM_MESH:
      return mj_rayMesh(m_, d_, g.id, pnt, vec);
    default:
      return -1;
  }
}

double RayCaster::cast(const double pnt[3], const double vec[3], int* geomid) const {
  double best = kInf;
  int best_id = -1;
  if (!d_ || vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2] < mjMINVAL * mjMINVAL) {
    if (geomid) *geomid = -1;
    return -1;
  }
  // mj_ray keeps the first geom (lowest id) among equal distances.
  auto consider = [&](double x, int id) {
    if (x >= 0 && (x < best || (x == best && id < best_id))) {
      best = x;
      best_id = id;
    }
  };
  for (const Geom& g : planes_) consider(hit_geom(g, pnt, vec), g.id);
  if (!nodes_.empty()) {
    double inv[3];
    float finv[3];
    for (int i = 0; i < 3; ++i) {
      inv[i] = vec[i] != 0 ? 1.0 / vec[i] : 1e300;
      finv[i] = static_cast<float>(std::max(-1e30, std::min(1e30, inv[i])));
    }
    // Entry distance into a node's box, or +inf when missed (or beyond the best hit).
    auto enter = [&](const Node& n) {
      double t0 = 0, t1 = best;
      for (int i = 0; i < 3; ++i) {
        const double a = (n.lo[i] - pnt[i]) * inv[i];
        const double b = (n.hi[i] - pnt[i]) * inv[i];
        t0 = std::max(t0, std::min(a, b));
        t1 = std::min(t1, std::max(a, b));
      }
      return t0 <= t1 ? t0 : kInf;
    };
    struct Entry {
      int node;
      double t;
    };
    Entry stack[128];
    int top = 0;
    const double t_root = enter(nodes_[0]);
    if (t_root < kInf) stack[top++] = {0, t_root};
    while (top > 0) {
      const Entry e = stack[--top];
      if (e.t > best) continue;
      const Node& n = nodes_[e.node];
      if (n.left < 0) {
        // Every box of the leaf at once, branch-free; then the hits nearest first.
        int cand[kLeafMax];
        float tc[kLeafMax];
        int nc = 0;
        const float* lx = soa_[0].data();
        const float* ly = soa_[1].data();
        const float* lz = soa_[2].data();
        const float* hx = soa_[3].data();
        const float* hy = soa_[4].data();
        const float* hz = soa_[5].data();
        const V4 px = splat(static_cast<float>(pnt[0])), py = splat(static_cast<float>(pnt[1])),
                 pz = splat(static_cast<float>(pnt[2]));
        const V4 ix = splat(finv[0]), iy = splat(finv[1]), iz = splat(finv[2]);
        const V4 zero = splat(0.0f);
        const V4 bst = splat(best < 1e30 ? static_cast<float>(best * (1 + 1e-4) + 1e-4) : kInfF);
        const int end = n.first + n.count;
        for (int k = n.first; k < end; k += 4) {
          const V4 ax = (load(lx + k) - px) * ix, bx = (load(hx + k) - px) * ix;
          const V4 ay = (load(ly + k) - py) * iy, by = (load(hy + k) - py) * iy;
          const V4 az = (load(lz + k) - pz) * iz, bz = (load(hz + k) - pz) * iz;
          const V4 t0 = vmax(vmax(zero, vmin(ax, bx)), vmax(vmin(ay, by), vmin(az, bz)));
          const V4 t1 = vmin(vmin(bst, vmax(ax, bx)), vmin(vmax(ay, by), vmax(az, bz)));
          const V4i hit = t0 <= t1;
          const int lanes = std::min(4, end - k);
          for (int j = 0; j < lanes; ++j) {
            cand[nc] = k + j;
            tc[nc] = t0[j];
            nc += hit[j] != 0;
          }
        }
        for (int a = 1; a < nc; ++a) {  // insertion sort by entry distance
          const int ck = cand[a];
          const float ct = tc[a];
          int b = a - 1;
          for (; b >= 0 && tc[b] > ct; --b) {
            cand[b + 1] = cand[b];
            tc[b + 1] = tc[b];
          }
          cand[b + 1] = ck;
          tc[b + 1] = ct;
        }
        // tc is a float lower bound of the entry into a padded box: prune with slack.
        for (int a = 0; a < nc && tc[a] <= best * (1 + 1e-4) + 1e-4; ++a) {
          const Geom& g = leaf_[static_cast<std::size_t>(cand[a])];
          consider(hit_geom(g, pnt, vec), g.id);
        }
        continue;
      }
      const double ta = enter(nodes_[n.left]);
      const double tb = enter(nodes_[n.left + 1]);
      // Push the farther first so the nearer is popped first.
      if (ta <= tb) {
        if (tb < kInf) stack[top++] = {n.left + 1, tb};
        if (ta < kInf) stack[top++] = {n.left, ta};
      } else {
        if (ta < kInf) stack[top++] = {n.left, ta};
        if (tb < kInf) stack[top++] = {n.left + 1, tb};
      }
    }
  }
  if (geomid) *geomid = best_id;
  return best_id < 0 ? -1 : best;
}

void RayCaster::cast_batch(const double* pnts, const double* vecs, int n, double* dist, int* geomid) const {
  for (int i = 0; i < n; ++i) dist[i] = cast(pnts + 3 * i, vecs + 3 * i, geomid ? geomid + i : nullptr);
}

void RayCaster::cast_batch_from(const double pnt[3], const double* vecs, int n, double* dist, int* geomid) const {
  for (int i = 0; i < n; ++i) dist[i] = cast(pnt, vecs + 3 * i, geomid ? geomid + i : nullptr);
}

}  // namespace scenebot::sim
