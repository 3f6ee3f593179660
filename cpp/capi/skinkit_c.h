/* SPDX-License-Identifier: GPL-3.0-or-later
 * SkinKit C ABI: the only symbols the shared library exports.
 *
 * Rules every entry point follows:
 *  - never throws, never aborts on bad input: it returns a status code, and
 *    skinkit_last_error() gives a message for the calling thread;
 *  - arrays are flat and C-contiguous; sizes are passed explicitly; matrices
 *    are row-major 4x4 doubles acting on column vectors (p' = M p);
 *  - every buffer is naturally aligned for its element type (4 bytes for
 *    float and int32, 8 for double) and holds at least what its description
 *    says; a negative count, or one that disagrees with a handle's, is
 *    refused before the buffer it sizes is read;
 *  - outputs go into caller-owned buffers; bind-time data lives in opaque
 *    handles created and destroyed explicitly.
 */
#ifndef SKINKIT_C_H
#define SKINKIT_C_H

#include <stdint.h>

#if defined(_WIN32)
#define SKINKIT_API __declspec(dllexport)
#else
#define SKINKIT_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped whenever a signature below changes; the Python gateway refuses a
 * library whose version it does not know. */
#define SKINKIT_ABI_VERSION 4

enum skinkit_status {
  SKINKIT_OK = 0,
  SKINKIT_ERROR_INVALID_ARGUMENT = 1, /* caller's input; message says which argument */
  SKINKIT_ERROR_OUT_OF_MEMORY = 2,
  SKINKIT_ERROR_INTERNAL = 3
};

enum skinkit_method {
  SKINKIT_METHOD_LBS = 0,   /* linear blend skinning */
  SKINKIT_METHOD_DQS = 1,   /* dual quaternion skinning, bone scale in a linear phase */
  SKINKIT_METHOD_BLEND = 2, /* per-vertex LBS -> DQS blend (skinkit_skin_set_blend_factors) */
  SKINKIT_METHOD_COR = 3    /* optimized centers of rotation (skinkit_skin_compute_centers) */
};

enum skinkit_bind_flags {
  /* Continuous top-K pruning: subtract the (K+1)-th largest weight from the
   * kept ones before renormalizing, so limiting influences does not crease. */
  SKINKIT_BIND_SMOOTH_PRUNING = 1u
};

enum skinkit_deform_flags {
  /* Write deformed - rest into out_positions instead of deformed positions. */
  SKINKIT_DEFORM_OUTPUT_OFFSETS = 1u,
  /* DQS/BLEND with scaled bones: take each bone's scale about the vertex
   * (Blender 4.0+'s Preserve Volume) instead of the linear phase before the
   * rigid blend (Kavan et al.; Blender 3.x). */
  SKINKIT_DEFORM_DQS_SCALE_PIVOT = 2u
};
/* The names before every flag carried its enum's prefix (same values). */
#define SKINKIT_OUTPUT_OFFSETS SKINKIT_DEFORM_OUTPUT_OFFSETS
#define SKINKIT_DQS_SCALE_PIVOT SKINKIT_DEFORM_DQS_SCALE_PIVOT

typedef struct skinkit_skin skinkit_skin;

SKINKIT_API int32_t skinkit_abi_version(void);

/* Message of the last failed call on this thread ("" after a success). The
 * pointer stays valid until the next SkinKit call on the same thread. */
SKINKIT_API const char* skinkit_last_error(void);

/* Binds a mesh to a skeleton.
 * rest_positions: #V by 3 float, mesh object space (rest shape).
 * rest_normals:   #V by 3 float or NULL (then out_normals is unavailable).
 * bind_matrices:  #B row-major 4x4 double, each bone's rest matrix in
 *                 armature space.
 * influence_offsets: #V+1 int32 (CSR): offsets[0] = 0, non-decreasing (all
 *                 checked before an entry is read); influence_bones /
 *                 influence_weights: offsets[V] entries each, not NULL when
 *                 #V > 0; bones in [0, #B); weights finite and >= 0, any count
 *                 per vertex; zero weights are dropped, a repeated bone's
 *                 weights summed; weights are normalized per vertex; a vertex
 *                 whose total is <= 1e-4 stays at rest.
 * max_influences: keep the K heaviest per vertex and renormalize; <= 0 keeps all.
 * flags: skinkit_bind_flags.
 * On success *out_skin owns a new handle (free with skinkit_skin_destroy);
 * on failure it is set to NULL. */
