// SPDX-License-Identifier: GPL-3.0-or-later
// Bind-time optimized centers of rotation for COR skinning (Le & Hodgins,
// "Real-time Skeletal Skinning with Optimized Centers of Rotation",
// SIGGRAPH 2016, section 4). Per vertex i with weights w_i:
//
//   p*_i = sum_t s(w_i, w_t) a_t c_t / sum_t s(w_i, w_t) a_t
//
// over the triangles t of the rest mesh, with a_t the area, c_t the
// centroid and w_t the mean of the weights of t's three vertices, and
//
//   s(w_p, w_v) = sum_{j != k} w_pj w_pk w_vj w_vk exp(-(w_pj w_vk - w_pk w_vj)^2 / sigma^2)
//
// over ordered pairs of distinct bones. A vertex whose denominator is zero
// or below 1e-24 of the mesh's area (a single influence, or no triangle with
// area shares two of its bones) gets its own rest position: COR skinning
// then equals LBS for it.
#pragma once

#include <cstdint>

namespace skinkit {

// Inputs of compute_cor_centers, all caller-owned. Bone ids are opaque
// (palette slots, say): any id >= 0. A vertex may repeat a bone (its weights
// are summed); zero weights contribute nothing, so the packed layout of
// influences.hpp (empty slots repeat the heaviest bone with weight 0) can be
// passed as is. Weights are normalized per vertex before use.
struct CorDesc {
  int32_t num_vertices = 0;
  const float* rest_positions = nullptr;  // #V by 3, rest, object space
  int32_t num_triangles = 0;
  const int32_t* triangles = nullptr;     // #T by 3 vertex indices in [0, #V)
  int32_t influences_per_vertex = 0;      // K >= 1
  const int32_t* bones = nullptr;         // #V by K bone ids >= 0
  const float* weights = nullptr;         // #V by K, finite, >= 0
  float sigma = 0.1f;                     // > 0, width of the similarity kernel
  int32_t threads = 0;                    // <= 0: default_thread_count()
};

struct CorResult {
  int32_t fallback_vertices = 0;  // vertices given their own rest position
};

// Writes #V by 3 centers (rest, object space) into out_centers.
//
// Cost: O(T K^2) to bin the triangles, then per vertex its bone pairs times
// the occupied cells of each pair's weight grid (see cor.cpp), not O(V T).
// The centers match the formula above to better than 1e-4 of the mesh's
// size (~1e-5 for smooth weights) for sigma >= 2.5e-4; the grid stops
// refining below that. The result is the same,
// bit for bit, for every thread count.
//
// Throws InvalidArgument, naming the argument, on negative counts, null
// pointers, K < 1, triangle indices out of range, non-finite positions,
// negative bone ids, negative or non-finite weights, or sigma not > 0.
// Zero-area and repeated triangles are accepted (zero area counts for
// nothing; a repeated triangle counts twice).
CorResult compute_cor_centers(const CorDesc& desc, float* out_centers);

}  // namespace skinkit
