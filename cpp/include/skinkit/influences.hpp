// SPDX-License-Identifier: GPL-3.0-or-later
// Sparse per-vertex bone influences, packed once at bind time into a fixed
// number K of (bone, weight) slots per vertex so the per-frame loops run
// without branches.
#pragma once

#include <cstdint>
#include <memory>
#include <new>
#include <utility>
#include <vector>

namespace skinkit {

// Below this total weight a vertex is left at rest, as Blender's Armature
// modifier does (armature_deform.c: `if (contrib > 0.0001f)`).
constexpr float kMinTotalWeight = 1e-4f;

// Influences of #V vertices in compressed sparse rows: the influences of
// vertex v are entries offsets[v] .. offsets[v+1]-1 of bones/weights.
// Any count per vertex, any order, duplicates allowed (they are summed).
struct SparseInfluences {
  int32_t num_vertices = 0;
  const int32_t* offsets = nullptr;  // #V+1, offsets[0] == 0, non-decreasing
  const int32_t* bones = nullptr;    // #nnz bone indices in [0, num_bones)
  const float* weights = nullptr;    // #nnz weights, finite and >= 0
};

// A std::allocator whose resize() leaves new elements uninitialized (for
// buffers that are filled right after, in parallel).
template <class T>
struct UninitializedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitializedAllocator<U>;
  };
  UninitializedAllocator() = default;
  template <class U>
  UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

// K slots per vertex, heaviest first, weights summing to one.
// A vertex whose total weight is <= kMinTotalWeight gets one slot of weight 1
// on `rest_slot` (a bone index reserved by the caller for the identity
// transform) and zeros elsewhere. Empty slots carry weight 0 on the vertex's
// heaviest bone, so they change nothing in LBS and DQS alike.
struct PackedInfluences {
  int32_t num_vertices = 0;
  int32_t per_vertex = 0;        // K >= 1
  std::vector<int32_t, UninitializedAllocator<int32_t>> bones;  // #V by K
  std::vector<float, UninitializedAllocator<float>> weights;     // #V by K
  int32_t pruned_vertices = 0;   // vertices that had more than K influences
  int32_t rest_vertices = 0;     // vertices left at rest (no usable weight)
};

// Validates and packs. max_influences <= 0 keeps every influence (K = the
// largest number of distinct bones with non-zero weight of any vertex);
// otherwise the K largest are kept and renormalized. smooth_pruning: where a
// vertex has more than K influences, the (K+1)-th largest normalized weight
// is first subtracted from the kept ones (clamped at zero), so that limiting
// influences does not crease the surface where the set of the K heaviest
// bones changes. Throws InvalidArgument naming `bone_indices`/`bone_weights`
// for out-of-range bones, NaN, infinite or negative weights, bad offsets
// (the first one, in vertex order). Runs on up to `threads` threads (<= 0:
// the default count); the result does not depend on how many.
PackedInfluences pack_influences(const SparseInfluences& in, int32_t num_bones,
                                 int32_t max_influences, int32_t rest_slot,
                                 bool smooth_pruning = false, int32_t threads = 0);

}  // namespace skinkit
