// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/dual_quaternion.hpp"

#include <glm/geometric.hpp>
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

}  // namespace skinkit
