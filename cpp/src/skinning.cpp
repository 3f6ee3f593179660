// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/skinning.hpp"

#include <cmath>

namespace skinkit {
namespace {

inline void apply_affine(const float* m, const float* p, float* out) {
  out[0] = m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3];
  out[1] = m[4] * p[0] + m[5] * p[1] + m[6] * p[2] + m[7];
  out[2] = m[8] * p[0] + m[9] * p[1] + m[10] * p[2] + m[11];
}

inline void apply_linear(const float* m, const float* n, float* out) {
  out[0] = m[0] * n[0] + m[1] * n[1] + m[2] * n[2];
  out[1] = m[4] * n[0] + m[5] * n[1] + m[6] * n[2];
  out[2] = m[8] * n[0] + m[9] * n[1] + m[10] * n[2];
}

// Cofactor matrix cof(A) = det(A) A^-T of the 3x3 part of a row-major 3x4,
// written as a row-major 3x4 with zero translation. With a0, a1, a2 the
// columns of A, cof(A) has columns a1 x a2, a2 x a0, a0 x a1.
inline void cofactor(const float* m, float* out) {
  const float a0[3] = {m[0], m[4], m[8]};
  const float a1[3] = {m[1], m[5], m[9]};
  const float a2[3] = {m[2], m[6], m[10]};
  const float c0[3] = {a1[1] * a2[2] - a1[2] * a2[1], a1[2] * a2[0] - a1[0] * a2[2],
                       a1[0] * a2[1] - a1[1] * a2[0]};
  const float c1[3] = {a2[1] * a0[2] - a2[2] * a0[1], a2[2] * a0[0] - a2[0] * a0[2],
                       a2[0] * a0[1] - a2[1] * a0[0]};
  const float c2[3] = {a0[1] * a1[2] - a0[2] * a1[1], a0[2] * a1[0] - a0[0] * a1[2],
                       a0[0] * a1[1] - a0[1] * a1[0]};
  for (int r = 0; r < 3; ++r) {
    out[4 * r + 0] = c0[r];
    out[4 * r + 1] = c1[r];
    out[4 * r + 2] = c2[r];
    out[4 * r + 3] = 0.0f;
  }
}

inline void normalize3(float* n) {
  const float len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  // A degenerate normal stays zero rather than becoming NaN.
  const float inv = len2 > 0.0f ? 1.0f / std::sqrt(len2) : 0.0f;
  n[0] *= inv;
  n[1] *= inv;
  n[2] *= inv;
}

}  // namespace

void run_lbs(const SkinningJob& job) {
  const int32_t k = job.influences_per_vertex;
  const bool normals = job.out_normals && job.rest_normals;
  for (int32_t v = 0; v < job.num_vertices; ++v) {
    const int32_t* bones = job.bones + static_cast<size_t>(v) * k;
    const float* weights = job.weights + static_cast<size_t>(v) * k;
    float blended[12] = {0};
    for (int32_t j = 0; j < k; ++j) {
      const float* m = job.lbs_palette[bones[j]].m;
      const float w = weights[j];
      for (int e = 0; e < 12; ++e) blended[e] += w * m[e];
    }
    const float* p = job.rest_positions + 3 * static_cast<size_t>(v);
    float* out = job.out_positions + 3 * static_cast<size_t>(v);
    apply_affine(blended, p, out);
    if (job.output_offsets) {
      out[0] -= p[0];
      out[1] -= p[1];
      out[2] -= p[2];
    }
    if (normals) {
      float cof[12];
      cofactor(blended, cof);
      float* n = job.out_normals + 3 * static_cast<size_t>(v);
      apply_linear(cof, job.rest_normals + 3 * static_cast<size_t>(v), n);
      normalize3(n);
    }
  }
}

void run_dqs(const SkinningJob& job) {
  const int32_t k = job.influences_per_vertex;
  const bool normals = job.out_normals && job.rest_normals;
  float pre_cof[12], post_cof[12];
  cofactor(job.pre.m, pre_cof);
  cofactor(job.post.m, post_cof);
  for (int32_t v = 0; v < job.num_vertices; ++v) {
    const int32_t* bones = job.bones + static_cast<size_t>(v) * k;
    const float* weights = job.weights + static_cast<size_t>(v) * k;
    const float* pivot = job.dqs_palette[bones[0]].real;
    float r[4] = {0, 0, 0, 0}, d[4] = {0, 0, 0, 0};
    for (int32_t j = 0; j < k; ++j) {
      const DualQuatf& q = job.dqs_palette[bones[j]];
      const float dot = q.real[0] * pivot[0] + q.real[1] * pivot[1] + q.real[2] * pivot[2] +
                        q.real[3] * pivot[3];
      const float w = std::copysign(weights[j], dot);
      for (int e = 0; e < 4; ++e) {
        r[e] += w * q.real[e];
        d[e] += w * q.dual[e];
      }
    }
    // Rotation of the non-unit quaternion r scaled by |r|^2, and translation
    // 2 * vec(d * conj(r)); both divided by |r|^2 (the DLB normalization).
    const float w = r[0], x = r[1], y = r[2], z = r[3];
    const float len2 = w * w + x * x + y * y + z * z;
    const float inv = 1.0f / len2;  // len2 >= (heaviest weight)^2 > 0
    const float rot[12] = {
        (w * w + x * x - y * y - z * z) * inv, 2 * (x * y - w * z) * inv, 2 * (x * z + w * y) * inv,
        2 * (-d[0] * x + w * d[1] - d[2] * z + y * d[3]) * inv,
        2 * (x * y + w * z) * inv, (w * w - x * x + y * y - z * z) * inv, 2 * (y * z - w * x) * inv,
        2 * (-d[0] * y + d[1] * z - x * d[3] + w * d[2]) * inv,
        2 * (x * z - w * y) * inv, 2 * (y * z + w * x) * inv, (w * w - x * x - y * y + z * z) * inv,
        2 * (-d[0] * z + x * d[2] + w * d[3] - d[1] * y) * inv};
    const float* p = job.rest_positions + 3 * static_cast<size_t>(v);
    float a[3], b[3];
    apply_affine(job.pre.m, p, a);
    apply_affine(rot, a, b);
    float* out = job.out_positions + 3 * static_cast<size_t>(v);
    apply_affine(job.post.m, b, out);
    if (job.output_offsets) {
      out[0] -= p[0];
      out[1] -= p[1];
      out[2] -= p[2];
    }
    if (normals) {
      float* n = job.out_normals + 3 * static_cast<size_t>(v);
      apply_linear(pre_cof, job.rest_normals + 3 * static_cast<size_t>(v), a);
      apply_linear(rot, a, b);
      apply_linear(post_cof, b, n);
      normalize3(n);
    }
  }
}

}  // namespace skinkit