SKINKIT_API int32_t skinkit_skin_create(int32_t num_vertices, const float* rest_positions,
                                        const float* rest_normals, int32_t num_bones,
                                        const double* bind_matrices,
                                        const int32_t* influence_offsets,
                                        const int32_t* influence_bones,
                                        const float* influence_weights, int32_t max_influences,
                                        uint32_t flags, skinkit_skin** out_skin);

/* Per-vertex LBS -> DQS factors for SKINKIT_METHOD_BLEND: #V floats, 0 = LBS,
 * 1 = DQS, clamped to [0, 1]; NaN or infinity is refused. NULL clears them. */
SKINKIT_API int32_t skinkit_skin_set_blend_factors(skinkit_skin* skin, int32_t num_vertices,
                                                   const float* factors);

/* Centers of rotation for SKINKIT_METHOD_COR: #V by 3 float, rest object
 * space (for example saved from skinkit_skin_compute_centers). NULL clears. */
SKINKIT_API int32_t skinkit_skin_set_centers(skinkit_skin* skin, int32_t num_vertices,
                                             const float* centers);

/* Computes the optimized centers of rotation (Le & Hodgins 2016) from the
 * bound rest positions, the packed weights and the mesh's triangles (#T by 3
 * int32 vertex indices), in parallel, and keeps them in the skin.
 * sigma: the weight-similarity width (<= 0: the paper's 0.1).
 * out_centers: #V by 3 float or NULL, receives them (to cache them).
 * out_fallback_vertices: NULL or the count of vertices that share no two
 * bones with any triangle and use their own position (COR = LBS there). */
SKINKIT_API int32_t skinkit_skin_compute_centers(skinkit_skin* skin, int32_t num_triangles,
                                                 const int32_t* triangles, float sigma,
                                                 float* out_centers,
                                                 int32_t* out_fallback_vertices);

/* Frees a handle; NULL is ignored. */
SKINKIT_API void skinkit_skin_destroy(skinkit_skin* skin);

/* Sizes of a bound skin; any output pointer may be NULL. */
SKINKIT_API int32_t skinkit_skin_info(const skinkit_skin* skin, int32_t* num_vertices,
                                      int32_t* num_bones, int32_t* influences_per_vertex,
                                      int32_t* pruned_vertices, int32_t* rest_vertices);

/* Deforms one frame. Allocation-free.
 * pose_matrices: #B row-major 4x4 double, posed bone matrices in armature space
 *                (Blender: pose_bone.matrix).
 * object_to_armature, armature_to_object: row-major 4x4 double or NULL for
 *                identity (Blender: armature.matrix_world^-1 @ mesh.matrix_world
 *                and its inverse).
 * rest_positions: #V by 3 float or NULL: this frame's undeformed shape (for
 *                example after shape keys) instead of the bound rest shape.
 * out_positions: #V by 3 float, mesh object space.
 * out_normals:   #V by 3 float or NULL.
 * rest_tangents: #V by 3 float or NULL; out_tangents: #V by 3 or NULL (needs
 *                rest_tangents). Normals follow the inverse transpose of each
 *                vertex's linear map, tangents the map itself; both unit length
 *                (zero where the input vector or the map is degenerate).
 * flags: skinkit_deform_flags.
 * Finite inputs give finite outputs where every intermediate fits in a float
 * (no method makes a NaN or an infinity of its own); non-finite
 * rest_positions or rest_tangents propagate to their vertices.
 * Runs on the threads and instruction set of skinkit_configure.
 * Not thread-safe for concurrent calls on the same handle. */
SKINKIT_API int32_t skinkit_skin_deform(skinkit_skin* skin, int32_t method, int32_t num_bones,
                                        const double* pose_matrices,
                                        const double* object_to_armature,
                                        const double* armature_to_object,
                                        const float* rest_positions, uint32_t flags,
                                        float* out_positions, float* out_normals,
                                        const float* rest_tangents, float* out_tangents);

