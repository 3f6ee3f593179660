// SPDX-License-Identifier: GPL-3.0-or-later
// Skeleton: bone hierarchy and the matrices skinning needs.
//
// Conventions used throughout SkinKit:
//  - matrices cross the public API as row-major 4x4 doubles (numpy's (B,4,4)
//    layout and Blender's Matrix[row][col]); they act on column vectors:
//    p' = M * p;
//  - "armature space" is the space of the whole skeleton (Blender: armature
//    object space); "local" is relative to the parent bone.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/mat4x4.hpp>

namespace skinkit {

// Reads one row-major 4x4 (16 doubles) into a glm matrix (column-major).
glm::dmat4 load_row_major(const double* m16);
// Writes a glm matrix as 16 row-major doubles.
void store_row_major(const glm::dmat4& m, double* m16);

// Bone hierarchy. parents[i] is the parent of bone i or -1 for a root; bones
// are topologically ordered (parents[i] < i), as Blender's and glTF's are
// after sorting.
struct Skeleton {
  std::vector<int32_t> parents;      // #B
  std::vector<glm::dmat4> rest_armature;  // #B rest (bind) matrices, armature space

  int32_t num_bones() const { return static_cast<int32_t>(parents.size()); }
  // Throws InvalidArgument when parents are out of order or out of range,
  // or a rest matrix is singular or not finite.
  void validate() const;
};

// Throws InvalidArgument (naming `parents`) unless every parents[i] is -1 or
// in [0, i).
void validate_parents(const int32_t* parents, int32_t num_bones);

// model[i] = model[parents[i]] * local[i] (local[i] for roots).
// parents: #B; local, model: #B matrices. model may not alias local.
void local_to_model(const std::vector<int32_t>& parents, const glm::dmat4* local,
                    glm::dmat4* model);

// Skinning (deformation) matrices: S[i] = pose_armature[i] * inverse(rest_armature[i]),
// the transform that carries a rest-pose point rigidly attached to bone i to
// its posed position, both in armature space. inverse_rest: #B.
void skinning_matrices(int32_t num_bones, const glm::dmat4* pose_armature,
                       const glm::dmat4* inverse_rest, glm::dmat4* out);

// True when every entry of the matrix is finite.
bool is_finite(const glm::dmat4& m);

// True when m is finite and its determinant is a normal (not zero, not
// subnormal) double: the one invertibility test SkinKit uses.
bool is_invertible(const glm::dmat4& m);

}  // namespace skinkit
