// SPDX-License-Identifier: GPL-3.0-or-later
// Small builders shared by the core's unit tests.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat4x4.hpp>

#include "skinkit/skeleton.hpp"

namespace skinkit::test {

inline std::vector<double> row_major(const std::vector<glm::dmat4>& ms) {
  std::vector<double> out(16 * ms.size());
  for (size_t i = 0; i < ms.size(); ++i) store_row_major(ms[i], &out[16 * i]);
  return out;
}

inline glm::dmat4 rotation(double angle, glm::dvec3 axis, glm::dvec3 pivot = {0, 0, 0}) {
  return glm::translate(glm::dmat4(1.0), pivot) *
         glm::rotate(glm::dmat4(1.0), angle, glm::normalize(axis)) *
         glm::translate(glm::dmat4(1.0), -pivot);
}

// A tube along +Z from 0 to `length`: rings x segments vertices with their
// outward normals, weights blending bone 0 (z < length/2) into bone 1.
struct Tube {
  std::vector<float> positions, normals;
  std::vector<int32_t> offsets, bones;
  std::vector<float> weights;
  int32_t num_vertices = 0;
};

inline Tube make_tube(int rings = 12, int segments = 8, double length = 2.0, double radius = 0.25) {
  Tube t;
  for (int r = 0; r < rings; ++r) {
    const double z = length * r / (rings - 1);
    for (int s = 0; s < segments; ++s) {
      const double a = 2.0 * M_PI * s / segments;
      const double x = radius * std::cos(a), y = radius * std::sin(a);
      t.positions.insert(t.positions.end(), {float(x), float(y), float(z)});
      t.normals.insert(t.normals.end(), {float(std::cos(a)), float(std::sin(a)), 0.0f});
      const double u = std::clamp((z - 0.35 * length) / (0.3 * length), 0.0, 1.0);
      const double w1 = u * u * (3 - 2 * u);
      t.offsets.push_back(int32_t(t.bones.size()));
      if (w1 < 1.0) {
        t.bones.push_back(0);
        t.weights.push_back(float(1.0 - w1));
      }
      if (w1 > 0.0) {
        t.bones.push_back(1);
        t.weights.push_back(float(w1));
      }
    }
  }
  t.num_vertices = rings * segments;
  t.offsets.push_back(int32_t(t.bones.size()));
  return t;
}

}  // namespace skinkit::test
