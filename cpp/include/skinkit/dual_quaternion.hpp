// SPDX-License-Identifier: GPL-3.0-or-later
// Unit dual quaternions for rigid transforms.
// Kavan, Collins, Zara, O'Sullivan: "Geometric skinning with approximate dual
// quaternion blending", ACM TOG 2008.
#pragma once

#include <glm/mat4x4.hpp>

namespace skinkit {

// real = rotation quaternion (w, x, y, z); dual = 0.5 * (0, t) * real.
// Stored as 8 floats so that the per-vertex blend is a flat weighted sum.
struct alignas(32) DualQuatf {
  float real[4];  // w, x, y, z
  float dual[4];  // w, x, y, z
};

// Dual quaternion of the rigid part of m: the rotation of its upper 3x3 made
// orthonormal from its first two columns (Gram-Schmidt; the third follows by
// cross product, so a reflection is dropped too), and the translation of its
// last column; canonical real.w >= 0. Scale and shear are dropped (see README).
// A zero first or second column gives NaN, which BoundSkin reports.
DualQuatf dual_quaternion_from_rigid(const glm::dmat4& m);

// A bone's skinning transform B = pose * rest^-1 split as B = rigid * scale,
// Blender's way (mat4_to_dquat): when B carries scale or shear (the posed
// bone's axes are not unit within 1e-4, B's 3x3 is not orthonormal within
// 1e-5, or det(B) < 0), the posed bone frame is made orthonormal around its
// Y axis (its length axis): rigid = that frame * rest^-1, and scale =
// rest * (frame^-1 * pose) * rest^-1, a scale/shear about the bone's rest
// head in armature space. Otherwise rigid = B and scale = identity.
struct RigidScale {
  glm::dmat4 rigid;
  glm::dmat4 scale;
  bool scaled = false;
};
RigidScale split_rigid_scale(const glm::dmat4& rest, const glm::dmat4& pose);
// The same, given rest^-1 and B = pose * rest^-1 already (per frame: no
// inverse of the rest matrix per bone).
RigidScale split_rigid_scale(const glm::dmat4& rest, const glm::dmat4& inv_rest,
                             const glm::dmat4& pose, const glm::dmat4& b);

}  // namespace skinkit
