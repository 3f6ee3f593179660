// SPDX-License-Identifier: GPL-3.0-or-later
// BoundSkin: everything computed once at bind time (packed influences, rest
// positions and normals, inverse bind matrices) plus the per-frame scratch
// palettes, so deform() neither allocates nor validates per vertex.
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
  const double* bind_matrices = nullptr;  // #B row-major 4x4, rest, skeleton (armature) space
  SparseInfluences influences;            // bone indices in [0, #B)
  int32_t max_influences = 0;             // <= 0: keep all
};

struct DeformDesc {
  Method method = Method::kLBS;
  int32_t num_bones = 0;                  // must equal the bound #B
  const double* pose_matrices = nullptr;  // #B row-major 4x4, posed, skeleton space
  // Row-major 4x4 maps between the mesh's object space and skeleton space;
  // null means identity. Blender: object_to_skeleton = armature.matrix_world^-1
  // * mesh.matrix_world, skeleton_to_object its inverse.
  const double* object_to_skeleton = nullptr;
  const double* skeleton_to_object = nullptr;
  // #V by 3 or null: this frame's undeformed shape (Blender: the mesh after
  // its shape keys) to skin instead of the bound rest positions. Offsets are
  // then relative to it. Non-finite values propagate to the output.
  const float* rest_positions = nullptr;
  bool output_offsets = false;
  float* out_positions = nullptr;  // #V by 3
  float* out_normals = nullptr;    // #V by 3 or null; needs rest normals
};

class BoundSkin {
 public:
  // Throws InvalidArgument on any invalid input.
  explicit BoundSkin(const BindDesc& desc);

  // Throws InvalidArgument on wrong bone count, non-finite or singular pose
  // or space matrices, or missing buffers. Not safe to call concurrently on
  // one BoundSkin (it reuses its palettes); distinct skins are independent.
  void deform(const DeformDesc& desc);

  int32_t num_vertices() const { return num_vertices_; }
  int32_t num_bones() const { return num_bones_; }
  int32_t influences_per_vertex() const { return influences_.per_vertex; }
  int32_t pruned_vertices() const { return influences_.pruned_vertices; }
  int32_t rest_vertices() const { return influences_.rest_vertices; }
  bool has_normals() const { return !rest_normals_.empty(); }

 private:
  int32_t num_vertices_ = 0;
  int32_t num_bones_ = 0;
  std::vector<float> rest_positions_;  // #V by 3
  std::vector<float> rest_normals_;    // #V by 3 or empty
  std::vector<glm::dmat4> inverse_bind_;  // #B
  PackedInfluences influences_;        // palette slot #B is the identity
  std::vector<Affine3f> lbs_palette_;   // #B+1, scratch
  std::vector<DualQuatf> dqs_palette_;  // #B+1, scratch
};

}  // namespace skinkit
