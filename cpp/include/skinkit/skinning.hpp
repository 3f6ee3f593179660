// SPDX-License-Identifier: GPL-3.0-or-later
// Per-frame skinning kernels: linear blend skinning and dual quaternion
// skinning of positions and, optionally, normals.
//
// LBS: p' = sum_k w_k S_k p (Magnenat-Thalmann et al. 1988).
// DQS: p' = DLB(sum_k s_k w_k q_k)(p), Kavan et al. 2008, with the sign s_k
// chosen against the vertex's heaviest influence (the pivot): s_k = +1 if
// dot(real(q_k), real(q_pivot)) >= 0, else -1. Blender instead compares with
// the running sum in vertex-group order; both agree for up to two influences
// and whenever the bone rotations of one vertex lie within 180 degrees of
// each other, which is every practical pose.
//
// Normals: LBS uses the cofactor of the blended 3x3 (inverse transpose up to
// a positive factor, and exactly the map (A e1) x (A e2) = cof(A)(e1 x e2)
// that face normals follow); DQS rotates by the blended rotation.
#pragma once

#include <cstdint>

#include "skinkit/dual_quaternion.hpp"

namespace skinkit {

enum class Method : int32_t { kLBS = 0, kDQS = 1 };

// A row-major 3x4 affine transform: p' = A p + t, rows (a00 a01 a02 t0) ...
struct Affine3f {
  float m[12];
};

// Inputs of one deformation, all caller-owned; nothing is allocated.
struct SkinningJob {
  int32_t num_vertices = 0;
  int32_t influences_per_vertex = 0;      // K
  const float* rest_positions = nullptr;  // #V by 3, rest, object space
  const float* rest_normals = nullptr;    // #V by 3 or null
  const int32_t* bones = nullptr;         // #V by K, heaviest first
  const float* weights = nullptr;         // #V by K, sum to one

  // LBS: one matrix per palette slot, taking rest object space to deformed
  // object space. Index rest_slot (if any) must hold the identity.
  const Affine3f* lbs_palette = nullptr;
  // DQS: one dual quaternion per palette slot, in the skinning space, and the
  // affine maps object -> skinning space (pre) and skinning -> object (post).
  // Blender skins in armature space: pre = armature^-1 * mesh world.
  const DualQuatf* dqs_palette = nullptr;
  Affine3f pre{{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0}};
  Affine3f post{{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0}};

  bool output_offsets = false;       // write deformed - rest instead of deformed
  float* out_positions = nullptr;    // #V by 3
  float* out_normals = nullptr;      // #V by 3 or null (needs rest_normals)
};

// Preconditions are the caller's (checked at bind time by BoundSkin); these
// loops do not validate and do not branch per vertex on the method.
void run_lbs(const SkinningJob& job);
void run_dqs(const SkinningJob& job);

}  // namespace skinkit
