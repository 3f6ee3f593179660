// SPDX-License-Identifier: GPL-3.0-or-later
// Unit dual quaternions for rigid transforms.
// Kavan, Collins, Zara, O'Sullivan: "Geometric skinning with approximate dual
// quaternion blending", ACM TOG 2008.
#pragma once

#include <glm/mat4x4.hpp>

namespace skinkit {

// real = rotation quaternion (w, x, y, z); dual = 0.5 * (0, t) * real.
// Stored as 8 floats so that the per-vertex blend is a flat weighted sum.
struct DualQuatf {
  float real[4];  // w, x, y, z
  float dual[4];  // w, x, y, z
};

// Dual quaternion of the rigid part of m: the rotation of its upper 3x3 made
// orthonormal from its first two columns (Gram-Schmidt; the third follows by
// cross product, so a reflection is dropped too), and the translation of its
// last column; canonical real.w >= 0. Scale and shear are dropped (see README).
// A zero first or second column gives NaN, which BoundSkin reports.
DualQuatf dual_quaternion_from_rigid(const glm::dmat4& m);

}  // namespace skinkit
