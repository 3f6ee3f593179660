// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/auto_weights.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <thread>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include "skinkit/error.hpp"
#include "skinkit/parallel.hpp"

namespace skinkit {
namespace {

using Vec3 = std::array<double, 3>;

inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

// Closest point to p on the segment a-b.
Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = sub(b, a);
  const double len2 = dot(ab, ab);
  double t = len2 > 0 ? dot(sub(p, a), ab) / len2 : 0.0;
  t = std::min(1.0, std::max(0.0, t));
  return add(a, scale(ab, t));
}

// Every bone's segment in SoA form, for the squared distances of one point to
// all of them in one vectorized pass (a reciprocal instead of a division, so
// within `slack` of closest_on_segment's, not bitwise equal). Used only to
// skip the bones that cannot be nearest before the exact evaluation: what
// the exact one would choose among all bones it chooses among the rest.
struct Segments {
  typedef double v2d __attribute__((vector_size(16)));
  std::vector<v2d> ax, ay, az, ux, uy, uz, inv;  // two bones a vector; the pad a far point
  double slack = 0.0;                            // bound on |approximate - exact| distance

  Segments(const std::vector<Vec3>& heads, const std::vector<Vec3>& tails, double extent) {
    const size_t pairs = (heads.size() + 1) / 2;
    for (auto* c : {&ax, &ay, &az, &ux, &uy, &uz, &inv}) c->assign(pairs, v2d{0, 0});
    double r = extent;
    for (size_t b = 0; b < 2 * pairs; ++b) {
      const bool real = b < heads.size();
      // The pad: a point at the far end of the double range's comfortable
      // part, never a candidate.
      const Vec3 a = real ? heads[b] : Vec3{1e150, 1e150, 1e150};
      const Vec3 u = real ? sub(tails[b], heads[b]) : Vec3{0, 0, 0};
      const double len2 = dot(u, u);
      const double values[7] = {a[0], a[1], a[2], u[0], u[1], u[2], len2 > 0 ? 1.0 / len2 : 0.0};
      std::vector<v2d>* fields[7] = {&ax, &ay, &az, &ux, &uy, &uz, &inv};
      for (int f = 0; f < 7; ++f) (*fields[f])[b / 2][b % 2] = values[f];
      if (real)
        for (int c = 0; c < 3; ++c) r = std::max({r, std::abs(a[c]), std::abs(tails[b][c])});
    }
    // Rounding differs by a few ulps of the coordinates' size: 1e4 times that.
    slack = 1e-12 * r;
  }

