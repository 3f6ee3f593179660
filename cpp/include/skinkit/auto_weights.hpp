// SPDX-License-Identifier: GPL-3.0-or-later
// Automatic skinning weights by heat diffusion (Baran & Popovic, "Automatic
// Rigging and Animation of 3D Characters", SIGGRAPH 2007), made robust for
// the meshes artists have:
//
//  - vertices closer than a tolerance relative to the mesh size are welded
//    first (unmerged duplicates, "every face its own island"), degenerate and
//    zero-area triangles are dropped, so no Laplacian row is empty;
//  - the Laplacian is the cotangent one (linear finite elements, negative
//    weights of obtuse angles kept, so the operator does not depend on how
//    the surface is triangulated and converges as it is refined; a sliver's
//    weights bounded by a floor on its area, which keeps each triangle's part
//    semi-definite) plus a small graph term, so it stays connected on
//    non-manifold and inner-face meshes; the weights, solved, are clipped to
//    [0, 1];
//  - per vertex, as Blender's bone heat: the sources are the bones at its
//    nearest distance (within 1e-4 of it; equally near bones share the heat),
//    the distance d / (0.5 (cos + 1.001)) with cos between the vertex normal
//    and the direction from the bone (thin parts keep the bone inside them),
//    each only if visible (a ray to the bone's closest point that crosses no
//    other triangle; a nearest bone behind a surface gives no heat, and the
//    vertex takes its weights from the surface around it): H = k/d^2, the
//    system (C + M H) w_b = M H p_b, symmetric positive definite, factored
//    once and solved for every bone in parallel;
//  - normals from a winding made consistent per connected piece and turned
//    to face away from the bones, so flipped faces do not change the result;
//  - a connected piece of the mesh that sees no bone (an eye in its socket,
//    teeth, an inner layer) takes the weights of the nearest weighted surface;
//    if no vertex sees any bone, visibility is ignored;
//  - all tolerances are relative to the mesh's bounding-box diagonal, so the
//    result does not depend on scene scale.
//
// With the bones' hierarchy (bone_parents), a bone with two or more children
// also has as sources the connectors from its segment to those of its
// children's heads that lie off it (the hips to the legs and the spine, the
// chest to the arms and the neck): the skin between moves with the parent.
//
// Every vertex ends with weights summing to one on at most max_influences
// bones. With the bones' hierarchy (bone_parents), the weight of each bone
// pruned from a vertex goes to the kept bone whose motion is nearest its own
// there: the one with the least sum of the vertex's distances to the heads
// of the bones between them in the hierarchy (the joints whose turn would
// move the two apart); without it the kept weights are scaled to sum to one.
#pragma once

#include <cstdint>

namespace skinkit {

struct AutoWeightsDesc {
  int32_t num_vertices = 0;
  const float* positions = nullptr;   // #V by 3, rest, mesh object space
  int32_t num_triangles = 0;
  const int32_t* triangles = nullptr; // #T by 3 vertex indices in [0, #V)
  int32_t num_bones = 0;
  const float* bone_heads = nullptr;  // #B by 3, same space as positions
  const float* bone_tails = nullptr;  // #B by 3
  // #B or null: each bone's parent among the #B, or -1 (a root; also for a
  // bone whose parent is not one of them: give the nearest ancestor that is).
  const int32_t* bone_parents = nullptr;
  int32_t max_influences = 4;         // K >= 1
  int32_t smoothing = 0;              // Laplacian smoothing passes of the weights
  bool visibility = true;             // false: every bone counts as visible
  int32_t threads = 0;                // <= 0: default_thread_count()
};

struct AutoWeightsReport {
  int32_t welded_vertices = 0;      // vertices merged into another
  int32_t dropped_triangles = 0;    // degenerate or zero-area
  int32_t components = 0;           // connected pieces (after welding)
  int32_t hidden_components = 0;    // pieces that see no bone
  int32_t copied_vertices = 0;      // weights taken from the nearest weighted surface
  int32_t unseen_vertices = 0;      // vertices that see no bone (weighted by diffusion)
  int32_t visibility_ignored = 0;   // 1 if no vertex saw any bone
};

// Writes #V by K bone indices and weights (heaviest first; unused slots have
// weight 0 and repeat the heaviest bone). Throws InvalidArgument, naming the
// argument, on null pointers, bad counts, indices out of range, non-finite
// coordinates, zero-length bones (head == tail), parents out of range or in
// a cycle, or an empty mesh with bones missing.
AutoWeightsReport compute_auto_weights(const AutoWeightsDesc& desc, int32_t* out_bones,
                                       float* out_weights);

}  // namespace skinkit
