// SPDX-License-Identifier: GPL-3.0-or-later
// BoundSkin: everything computed once at bind time (packed influences, rest
// positions and normals, inverse bind matrices, per-vertex blend factors and
// centers of rotation) plus the per-frame scratch palettes, so deform()
// neither allocates nor validates per vertex.
// The OpenSubdiv split: build once per topology, apply every frame.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/mat4x4.hpp>

#include "skinkit/influences.hpp"
#include "skinkit/skinning.hpp"

namespace skinkit {

struct BindDesc {
  int32_t num_vertices = 0;
  const float* rest_positions = nullptr;  // #V by 3, object space of the mesh
  const float* rest_normals = nullptr;    // #V by 3 or null
  int32_t num_bones = 0;
  const double* bind_matrices = nullptr;  // #B row-major 4x4, rest, armature space
  SparseInfluences influences;            // bone indices in [0, #B)
  int32_t max_influences = 0;             // <= 0: keep all
  bool smooth_pruning = false;            // see pack_influences
  int32_t threads = 0;                    // for packing; <= 0: default_thread_count()
};

// How DQS treats bone scale (see skinning.hpp): kTwoPhase is Kavan's linear
// phase before the rigid blend and Blender 3.x's Preserve Volume; kPivot is
// Blender 4.0+'s, which takes each bone's scale about the vertex.
enum class DqsScale : int32_t { kTwoPhase = 0, kPivot = 1 };

struct DeformDesc {
  Method method = Method::kLBS;
  DqsScale dqs_scale = DqsScale::kTwoPhase;  // DQS and BLEND
  int32_t num_bones = 0;                  // must equal the bound #B
  const double* pose_matrices = nullptr;  // #B row-major 4x4, posed, armature space
  // Row-major 4x4 maps between the mesh's object space and armature space;
  // null means identity. Blender: object_to_armature = armature.matrix_world^-1
  // * mesh.matrix_world, armature_to_object its inverse.
  const double* object_to_armature = nullptr;
  const double* armature_to_object = nullptr;
  // #V by 3 or null: this frame's undeformed shape (Blender: the mesh after
  // its shape keys) to skin instead of the bound rest positions. Offsets are
  // then relative to it. Non-finite values propagate to the output.
  const float* rest_positions = nullptr;
  bool output_offsets = false;
  float* out_positions = nullptr;        // #V by 3
  float* out_normals = nullptr;          // #V by 3 or null; needs rest normals
  const float* rest_tangents = nullptr;  // #V by 3 or null, rest object space
  float* out_tangents = nullptr;         // #V by 3 or null; needs rest_tangents
  // Instead of deforming: #V by 12, each vertex's map (rest object space ->
  // deformed object space) as a row-major 3x4; out_positions may then be null.
  float* out_matrices = nullptr;
  int32_t threads = 0;                   // <= 0: default_thread_count()
  int32_t isa = -1;                      // an Isa, or -1 for best_isa()
};

class BoundSkin {
 public:
  // Throws InvalidArgument on any invalid input.
  explicit BoundSkin(const BindDesc& desc);

  // Per-vertex LBS -> DQS factors for Method::kBlend (#V, clamped to [0, 1];
  // non-finite values are refused); null clears them.
  void set_blend_factors(const float* factors);
  // Centers of rotation for Method::kCOR (#V by 3, rest object space), e.g.
  // from compute_cor_centers; null clears them.
  void set_centers(const float* centers);

  // Throws InvalidArgument on wrong bone count, non-finite or singular pose
  // or space matrices, missing buffers, or a method whose per-vertex data
  // (blend factors, centers) was not set. Not safe to call concurrently on
  // one BoundSkin (it reuses its palettes); distinct skins are independent.
  void deform(const DeformDesc& desc);

  int32_t num_vertices() const { return num_vertices_; }
  int32_t num_bones() const { return num_bones_; }
  int32_t influences_per_vertex() const { return influences_.per_vertex; }
  int32_t pruned_vertices() const { return influences_.pruned_vertices; }
  int32_t rest_vertices() const { return influences_.rest_vertices; }
  bool has_normals() const { return !rest_normals_.empty(); }
  bool has_blend_factors() const { return !blend_factors_.empty(); }
  bool has_centers() const { return !centers_.empty(); }
  const PackedInfluences& influences() const { return influences_; }
  const float* rest_positions() const { return rest_positions_.data(); }
  // Whether the last deform() took bone scale into account (some bone had it).
  bool last_frame_scaled() const { return last_scaled_; }

  // From this many vertices, deform() writes the positions (LBS, and DQS,
  // COR and BLEND without bone scale) with streaming stores where they are
  // 16-byte aligned and no normals or tangents are asked for: past the
  // caches' size the output cannot stay cached until it is read, and
  // writing a line without reading it first saves 12 of the 56 bytes an LBS
  // vertex moves (docs/performance.md). The same bits either way.
  static constexpr int32_t kStreamMinVertices = 1 << 18;
  // Whether the last deform() wrote with streaming stores.
  bool last_frame_streamed() const { return last_streamed_; }
  // The DQ blend's sign rule (each influence in the heaviest one's
  // hemisphere): palettes up to this size get a per-frame table of signs
  // (<= 64 KB) instead of a dot product per influence, where the mesh has
  // at least as many influences (#V x K) as the table has entries.
  static constexpr int32_t kMaxSignTableSlots = 128;
  // Up to this many palette slots (and from as many vertices as slots^2) the
  // DQ entries are also kept with each pivot's signs applied (slots^2
  // entries of 32 bytes: 288 KB at 96, within a core's L2), which saves the
  // sign's load and multiply per influence.
  static constexpr int32_t kMaxSignedPaletteSlots = 96;

 private:
  int32_t num_vertices_ = 0;
  int32_t num_bones_ = 0;
  std::vector<float> rest_positions_;  // #V by 3
  std::vector<float> rest_normals_;    // #V by 3 or empty
  std::vector<float> blend_factors_;   // #V or empty
  std::vector<float> centers_;         // #V by 3 or empty
  std::vector<glm::dmat4> bind_;          // #B
  std::vector<glm::dmat4> inverse_bind_;  // #B
  PackedInfluences influences_;        // palette slot #B is the identity
  // influences_.bones narrowed, when the palette (#B + 1 slots) fits: what
  // the per-frame kernels read (a quarter or half of the bytes).
  std::vector<uint8_t, UninitializedAllocator<uint8_t>> bones_u8_;
  std::vector<uint16_t, UninitializedAllocator<uint16_t>> bones_u16_;
  // Per-frame scratch, #B+1 each (see SkinningJob for their spaces).
  std::vector<ColumnAffine> lbs_palette_;
  std::vector<DualQuatf> dq_palette_;
  std::vector<ColumnAffine> scale_palette_;
  std::vector<ColumnAffine> cor_palette_;
  std::vector<float> sign_table_;
  std::vector<DualQuatf> signed_dq_;
  bool last_scaled_ = false;
  bool last_streamed_ = false;
};

}  // namespace skinkit
