// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/influences.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "skinkit/error.hpp"
#include "skinkit/parallel.hpp"

namespace skinkit {
namespace {

std::string at(int32_t vertex, int32_t entry) {
  return "vertex " + std::to_string(vertex) + " (entry " + std::to_string(entry) + ")";
}

}  // namespace

#define SK_FORCE_INLINE inline __attribute__((always_inline))

namespace {

// Vertices with at most this many entries are packed on the stack.
constexpr int32_t kSmall = 32;

struct Entry {
  double weight;  // double: repeated bones are summed (see below)
  int32_t bone;
};

// Stable insertion sort (the input is a handful of entries).
template <class Less>
void insertion_sort(Entry* e, int32_t n, Less less) {
  for (int32_t i = 1; i < n; ++i) {
    const Entry x = e[i];
    int32_t j = i;
    for (; j > 0 && less(x, e[j - 1]); --j) e[j] = e[j - 1];
    e[j] = x;
  }
}

// The distinct bones with non-zero weight of vertex v, or -1 if one of its
// entries is invalid (then the serial pass names it).
int32_t distinct_count(const SparseInfluences& in, int32_t num_bones, int32_t v,
                       std::vector<int32_t>& heap) {
  const int32_t b = in.offsets[v], e = in.offsets[v + 1];
  int32_t small[kSmall];
  int32_t* seen = small;
  if (e - b > kSmall) {
    heap.resize(static_cast<size_t>(e - b));
    seen = heap.data();
  }
  int32_t n = 0;
  for (int32_t j = b; j < e; ++j) {
    const int32_t bone = in.bones[j];
    const float w = in.weights[j];
    if (bone < 0 || bone >= num_bones || !std::isfinite(w) || w < 0.0f) return -1;
    if (w > 0.0f) seen[n++] = bone;
  }
  if (n <= 1) return n;
  if (n <= kSmall) {
    int32_t count = 0;
    for (int32_t i = 0; i < n; ++i) {
      bool repeat = false;
      for (int32_t j = 0; j < i && !repeat; ++j) repeat = seen[j] == seen[i];
      count += repeat ? 0 : 1;
    }
    return count;
  }
  std::sort(seen, seen + n);
  return static_cast<int32_t>(std::unique(seen, seen + n) - seen);
}

// The serial pass: throws for the first invalid entry, naming it.
void validate(const SparseInfluences& in, int32_t num_bones) {
  for (int32_t v = 0; v < in.num_vertices; ++v) {
    const int32_t b = in.offsets[v], e = in.offsets[v + 1];
    for (int32_t j = b; j < e; ++j) {
      const int32_t bone = in.bones[j];
      const float w = in.weights[j];
      if (bone < 0 || bone >= num_bones)
        throw InvalidArgument("bone_indices: " + at(v, j - b) + " refers to bone " +
                              std::to_string(bone) + ", but there are " +
                              std::to_string(num_bones) + " bones");
      if (!std::isfinite(w))
        throw InvalidArgument("bone_weights: " + at(v, j - b) + " is not finite");
      if (w < 0.0f)
        throw InvalidArgument("bone_weights: " + at(v, j - b) + " is negative (" +
                              std::to_string(w) + ")");
    }
  }
}

// Packs vertex v into its K slots; returns 1 if it was pruned, 2 if it was
// left at rest, else 0.
int pack_vertex(const SparseInfluences& in, int32_t v, int32_t k, int32_t rest_slot,
                bool smooth_pruning, int32_t* bones, float* weights, std::vector<Entry>& heap) {
  const int32_t b = in.offsets[v], e = in.offsets[v + 1];
  Entry small[kSmall];
  Entry* list = small;
  if (e - b > kSmall) {
    heap.resize(static_cast<size_t>(e - b));
    list = heap.data();
  }
  int32_t n = 0;
  for (int32_t j = b; j < e; ++j)
    if (in.weights[j] > 0.0f) list[n++] = {in.weights[j], in.bones[j]};
  // Merge duplicate bones (sum their weights, in input order).
  const auto by_bone = [](const Entry& a, const Entry& c) { return a.bone < c.bone; };
  if (n <= kSmall) insertion_sort(list, n, by_bone);
  else std::stable_sort(list, list + n, by_bone);
  int32_t m = 0;
  for (int32_t j = 0; j < n; ++j) {
    if (m > 0 && list[m - 1].bone == list[j].bone) list[m - 1].weight += list[j].weight;
    else list[m++] = list[j];
  }
  n = m;
  // Heaviest first; ties by bone index, so the result never depends on
  // input order.
  const auto heavier = [](const Entry& a, const Entry& c) {
    return a.weight != c.weight ? a.weight > c.weight : a.bone < c.bone;
  };
  if (n <= kSmall) insertion_sort(list, n, heavier);
  else std::sort(list, list + n, heavier);
  double total = 0.0;
  for (int32_t j = 0; j < n; ++j) total += list[j].weight;

  if (!(total > kMinTotalWeight)) {
    bones[0] = rest_slot;
    weights[0] = 1.0f;
    for (int32_t j = 1; j < k; ++j) {
      bones[j] = rest_slot;
      weights[j] = 0.0f;
    }
    return 2;
  }
  const int32_t kept = std::min(k, n);
  // Continuous pruning: subtract the largest dropped weight from the kept
  // ones, so a weight reaches zero exactly where its bone leaves the top K
  // and the surface does not crease there. (If that leaves nothing, the
  // kept weights are used as they are.)
  const double floor = smooth_pruning && n > k ? list[k].weight / total : 0.0;
  double kept_total = 0.0, reduced_total = 0.0;
  for (int32_t j = 0; j < kept; ++j) kept_total += list[j].weight;
  if (floor > 0.0)  // only then is reduced_total used
    for (int32_t j = 0; j < kept; ++j) reduced_total += std::max(0.0, list[j].weight / total - floor);
  const bool reduce = floor > 0.0 && reduced_total > 1e-12;
  for (int32_t j = 0; j < k; ++j) {
    if (j < kept) {
      bones[j] = list[j].bone;
      weights[j] = reduce ? static_cast<float>(std::max(0.0, list[j].weight / total - floor) /
                                               reduced_total)
                          : static_cast<float>(list[j].weight / kept_total);
    } else {
      bones[j] = list[0].bone;
      weights[j] = 0.0f;
    }
  }
  return n > k ? 1 : 0;
}

// The dense fast path: every vertex has exactly E entries (E <= 8, what
// from_dense and the Blender bridge give). Fixed-size loops and a sorting
// network instead of vectors and std::sort; the results are those of the
// general path (pack_vertex): repeated bones summed in input order, the same
// order (heaviest first, ties by bone index), the same sums in the same
// order, the same divisions.
constexpr int32_t kMaxDense = 8;

// Distinct non-zero bones of a dense vertex, or -1 if an entry is invalid.
template <int E>
SK_FORCE_INLINE int32_t dense_count(const int32_t* bones, const float* weights, int32_t nb) {
  uint32_t bad = 0;
  int32_t n = 0;
  bool nz[E];
  for (int i = 0; i < E; ++i) {
    uint32_t u;
    std::memcpy(&u, weights + i, sizeof u);
    // Negative (-0 aside), infinite or NaN, or a bone out of range.
    bad |= static_cast<uint32_t>(u > 0x80000000u) |
           static_cast<uint32_t>((u & 0x7f800000u) == 0x7f800000u) |
           static_cast<uint32_t>(static_cast<uint32_t>(bones[i]) >= static_cast<uint32_t>(nb));
    nz[i] = (u & 0x7fffffffu) != 0;
    bool repeat = false;
    for (int j = 0; j < i; ++j) repeat |= nz[j] & (bones[i] == bones[j]);
    n += nz[i] & !repeat;
  }
  return bad ? -1 : n;
}

// Packs a valid dense vertex without a repeated bone; as pack_vertex. The
// weights are then exact floats, so (weight bits, ~bone) is an exact sort key:
// non-negative floats order as their bits (-0 is taken as 0), and
// descending keys are heaviest first, ties by ascending bone. Branch-free
// (the order of random weights would defeat the branch predictor).
template <int E>
SK_FORCE_INLINE int pack_dense(const int32_t* in_bones, const float* in_weights, int32_t k,
                               int32_t rest_slot, bool smooth_pruning, int32_t* bones,
                               float* weights) {
  uint64_t key[E];
  for (int i = 0; i < E; ++i) {
    uint32_t u;
    std::memcpy(&u, in_weights + i, sizeof u);
    u &= 0x7fffffffu;
    key[i] = (static_cast<uint64_t>(u) << 32) | static_cast<uint32_t>(~in_bones[i]);
  }
  // Odd-even transposition network, descending.
  for (int pass = 0; pass < E; ++pass)
    for (int i = pass & 1; i + 1 < E; i += 2) {
      const uint64_t x = key[i], y = key[i + 1];
      key[i] = x > y ? x : y;
      key[i + 1] = x > y ? y : x;
    }
  double w[E];
  int32_t bone[E];
  int32_t n = 0;
  for (int i = 0; i < E; ++i) {
    const uint32_t u = static_cast<uint32_t>(key[i] >> 32);
    float f;
    std::memcpy(&f, &u, sizeof f);
    w[i] = f;
    bone[i] = static_cast<int32_t>(~static_cast<uint32_t>(key[i]));
    n += u != 0;
  }
  double total = 0.0;
  for (int i = 0; i < E; ++i) total += i < n ? w[i] : 0.0;
  if (!(total > kMinTotalWeight)) {
    bones[0] = rest_slot;
    weights[0] = 1.0f;
    for (int32_t j = 1; j < k; ++j) {
      bones[j] = rest_slot;
      weights[j] = 0.0f;
    }
    return 2;
  }
  const int32_t kept = std::min(k, n);
  const double floor = smooth_pruning && n > k ? w[k] / total : 0.0;
  double kept_total = 0.0, reduced_total = 0.0;
  for (int32_t j = 0; j < kept; ++j) kept_total += w[j];
  if (floor > 0.0)  // only then is reduced_total used
    for (int32_t j = 0; j < kept; ++j) reduced_total += std::max(0.0, w[j] / total - floor);
  const bool reduce = floor > 0.0 && reduced_total > 1e-12;
  for (int32_t j = 0; j < k; ++j) {
    if (j < kept) {
      bones[j] = bone[j];
      weights[j] = reduce ? static_cast<float>(std::max(0.0, w[j] / total - floor) / reduced_total)
                          : static_cast<float>(w[j] / kept_total);
    } else {
      bones[j] = bone[0];
      weights[j] = 0.0f;
    }
  }
  return n > k ? 1 : 0;
}

// Whether a dense vertex names one bone twice with non-zero weights.
template <int E>
SK_FORCE_INLINE bool has_repeat(const int32_t* bones, const float* weights) {
  bool repeat = false;
  for (int i = 1; i < E; ++i)
    for (int j = 0; j < i; ++j)
      repeat |= (bones[i] == bones[j]) & (weights[i] != 0.0f) & (weights[j] != 0.0f);
  return repeat;
}

template <int E>
int32_t dense_max_count(const SparseInfluences& in, int32_t nb, int64_t begin, int64_t end) {
  int32_t local = 0;
  for (int64_t v = begin; v < end; ++v) {
    const int32_t c = dense_count<E>(in.bones + v * E, in.weights + v * E, nb);
    if (c < 0) return -1;
    local = std::max(local, c);
  }
  return local;
}

template <int E>
void dense_pack_range(const SparseInfluences& in, int32_t /*nb*/, int32_t k, int32_t rest_slot,
                      bool smooth, int64_t begin, int64_t end, int32_t* out_bones,
                      float* out_weights, int32_t& pruned, int32_t& rest,
                      std::vector<Entry>& heap) {
  for (int64_t v = begin; v < end; ++v) {
    const size_t row = static_cast<size_t>(v) * k;
    const int32_t* b = in.bones + v * E;
    const float* w = in.weights + v * E;
    const int r = has_repeat<E>(b, w) ? pack_vertex(in, static_cast<int32_t>(v), k, rest_slot,
                                                    smooth, out_bones + row, out_weights + row,
                                                    heap)
                                      : pack_dense<E>(b, w, k, rest_slot, smooth, out_bones + row,
                                                      out_weights + row);
    pruned += r == 1;
    rest += r == 2;
  }
}

}  // namespace

PackedInfluences pack_influences(const SparseInfluences& in, int32_t num_bones,
                                 int32_t max_influences, int32_t rest_slot,
                                 bool smooth_pruning, int32_t threads) {
  const int32_t nv = in.num_vertices;
  if (nv < 0) throw InvalidArgument("num_vertices must be >= 0");
  if (nv > 0 && (!in.offsets || !in.bones || !in.weights))
    throw InvalidArgument("bone_indices/bone_weights: null pointer");
  if (nv > 0 && in.offsets[0] != 0)
    throw InvalidArgument("influence offsets must start at 0");
  // Every offset before any entry: bones and weights hold offsets[V]
  // entries, so an inner offset past that (the offsets then decrease later)
  // would have an earlier vertex read beyond their end.
  // Dense: every vertex has the same count E of entries (then the fast path).
  const int32_t step = nv > 0 ? in.offsets[1] - in.offsets[0] : 0;
  bool uniform = nv > 0 && step >= 1 && step <= kMaxDense;
  for (int32_t v = 0; v < nv; ++v) {
    if (in.offsets[v + 1] < in.offsets[v])
      throw InvalidArgument("influence offsets decrease at vertex " + std::to_string(v));
    uniform &= in.offsets[v + 1] - in.offsets[v] == step;
  }
  const int32_t dense = uniform ? step : 0;

  // Pass 1, in parallel: validate, and find the largest number of distinct
  // non-zero influences of any vertex (a repeated bone is one influence:
  // its weights are summed below). An invalid entry anywhere sends us to
  // the serial pass, which names the first one.
  std::atomic<int32_t> max_count{0};
  std::atomic<bool> bad{false};
  constexpr int64_t kBlock = 16384;
  parallel_for_blocks(nv, kBlock, kBlock, threads, [&](int64_t begin, int64_t end) {
    std::vector<int32_t> heap;
    int32_t local = 0;
    if (dense > 0) {
      switch (dense) {
#define SK_CASE(E) \
  case E: local = dense_max_count<E>(in, num_bones, begin, end); break;
        SK_CASE(1) SK_CASE(2) SK_CASE(3) SK_CASE(4) SK_CASE(5) SK_CASE(6) SK_CASE(7) SK_CASE(8)
#undef SK_CASE
      }
      if (local < 0) {
        bad.store(true);
        return;
      }
    }
    for (int64_t v = dense > 0 ? end : begin; v < end; ++v) {
      const int32_t c = distinct_count(in, num_bones, static_cast<int32_t>(v), heap);
      if (c < 0) {
        bad.store(true);
        return;
      }
      local = std::max(local, c);
    }
    int32_t prev = max_count.load();
    while (prev < local && !max_count.compare_exchange_weak(prev, local)) {
    }
  });
  if (bad.load()) validate(in, num_bones);

  PackedInfluences out;
  out.num_vertices = nv;
  int32_t k = max_influences > 0 ? std::min(max_influences, max_count.load()) : max_count.load();
  k = std::max(k, 1);
  out.per_vertex = k;
  // Every slot is written below (in parallel, so the pages are first
  // touched by the threads that fill them).
  out.bones.resize(static_cast<size_t>(nv) * k);
  out.weights.resize(static_cast<size_t>(nv) * k);

  // Pass 2, in parallel: each vertex's slots.
  std::atomic<int32_t> pruned{0}, rest{0};
  parallel_for_blocks(nv, kBlock, kBlock, threads, [&](int64_t begin, int64_t end) {
    std::vector<Entry> heap;
    int32_t local_pruned = 0, local_rest = 0;
    switch (dense) {
#define SK_CASE(E)                                                                             \
  case E:                                                                                      \
    dense_pack_range<E>(in, num_bones, k, rest_slot, smooth_pruning, begin, end,               \
                        out.bones.data(), out.weights.data(), local_pruned, local_rest, heap); \
    break;
      SK_CASE(1) SK_CASE(2) SK_CASE(3) SK_CASE(4) SK_CASE(5) SK_CASE(6) SK_CASE(7) SK_CASE(8)
#undef SK_CASE
    }
    for (int64_t v = dense > 0 ? end : begin; v < end; ++v) {
      const size_t row = static_cast<size_t>(v) * k;
      const int r = pack_vertex(in, static_cast<int32_t>(v), k, rest_slot, smooth_pruning,
                                &out.bones[row], &out.weights[row], heap);
      local_pruned += r == 1;
      local_rest += r == 2;
    }
    pruned += local_pruned;
    rest += local_rest;
  });
  out.pruned_vertices = pruned.load();
  out.rest_vertices = rest.load();
  return out;
}

}  // namespace skinkit