  // d2[b] for every bone (and the pad's, huge).
  void distances2(const Vec3& p, double* d2) const {
    const v2d zero{0, 0}, one{1, 1};
    const v2d px{p[0], p[0]}, py{p[1], p[1]}, pz{p[2], p[2]};
    for (size_t i = 0; i < ax.size(); ++i) {
      const v2d dx = px - ax[i], dy = py - ay[i], dz = pz - az[i];
      v2d t = (dx * ux[i] + dy * uy[i] + dz * uz[i]) * inv[i];
      t = t > zero ? t : zero;
      t = t < one ? t : one;
      const v2d ex = dx - ux[i] * t, ey = dy - uy[i] * t, ez = dz - uz[i] * t;
      const v2d r = ex * ex + ey * ey + ez * ez;
      __builtin_memcpy(d2 + 2 * i, &r, sizeof r);
    }
  }
};

// Hash grid over points, for welding and nearest-point queries. Cells are
// counted from `origin`, the corner of the mesh's bounding box: from the
// coordinates' own origin, a small mesh far from it (or a single point,
// whose cell is 2e-6 wide) has cell numbers past the range of int64.
struct Grid {
  double cell;
  Vec3 origin;
  std::unordered_map<int64_t, std::vector<int32_t>> cells;
  static int64_t key(int64_t x, int64_t y, int64_t z) {
    // Unsigned: the products wrap, as a hash may.
    return static_cast<int64_t>((static_cast<uint64_t>(x) * 73856093ULL) ^
                                (static_cast<uint64_t>(y) * 19349663ULL) ^
                                (static_cast<uint64_t>(z) * 83492791ULL));
  }
  std::array<int64_t, 3> coord(const Vec3& p) const {
    return {static_cast<int64_t>(std::floor((p[0] - origin[0]) / cell)),
            static_cast<int64_t>(std::floor((p[1] - origin[1]) / cell)),
            static_cast<int64_t>(std::floor((p[2] - origin[2]) / cell))};
  }
  void insert(const Vec3& p, int32_t i) {
    const auto c = coord(p);
    cells[key(c[0], c[1], c[2])].push_back(i);
  }
};

// 21 bits spread to every third bit of 63 (a Morton code's axis).
uint64_t spread_bits(uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

// The points sorted by their Morton codes (21 bits an axis of their bounding
// box): (code, index) pairs, nearby points nearby in the order.
std::vector<std::pair<uint64_t, int32_t>> morton_sorted(const std::vector<Vec3>& points) {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const Vec3& c : points)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], c[k]);
      hi[k] = std::max(hi[k], c[k]);
    }
  std::vector<std::pair<uint64_t, int32_t>> keyed(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    uint64_t code = 0;
    for (int k = 0; k < 3; ++k) {
      const double span = hi[k] - lo[k];
      const double f = span > 0 ? (points[i][k] - lo[k]) / span : 0.0;
      code |= spread_bits(static_cast<uint64_t>(std::min(1.0, std::max(0.0, f)) * 2097151.0)) << k;
    }
    keyed[i] = {code, static_cast<int32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  return keyed;
}

// A bounding volume hierarchy over triangles for segment queries. Each node
// holds its two children's boxes (float, rounded outwards, so a box test
// never rejects what the double box would accept: the triangles tested are a
// superset, the triangle test is the same double one), 64 bytes: one cache
// line a node, both children tested before descending. The triangles are
// stored in the tree's order with their edges (a, b - a, c - a) in double.
struct Bvh {
  struct Child {
    float lo[3], hi[3];
    int32_t index = -1;  // count > 0: first triangle of a leaf; else the node
    int32_t count = 0;
  };
  struct Node {
    Child c[2];
  };
  struct Tri {
    Vec3 a, e1, e2;
    int32_t v[3];
    int32_t piece = 0;  // the connected piece of the mesh (set by orient)
  };
  std::vector<Node> nodes;
  std::vector<Tri> ordered;
  Child root;
  std::vector<int32_t> order;
  std::vector<Vec3> centroids;
  std::vector<uint64_t> codes;  // Morton codes, in `order`
  std::vector<std::array<Vec3, 2>> boxes;  // per triangle, in double
  const std::vector<Vec3>* p = nullptr;
  const std::vector<std::array<int32_t, 3>>* tris = nullptr;

  static float down(double x) {
    float f = static_cast<float>(x);
    return static_cast<double>(f) > x ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
  }
  static float up(double x) {
    float f = static_cast<float>(x);
    return static_cast<double>(f) < x ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
  }

  void build(const std::vector<Vec3>& positions, const std::vector<std::array<int32_t, 3>>& t) {
    p = &positions;
    tris = &t;
    order.resize(t.size());
    std::iota(order.begin(), order.end(), 0);
    centroids.resize(t.size());
    boxes.resize(t.size());
    for (size_t i = 0; i < t.size(); ++i) {
      const Vec3 &a = positions[t[i][0]], &b = positions[t[i][1]], &c = positions[t[i][2]];
      centroids[i] = scale(add(add(a, b), c), 1.0 / 3.0);
      for (int k = 0; k < 3; ++k) {
        boxes[i][0][k] = std::min({a[k], b[k], c[k]});
        boxes[i][1][k] = std::max({a[k], b[k], c[k]});
      }
    }
    // Triangles in Morton order of their centroids.
    {
      const auto keyed = morton_sorted(centroids);
      codes.resize(t.size());
      for (size_t i = 0; i < t.size(); ++i) {
        codes[i] = keyed[i].first;
        order[i] = keyed[i].second;
      }
    }
    nodes.clear();
    nodes.reserve(t.size() + 1);
    if (!t.empty()) root = build_node(0, static_cast<int32_t>(t.size()));
    codes.clear();
    codes.shrink_to_fit();
    ordered.resize(t.size());
    for (size_t i = 0; i < t.size(); ++i) {
      const auto& tr = t[order[i]];
      const Vec3& a = positions[tr[0]];
      ordered[i] = {a, sub(positions[tr[1]], a), sub(positions[tr[2]], a), {tr[0], tr[1], tr[2]}};
    }
    centroids.clear();
    centroids.shrink_to_fit();
    boxes.clear();
    boxes.shrink_to_fit();
  }

  // Builds [first, first + count) of `order`; returns its box and where it is.
  Child build_node(int32_t first, int32_t count) {
    if (count <= 4) {
      Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
      for (int32_t i = first; i < first + count; ++i)
        for (int c = 0; c < 3; ++c) {
          lo[c] = std::min(lo[c], boxes[order[i]][0][c]);
          hi[c] = std::max(hi[c], boxes[order[i]][1][c]);
        }
      Child leaf;
      for (int c = 0; c < 3; ++c) {
        leaf.lo[c] = down(lo[c]);
        leaf.hi[c] = up(hi[c]);
      }
      leaf.index = first;
      leaf.count = count;
      return leaf;
    }
    // Split where the highest bit of the Morton codes changes (an octree
    // cell's halves); identical codes at the middle.
    const uint64_t c0 = codes[first], c1 = codes[first + count - 1];
    int32_t mid = first + count / 2;
    if (c0 != c1) {
      const uint64_t bit = uint64_t(1) << (63 - __builtin_clzll(c0 ^ c1));
      mid = static_cast<int32_t>(
          std::partition_point(codes.begin() + first, codes.begin() + first + count,
                               [&](uint64_t c) { return (c & bit) == 0; }) - codes.begin());
    }
    const int32_t index = static_cast<int32_t>(nodes.size());
    nodes.emplace_back();
    const Child l = build_node(first, mid - first);
    const Child r = build_node(mid, first + count - mid);
    nodes[index].c[0] = l;
    nodes[index].c[1] = r;
    Child inner;
    for (int c = 0; c < 3; ++c) {
      inner.lo[c] = std::min(l.lo[c], r.lo[c]);
      inner.hi[c] = std::max(l.hi[c], r.hi[c]);
    }
    inner.index = index;
    inner.count = 0;
    return inner;
  }

  // Slab test of the segment o + t d, t in [0, 1], with inv = 1 / d per axis
  // (infinite where d is zero: that axis then tests o alone).
  static bool segment_box(const Vec3& o, const Vec3& inv, const float* lo, const float* hi) {
    double t0 = 0.0, t1 = 1.0;
    for (int c = 0; c < 3; ++c) {
      if (std::isinf(inv[c])) {
        if (o[c] < lo[c] || o[c] > hi[c]) return false;
        continue;
      }
      double a = (double(lo[c]) - o[c]) * inv[c], b = (double(hi[c]) - o[c]) * inv[c];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
      if (t0 > t1) return false;
    }
    return true;
  }
  // The same when no inv is infinite (almost every segment), without
  // branches: the same bounds, tested once at the end.
  static bool segment_box_finite(const Vec3& o, const Vec3& inv, const float* lo, const float* hi) {
    double t0 = 0.0, t1 = 1.0;
    for (int c = 0; c < 3; ++c) {
      const double a = (double(lo[c]) - o[c]) * inv[c], b = (double(hi[c]) - o[c]) * inv[c];
      t0 = std::max(t0, std::min(a, b));
      t1 = std::min(t1, std::max(a, b));
    }
    return t0 <= t1;
  }

  // Winds every triangle as its outward normal (reversed[t]: triangle t of
  // the input is wound inwards) and records its piece of the mesh, so that a
  // crossing's side and piece are known: a segment entering the volume
  // crosses a triangle against its normal.
  void orient(const std::vector<int8_t>& reversed, const std::vector<int32_t>& component) {
    for (size_t i = 0; i < ordered.size(); ++i) {
      Tri& tr = ordered[i];
      if (reversed[order[i]]) {
        std::swap(tr.e1, tr.e2);
        std::swap(tr.v[1], tr.v[2]);
      }
      tr.piece = component[tr.v[0]];
    }
  }

  // Calls stop(tri, entering) for each triangle that the segment o + t d,
  // t in (tmin, tmax), crosses and that does not use vertex `skip`
  // (entering: the segment runs against the triangle's normal), until stop
  // returns true; returns whether it did.
  template <class Stop>
  bool crossings(const Vec3& o, const Vec3& d, double tmin, double tmax, int32_t skip,
                 Stop&& stop) const {
    if (ordered.empty()) return false;
    Vec3 inv;
    for (int c = 0; c < 3; ++c)
      inv[c] = std::abs(d[c]) < 1e-300 ? std::numeric_limits<double>::infinity() : 1.0 / d[c];
    const bool finite = !std::isinf(inv[0]) && !std::isinf(inv[1]) && !std::isinf(inv[2]);
    auto box = [&](const float* lo, const float* hi) {
      return finite ? segment_box_finite(o, inv, lo, hi) : segment_box(o, inv, lo, hi);
    };
    auto leaf_hit = [&](const Child& leaf) {
      for (int32_t i = leaf.index; i < leaf.index + leaf.count; ++i) {
        const Tri& tr = ordered[i];
        if (tr.v[0] == skip || tr.v[1] == skip || tr.v[2] == skip) continue;
        bool entering;
        if (hits(o, d, tr, tmin, tmax, &entering) && stop(tr, entering)) return true;
      }
      return false;
    };
    if (!box(root.lo, root.hi)) return false;
    if (root.count > 0) return leaf_hit(root);
    int32_t stack[128];
    int32_t top = 0;
    stack[top++] = root.index;
    while (top) {
      const Node& n = nodes[stack[--top]];
      for (const Child& c : n.c) {
        if (!box(c.lo, c.hi)) continue;
        if (c.count > 0) {
          if (leaf_hit(c)) return true;
        } else if (top < 128) {
          stack[top++] = c.index;
        }
      }
    }
    return false;
  }

  static bool hits(const Vec3& o, const Vec3& d, const Tri& tr, double tmin, double tmax,
                   bool* entering) {
    // Moller-Trumbore. det = -d . (e1 x e2): positive where the segment runs
    // against the triangle's normal.
    const Vec3& a = tr.a;
    const Vec3 &e1 = tr.e1, &e2 = tr.e2;
    const Vec3 h = cross(d, e2);
    const double det = dot(e1, h);
    if (std::abs(det) < 1e-30) return false;
    const double inv = 1.0 / det;
    const Vec3 s = sub(o, a);
    const double u = dot(s, h) * inv;
    if (u < 0.0 || u > 1.0) return false;
    const Vec3 q = cross(s, e1);
    const double v = dot(d, q) * inv;
    if (v < 0.0 || u + v > 1.0) return false;
    const double t = dot(e2, q) * inv;
    *entering = det > 0;
    return t > tmin && t < tmax;
  }
};

// Vertex normals from triangles whose winding is first made consistent across
// each edge shared by two of them (a breadth-first walk per connected piece),
// then per piece turned to face away from the bones (most of the surface has
// its nearest bone inside): so a mesh with flipped or mixed-up faces gets the
// normals of its shape, not of its winding.
std::vector<Vec3> oriented_normals(const std::vector<Vec3>& p,
                                   const std::vector<std::array<int32_t, 3>>& tris,
                                   const std::vector<int32_t>& component, int32_t components,
                                   const std::vector<Vec3>& to_bone,
                                   std::vector<int8_t>* reversed) {
  const size_t nt = tris.size();
  struct Half {
    int64_t key;
    int32_t tri;
    int8_t forward;  // the edge runs from its lower to its higher vertex in this triangle
  };
  // Sorted by (edge, triangle): counted into buckets by the edge's lower
  // vertex (in triangle order), then each small bucket sorted by the higher
  // one, stably (the order std::sort by (key, tri) gives, without its cost).
  std::vector<Half> halves(3 * nt);
  {
    std::vector<int32_t> start(p.size() + 1, 0);
    for (size_t t = 0; t < nt; ++t)
      for (int c = 0; c < 3; ++c) ++start[std::min(tris[t][c], tris[t][(c + 1) % 3]) + 1];
    for (size_t v = 0; v < p.size(); ++v) start[v + 1] += start[v];
    std::vector<int32_t> fill(start.begin(), start.end() - 1);
    for (size_t t = 0; t < nt; ++t)
      for (int c = 0; c < 3; ++c) {
        const int32_t a = tris[t][c], b = tris[t][(c + 1) % 3];
        const int64_t lo = std::min(a, b), hi = std::max(a, b);
        halves[fill[lo]++] = {(lo << 32) | hi, static_cast<int32_t>(t), static_cast<int8_t>(a < b)};
      }
    for (size_t v = 0; v < p.size(); ++v)
      for (int32_t i = start[v] + 1; i < start[v + 1]; ++i) {
        const Half x = halves[i];
        int32_t j = i;
        for (; j > start[v] && halves[j - 1].key > x.key; --j) halves[j] = halves[j - 1];
        halves[j] = x;
      }
  }
  // Neighbours across edges (each half linked to the first one of its edge),
  // as (triangle, same direction) lists in one array.
  std::vector<std::array<int32_t, 3>> links;
  links.reserve(3 * nt);
  for (size_t i = 0; i < halves.size();) {
    size_t j = i + 1;
    while (j < halves.size() && halves[j].key == halves[i].key) ++j;
    for (size_t k = i + 1; k < j; ++k) {
      const int32_t same = halves[k].forward == halves[i].forward;
      links.push_back({halves[i].tri, halves[k].tri, same});
      links.push_back({halves[k].tri, halves[i].tri, same});
    }
    i = j;
  }
  std::vector<int32_t> first(nt + 1, 0);
  for (const auto& l : links) ++first[l[0] + 1];
  for (size_t t = 0; t < nt; ++t) first[t + 1] += first[t];
  std::vector<std::pair<int32_t, int8_t>> adjacent(links.size());
  {
    std::vector<int32_t> fill(first.begin(), first.end() - 1);
    for (const auto& l : links) adjacent[fill[l[0]]++] = {l[1], static_cast<int8_t>(l[2])};
  }
  std::vector<int8_t> flip(nt, -1);
  std::vector<int32_t> queue;
  for (size_t seed = 0; seed < nt; ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    queue.assign(1, static_cast<int32_t>(seed));
    for (size_t q = 0; q < queue.size(); ++q) {
      const int32_t t = queue[q];
      for (int32_t a = first[t]; a < first[t + 1]; ++a) {
        const auto [u, same] = adjacent[a];
        if (flip[u] >= 0) continue;
        // Consistent neighbours run a shared edge in opposite directions.
        flip[u] = static_cast<int8_t>(flip[t] ^ same);
        queue.push_back(u);
      }
    }
  }
  std::vector<Vec3> normals(p.size(), Vec3{0, 0, 0});
  for (size_t t = 0; t < nt; ++t) {
    const auto& tr = tris[t];
    Vec3 fn = cross(sub(p[tr[1]], p[tr[0]]), sub(p[tr[2]], p[tr[0]]));  // area-weighted
    if (flip[t]) fn = scale(fn, -1.0);
    for (int c = 0; c < 3; ++c) normals[tr[c]] = add(normals[tr[c]], fn);
  }
  std::vector<double> facing(components, 0.0);
  for (size_t v = 0; v < p.size(); ++v) facing[component[v]] += dot(normals[v], to_bone[v]);
  for (size_t v = 0; v < p.size(); ++v) {
    Vec3& nv = normals[v];
    // to_bone points from the vertex to its nearest bone: inside, against the normal.
    const double len = norm(nv);
    nv = len > 0 ? scale(nv, (facing[component[v]] > 0 ? -1.0 : 1.0) / len) : Vec3{0, 0, 0};
  }
  // Each triangle's winding against its outward normal (the one the vertex
  // normals are summed from).
  reversed->resize(nt);
  for (size_t t = 0; t < nt; ++t)
    (*reversed)[t] = static_cast<int8_t>(flip[t] ^ (facing[component[tris[t][0]]] > 0 ? 1 : 0));
  return normals;
}

struct UnionFind {
  std::vector<int32_t> parent;
  explicit UnionFind(int32_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int32_t find(int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int32_t a, int32_t b) { parent[find(a)] = find(b); }
};

// H = kHeat / d^2 (d: Blender's normal-weighted distance, below). With this
// system's scaling (cotangent weights halved, barycentric vertex areas), 4 is
// the balance of Blender's bone heat (its vertex area is twice the Voronoi
// area and its rows are divided by it). Re-chosen on real characters once the
// Laplacian kept its negative cotangents (benchmarks/auto_weights.py
// --characters and --quality, docs/auto_weights.md, item 4): no value is at
// or below bone heat on every case; 4 has the smallest excess over it (Fox x3
// p99 +0.9%; 6, chosen with the clamped cotangents, +2.2%); 3 is too soft
// (the bend tube 1.5x bone heat's deviation, the Fox's mean above it).
constexpr double kHeat = 4.0;

// Blender's trim of small weights (meshlaplacian.c): below kTrimEnd a
// weight goes, up to kTrimStart it fades in, so tails do not reach far.
constexpr float kTrimStart = 0.05f, kTrimEnd = 0.025f;

void validate(const AutoWeightsDesc& d, const int32_t* out_bones, const float* out_weights) {
  if (d.num_vertices < 0) throw InvalidArgument("positions: negative vertex count");
  if (d.num_triangles < 0) throw InvalidArgument("triangles: negative count");
  if (d.num_bones < 1) throw InvalidArgument("bone_heads: at least one bone is needed");
  if (d.max_influences < 1) throw InvalidArgument("max_influences: must be at least 1");
  if (d.smoothing < 0) throw InvalidArgument("smoothing: must not be negative");
  if (d.num_vertices > 0 && (!d.positions || !out_bones || !out_weights))
    throw InvalidArgument("positions: null pointer");
  if (d.num_triangles > 0 && !d.triangles) throw InvalidArgument("triangles: null pointer");
  if (!d.bone_heads || !d.bone_tails) throw InvalidArgument("bone_heads: null pointer");
  for (int64_t i = 0; i < 3 * int64_t(d.num_vertices); ++i)
    if (!std::isfinite(d.positions[i]))
      throw InvalidArgument("positions: vertex " + std::to_string(i / 3) + " is not finite");
  for (int64_t i = 0; i < 3 * int64_t(d.num_triangles); ++i)
    if (d.triangles[i] < 0 || d.triangles[i] >= d.num_vertices)
      throw InvalidArgument("triangles: triangle " + std::to_string(i / 3) + " refers to vertex " +
                            std::to_string(d.triangles[i]) + ", but there are " +
                            std::to_string(d.num_vertices));
  for (int32_t b = 0; b < d.num_bones; ++b) {
    double len2 = 0;
    for (int c = 0; c < 3; ++c) {
      const float h = d.bone_heads[3 * b + c], t = d.bone_tails[3 * b + c];
      if (!std::isfinite(h) || !std::isfinite(t))
        throw InvalidArgument("bone_heads: bone " + std::to_string(b) + " is not finite");
      len2 += double(t - h) * double(t - h);
    }
    if (!(len2 > 0))
      throw InvalidArgument("bone_tails: bone " + std::to_string(b) +
                            " has zero length (head == tail)");
  }
  if (d.bone_parents) {
    for (int32_t b = 0; b < d.num_bones; ++b) {
      const int32_t parent = d.bone_parents[b];
      if (parent < -1 || parent >= d.num_bones)
        throw InvalidArgument("bone_parents: bone " + std::to_string(b) + " has parent " +
                              std::to_string(parent) + ", not -1 or one of the " +
                              std::to_string(d.num_bones) + " bones");
    }
    // Each bone's chain walked up to a root or to a bone already seen to
    // reach one (so every bone is walked once): meeting the chain being
    // walked is a cycle.
    std::vector<int32_t> seen(d.num_bones, -1);  // the walk that reached it
    std::vector<char> done(d.num_bones, 0);
    for (int32_t b = 0; b < d.num_bones; ++b) {
      int32_t x = b;
      while (x >= 0 && !done[x]) {
        if (seen[x] == b)
          throw InvalidArgument("bone_parents: bone " + std::to_string(x) +
                                " is its own ancestor (a cycle)");
        seen[x] = b;
        x = d.bone_parents[x];
      }
      for (x = b; x >= 0 && !done[x]; x = d.bone_parents[x]) done[x] = 1;
    }
  }
}

// The bones' hierarchy, for pruning: a weight dropped from a vertex goes to
// the kept bone that moves most like the dropped one there. Turning a joint
// (a bone about its head) moves one of two bones and not the other exactly
// when the bone is an ancestor (or itself) of one and not of the other; the
// vertex then moves apart by about its distance to that head. So the cost of
// moving weight from bone a to bone b at vertex p is the sum of p's distances
// to the heads of the bones on the path between them, the common ancestor
// and those above it excluded.
struct Hierarchy {
  std::vector<int32_t> parent, depth;

  Hierarchy() = default;
  // d.bone_parents validated (no cycles).
  explicit Hierarchy(const AutoWeightsDesc& d)
      : parent(d.bone_parents, d.bone_parents + d.num_bones), depth(d.num_bones, -1) {
    std::vector<int32_t> chain;
    for (int32_t b = 0; b < d.num_bones; ++b) {
      // Up to a root or a bone whose depth is known, then down again.
      chain.clear();
      int32_t x = b;
      while (x >= 0 && depth[x] < 0) {
        chain.push_back(x);
        x = parent[x];
      }
      int32_t known = x >= 0 ? depth[x] : -1;
      for (auto it = chain.rbegin(); it != chain.rend(); ++it) depth[*it] = ++known;
    }
  }

  // dist(x): the vertex's distance to bone x's head.
  template <class Dist>
  double cost(int32_t a, int32_t b, Dist&& dist) const {
    double sum = 0;
    while (a != b) {
      // Up from the deeper one (either, at equal depth; in different trees
      // both reach -1 after their roots).
      if (a >= 0 && (b < 0 || depth[a] >= depth[b])) {
        sum += dist(a);
        a = parent[a];
      } else {
        sum += dist(b);
        b = parent[b];
      }
    }
    return sum;
  }
};

// x = L^-T D^-1 L^-1 x for `width` right-hand sides stored row-major (a
// row's entries contiguous), L strictly lower in CSC (columns j: rows
// inner[outer[j] .. outer[j+1])). Each entry of L is applied to the whole
// row, in Eigen's order of operations per column: the same bits as its
// solve. Compiled twice on x86-64: the AVX clone does the same mul and
// sub in 4-wide registers (no FMA, which would round differently), chosen
// at load time where the CPU has AVX (Linux: the loader picks the clone).
// Not under the sanitizers: the clone's resolver runs while the program is
// relocated, before their runtimes start (TSan's build, with Clang, crashed
// at startup). GCC names them __SANITIZE_*__, Clang answers __has_feature.
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define SKINKIT_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SKINKIT_SANITIZED 1
#endif
#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__) && !defined(SKINKIT_SANITIZED)
__attribute__((target_clones("avx", "default")))
#endif
void sweep(int32_t n, int64_t width, const Eigen::Index* outer, const int* inner,
           const double* value, const double* D, double* x) {
  for (int32_t j = 0; j < n; ++j) {  // L y = P b
    const double* xj = &x[static_cast<size_t>(j) * width];
    for (Eigen::Index q = outer[j]; q < outer[j + 1]; ++q) {
      double* xi = &x[static_cast<size_t>(inner[q]) * width];
      const double l = value[q];
      for (int64_t c = 0; c < width; ++c) xi[c] -= xj[c] * l;
    }
  }
  for (int32_t j = 0; j < n; ++j) {  // D z = y
    const double inv = 1.0 / D[j];
    double* xj = &x[static_cast<size_t>(j) * width];
    for (int64_t c = 0; c < width; ++c) xj[c] = inv * xj[c];
  }
  for (int32_t j = n - 1; j >= 0; --j) {  // L^T x = z
    double* xj = &x[static_cast<size_t>(j) * width];
    for (Eigen::Index q = outer[j]; q < outer[j + 1]; ++q) {
      const double* xi = &x[static_cast<size_t>(inner[q]) * width];
      const double l = value[q];
      for (int64_t c = 0; c < width; ++c) xj[c] -= l * xi[c];
    }
  }
}

// Phase times on stderr when SKINKIT_AUTO_WEIGHTS_TIMES is set (profiling).
struct PhaseTimer {
  bool on = std::getenv("SKINKIT_AUTO_WEIGHTS_TIMES") != nullptr;
  std::chrono::steady_clock::time_point last = std::chrono::steady_clock::now();
  void operator()(const char* phase) {
    if (!on) return;
    const auto now = std::chrono::steady_clock::now();
    std::fprintf(stderr, "auto_weights %-14s %.3f s\n", phase,
                 std::chrono::duration<double>(now - last).count());
    last = now;
  }
};

}  // namespace

// Joints off a bone's segment. A bone's tail points at one child at most; its
// other children (legs and spine from the hips, arms and neck from the chest,
// the legs and tail of a quadruped's pelvis) start elsewhere, and the skin
// between the bone and those joints moves with the bone: a child turns about
// its own head. Bone heat's sources are the segments alone, so that skin
// went to the children or to other bones (the Mixamo rigs' pelvis, less than
// a third on their `Hips`, a stub, where the artist gives it 0.8; CesiumMan's
// upper chest 0.15 on its bone against the artist's 0.54). So a bone with two
// or more children also owns, as a source, the segment from its own segment's
// nearest point to each of their heads that is off it (by more than
// min_length, 1e-3 of the mesh's diagonal: not relative to the bone, which
// importers make of any length; Blender 4.5's glTF importer makes the Mixamo
// rigs' Hips 1000 units long, out through the head). A bone with one child
// does not: its segment was placed away from that child on purpose (the
// Fox's root, through the body, which the artist leaves unweighted, would
// take the body's lower half: in a trial the Fox's mean 0.000442 without that
// connector, 0.000511 with it).
void add_connectors(const int32_t* parents, const std::vector<Vec3>& heads,
                    const std::vector<Vec3>& tails, double min_length, std::vector<Vec3>& src_heads,
                    std::vector<Vec3>& src_tails, std::vector<int32_t>& src_bone) {
  const int32_t nb = static_cast<int32_t>(heads.size());
  std::vector<int32_t> children(nb, 0);
  for (int32_t b = 0; b < nb; ++b)
    if (parents[b] >= 0) ++children[parents[b]];
  for (int32_t c = 0; c < nb; ++c) {
    const int32_t q = parents[c];
    if (q < 0 || children[q] < 2) continue;
    const Vec3 a = closest_on_segment(heads[c], heads[q], tails[q]);
    if (norm(sub(heads[c], a)) <= min_length) continue;
    src_heads.push_back(a);
    src_tails.push_back(heads[c]);
    src_bone.push_back(q);
  }
}

AutoWeightsReport compute_auto_weights(const AutoWeightsDesc& d, int32_t* out_bones,
                                       float* out_weights) {
  PhaseTimer mark;
  validate(d, out_bones, out_weights);
  AutoWeightsReport report;
  const int32_t nv = d.num_vertices, nb = d.num_bones, k = d.max_influences;
  if (nv == 0) return report;

  // --- sizes and tolerances relative to the mesh -------------------------------
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (int32_t v = 0; v < nv; ++v)
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], double(d.positions[3 * v + c]));
      hi[c] = std::max(hi[c], double(d.positions[3 * v + c]));
    }
  double diag = norm(sub(hi, lo));
  if (!(diag > 0)) diag = 1.0;  // a single point
  const double weld_eps = 1e-6 * diag;

  // --- weld near-duplicate vertices -------------------------------------------
  // Cells of twice the tolerance, sorted by cell (no hash map: at 60k
  // vertices a map of vectors cost more than the whole heat solve).
  std::vector<int32_t> to_welded(nv);
  std::vector<Vec3> p;  // welded positions
  {
    // Cells four tolerances wide: a vertex looks into a neighbouring cell only
    // on the axes where it lies within the tolerance of the cell's side.
    Grid grid{weld_eps * 4, lo, {}};
    std::vector<std::pair<int64_t, int32_t>> sorted(nv);
    std::vector<std::array<int64_t, 3>> cell(nv);
    parallel_for(nv, 4096, d.threads, [&](int64_t begin, int64_t end) {
      for (int64_t v = begin; v < end; ++v) {
        const Vec3 x{d.positions[3 * v], d.positions[3 * v + 1], d.positions[3 * v + 2]};
        cell[v] = grid.coord(x);
        sorted[v] = {Grid::key(cell[v][0], cell[v][1], cell[v][2]), static_cast<int32_t>(v)};
      }
    });
    std::sort(sorted.begin(), sorted.end());
    // Open addressing: cell key -> first position in `sorted`.
    size_t slots = 16;
    while (slots < 2 * static_cast<size_t>(nv)) slots *= 2;
    std::vector<int64_t> slot_key(slots);
    std::vector<int32_t> slot_start(slots, -1);
    auto slot_of = [&](int64_t key) {
      size_t h = static_cast<size_t>(static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ULL >> 7) & (slots - 1);
      while (slot_start[h] >= 0 && slot_key[h] != key) h = (h + 1) & (slots - 1);
      return h;
    };
    for (int32_t i = 0; i < nv; ++i)
      if (i == 0 || sorted[i].first != sorted[i - 1].first) {
        const size_t h = slot_of(sorted[i].first);
        slot_key[h] = sorted[i].first;
        slot_start[h] = i;
      }
    std::fill(to_welded.begin(), to_welded.end(), -1);
    for (int32_t v = 0; v < nv; ++v) {
      const Vec3 x{d.positions[3 * v], d.positions[3 * v + 1], d.positions[3 * v + 2]};
      int32_t found = -1;
      // The earliest vertex within the tolerance that is itself kept.
      std::array<int64_t, 3> from, to;
      for (int c = 0; c < 3; ++c) {
        const double f = (x[c] - lo[c]) / grid.cell - static_cast<double>(cell[v][c]);
        from[c] = f < 0.3 ? -1 : 0;  // 0.25 plus a margin for rounding
        to[c] = f > 0.7 ? 1 : 0;
      }
      for (int64_t dx = from[0]; dx <= to[0]; ++dx)
        for (int64_t dy = from[1]; dy <= to[1]; ++dy)
          for (int64_t dz = from[2]; dz <= to[2]; ++dz) {
            const int64_t key = Grid::key(cell[v][0] + dx, cell[v][1] + dy, cell[v][2] + dz);
            const size_t h = slot_of(key);
            if (slot_start[h] < 0) continue;
            for (auto it = sorted.begin() + slot_start[h];
                 it != sorted.end() && it->first == key && it->second < v; ++it) {
              const int32_t u = it->second;
              if (found >= 0 && u >= found) break;
              const int32_t wu = to_welded[u];
              if (p[wu][0] != d.positions[3 * u] || p[wu][1] != d.positions[3 * u + 1] ||
                  p[wu][2] != d.positions[3 * u + 2])
                continue;  // u was merged into another vertex
              if (norm(sub(p[wu], x)) <= weld_eps) found = u;
            }
          }
      if (found < 0) {
        to_welded[v] = static_cast<int32_t>(p.size());
        p.push_back(x);
      } else {
        to_welded[v] = to_welded[found];
      }
    }
  }
  const int32_t n = static_cast<int32_t>(p.size());
  report.welded_vertices = nv - n;

  mark("weld");
  // --- triangles, without degenerate ones ---------------------------------------
  std::vector<std::array<int32_t, 3>> tris;
  tris.reserve(d.num_triangles);
  const double min_area = 1e-14 * diag * diag;
  for (int32_t t = 0; t < d.num_triangles; ++t) {
    std::array<int32_t, 3> tr{to_welded[d.triangles[3 * t]], to_welded[d.triangles[3 * t + 1]],
                              to_welded[d.triangles[3 * t + 2]]};
    if (tr[0] == tr[1] || tr[1] == tr[2] || tr[0] == tr[2]) {
      ++report.dropped_triangles;
      continue;
    }
    const double area = 0.5 * norm(cross(sub(p[tr[1]], p[tr[0]]), sub(p[tr[2]], p[tr[0]])));
    if (!(area > min_area)) {
      ++report.dropped_triangles;
      continue;
    }
    tris.push_back(tr);
  }

  // --- components ---------------------------------------------------------------
  UnionFind uf(n);
  for (const auto& tr : tris) {
    uf.unite(tr[0], tr[1]);
    uf.unite(tr[1], tr[2]);
  }
  std::vector<int32_t> component(n);
  {
    std::unordered_map<int32_t, int32_t> ids;
    for (int32_t v = 0; v < n; ++v) {
      const int32_t r = uf.find(v);
      auto it = ids.find(r);
      if (it == ids.end()) it = ids.emplace(r, static_cast<int32_t>(ids.size())).first;
      component[v] = it->second;
    }
    report.components = static_cast<int32_t>(ids.size());
  }

  mark("triangles");
  // The elimination order (AMD) and the factor's structure depend only on
  // the matrix's pattern: every triangle edge and the diagonal (the edges of
  // a piece that no bone reaches stay in it as zeros). That analysis runs on
  // its own thread while the bones' visibility is found.
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  std::exception_ptr analysis_error;
  const int32_t solve_threads = d.threads > 0 ? d.threads : default_thread_count();
  std::thread analysis;
  auto analyse_full_pattern = [&] {
    try {
      std::vector<Eigen::Triplet<double>> pattern;
      pattern.reserve(3 * tris.size() + n);
      for (const auto& tr : tris)
        for (int c = 0; c < 3; ++c) {
          const int32_t i = tr[(c + 1) % 3], j = tr[(c + 2) % 3];
          pattern.emplace_back(std::max(i, j), std::min(i, j), 1.0);
        }
      for (int32_t v = 0; v < n; ++v) pattern.emplace_back(v, v, 1.0);
      Eigen::SparseMatrix<double> P(n, n);
      P.setFromTriplets(pattern.begin(), pattern.end());
      solver.analyzePattern(P);
    } catch (...) {
      analysis_error = std::current_exception();
    }
  };
  if (solve_threads > 1) {
    analysis = std::thread(analyse_full_pattern);
  } else {
    analyse_full_pattern();
  }
  struct Join {  // joined on every way out, exceptions included
    std::thread& t;
    ~Join() {
      if (t.joinable()) t.join();
    }
  } join_analysis{analysis};
  // --- nearest visible bone per vertex -----------------------------------------
  std::vector<Vec3> heads(nb), tails(nb);
  for (int32_t b = 0; b < nb; ++b) {
    heads[b] = {d.bone_heads[3 * b], d.bone_heads[3 * b + 1], d.bone_heads[3 * b + 2]};
    tails[b] = {d.bone_tails[3 * b], d.bone_tails[3 * b + 1], d.bone_tails[3 * b + 2]};
  }
  // The heat's sources: every bone's segment, then, with the hierarchy, the
  // joints' connectors (add_connectors). src_bone[s]: the bone a source is.
  std::vector<Vec3> src_heads = heads, src_tails = tails;
  std::vector<int32_t> src_bone(nb);
  for (int32_t b = 0; b < nb; ++b) src_bone[b] = b;
  if (d.bone_parents)
    add_connectors(d.bone_parents, heads, tails, 1e-3 * diag, src_heads, src_tails, src_bone);
  const int32_t ns = static_cast<int32_t>(src_bone.size());
  if (mark.on) std::fprintf(stderr, "auto_weights %d bones, %d connectors\n", nb, ns - nb);
  const Segments segments(src_heads, src_tails,
                          std::max({std::abs(lo[0]), std::abs(lo[1]), std::abs(lo[2]),
                                    std::abs(hi[0]), std::abs(hi[1]), std::abs(hi[2]), diag}));
  Bvh bvh;
  if (d.visibility) bvh.build(p, tris);
  mark("bvh");
  // Blender's heat_source_distance (meshlaplacian.c): the distance to a bone
  // grows where the vertex normal turns away from it, d / (0.5 (cos + 1.001)),
  // so a vertex of a thin part (a finger, an ear, a tail) belongs to the bone
  // inside that part, not to a nearer one across the gap, seen past the edge.
  std::vector<Vec3> normals;
  {
    std::vector<Vec3> to_bone(n);
    parallel_for(n, 1024, d.threads, [&](int64_t begin, int64_t end) {
      std::vector<double> d2(2 * segments.ax.size());
      for (int64_t v = begin; v < end; ++v) {
        // Only the bones within 2 slack of the nearest approximate distance
        // can be the exact nearest (the lowest-numbered of equals, as a scan
        // of all bones takes).
        segments.distances2(p[v], d2.data());
        const double near = std::sqrt(*std::min_element(d2.begin(), d2.begin() + ns));
        const double reach = (near + 2 * segments.slack) * (1 + 1e-12);
        double best = 1e300;
        for (int32_t b = 0; b < ns; ++b) {
          if (d2[b] > reach * reach) continue;
          const Vec3 q = sub(closest_on_segment(p[v], src_heads[b], src_tails[b]), p[v]);
          const double dq = dot(q, q);
          if (dq < best) {
            best = dq;
            to_bone[v] = q;
          }
        }
      }
    });
    std::vector<int8_t> reversed;
    normals = oriented_normals(p, tris, component, report.components, to_bone, &reversed);
    if (d.visibility) bvh.orient(reversed, component);
  }
  mark("normals");
  auto source_distance = [&](int64_t v, int32_t s, Vec3* closest) {
    *closest = closest_on_segment(p[v], src_heads[s], src_tails[s]);
    const Vec3 away = sub(p[v], *closest);
    const double dist = norm(away);
    const double cosine = dist > 0 ? dot(away, normals[v]) / dist : 0.0;
    return dist / (0.5 * (cosine + 1.001));
  };
  // The pieces of the mesh whose surface each bone passes through (a bone
  // poking out of the skin, as rigs' arm and tail bones often do). Seen from
  // a vertex, such a bone is not hidden by that piece's surface where the
  // segment to it leaves the piece (the bone's point outside, beyond the
  // skin the vertex is on): Blender's bone heat never counts a surface left
  // from inside. A piece the bone does not pass through (a plate beside a
  // limb, seeing a far bone through its own back) still hides it.
  std::vector<std::vector<int32_t>> pierced(ns);
  if (d.visibility)
    for (int32_t b = 0; b < ns; ++b) {
      auto& pieces = pierced[b];
      bvh.crossings(src_heads[b], sub(src_tails[b], src_heads[b]), 0.0, 1.0, -1,
                    [&](const Bvh::Tri& tr, bool) {
                      pieces.push_back(tr.piece);
                      return false;
                    });
      std::sort(pieces.begin(), pieces.end());
      pieces.erase(std::unique(pieces.begin(), pieces.end()), pieces.end());
    }
  std::vector<double> heat(n, 0.0);    // H per source: kHeat / d^2 at the nearest bone, or 0
  std::vector<int32_t> nearest(n, -1); // a visible nearest bone, or -1
  // The bones at the vertex's nearest distance (within 1e-4 of it, as Blender)
  // that it can see: each a source of heat. A nearest bone behind a surface is
  // no source: the vertex then takes its weights from the surface around it
  // (the heat of a farther bone would put it on that bone).
  constexpr int kTies = 8;
  std::vector<int32_t> ties(static_cast<size_t>(n) * kTies, -1);
  std::vector<int32_t> tie_count(n, 0);
  // The vertices in Morton order of their positions: neighbouring rays in a
  // block meet the same nodes of the tree.
  // (The order changes only which thread finds a vertex's heat, not the heat.)
  std::vector<int32_t> ray_order(n);
  {
    const auto keyed = morton_sorted(p);
    for (int32_t v = 0; v < n; ++v) ray_order[v] = keyed[v].second;
  }
  // A bone that folds back over its parent (starts at the parent's tail and
  // turns by more than 90 degrees from it): folded_parent[b], else -1. Where a
  // vertex's nearest point is that joint on both, the two tie as sources (as
  // at any joint), but here the region tied is everything beyond the chain's
  // end, which is the child's: importers make such leaves (the glTF
  // importer's head bone of CesiumMan runs from the neck's top back down over
  // the neck, so the whole head was split 0.50 / 0.50 by bone heat and by
  // SkinKit, against the artist's 0.94 on the head bone). The parent is then
  // no source there. Needs the hierarchy (bone_parents).
  std::vector<int32_t> folded_parent(nb, -1);
  if (d.bone_parents)
    for (int32_t b = 0; b < nb; ++b) {
      const int32_t q = d.bone_parents[b];
      if (q < 0) continue;
      const Vec3 up = sub(tails[q], heads[q]), down = sub(tails[b], heads[b]);
      const bool at_tail = norm(sub(heads[b], tails[q])) <= 0.1 * norm(up);
      if (dot(up, down) < 0 && at_tail) folded_parent[b] = q;
    }
  auto find_heat = [&](bool use_visibility) {
    // Blocks claimed as threads finish (the analysis thread may hold a core).
    parallel_for_blocks(n, 1024, 1024, d.threads, [&](int64_t begin, int64_t end) {
      std::vector<double> dist(ns), d2(2 * segments.ax.size());
      std::vector<Vec3> closest(ns);
      std::vector<int32_t> candidates(ns);
      for (int64_t i = begin; i < end; ++i) {
        const int64_t v = ray_order[i];
        // The source distance is at least the distance / 1.0005 (the normal
        // facing the bone): a bone farther than 1.0005 times the source
        // distance of the nearest one (with margins for rounding) is neither
        // the nearest source nor within the ties' 1e-4 of it. The exact
        // distances only for the others, in bone order as before.
        segments.distances2(p[v], d2.data());
        const int32_t first =
            static_cast<int32_t>(std::min_element(d2.begin(), d2.begin() + ns) - d2.begin());
        Vec3 unused;
        const double bound = source_distance(v, first, &unused);
        const double reach =
            1.01 * 1.0005 * (bound * (1 + 1e-4) + 1e-12 * diag) + segments.slack;
        int32_t count = 0;
        for (int32_t b = 0; b < ns; ++b) {  // written always, kept where near enough
          candidates[count] = b;
          count += d2[b] <= reach * reach;
        }
        double mindist = 1e300;
        for (int32_t c = 0; c < count; ++c) {
          const int32_t b = candidates[c];
          dist[b] = source_distance(v, b, &closest[b]);
          mindist = std::min(mindist, dist[b]);
        }
        heat[v] = 0.0;
        nearest[v] = -1;
        tie_count[v] = 0;
        const double limit = mindist * (1 + 1e-4) + 1e-12 * diag;
        for (int32_t c = 0; c < count && tie_count[v] < kTies; ++c) {
          const int32_t b = candidates[c];
          if (dist[b] > limit) continue;
          if (use_visibility) {
            // Hidden by a surface of the vertex's own piece that the segment
            // enters, or leaves where the bone does not pass through that
            // piece. Other pieces never hide a bone: separate pieces (armour
            // plates, a robot's shells, clothes, eyes) lie over or beside the
            // body, and the segment from one of them to its bone often crosses
            // another. Hidden so (as Blender's bone heat hides it), a piece
            // took its weights from its own vertices that saw a bone, or, when
            // none did, from the nearest weighted surface: BrainStem's mean
            // and p99 deviation 2.2x the present ones, Xbot's p99 6x.
            const auto& through = pierced[b];
            const int32_t own = component[v];
            const bool hidden = bvh.crossings(
                p[v], sub(closest[b], p[v]), 1e-6, 1.0 - 1e-6, static_cast<int32_t>(v),
                [&](const Bvh::Tri& tr, bool entering) {
                  return tr.piece == own &&
                         (entering || !std::binary_search(through.begin(), through.end(), own));
                });
            if (hidden) continue;
          }
          // A bone's segment and its connectors tie as one source.
          const int32_t bone = src_bone[b];
          int32_t* t = &ties[static_cast<size_t>(v) * kTies];
          if (std::find(t, t + tie_count[v], bone) != t + tie_count[v]) continue;
          if (nearest[v] < 0) nearest[v] = bone;
          t[tie_count[v]++] = bone;
        }
        if (tie_count[v] > 1) {
          // A parent tied at the joint with a child folded over it (the
          // vertex beyond the parent's tail and before the child's head):
          // no source. Along the overlap (nearest points inside the
          // segments) both stay sources.
          int32_t* t = &ties[static_cast<size_t>(v) * kTies];
          const auto beyond_tail = [&](int32_t b) {
            return dot(sub(p[v], tails[b]), sub(tails[b], heads[b])) >= 0;
          };
          const auto before_head = [&](int32_t b) {
            return dot(sub(p[v], heads[b]), sub(tails[b], heads[b])) <= 0;
          };
          int32_t kept = 0;
          for (int32_t a = 0; a < tie_count[v]; ++a) {
            bool folded_over = false;
            for (int32_t c = 0; c < tie_count[v]; ++c)
              folded_over |= folded_parent[t[c]] == t[a] && beyond_tail(t[a]) && before_head(t[c]);
            if (!folded_over) t[kept++] = t[a];
          }
          tie_count[v] = kept;  // at least one: a child is never its own parent
          nearest[v] = t[0];
        }
        if (nearest[v] >= 0) {
          const double dd = std::max(mindist, 1e-4 * diag);
          heat[v] = kHeat / (dd * dd);
        }
      }
    });
  };
  find_heat(d.visibility);
  if (d.visibility && std::none_of(nearest.begin(), nearest.end(), [](int32_t b) { return b >= 0; })) {
    report.visibility_ignored = 1;
    find_heat(false);
  }
  mark("heat rays");
  // Components that see no bone are filled from the nearest weighted surface.
  std::vector<char> component_seen(report.components, 0);
  for (int32_t v = 0; v < n; ++v)
    if (nearest[v] >= 0) component_seen[component[v]] = 1;
  report.hidden_components =
      static_cast<int32_t>(std::count(component_seen.begin(), component_seen.end(), 0));
  std::vector<char> solved(n);
  for (int32_t v = 0; v < n; ++v) {
    solved[v] = component_seen[component[v]];
    if (solved[v] && nearest[v] < 0) ++report.unseen_vertices;
  }

  // --- the Laplacian: cotangents + a small graph term, lumped mass ---------------
  // The cotangent weights are those of linear finite elements, negative ones
  // (obtuse angles) kept: with them the operator is the surface's Laplacian
  // whatever the triangulation, and each triangle's part of the matrix is
  // positive semi-definite (its Dirichlet energy). Clamped at zero, as
  // before, diffusion ran along the obtuse triangles' long diagonals: quads
  // split in two and subdivided meshes (two thirds of their triangles
  // obtuse, a tenth of the weight negative) had weights that depended on the
  // triangulation and did not converge as the mesh was refined. A sliver's
  // cotangents are bounded by dividing all three by one floor of twice its
  // area (relative to its own edges): a positive multiple of its energy, so
  // still semi-definite (a floor per angle would not be).
  std::vector<double> mass(n, 0.0);
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(tris.size() * 12 + n);
  std::vector<double> diagonal(n, 0.0);
  double mean_weight = 0.0;
  std::vector<std::array<double, 3>> cot(tris.size());
  for (size_t t = 0; t < tris.size(); ++t) {
    const auto& tr = tris[t];
    const Vec3 e1 = sub(p[tr[1]], p[tr[0]]), e2 = sub(p[tr[2]], p[tr[0]]), e3 = sub(e2, e1);
    const double twice_area = norm(cross(e1, e2));
    for (int c = 0; c < 3; ++c) mass[tr[c]] += twice_area / 6.0;
    const double s =
        std::max({twice_area, 1e-5 * (dot(e1, e1) + dot(e2, e2) + dot(e3, e3)), 1e-300});
    for (int c = 0; c < 3; ++c) {
      // The angle at corner c faces the edge (c+1, c+2).
      const Vec3 a = sub(p[tr[(c + 1) % 3]], p[tr[c]]), b = sub(p[tr[(c + 2) % 3]], p[tr[c]]);
      cot[t][c] = dot(a, b) / s;
      // The graph term's scale: the mean positive weight (as before).
      mean_weight += std::max(0.0, cot[t][c]);
    }
  }
  mean_weight = tris.empty() ? 1.0 : mean_weight / (3.0 * tris.size());
  const double graph = 1e-3 * std::max(mean_weight, 1e-6);
  for (size_t t = 0; t < tris.size(); ++t) {
    const auto& tr = tris[t];
    for (int c = 0; c < 3; ++c) {
      const int32_t i = tr[(c + 1) % 3], j = tr[(c + 2) % 3];
      // Whole components are in or out together. An edge of a piece left out
      // of the solve stays in the pattern with the value 0: the pattern is
      // then the one analysed beforehand, whatever is hidden.
      const double w = solved[i] ? 0.5 * cot[t][c] + 0.5 * graph : 0.0;  // seen from two sides
      // The lower triangle only: the factorization reads no other.
      entries.emplace_back(std::max(i, j), std::min(i, j), -w);
      diagonal[i] += w;
      diagonal[j] += w;
    }
  }
  double mean_mass = 0.0;
  for (double m : mass) mean_mass += m;
  mean_mass = mean_mass / n;
  if (!(mean_mass > 0)) mean_mass = diag * diag * 1e-6;
  for (int32_t v = 0; v < n; ++v) {
    mass[v] = std::max(mass[v], 1e-6 * mean_mass);
    // Vertices outside the solve keep an identity row.
    const double value = solved[v] ? diagonal[v] + mass[v] * heat[v] * tie_count[v] : 1.0;
    entries.emplace_back(v, v, value);
  }
  mark("laplacian");
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(entries.begin(), entries.end());
  entries.clear();
  entries.shrink_to_fit();
  mark("matrix");
  if (analysis.joinable()) analysis.join();
  if (analysis_error) std::rethrow_exception(analysis_error);
  solver.factorize(A);
  if (solver.info() != Eigen::Success)
    throw InvalidArgument("positions: the heat system could not be factored");

  mark("factorize");
  if (mark.on)
    std::fprintf(stderr, "auto_weights n %d, nnz(A) %ld, nnz(L) %ld\n", n,
                 static_cast<long>(A.nonZeros()), static_cast<long>(solver.matrixL().nestedExpression().nonZeros()));
  // --- one solve for every bone --------------------------------------------------
  // Eigen's multi-column solve sweeps the whole factor once per column (memory
  // bound: at 60k vertices the factor is tens of MB). Here each sweep applies
  // every entry of L to all the bones of a block at once (a vertex's bones
  // contiguous), in Eigen's order of operations per column, so the result is
  // the same, bit for bit: x = P^-1 L^-T D^-1 L^-1 P b.
  std::vector<float> w(static_cast<size_t>(n) * nb, 0.0f);  // vertex-major
  {
    const auto& L = solver.matrixL().nestedExpression();  // strictly lower, CSC
    const auto& D = solver.vectorD();
    const auto& perm = solver.permutationP().indices();  // (P b)[perm[i]] = b[i]
    const Eigen::Index* outer = nullptr;
    std::vector<Eigen::Index> starts;
    {
      starts.resize(static_cast<size_t>(n) + 1);
      for (int32_t j = 0; j < n; ++j) {
        starts[j] = L.outerIndexPtr()[j];
        starts[j + 1] = L.outerIndexPtr()[j] +
                        (L.isCompressed() ? L.outerIndexPtr()[j + 1] - L.outerIndexPtr()[j]
                                          : L.innerNonZeroPtr()[j]);
      }
      outer = starts.data();
    }
    const auto* inner = L.innerIndexPtr();
    const double* value = L.valuePtr();
    const int64_t threads = std::max<int64_t>(1, std::min<int64_t>(nb, default_thread_count()));
    const int64_t per = (nb + threads - 1) / threads;
    parallel_for(threads, 1, d.threads, [&](int64_t begin, int64_t end) {
      for (int64_t block = begin; block < end; ++block) {
        const int64_t b0 = block * per, b1 = std::min<int64_t>(nb, b0 + per);
        if (b0 >= b1) continue;
        const int64_t width = b1 - b0;
        std::vector<double> x(static_cast<size_t>(n) * width, 0.0);  // permuted, row-major
        for (int32_t v = 0; v < n; ++v) {
          if (!solved[v]) continue;
          const int32_t* t = &ties[static_cast<size_t>(v) * kTies];
          double* row = &x[static_cast<size_t>(perm[v]) * width];
          for (int j = 0; j < tie_count[v]; ++j)
            if (t[j] >= b0 && t[j] < b1) row[t[j] - b0] = mass[v] * heat[v];
        }
        sweep(n, width, outer, inner, value, D.data(), x.data());
        for (int32_t v = 0; v < n; ++v) {
          const double* row = &x[static_cast<size_t>(perm[v]) * width];
          for (int64_t b = b0; b < b1; ++b)
            w[static_cast<size_t>(v) * nb + b] =
                solved[v] ? static_cast<float>(std::min(1.0, std::max(0.0, row[b - b0]))) : 0.0f;
        }
      }
    });
  }

  mark("solves");
  // --- optional smoothing over edges -------------------------------------------
  if (d.smoothing > 0 && !tris.empty()) {
    std::vector<std::vector<int32_t>> ring(n);
    for (const auto& tr : tris)
      for (int c = 0; c < 3; ++c) {
        ring[tr[c]].push_back(tr[(c + 1) % 3]);
        ring[tr[c]].push_back(tr[(c + 2) % 3]);
      }
    std::vector<float> next(w.size());
    for (int it = 0; it < d.smoothing; ++it) {
      parallel_for(n, 1024, d.threads, [&](int64_t begin, int64_t end) {
        for (int64_t v = begin; v < end; ++v) {
          float* out = &next[static_cast<size_t>(v) * nb];
          const float* self = &w[static_cast<size_t>(v) * nb];
          if (ring[v].empty() || !solved[v]) {
            std::copy(self, self + nb, out);
            continue;
          }
          for (int32_t b = 0; b < nb; ++b) {
            double sum = 0;
            for (int32_t u : ring[v]) sum += w[static_cast<size_t>(u) * nb + b];
            out[b] = static_cast<float>(0.5 * self[b] + 0.5 * sum / ring[v].size());
          }
        }
      });
      w.swap(next);
    }
  }

  // --- hidden components: the weights of the nearest weighted vertex -------------
  if (report.hidden_components > 0) {
    Grid grid{diag / 64.0, lo, {}};
    for (int32_t v = 0; v < n; ++v)
      if (solved[v]) grid.insert(p[v], v);
    // In parallel: each vertex writes its own row, from rows of solved ones.
    std::vector<char> copied(n, 0);
    parallel_for(n, 256, d.threads, [&](int64_t begin, int64_t end) {
      for (int64_t v = begin; v < end; ++v) {
        if (solved[v]) continue;
        const auto c = grid.coord(p[v]);
        int32_t best = -1;
        double best_d = std::numeric_limits<double>::infinity();
        // Shells of cells of growing radius; after the first hit, one more
        // shell (a closer point may sit there); far away, all solved vertices.
        auto scan = [&](int64_t r) {
          for (int64_t dx = -r; dx <= r; ++dx)
            for (int64_t dy = -r; dy <= r; ++dy)
              for (int64_t dz = -r; dz <= r; ++dz) {
                if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;
                auto it = grid.cells.find(Grid::key(c[0] + dx, c[1] + dy, c[2] + dz));
                if (it == grid.cells.end()) continue;
                for (int32_t u : it->second) {
                  const double dist = norm(sub(p[u], p[v]));
                  if (dist < best_d) {
                    best_d = dist;
                    best = u;
                  }
                }
              }
        };
        int64_t r = 0;
        for (; r <= 8 && best < 0; ++r) scan(r);
        if (best >= 0) {
          scan(r);
        } else {
          for (int32_t u = 0; u < n; ++u) {
            if (!solved[u]) continue;
            const double dist = norm(sub(p[u], p[v]));
            if (dist < best_d) {
              best_d = dist;
              best = u;
            }
          }
        }
        if (best >= 0) {
          std::copy(&w[static_cast<size_t>(best) * nb], &w[static_cast<size_t>(best) * nb] + nb,
                    &w[static_cast<size_t>(v) * nb]);
          copied[v] = 1;
        }
      }
    });
    report.copied_vertices = static_cast<int32_t>(std::count(copied.begin(), copied.end(), 1));
  }

  mark("fill/smooth");
  // --- top K, normalized; back to the original vertices ---------------------------
  std::vector<int32_t> kb(static_cast<size_t>(n) * k);
  std::vector<float> kw(static_cast<size_t>(n) * k);
  const bool tree = d.bone_parents != nullptr && k < nb;
  Hierarchy hierarchy;
  if (tree) hierarchy = Hierarchy(d);
  const auto heavier = [](const std::pair<float, int32_t>& a, const std::pair<float, int32_t>& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  };
  parallel_for(n, 4096, d.threads, [&](int64_t begin, int64_t end) {
    std::vector<std::pair<float, int32_t>> order(nb);
    std::vector<double> head_dist(tree ? nb : 0), moved(tree ? k : 0);
    std::vector<int64_t> head_stamp(tree ? nb : 0, -1);
    for (int64_t v = begin; v < end; ++v) {
      const float* row = &w[static_cast<size_t>(v) * nb];
      double kept = 0.0;
      for (int32_t b = 0; b < nb; ++b) {
        const float x = row[b];
        const float trimmed = x >= kTrimStart ? x
                              : x > kTrimEnd  ? x * (x - kTrimEnd) / (kTrimStart - kTrimEnd)
                                              : 0.0f;
        order[b] = {trimmed, b};
        kept += trimmed;
      }
      if (!(kept > 0))  // only tiny weights (many bones far away): keep them all
        for (int32_t b = 0; b < nb; ++b) order[b] = {row[b], b};
      std::partial_sort(order.begin(), order.begin() + std::min(k, nb), order.end(), heavier);
      double total = 0;
      for (int32_t j = 0; j < std::min(k, nb); ++j)
        if (order[j].first > 1e-6f) total += order[j].first;
      int32_t* ob = &kb[static_cast<size_t>(v) * k];
      float* ow = &kw[static_cast<size_t>(v) * k];
      if (!(total > 0)) {
        // Nothing reached this vertex (cannot happen for a solved or copied
        // vertex; kept as a guarantee): all on the nearest bone.
        int32_t best = 0;
        double best_d = 1e300;
        for (int32_t b = 0; b < nb; ++b) {
          const double dist = norm(sub(closest_on_segment(p[v], heads[b], tails[b]), p[v]));
          if (dist < best_d) {
            best_d = dist;
            best = b;
          }
        }
        for (int32_t j = 0; j < k; ++j) {
          ob[j] = best;
          ow[j] = j == 0 ? 1.0f : 0.0f;
        }
        continue;
      }
      if (tree) {
        // Each pruned weight to the kept bone nearest its bone in motion
        // (Hierarchy); the total then includes them (the kept weights keep
        // their share of the vertex, as unpruned).
        int32_t kept_count = 0;
        while (kept_count < k && order[kept_count].first > 1e-6f) ++kept_count;
        for (int32_t j = 0; j < kept_count; ++j) moved[j] = order[j].first;
        const auto dist = [&](int32_t x) {
          if (head_stamp[x] != v) {
            head_stamp[x] = v;
            head_dist[x] = norm(sub(p[v], heads[x]));
          }
          return head_dist[x];
        };
        for (int32_t j = kept_count; j < nb; ++j) {
          if (!(order[j].first > 1e-6f)) continue;
          int32_t best = 0;
          double best_cost = 1e300;
          for (int32_t i = 0; i < kept_count; ++i) {
            const double c = hierarchy.cost(order[j].second, order[i].second, dist);
            if (c < best_cost) {  // ties: the heavier kept bone (earlier)
              best_cost = c;
              best = i;
            }
          }
          moved[best] += order[j].first;
          total += order[j].first;
        }
        for (int32_t j = 0; j < kept_count; ++j) order[j].first = static_cast<float>(moved[j]);
        std::sort(order.begin(), order.begin() + kept_count, heavier);  // heaviest first again
      }
      for (int32_t j = 0; j < k; ++j) {
        const bool used = j < nb && order[j].first > 1e-6f;
        ob[j] = used ? order[j].second : order[0].second;
        ow[j] = used ? static_cast<float>(order[j].first / total) : 0.0f;
      }
    }
  });
  for (int32_t v = 0; v < nv; ++v) {
    const int32_t wv = to_welded[v];
    std::copy(&kb[static_cast<size_t>(wv) * k], &kb[static_cast<size_t>(wv) * k] + k,
              out_bones + static_cast<size_t>(v) * k);
    std::copy(&kw[static_cast<size_t>(wv) * k], &kw[static_cast<size_t>(wv) * k] + k,
              out_weights + static_cast<size_t>(v) * k);
  }
  mark("top k");
  return report;
}

}  // namespace skinkit
