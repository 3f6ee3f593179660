// SPDX-License-Identifier: GPL-3.0-or-later
// Per-frame skinning kernels. Every method computes, per vertex, one affine
// map M_v (rest object space -> deformed object space) from the vertex's
// influences, then p' = M_v p, n' ~ cof(M_v) n (the inverse transpose up to a
// positive factor: the map that face normals follow), t' ~ A_v t (tangents
// follow the linear part A_v). Normals and tangents are renormalized.
//
// LBS:   M_v = sum_k w_k M_k (Magnenat-Thalmann et al. 1988).
// DQS:   M_v = P * DLB(sum_k s_k w_k q_k) * sum_k w_k S_k (Kavan et al. 2008,
//        with the separate linear phase S for bone scale and shear; S_k is
//        the identity for a bone without scale). This is Blender 3.x's
//        Preserve Volume. Pivot mode (Blender 4.0+): each bone's scale is
//        taken about the vertex instead, so bone k contributes the rigid map
//        with q_k's rotation that takes the vertex to S_k's image of it (its
//        dual part gains 1/2 q_k (0, S_k p - p)); the blended S then only
//        shapes normals and tangents. The sign s_k is chosen
//        against the vertex's heaviest influence (the pivot): s_k = +1 if
//        dot(real(q_k), real(q_pivot)) >= 0, else -1. Blender instead compares
//        with the running sum in vertex-group order; both agree for up to two
//        influences and whenever the bone rotations of one vertex lie within
//        180 degrees of each other.
// COR:   Le & Hodgins 2016: rotation R of the blended quaternion (same signs as
//        DQS), translation through the vertex's center of rotation c_v:
//        M_v p = P (R S (p - c_v) + sum_k w_k L_k c_v), with L_k the LBS
//        palette in the same space as the quaternions.
// BLEND: M_v = (1 - f_v) M_v(LBS) + f_v M_v(DQS), f_v in [0, 1] per vertex.
//
// "DQ space" is where quaternions are blended. When the mesh-to-armature map
// is rigid, BoundSkin conjugates every bone's transform into object space, so
// DQ space is object space and P is the identity; otherwise DQ space is the
// armature space, S_k includes the object-to-armature map and P maps back.
#pragma once

#include <cstdint>

#include "skinkit/dual_quaternion.hpp"

namespace skinkit {

enum class Method : int32_t { kLBS = 0, kDQS = 1, kBlend = 2, kCOR = 3 };
constexpr int32_t kNumMethods = 4;

// An affine map p' = A p + t stored by columns, each padded to four floats:
// (A e0, 0), (A e1, 0), (A e2, 0), (t, 0). 64 bytes, one cache line, one
// AVX-512 register: the per-vertex blend is a weighted sum of these.
struct alignas(64) ColumnAffine {
  float c[16];
};
constexpr ColumnAffine kIdentityAffine{{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0}};

// The loop a job runs, chosen once per frame. "Rigid" variants skip the
// linear scale phase (no bone has scale and DQ space is object space).
enum class Kernel : int32_t {
  kLBS,
  kDQSRigid,
  kDQSScaled,
  kDQSPivot,
  kCORRigid,
  kCORScaled,
  kBlendRigid,
  kBlendScaled,
  kBlendPivot,
};

// Inputs of one deformation, all caller-owned; nothing is allocated. The
// palettes and the dual quaternions must be aligned to their types.
struct SkinningJob {
  Kernel kernel = Kernel::kLBS;
  int32_t influences_per_vertex = 0;      // K
  const float* rest_positions = nullptr;  // #V by 3, rest, object space
  const float* rest_normals = nullptr;    // #V by 3 or null
  const float* rest_tangents = nullptr;   // #V by 3 or null
  const int32_t* bones = nullptr;         // #V by K palette slots, heaviest first
  // The same slots in 1 or 2 bytes each, for palettes of up to 256 or 65536
  // slots (fewer bytes per frame); the per-frame kernels read the first of
  // bones_u8, bones_u16, bones that is set (run_vertex_matrices: bones).
  const uint8_t* bones_u8 = nullptr;
  const uint16_t* bones_u16 = nullptr;
  const float* weights = nullptr;         // #V by K, sum to one
  const float* blend_factors = nullptr;   // #V (BLEND)
  const float* centers = nullptr;         // #V by 3, rest object space (COR)

  const ColumnAffine* lbs_palette = nullptr;    // object space -> object space (LBS, BLEND)
  const DualQuatf* dq_palette = nullptr;    // rigid part, DQ space (DQS, COR, BLEND)
  // Optional: sign_table[a * palette_size + b] = +1 or -1, the sign of
  // dot(real(q_a), real(q_b)) >= 0 (the DQS sign rule), precomputed per frame
  // for small palettes so the loop does a lookup instead of a dot product.
  const float* sign_table = nullptr;
  // Optional, for smaller palettes still: signed_dq[a * palette_size + b] =
  // sign_table[a * palette_size + b] * dq_palette[b], the entries with the
  // sign already applied (one load and one multiply-add per influence).
  const DualQuatf* signed_dq = nullptr;
  int32_t palette_size = 0;
  const ColumnAffine* scale_palette = nullptr;  // object space -> DQ space ("Scaled" kernels)
  const ColumnAffine* cor_palette = nullptr;    // object space -> DQ space, full affine (COR)
  ColumnAffine pre = kIdentityAffine;   // object -> DQ space ("Pivot")
  ColumnAffine post = kIdentityAffine;  // DQ space -> object ("Scaled", "Pivot")

  bool output_offsets = false;        // write deformed - rest instead of deformed
  // Write the outputs with streaming stores (they bypass the caches): for
  // outputs much larger than the caches, every output 16-byte aligned.
  bool stream_outputs = false;
  float* out_positions = nullptr;     // #V by 3
  float* out_normals = nullptr;       // #V by 3 or null (needs rest_normals)
  float* out_tangents = nullptr;      // #V by 3 or null (needs rest_tangents)
  // run_vertex_matrices only: #V by 12, each vertex's map as a row-major 3x4.
  float* out_matrices = nullptr;
};

// Instruction sets the kernels are compiled for; the best one the CPU has is
// chosen at run time. kScalar is the portable x86-64 baseline (SSE2) and the
// reference the others are tested against.
enum class Isa : int32_t { kScalar = 0, kAvx2 = 1, kAvx512 = 2 };

// The best Isa this CPU supports (SKINKIT_ISA=scalar|avx2|avx512 lowers it).
Isa best_isa();
bool isa_supported(Isa isa);
const char* isa_name(Isa isa);

// Runs the job's kernel over vertices [begin, end) with the given Isa (which
// must be supported). Preconditions are the caller's (BoundSkin checks them
// at bind time); the loop neither validates nor branches per vertex.
void run_skinning(const SkinningJob& job, int64_t begin, int64_t end, Isa isa);

// Writes job.out_matrices for vertices [begin, end): the map each vertex's
// rest position goes through (baseline instruction set; not per frame).
void run_vertex_matrices(const SkinningJob& job, int64_t begin, int64_t end);

}  // namespace skinkit
