// SPDX-License-Identifier: GPL-3.0-or-later
// Optimized centers of rotation (Le & Hodgins 2016, section 4), computed at
// bind time without the O(V T) double loop.
//
// The similarity is a sum over bone pairs, and the term of pair (j, k) sees a
// triangle only through its two weights (x, y) = (w_tj, w_tk), its area and
// its centroid. So, per unordered pair j < k that some vertex has, the
// triangles whose mean weights have both bones are binned on an N x N grid
// over (x, y) in [0, 1]^2; each occupied cell keeps, in double, A = sum a_t,
// the area-weighted mean weights (x_c, y_c), C = sum a_t c_t and the first
// moments X = sum a_t (x_t - x_c) c_t, Y = sum a_t (y_t - y_c) c_t. A vertex
// with weights (a, b) on the pair evaluates f(x, y) = x y exp(-(a y - b x)^2
// / sigma^2) once per cell, to first order about the cell's mean:
//
//   sum_t f(x_t, y_t) a_t      ~ f A                  (the linear term is 0)
//   sum_t f(x_t, y_t) a_t c_t  ~ f C + f_x X + f_y Y
//
// so the error is second order in the cell width h, about h^2 / sigma^2
// relative to a cell's share. The grid: h = sigma / 8, so N = 80 for the
// default sigma 0.1 (at least 16, at most 32768 cells per axis). Measured
// against the exact formula (tests/cpp/test_cor.cpp), centers agree to
// < 1e-5 of the bounding-box diagonal on smooth weights and < 5e-5 with
// random weights; with h = sigma / 4 it is ~4e-4, and without the first-order
// terms ~10x worse at either h. A vertex costs the occupied cells of its
// K(K-1)/2 pairs: for smooth weights they lie along a curve, O(N) per pair;
// noisy weights fill a band of the grid.
#include "skinkit/cor.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "skinkit/error.hpp"
#include "skinkit/parallel.hpp"

namespace skinkit {
namespace {

// Grid cells per sigma along each weight axis, and the bounds of N.
constexpr double kCellsPerSigma = 8.0;
constexpr int32_t kMinCells = 16;
constexpr int32_t kMaxCells = 1 << 15;  // N * N fits the low 32 bits of a cell key

// A denominator at or below this fraction of the total area is treated as 0.
constexpr double kTinyDenominator = 1e-24;

constexpr int64_t kMinVerticesPerChunk = 512;

// Open-addressing map from a 64-bit key to a dense index. Keys are never
// ~0 (they pack two non-negative int32). Read-only lookups may run
// concurrently.
class IndexMap {
 public:
  static constexpr int32_t kMissing = -1;

  explicit IndexMap(size_t expected = 0) { rehash(capacity_for(expected)); }

  size_t size() const { return size_; }

  int32_t find(uint64_t key) const {
    for (size_t slot = hash(key) & mask_;; slot = (slot + 1) & mask_) {
      if (keys_[slot] == key) return values_[slot];
      if (keys_[slot] == kEmpty) return kMissing;
    }
  }

