// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/bound_skin.hpp"

#include <cmath>
#include <string>

#include <glm/matrix.hpp>

#include "skinkit/error.hpp"
#include "skinkit/skeleton.hpp"

namespace skinkit {
namespace {

void require_finite(const float* data, size_t count, const char* name) {
  for (size_t i = 0; i < count; ++i)
    if (!std::isfinite(data[i]))
      throw InvalidArgument(std::string(name) + ": vertex " + std::to_string(i / 3) +
                            " is not finite");
}

Affine3f to_affine3f(const glm::dmat4& m) {
  Affine3f a;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) a.m[4 * r + c] = static_cast<float>(m[c][r]);
  return a;
}

glm::dmat4 load_space(const double* m16, const char* name) {
  if (!m16) return glm::dmat4(1.0);
  const glm::dmat4 m = load_row_major(m16);
  if (!is_invertible(m)) throw InvalidArgument(std::string(name) + " is singular or not finite");
  return m;
}

bool is_finite(const DualQuatf& q) {
  for (int e = 0; e < 4; ++e)
    if (!std::isfinite(q.real[e]) || !std::isfinite(q.dual[e])) return false;
  return true;
}

}  // namespace

BoundSkin::BoundSkin(const BindDesc& desc) {
  if (desc.num_vertices < 0) throw InvalidArgument("rest_positions: negative vertex count");
  if (desc.num_bones < 0 || desc.num_bones > (1 << 24))
    throw InvalidArgument("bind_matrices: bone count must be in [0, 16777216]");
  if (desc.num_vertices > 0 && !desc.rest_positions)
    throw InvalidArgument("rest_positions: null pointer");
  if (desc.num_bones > 0 && !desc.bind_matrices)
    throw InvalidArgument("bind_matrices: null pointer");
  if (desc.influences.num_vertices != desc.num_vertices)
    throw InvalidArgument("bone_indices: influences are given for " +
                          std::to_string(desc.influences.num_vertices) + " vertices, the mesh has " +
                          std::to_string(desc.num_vertices));
  num_vertices_ = desc.num_vertices;
  num_bones_ = desc.num_bones;
  const size_t n3 = 3 * static_cast<size_t>(num_vertices_);
  require_finite(desc.rest_positions, n3, "rest_positions");
  rest_positions_.assign(desc.rest_positions, desc.rest_positions + n3);
  if (desc.rest_normals) {
    require_finite(desc.rest_normals, n3, "rest_normals");
    rest_normals_.assign(desc.rest_normals, desc.rest_normals + n3);
  }
  inverse_bind_.resize(num_bones_);
  for (int32_t i = 0; i < num_bones_; ++i) {
    const glm::dmat4 m = load_row_major(desc.bind_matrices + 16 * static_cast<size_t>(i));
    if (!is_invertible(m))
      throw InvalidArgument("bind_matrices[" + std::to_string(i) +
                            "] is singular or not finite (zero-length or zero-scale bone?)");
    inverse_bind_[i] = glm::inverse(m);
  }
  influences_ = pack_influences(desc.influences, num_bones_, desc.max_influences,
                                /*rest_slot=*/num_bones_);
  lbs_palette_.resize(num_bones_ + 1);
  dqs_palette_.resize(num_bones_ + 1);
  lbs_palette_[num_bones_] = to_affine3f(glm::dmat4(1.0));
  dqs_palette_[num_bones_] = DualQuatf{{1, 0, 0, 0}, {0, 0, 0, 0}};
}

void BoundSkin::deform(const DeformDesc& desc) {
  if (desc.num_bones != num_bones_)
    throw InvalidArgument("pose_matrices: the skin is bound to " + std::to_string(num_bones_) +
                          " bones, got " + std::to_string(desc.num_bones));
  if (num_bones_ > 0 && !desc.pose_matrices) throw InvalidArgument("pose_matrices: null pointer");
  if (num_vertices_ > 0 && !desc.out_positions)
    throw InvalidArgument("out_positions: null pointer");
  if (desc.out_normals && rest_normals_.empty())
    throw InvalidArgument("out_normals: the skin was bound without rest normals");
  if (desc.method != Method::kLBS && desc.method != Method::kDQS)
    throw InvalidArgument("method: unknown skinning method " +
                          std::to_string(static_cast<int32_t>(desc.method)));

  const glm::dmat4 pre = load_space(desc.object_to_skeleton, "object_to_skeleton");
  const glm::dmat4 post = load_space(desc.skeleton_to_object, "skeleton_to_object");
  for (int32_t i = 0; i < num_bones_; ++i) {
    const glm::dmat4 pose = load_row_major(desc.pose_matrices + 16 * static_cast<size_t>(i));
    if (!is_finite(pose))
      throw InvalidArgument("pose_matrices[" + std::to_string(i) + "] is not finite");
    const glm::dmat4 skin = pose * inverse_bind_[i];
    if (desc.method == Method::kLBS) {
      lbs_palette_[i] = to_affine3f(post * skin * pre);
    } else {
      dqs_palette_[i] = dual_quaternion_from_rigid(skin);
      if (!is_finite(dqs_palette_[i]))
        throw InvalidArgument("pose_matrices[" + std::to_string(i) +
                              "] has no rotation (zero scale?)");
    }
  }

  SkinningJob job;
  job.num_vertices = num_vertices_;
  job.influences_per_vertex = influences_.per_vertex;
  job.rest_positions = desc.rest_positions ? desc.rest_positions : rest_positions_.data();
  job.rest_normals = rest_normals_.empty() ? nullptr : rest_normals_.data();
  job.bones = influences_.bones.data();
  job.weights = influences_.weights.data();
  job.output_offsets = desc.output_offsets;
  job.out_positions = desc.out_positions;
  job.out_normals = desc.out_normals;
  if (desc.method == Method::kLBS) {
    job.lbs_palette = lbs_palette_.data();
    run_lbs(job);
  } else {
    job.dqs_palette = dqs_palette_.data();
    job.pre = to_affine3f(pre);
    job.post = to_affine3f(post);
    run_dqs(job);
  }
}

}  // namespace skinkit
