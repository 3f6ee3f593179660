// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/skeleton.hpp"

#include <cmath>
#include <string>

#include <glm/matrix.hpp>

#include "skinkit/error.hpp"

namespace skinkit {

glm::dmat4 load_row_major(const double* m16) {
  glm::dmat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[c][r] = m16[4 * r + c];
  return m;
}

void store_row_major(const glm::dmat4& m, double* m16) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m16[4 * r + c] = m[c][r];
}

bool is_finite(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

bool is_invertible(const glm::dmat4& m) {
  return is_finite(m) && std::isnormal(glm::determinant(m));
}

void validate_parents(const int32_t* parents, int32_t num_bones) {
  for (int32_t i = 0; i < num_bones; ++i)
    if (parents[i] < -1 || parents[i] >= i)
      throw InvalidArgument("parents: bone " + std::to_string(i) + " has parent " +
                            std::to_string(parents[i]) +
                            "; parents must be -1 or a smaller index");
}

void Skeleton::validate() const {
  if (rest_armature.size() != parents.size())
    throw InvalidArgument("rest_matrices: expected one per bone (" +
                          std::to_string(parents.size()) + "), got " +
                          std::to_string(rest_armature.size()));
  validate_parents(parents.data(), num_bones());
  for (size_t i = 0; i < parents.size(); ++i) {
    if (!is_invertible(rest_armature[i]))
      throw InvalidArgument("rest_matrices[" + std::to_string(i) +
                            "] is singular or not finite (zero-length bone?)");
  }
}

void local_to_model(const std::vector<int32_t>& parents, const glm::dmat4* local,
                    glm::dmat4* model) {
  for (size_t i = 0; i < parents.size(); ++i)
    model[i] = parents[i] < 0 ? local[i] : model[parents[i]] * local[i];
}

void skinning_matrices(int32_t num_bones, const glm::dmat4* pose_armature,
                       const glm::dmat4* inverse_rest, glm::dmat4* out) {
  for (int32_t i = 0; i < num_bones; ++i) out[i] = pose_armature[i] * inverse_rest[i];
}

}  // namespace skinkit