  // The index of `key`, inserting it with index size() if it is new.
  int32_t find_or_insert(uint64_t key) {
    if (2 * (size_ + 1) > keys_.size()) rehash(2 * keys_.size());
    for (size_t slot = hash(key) & mask_;; slot = (slot + 1) & mask_) {
      if (keys_[slot] == key) return values_[slot];
      if (keys_[slot] == kEmpty) {
        keys_[slot] = key;
        values_[slot] = static_cast<int32_t>(size_);
        return static_cast<int32_t>(size_++);
      }
    }
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t(0);

  static size_t capacity_for(size_t expected) {
    size_t c = 16;
    while (c < 2 * expected) c *= 2;
    return c;
  }

  static uint64_t hash(uint64_t x) {  // splitmix64's finalizer
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }

  void rehash(size_t capacity) {
    std::vector<uint64_t> old_keys(capacity, kEmpty);
    std::vector<int32_t> old_values(capacity, kMissing);
    old_keys.swap(keys_);
    old_values.swap(values_);
    mask_ = capacity - 1;
    for (size_t i = 0; i < old_keys.size(); ++i) {
      if (old_keys[i] == kEmpty) continue;
      size_t slot = hash(old_keys[i]) & mask_;
      while (keys_[slot] != kEmpty) slot = (slot + 1) & mask_;
      keys_[slot] = old_keys[i];
      values_[slot] = old_values[i];
    }
  }

  std::vector<uint64_t> keys_;
  std::vector<int32_t> values_;
  size_t mask_ = 0;
  size_t size_ = 0;
};

uint64_t pair_key(int32_t lo, int32_t hi) {
  return (static_cast<uint64_t>(lo) << 32) | static_cast<uint32_t>(hi);
}

struct Influence {
  int32_t bone;
  double weight;
};

// Each vertex's non-zero influences, duplicates merged, sorted by bone id,
// normalized to sum to one; K slots per vertex, count[v] of them used.
struct VertexInfluences {
  int32_t k = 0;
  std::vector<int32_t> count;
  std::vector<Influence> slots;