/* Automatic weights by robust heat diffusion (see cpp/include/skinkit/auto_weights.hpp).
 * positions: #V by 3 float, triangles: #T by 3 int32, bone_heads / bone_tails:
 * #B by 3 float, all in one space (the mesh's object space). bone_parents:
 * NULL or #B int32, each bone's parent among them or -1: a weight pruned by
 * max_influences then goes to the kept bone nearest its bone in the
 * hierarchy, instead of the kept weights being scaled up. flags: bit 0 =
 * ignore visibility. out_bones / out_weights: #V by max_influences, heaviest
 * first, weights summing to one. out_report: NULL or 7 int32: welded vertices,
 * dropped triangles, components, hidden components, copied vertices, unseen
 * vertices, visibility ignored (0/1). Bones so far from the mesh, for its
 * size, that their heat vanishes in double precision (some 1e5 of its sizes;
 * fewer with sliver triangles) can leave the heat system unsolvable:
 * INVALID_ARGUMENT then, naming it. */
#define SKINKIT_AUTO_WEIGHTS_NO_VISIBILITY 1u
SKINKIT_API int32_t skinkit_auto_weights(int32_t num_vertices, const float* positions,
                                         int32_t num_triangles, const int32_t* triangles,
                                         int32_t num_bones, const float* bone_heads,
                                         const float* bone_tails, const int32_t* bone_parents,
                                         int32_t max_influences,
                                         int32_t smoothing, uint32_t flags, int32_t* out_bones,
                                         float* out_weights, int32_t* out_report);

/* Each vertex's map for this pose (what skinkit_skin_deform applies to its
 * rest position), as #V by 12 floats, row-major 3x4 (rest object space ->
 * deformed object space). Same arguments as skinkit_skin_deform; flags may
 * hold SKINKIT_DEFORM_DQS_SCALE_PIVOT. For inverting the skinning (correctives). */
SKINKIT_API int32_t skinkit_skin_vertex_matrices(skinkit_skin* skin, int32_t method,
                                                 int32_t num_bones, const double* pose_matrices,
                                                 const double* object_to_armature,
                                                 const double* armature_to_object,
                                                 uint32_t flags, float* out_matrices);

/* out_positions = base + sum_c weights[c] * deltas[c]: count deltas of
 * num_vertices by 3 floats each, contiguous (C by V by 3); base and
 * out_positions V by 3 (may be the same buffer). The correctives'
 * bind-space offsets, per frame. */
SKINKIT_API int32_t skinkit_apply_deltas(int32_t count, int32_t num_vertices, const float* deltas,
                                         const float* weights, const float* base,
                                         float* out_positions);

/* Threads for deform (<= 0: all cores, or the SKINKIT_THREADS environment
 * variable; at most 256, larger requests are taken as 256) and instruction set (-1: the best this CPU has; 0 scalar
 * baseline, 1 AVX2, 2 AVX-512; refused if the CPU lacks it). Process-wide. */
SKINKIT_API int32_t skinkit_configure(int32_t threads, int32_t isa);

/* *out_equal = 1 if the num_bytes bytes at a and b are the same, else 0;
 * the two ranges are read in parallel blocks on deform's threads (the
 * one-shot functions' test of whether a call's inputs are the previous
 * call's). a and b may be NULL only when num_bytes is 0. */
SKINKIT_API int32_t skinkit_equal_bytes(const void* a, const void* b, int64_t num_bytes,
                                        int32_t* out_equal);

/* The instruction set and thread count deform uses now; either may be NULL. */
SKINKIT_API int32_t skinkit_runtime_info(int32_t* isa, int32_t* threads);

/* out_armature[i] = out_armature[parents[i]] * local[i]; parents[i] in [-1, i)
 * ("model" in the name is armature space).
 * local, out_armature: #B row-major 4x4 double (may not alias). */
SKINKIT_API int32_t skinkit_local_to_model(int32_t num_bones, const int32_t* parents,
                                           const double* local, double* out_armature);

/* out_matrices[i] = pose_armature[i] * inverse(rest_armature[i]); all #B
 * row-major 4x4 double, armature space. */
SKINKIT_API int32_t skinkit_skinning_matrices(int32_t num_bones, const double* pose_armature,
                                              const double* rest_armature, double* out_matrices);

#ifdef __cplusplus
}
#endif

/* Analytic IK: its own header, same rules. */
#include "skinkit_ik.h"

#endif /* SKINKIT_C_H */
