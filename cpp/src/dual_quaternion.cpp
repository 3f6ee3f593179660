// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/dual_quaternion.hpp"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include <glm/gtc/quaternion.hpp>

namespace skinkit {

DualQuatf dual_quaternion_from_rigid(const glm::dmat4& m) {
  // Orthonormalize the rotation part (Gram-Schmidt on columns), so that a
  // matrix carrying scale still yields a unit rotation.
  glm::dvec3 x = glm::normalize(glm::dvec3(m[0]));
  glm::dvec3 y = glm::dvec3(m[1]);
  y = glm::normalize(y - glm::dot(y, x) * x);
  glm::dvec3 z = glm::cross(x, y);
  glm::dquat q = glm::quat_cast(glm::dmat3(x, y, z));
  if (q.w < 0.0) q = -q;
  q = glm::normalize(q);
  const glm::dvec3 t(m[3]);
  // dual = 0.5 * (0, t) * q
  const glm::dquat d = 0.5 * (glm::dquat(0.0, t.x, t.y, t.z) * q);
  DualQuatf out;
  out.real[0] = static_cast<float>(q.w);
  out.real[1] = static_cast<float>(q.x);
  out.real[2] = static_cast<float>(q.y);
  out.real[3] = static_cast<float>(q.z);
  out.dual[0] = static_cast<float>(d.w);
  out.dual[1] = static_cast<float>(d.x);
  out.dual[2] = static_cast<float>(d.y);
  out.dual[3] = static_cast<float>(d.z);
  return out;
}

namespace {

bool is_orthonormal(const glm::dmat3& m, double eps) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double d = glm::dot(m[i], m[j]) - (i == j ? 1.0 : 0.0);
      if (std::abs(d) > eps) return false;
    }
  return true;
}

// Blender's orthogonalize_m4(m, 1): keep Y, Z = normalize(X x Y), X = Y x Z.
// A bone scaled to (nearly) nothing has no rotation left to keep, and the
// split must still be exact (rigid * scale = pose) with a finite rotation:
// Y gone (scale 0 along the bone, or everywhere), the identity, which is
// what Blender's own split reads from the empty matrix; X gone or along Y,
// Z completes the frame, or, gone too, any axis across Y. The scale part
// then carries the collapse exactly, so a vertex on that bone alone lands
// where the pose puts it.
glm::dmat3 rotation_frame(const glm::dmat3& m) {
  constexpr double kTiny = 1e-9;
  const double ylen = glm::length(m[1]);
  if (!(ylen > kTiny)) return glm::dmat3(1.0);
  const glm::dvec3 y = m[1] / ylen;
  glm::dvec3 z = glm::cross(m[0], y);
  double zlen = glm::length(z);
  if (!(zlen > kTiny * glm::length(m[0])) || !(zlen > kTiny)) {
    z = m[2] - glm::dot(m[2], y) * y;
    zlen = glm::length(z);
    if (!(zlen > kTiny)) {
      const glm::dvec3 across = std::abs(y.x) < 0.5 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
      z = glm::cross(across, y);
      zlen = glm::length(z);
    }
  }
  z /= zlen;
  return glm::dmat3(glm::cross(y, z), y, z);
}

}  // namespace

RigidScale split_rigid_scale(const glm::dmat4& rest, const glm::dmat4& pose) {
  const glm::dmat4 inv_rest = glm::inverse(rest);
  return split_rigid_scale(rest, inv_rest, pose, pose * inv_rest);
}

RigidScale split_rigid_scale(const glm::dmat4& rest, const glm::dmat4& inv_rest,
                             const glm::dmat4& pose, const glm::dmat4& b) {
  const glm::dvec3 size(glm::length(glm::dvec3(pose[0])), glm::length(glm::dvec3(pose[1])),
                        glm::length(glm::dvec3(pose[2])));
  const glm::dvec3 dscale = size - glm::dvec3(1.0);
  RigidScale out;
  const glm::dmat3 b3(b);
  if (is_orthonormal(b3, 1e-5) && glm::determinant(b3) >= 0.0 &&
      glm::dot(dscale, dscale) <= 1e-8) {
    out.rigid = b;
    out.scale = glm::dmat4(1.0);
    return out;
  }
  const glm::dmat3 axes = rotation_frame(glm::dmat3(pose));
  glm::dmat4 frame(1.0);
  frame[0] = glm::dvec4(axes[0], 0.0);
  frame[1] = glm::dvec4(axes[1], 0.0);
  frame[2] = glm::dvec4(axes[2], 0.0);
  frame[3] = pose[3];
  out.rigid = frame * inv_rest;
  out.scale = rest * (glm::inverse(frame) * pose) * inv_rest;
  out.scaled = true;
  return out;
}

}  // namespace skinkit