  const Influence* of(int64_t v) const { return &slots[static_cast<size_t>(v) * k]; }
};

// Sorts a short list by bone id and merges repeated bones (summing weights).
// Returns the new length.
int32_t sort_and_merge(Influence* list, int32_t n) {
  for (int32_t i = 1; i < n; ++i) {  // insertion sort: n is at most 3 K
    const Influence x = list[i];
    int32_t j = i;
    for (; j > 0 && list[j - 1].bone > x.bone; --j) list[j] = list[j - 1];
    list[j] = x;
  }
  int32_t m = 0;
  for (int32_t i = 0; i < n; ++i) {
    if (m > 0 && list[m - 1].bone == list[i].bone)
      list[m - 1].weight += list[i].weight;
    else
      list[m++] = list[i];
  }
  return m;
}

VertexInfluences merge_influences(const CorDesc& d) {
  VertexInfluences out;
  out.k = d.influences_per_vertex;
  out.count.assign(static_cast<size_t>(d.num_vertices), 0);
  out.slots.assign(static_cast<size_t>(d.num_vertices) * out.k, Influence{0, 0.0});
  for (int64_t v = 0; v < d.num_vertices; ++v) {
    Influence* list = &out.slots[static_cast<size_t>(v) * out.k];
    int32_t n = 0;
    double total = 0.0;
    for (int32_t s = 0; s < out.k; ++s) {
      const size_t i = static_cast<size_t>(v) * out.k + s;
      if (d.weights[i] > 0.0f) {
        list[n++] = {d.bones[i], static_cast<double>(d.weights[i])};
        total += d.weights[i];
      }
    }
    n = sort_and_merge(list, n);
    if (total > 0.0)
      for (int32_t s = 0; s < n; ++s) list[s].weight /= total;
    out.count[v] = n;
  }
  return out;
}

// The occupied cells of every pair's grid, structure of arrays, each pair's
// cells in [begin[p], begin[p + 1]) and padded with empty cells (all zero:
// they add nothing) to a multiple of kLanes. Per cell, with A, (x, y), C, X,
// Y as in the file comment, the sums a vertex needs are folded into
//   d = x y A,   P = x y C + y X + x Y,   Q = x y X,   R = x y Y
// so that, with E = exp(-u^2 / sigma^2) and u = a y - b x,
//   f A = E d,   f C + f_x X + f_y Y = E P + (2 / sigma^2) E u (b Q - a R).
constexpr int32_t kLanes = 2;  // cells per vector (v2d below)

struct PairGrid {
  IndexMap pairs;               // (lo, hi) bone ids -> pair index
  std::vector<int64_t> begin;   // #pairs + 1
  std::vector<double> x, y, d;  // per cell
  std::vector<double> p[3], q[3], r[3];
  double total_area = 0.0;
};

PairGrid bin_triangles(const CorDesc& d, const VertexInfluences& vi) {
  PairGrid g;
  // Only pairs some vertex has can be asked for.
  for (int64_t v = 0; v < d.num_vertices; ++v) {
    const Influence* list = vi.of(v);
    for (int32_t i = 0; i < vi.count[v]; ++i)
      for (int32_t j = i + 1; j < vi.count[v]; ++j)
        g.pairs.find_or_insert(pair_key(list[i].bone, list[j].bone));
  }
  const double wanted = std::ceil(kCellsPerSigma / d.sigma);
  const int32_t n = static_cast<int32_t>(
      std::clamp(wanted, static_cast<double>(kMinCells), static_cast<double>(kMaxCells)));
  // Where the grid cannot be made fine enough (sigma < kCellsPerSigma /
  // kMaxCells), the kernel varies too much across a cell for the first-order
  // terms to help: cells are then taken at their mean only (a convex
  // combination of centroids, still, just coarser).
  const bool first_order = wanted <= kMaxCells;

  // Accumulate raw sums per (pair, cell), in triangle order: cell i's sums
  // are sum a, sum a x, sum a y, sum a c, sum a x c, sum a y c.
  struct Sums {
    double a = 0, ax = 0, ay = 0, c[3] = {0, 0, 0}, xc[3] = {0, 0, 0}, yc[3] = {0, 0, 0};
  };
  IndexMap cell_index;
  std::vector<Sums> sums;
  std::vector<int32_t> cell_pair;  // pair of each cell
  std::vector<Influence> scratch(static_cast<size_t>(3) * vi.k);
  for (int64_t t = 0; t < d.num_triangles; ++t) {
    const int32_t* tri = &d.triangles[3 * t];
    double p[3][3];
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < 3; ++a) p[c][a] = d.rest_positions[3 * static_cast<int64_t>(tri[c]) + a];
    const double e1[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double e2[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double nx = e1[1] * e2[2] - e1[2] * e2[1];
    const double ny = e1[2] * e2[0] - e1[0] * e2[2];
    const double nz = e1[0] * e2[1] - e1[1] * e2[0];
    const double area = 0.5 * std::sqrt(nx * nx + ny * ny + nz * nz);
    if (!(area > 0.0)) continue;  // zero area counts for nothing
    g.total_area += area;
    double centroid[3];
    for (int a = 0; a < 3; ++a) centroid[a] = (p[0][a] + p[1][a] + p[2][a]) / 3.0;

    // w_t: the mean of the three vertices' weights, sparse.
    int32_t m = 0;
    for (int c = 0; c < 3; ++c) {
      const Influence* list = vi.of(tri[c]);
      for (int32_t i = 0; i < vi.count[tri[c]]; ++i)
        scratch[m++] = {list[i].bone, list[i].weight / 3.0};
    }
    m = sort_and_merge(scratch.data(), m);

    for (int32_t i = 0; i < m; ++i) {
      for (int32_t j = i + 1; j < m; ++j) {
        const int32_t pair = g.pairs.find(pair_key(scratch[i].bone, scratch[j].bone));
        if (pair == IndexMap::kMissing) continue;
        const double x = scratch[i].weight, y = scratch[j].weight;
        const int32_t ix = std::min(n - 1, static_cast<int32_t>(x * n));
        const int32_t iy = std::min(n - 1, static_cast<int32_t>(y * n));
        const uint64_t key = (static_cast<uint64_t>(pair) << 32) |
                             (static_cast<uint64_t>(ix) * n + iy);
        const int32_t cell = cell_index.find_or_insert(key);
        if (cell == static_cast<int32_t>(sums.size())) {
          sums.emplace_back();
          cell_pair.push_back(pair);
        }
        Sums& s = sums[cell];
        s.a += area;
        s.ax += area * x;
        s.ay += area * y;
        for (int a = 0; a < 3; ++a) {
          const double ac = area * centroid[a];
          s.c[a] += ac;
          s.xc[a] += ac * x;
          s.yc[a] += ac * y;
        }
      }
    }
  }

  // Group the cells by pair (stable, so the order stays the triangle order),
  // each pair padded to a multiple of kLanes.
  const size_t num_pairs = g.pairs.size();
  g.begin.assign(num_pairs + 1, 0);
  for (int32_t pair : cell_pair) ++g.begin[pair + 1];
  for (size_t p = 0; p < num_pairs; ++p) {
    const int64_t padded = (g.begin[p + 1] + kLanes - 1) / kLanes * kLanes;
    g.begin[p + 1] = g.begin[p] + padded;
  }
  const size_t total = static_cast<size_t>(g.begin[num_pairs]);
  for (std::vector<double>* a : {&g.x, &g.y, &g.d}) a->assign(total, 0.0);
  for (int k = 0; k < 3; ++k)
    for (std::vector<double>* a : {&g.p[k], &g.q[k], &g.r[k]}) a->assign(total, 0.0);
  std::vector<int64_t> next(g.begin.begin(), g.begin.end() - 1);
  for (size_t i = 0; i < sums.size(); ++i) {
    const Sums& s = sums[i];
    const size_t c = static_cast<size_t>(next[cell_pair[i]]++);
    const double x = s.ax / s.a, y = s.ay / s.a;
    g.x[c] = x;
    g.y[c] = y;
    g.d[c] = x * y * s.a;
    for (int k = 0; k < 3; ++k) {
      const double cx = first_order ? s.xc[k] - x * s.c[k] : 0.0;  // sum a_t (x_t - x) c_t
      const double cy = first_order ? s.yc[k] - y * s.c[k] : 0.0;  // sum a_t (y_t - y) c_t
      g.p[k][c] = x * y * s.c[k] + y * cx + x * cy;
      g.q[k][c] = x * y * cx;
      g.r[k][c] = x * y * cy;
    }
  }
  return g;
}

// The cell loops use GCC/Clang vector extensions: v2d is one SSE2 register
// on the x86-64 baseline.
typedef double v2d __attribute__((vector_size(16)));
typedef int64_t v2i __attribute__((vector_size(16)));

[[gnu::always_inline]] inline v2d load2(const double* p) {
  v2d r;
  std::memcpy(&r, p, sizeof r);
  return r;
}

// exp(x) per lane for x <= 0, because the kernel's exp is most of the cost
// and std::exp does not vectorize: x = n ln 2 + r with |r| <= ln(2) / 2
// (Cody and Waite's split of ln 2), exp(r) by its Taylor series to degree 11
// (relative error < 1e-14), 2^n written into the exponent bits. Below -700
// it returns exp(-700) ~ 1e-304 instead of 0 or a subnormal. The rounding
// trick needs IEEE arithmetic as written: no -ffast-math for this file.
[[gnu::always_inline]] inline v2d exp_nonpositive(v2d x) {
  constexpr double kLog2e = 1.4426950408889634;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // fdlibm's split of ln 2
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kRound = 6755399441055744.0;  // 1.5 * 2^52: t + kRound rounds t to an integer
  constexpr int64_t kRoundBits = 0x4338000000000000;  // the bits of kRound
  const v2d lowest = v2d{} - 700.0;
  x = x < lowest ? lowest : x;
  const v2d shifted = x * kLog2e + kRound;
  const v2d n = shifted - kRound;
  const v2d r = (x - n * kLn2Hi) - n * kLn2Lo;
  // Estrin's scheme: independent halves, a short dependency chain.
  const v2d r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const v2d p01 = 1.0 + r, p23 = 1.0 / 2 + r * (1.0 / 6);
  const v2d p45 = 1.0 / 24 + r * (1.0 / 120), p67 = 1.0 / 720 + r * (1.0 / 5040);
  const v2d p89 = 1.0 / 40320 + r * (1.0 / 362880);
  const v2d p1011 = 1.0 / 3628800 + r * (1.0 / 39916800);
  const v2d e = (p01 + r2 * p23) + r4 * (p45 + r2 * p67) + r8 * (p89 + r2 * p1011);
  // The low bits of `shifted` hold n; move n + 1023 into the exponent field.
  v2i bits;
  std::memcpy(&bits, &shifted, sizeof bits);
  const v2i scale_bits = (bits - kRoundBits + 1023) << 52;
  v2d scale;
  std::memcpy(&scale, &scale_bits, sizeof scale);
  return e * scale;
}

// Cells per block of the two passes below (their kernel values sit on the
// stack: the per-vertex loop allocates nothing and so cannot throw).
constexpr size_t kBlock = 256;
static_assert(kBlock % kLanes == 0, "blocks hold whole vectors");

// The center of vertex v, or false if its denominator vanishes. Per block of
// a pair's cells, first the kernel of every cell (independent lanes, so the
// exp chains overlap), then the sums, each lane summing every other cell and
// the two lanes added last: a fixed order, so the result does not depend on
// the thread count.
bool vertex_center(const PairGrid& g, const VertexInfluences& vi, int64_t v, double inv_sigma2,
                   double tiny, double out[3]) {
  const Influence* list = vi.of(v);
  double num[3] = {0, 0, 0}, den = 0.0;
  double ev[kBlock], euv[kBlock];
  for (int32_t i = 0; i < vi.count[v]; ++i) {
    for (int32_t j = i + 1; j < vi.count[v]; ++j) {
      const int32_t pair = g.pairs.find(pair_key(list[i].bone, list[j].bone));
      const double a = list[i].weight, b = list[j].weight;
      v2d sd = {}, sp[3] = {}, sq[3] = {}, sr[3] = {};
      const size_t end = static_cast<size_t>(g.begin[pair + 1]);
      for (size_t first = static_cast<size_t>(g.begin[pair]); first < end; first += kBlock) {
        const size_t count = std::min(kBlock, end - first);
        const double* x = g.x.data() + first;
        const double* y = g.y.data() + first;
        for (size_t c = 0; c < count; c += kLanes) {
          const v2d u = a * load2(y + c) - b * load2(x + c);
          const v2d e = exp_nonpositive(-(u * u) * inv_sigma2);
          const v2d eu = e * u;
          std::memcpy(ev + c, &e, sizeof e);
          std::memcpy(euv + c, &eu, sizeof eu);
        }
        for (size_t c = 0; c < count; c += kLanes) {
          const v2d e = load2(ev + c), eu = load2(euv + c);
          sd += e * load2(g.d.data() + first + c);
          for (int k = 0; k < 3; ++k) {
            sp[k] += e * load2(g.p[k].data() + first + c);
            sq[k] += eu * load2(g.q[k].data() + first + c);
            sr[k] += eu * load2(g.r[k].data() + first + c);
          }
        }
      }
      // Both orders (j, k) and (k, j) of the pair: 2 w_ij w_ik.
      const double w = 2.0 * a * b;
      den += w * (sd[0] + sd[1]);
      for (int k = 0; k < 3; ++k)
        num[k] += w * ((sp[k][0] + sp[k][1]) +
                       2.0 * inv_sigma2 * (b * (sq[k][0] + sq[k][1]) - a * (sr[k][0] + sr[k][1])));
    }
  }
  if (!(den > tiny)) return false;
  for (int k = 0; k < 3; ++k) out[k] = num[k] / den;
  return std::isfinite(out[0]) && std::isfinite(out[1]) && std::isfinite(out[2]);
}

std::string slot(int64_t v, int32_t s) {
  return "vertex " + std::to_string(v) + " (slot " + std::to_string(s) + ")";
}

void validate(const CorDesc& d, const float* out_centers) {
  if (d.num_vertices < 0) throw InvalidArgument("num_vertices must be >= 0");
  if (d.num_triangles < 0) throw InvalidArgument("num_triangles must be >= 0");
  if (d.influences_per_vertex < 1)
    throw InvalidArgument("influences_per_vertex must be >= 1 (got " +
                          std::to_string(d.influences_per_vertex) + ")");
  if (!(d.sigma > 0.0f) || !std::isfinite(d.sigma))
    throw InvalidArgument("sigma must be finite and > 0 (got " + std::to_string(d.sigma) + ")");
  if (d.num_vertices > 0) {
    if (!d.rest_positions) throw InvalidArgument("rest_positions: null pointer");
    if (!d.bones) throw InvalidArgument("bones: null pointer");
    if (!d.weights) throw InvalidArgument("weights: null pointer");
    if (!out_centers) throw InvalidArgument("out_centers: null pointer");
  }
  if (d.num_triangles > 0 && !d.triangles) throw InvalidArgument("triangles: null pointer");

  const int32_t k = d.influences_per_vertex;
  for (int64_t v = 0; v < d.num_vertices; ++v) {
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(d.rest_positions[3 * v + a]))
        throw InvalidArgument("rest_positions: vertex " + std::to_string(v) + " is not finite");
    for (int32_t s = 0; s < k; ++s) {
      const int32_t bone = d.bones[v * k + s];
      const float w = d.weights[v * k + s];
      if (bone < 0)
        throw InvalidArgument("bones: " + slot(v, s) + " is negative (" + std::to_string(bone) +
                              ")");
      if (!std::isfinite(w)) throw InvalidArgument("weights: " + slot(v, s) + " is not finite");
      if (w < 0.0f)
        throw InvalidArgument("weights: " + slot(v, s) + " is negative (" + std::to_string(w) +
                              ")");
    }
  }
  for (int64_t t = 0; t < d.num_triangles; ++t)
    for (int c = 0; c < 3; ++c) {
      const int32_t i = d.triangles[3 * t + c];
      if (i < 0 || i >= d.num_vertices)
        throw InvalidArgument("triangles: triangle " + std::to_string(t) + " refers to vertex " +
                              std::to_string(i) + ", but there are " +
                              std::to_string(d.num_vertices) + " vertices");
    }
}

}  // namespace

CorResult compute_cor_centers(const CorDesc& desc, float* out_centers) {
  validate(desc, out_centers);
  CorResult result;
  if (desc.num_vertices == 0) return result;

  const VertexInfluences vi = merge_influences(desc);
  const PairGrid grid = bin_triangles(desc, vi);
  const double sigma = desc.sigma;
  const double inv_sigma2 = 1.0 / (sigma * sigma);
  const double tiny = kTinyDenominator * grid.total_area;

  // Each vertex on its own, in a fixed order: the same bits for any split.
  std::vector<uint8_t> fallback(static_cast<size_t>(desc.num_vertices), 0);
  parallel_for(desc.num_vertices, kMinVerticesPerChunk, desc.threads,
               [&](int64_t begin, int64_t end) {
                 for (int64_t v = begin; v < end; ++v) {
                   double c[3];
                   float* out = &out_centers[3 * v];
                   if (vertex_center(grid, vi, v, inv_sigma2, tiny, c)) {
                     for (int a = 0; a < 3; ++a) out[a] = static_cast<float>(c[a]);
                   } else {
                     for (int a = 0; a < 3; ++a) out[a] = desc.rest_positions[3 * v + a];
                     fallback[v] = 1;
                   }
                 }
               });
  for (uint8_t f : fallback) result.fallback_vertices += f;
  return result;
}

}  // namespace skinkit
