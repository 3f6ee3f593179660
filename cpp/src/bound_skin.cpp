// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/bound_skin.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include <glm/matrix.hpp>

#include "skinkit/error.hpp"
#include "skinkit/parallel.hpp"
#include "skinkit/skeleton.hpp"

namespace skinkit {
namespace {

void require_finite(const float* data, size_t count, const char* name) {
  // A branch-free test of the exponent bits, 1024 values at a time (it
  // vectorizes); the exact place is looked for only once one is found.
  for (size_t b = 0; b < count; b += 1024) {
    const size_t e = std::min(count, b + 1024);
    uint32_t bad = 0;
    for (size_t i = b; i < e; ++i) {
      uint32_t u;
      std::memcpy(&u, data + i, sizeof u);
      bad |= static_cast<uint32_t>((u & 0x7f800000u) == 0x7f800000u);
    }
    if (!bad) continue;
    for (size_t i = b; i < e; ++i)
      if (!std::isfinite(data[i]))
        throw InvalidArgument(std::string(name) + ": vertex " + std::to_string(i / 3) +
                              " is not finite");
  }
}

ColumnAffine to_affine(const glm::dmat4& m) {
  ColumnAffine a;
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 3; ++r) a.c[4 * c + r] = static_cast<float>(m[c][r]);
    a.c[4 * c + 3] = 0.0f;
  }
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

// pre is a rotation plus translation and post undoes it: then every bone's
// transform can be conjugated into object space (exactly, for dual
// quaternions: q -> q_post q q_pre keeps dot products and norms).
bool is_rigid_pair(const glm::dmat4& pre, const glm::dmat4& post) {
  const glm::dmat3 a(pre);
  const glm::dmat3 ata = glm::transpose(a) * a;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (std::abs(ata[i][j] - (i == j ? 1.0 : 0.0)) > 1e-6) return false;
  if (glm::determinant(a) <= 0.0) return false;
  const glm::dmat4 id = post * pre;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      if (std::abs(id[i][j] - (i == j ? 1.0 : 0.0)) > 1e-6) return false;
  return true;
}

Kernel choose_kernel(Method method, bool scaled, bool pivot) {
  switch (method) {
    case Method::kLBS: return Kernel::kLBS;
    case Method::kDQS:
      return !scaled ? Kernel::kDQSRigid : pivot ? Kernel::kDQSPivot : Kernel::kDQSScaled;
    case Method::kBlend:
      return !scaled ? Kernel::kBlendRigid : pivot ? Kernel::kBlendPivot : Kernel::kBlendScaled;
    case Method::kCOR: return scaled ? Kernel::kCORScaled : Kernel::kCORRigid;
  }
  return Kernel::kLBS;
}

bool aligned16(const void* p) { return (reinterpret_cast<uintptr_t>(p) & 15u) == 0; }

// Streaming stores need 16-byte aligned outputs (NumPy's and Blender's large
// arrays are); the kernels' steps then fall on 16-byte boundaries (blocks
// start at multiples of 64 vertices).
// Positions only, and only from the kernels with 8-vertex steps (LBS, and
// DQS, COR and BLEND without bone scale): two streams of streaming stores
// (positions and normals) whose addresses are close modulo 4 KB (NumPy's and
// malloc's large arrays often are) ran at half the speed of plain stores on
// the development machine (AMD Zen 3), and no faster where they were not.
// Staging the normals in L1 and streaming them out 256 vertices at a time
// (one stream at a time) was no faster either (docs/performance.md).
bool stream_outputs(const DeformDesc& desc, int32_t num_vertices, Kernel kernel) {
  const bool steps = kernel == Kernel::kLBS || kernel == Kernel::kDQSRigid ||
                     kernel == Kernel::kCORRigid || kernel == Kernel::kBlendRigid;
  return steps && num_vertices >= BoundSkin::kStreamMinVertices &&
         aligned16(desc.out_positions) && !desc.out_normals && !desc.out_tangents;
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
    // Unit length (zero stays zero), as every kernel writes them: the rigid
    // ones (DQS, COR) then only rotate them, with no square root and division
    // per vertex and frame.
    float* n = rest_normals_.data();
    parallel_for_blocks(num_vertices_, 1 << 16, 1 << 16, desc.threads, [=](int64_t b, int64_t e) {
      for (int64_t v = b; v < e; ++v) {
        float* q = n + 3 * v;
        const float len2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
        const float inv = len2 > 0.0f ? 1.0f / std::sqrt(len2) : 0.0f;
        q[0] *= inv;
        q[1] *= inv;
        q[2] *= inv;
      }
    });
  }
  bind_.resize(num_bones_);
  inverse_bind_.resize(num_bones_);
  for (int32_t i = 0; i < num_bones_; ++i) {
    const glm::dmat4 m = load_row_major(desc.bind_matrices + 16 * static_cast<size_t>(i));
    if (!is_invertible(m))
      throw InvalidArgument("bind_matrices[" + std::to_string(i) +
                            "] is singular or not finite (zero-length or zero-scale bone?)");
    bind_[i] = m;
    inverse_bind_[i] = glm::inverse(m);
  }
  influences_ = pack_influences(desc.influences, num_bones_, desc.max_influences,
                                /*rest_slot=*/num_bones_, desc.smooth_pruning, desc.threads);
  const size_t slots = influences_.bones.size();
  const int32_t* wide = influences_.bones.data();
  if (num_bones_ + 1 <= 256) {
    bones_u8_.resize(slots);
    uint8_t* narrow = bones_u8_.data();
    parallel_for_blocks(static_cast<int64_t>(slots), 1 << 18, 1 << 18, desc.threads,
                        [=](int64_t b, int64_t e) {
                          for (int64_t i = b; i < e; ++i) narrow[i] = static_cast<uint8_t>(wide[i]);
                        });
  } else if (num_bones_ + 1 <= 65536) {
    bones_u16_.resize(slots);
    uint16_t* narrow = bones_u16_.data();
    parallel_for_blocks(static_cast<int64_t>(slots), 1 << 18, 1 << 18, desc.threads,
                        [=](int64_t b, int64_t e) {
                          for (int64_t i = b; i < e; ++i)
                            narrow[i] = static_cast<uint16_t>(wide[i]);
                        });
  }
  lbs_palette_.resize(num_bones_ + 1);
  dq_palette_.resize(num_bones_ + 1);
  scale_palette_.resize(num_bones_ + 1);
  cor_palette_.resize(num_bones_ + 1);
  // The DQ sign rule as a per-frame table for small palettes (a lookup per
  // influence instead of a dot product), only where the mesh has at least as
  // many influences as the table has entries: below that the table costs
  // more than the dot products it saves (64 vertices, 64 bones: 36 -> 16 us
  // a DQS frame). The entries signed per pivot as well where there are at
  // least as many vertices as entries. Decided here, once: deform() uses
  // what is allocated.
  const int64_t palette = num_bones_ + 1, entries = palette * palette;
  if (palette <= kMaxSignTableSlots &&
      entries <= static_cast<int64_t>(num_vertices_) * influences_.per_vertex) {
    sign_table_.resize(static_cast<size_t>(entries));
    if (palette <= kMaxSignedPaletteSlots && entries <= num_vertices_)
      signed_dq_.resize(static_cast<size_t>(entries));
  }
}

void BoundSkin::set_blend_factors(const float* factors) {
  if (!factors) {
    blend_factors_.clear();
    return;
  }
  std::vector<float> f(factors, factors + num_vertices_);
  for (int32_t v = 0; v < num_vertices_; ++v) {
    if (!std::isfinite(f[v]))
      throw InvalidArgument("blend_factors: vertex " + std::to_string(v) + " is not finite");
    f[v] = std::min(1.0f, std::max(0.0f, f[v]));
  }
  blend_factors_.swap(f);
}

void BoundSkin::set_centers(const float* centers) {
  if (!centers) {
    centers_.clear();
    return;
  }
  const size_t n3 = 3 * static_cast<size_t>(num_vertices_);
  require_finite(centers, n3, "centers");
  centers_.assign(centers, centers + n3);
}

void BoundSkin::deform(const DeformDesc& desc) {
  if (desc.num_bones != num_bones_)
    throw InvalidArgument("pose_matrices: the skin is bound to " + std::to_string(num_bones_) +
                          " bones, got " + std::to_string(desc.num_bones));
  if (num_bones_ > 0 && !desc.pose_matrices) throw InvalidArgument("pose_matrices: null pointer");
  if (num_vertices_ > 0 && !desc.out_positions && !desc.out_matrices)
    throw InvalidArgument("out_positions: null pointer");
  if (desc.out_normals && rest_normals_.empty())
    throw InvalidArgument("out_normals: the skin was bound without rest normals");
  if (desc.out_tangents && !desc.rest_tangents)
    throw InvalidArgument("out_tangents: needs rest_tangents");
  const int32_t m = static_cast<int32_t>(desc.method);
  if (m < 0 || m >= kNumMethods)
    throw InvalidArgument("method: unknown skinning method " + std::to_string(m));
  if (desc.dqs_scale != DqsScale::kTwoPhase && desc.dqs_scale != DqsScale::kPivot)
    throw InvalidArgument("dqs_scale: unknown mode " +
                          std::to_string(static_cast<int32_t>(desc.dqs_scale)));
  if (desc.method == Method::kBlend && blend_factors_.empty() && num_vertices_ > 0)
    throw InvalidArgument("method BLEND needs per-vertex blend factors (set_blend_factors)");
  if (desc.method == Method::kCOR && centers_.empty() && num_vertices_ > 0)
    throw InvalidArgument("method COR needs centers of rotation (compute or set them first)");
  Isa isa = best_isa();
  if (desc.isa >= 0) {
    if (desc.isa > static_cast<int32_t>(Isa::kAvx512) || !isa_supported(static_cast<Isa>(desc.isa)))
      throw InvalidArgument("isa: instruction set " + std::to_string(desc.isa) +
                            " is not supported by this CPU");
    isa = static_cast<Isa>(desc.isa);
  }

  const glm::dmat4 pre = load_space(desc.object_to_armature, "object_to_armature");
  const glm::dmat4 post = load_space(desc.armature_to_object, "armature_to_object");
  const bool fold = is_rigid_pair(pre, post);
  const bool needs_dq = desc.method != Method::kLBS;
  bool any_scale = false;
  for (int32_t i = 0; i < num_bones_; ++i) {
    const glm::dmat4 pose = load_row_major(desc.pose_matrices + 16 * static_cast<size_t>(i));
    if (!is_finite(pose))
      throw InvalidArgument("pose_matrices[" + std::to_string(i) + "] is not finite");
    const glm::dmat4 skin = pose * inverse_bind_[i];
    lbs_palette_[i] = to_affine(post * skin * pre);
    if (!needs_dq) continue;
    const RigidScale split = split_rigid_scale(bind_[i], inverse_bind_[i], pose, skin);
    any_scale = any_scale || split.scaled;
    if (fold) {
      dq_palette_[i] = dual_quaternion_from_rigid(post * split.rigid * pre);
      scale_palette_[i] = to_affine(post * split.scale * pre);
      cor_palette_[i] = lbs_palette_[i];
    } else {
      dq_palette_[i] = dual_quaternion_from_rigid(split.rigid);
      scale_palette_[i] = to_affine(split.scale * pre);
      cor_palette_[i] = to_affine(skin * pre);
    }
    if (!is_finite(dq_palette_[i]))
      throw InvalidArgument("pose_matrices[" + std::to_string(i) +
                            "] has no rotation (zero scale?)");
  }
  // The identity slot, for vertices without usable weights.
  const int32_t id = num_bones_;
  lbs_palette_[id] = to_affine(glm::dmat4(1.0));
  dq_palette_[id] = DualQuatf{{1, 0, 0, 0}, {0, 0, 0, 0}};
  scale_palette_[id] = to_affine(fold ? glm::dmat4(1.0) : pre);
  cor_palette_[id] = scale_palette_[id];
  // The sign table (sized at bind time where it pays); the same decisions
  // as the loop's own test. The signed entries: multiplying by +-1 is exact,
  // so the kernels' products are the same.
  const int32_t slots = num_bones_ + 1;
  const bool use_table = needs_dq && !sign_table_.empty();
  const bool signed_palette = needs_dq && !signed_dq_.empty();
  if (use_table) {
    for (int32_t a = 0; a < slots; ++a) {
      const float* qa = dq_palette_[a].real;
      for (int32_t b = 0; b < slots; ++b) {
        const float* qb = dq_palette_[b].real;
        const float dot = (qb[0] * qa[0] + qb[1] * qa[1]) + (qb[2] * qa[2] + qb[3] * qa[3]);
        const size_t ab = static_cast<size_t>(a) * slots + b;
        const float sign = std::copysign(1.0f, dot);
        sign_table_[ab] = sign;
        if (!signed_palette) continue;
        DualQuatf& q = signed_dq_[ab];
        q = dq_palette_[b];
        for (int c = 0; c < 4; ++c) {
          q.real[c] *= sign;
          q.dual[c] *= sign;
        }
      }
    }
  }
  const bool scaled = any_scale || !fold;
  last_scaled_ = any_scale;

  SkinningJob job;
  job.kernel = choose_kernel(desc.method, scaled, desc.dqs_scale == DqsScale::kPivot);
  job.influences_per_vertex = influences_.per_vertex;
  job.rest_positions = desc.rest_positions ? desc.rest_positions : rest_positions_.data();
  job.rest_normals = rest_normals_.empty() ? nullptr : rest_normals_.data();
  job.rest_tangents = desc.rest_tangents;
  job.bones = influences_.bones.data();
  job.bones_u8 = bones_u8_.empty() ? nullptr : bones_u8_.data();
  job.bones_u16 = bones_u16_.empty() ? nullptr : bones_u16_.data();
  job.weights = influences_.weights.data();
  job.blend_factors = blend_factors_.empty() ? nullptr : blend_factors_.data();
  job.centers = centers_.empty() ? nullptr : centers_.data();
  job.lbs_palette = lbs_palette_.data();
  job.dq_palette = dq_palette_.data();
  job.sign_table = use_table ? sign_table_.data() : nullptr;
  job.signed_dq = signed_palette ? signed_dq_.data() : nullptr;
  job.palette_size = slots;
  job.scale_palette = scale_palette_.data();
  job.cor_palette = cor_palette_.data();
  if (!fold) {
    job.pre = to_affine(pre);
    job.post = to_affine(post);
  }
  job.output_offsets = desc.output_offsets;
  job.out_positions = desc.out_positions;
  job.out_normals = desc.out_normals;
  job.out_tangents = desc.out_tangents;
  job.stream_outputs = stream_outputs(desc, num_vertices_, job.kernel);
  last_streamed_ = job.stream_outputs;

  // Threads only from 16k vertices each (below that a thread costs more than
  // it saves), in blocks claimed as threads come free: on a shared machine a
  // late thread then costs one block, not half the frame. Blocks start at
  // multiples of 64 vertices, so the kernels' 8-vertex steps fall on the
  // same vertices for any thread count (identical results), and no two
  // threads write one cache line of an output.
  const int32_t threads = desc.threads > 0 ? desc.threads : default_thread_count();
  const int64_t per_thread_share = num_vertices_ / (8 * static_cast<int64_t>(threads));
  const int64_t block =
      std::min<int64_t>(16384, std::max<int64_t>(2048, (per_thread_share + 63) / 64 * 64));
  if (desc.out_matrices) {
    job.out_matrices = desc.out_matrices;
    const SkinningJob* j = &job;
    parallel_for_blocks(num_vertices_, block, 16384, threads,
                        [j](int64_t begin, int64_t end) { run_vertex_matrices(*j, begin, end); });
    return;
  }
  struct Task {
    const SkinningJob* job;
    Isa isa;
  } task{&job, isa};
  parallel_for_blocks(num_vertices_, block, 16384, threads, [&task](int64_t begin, int64_t end) {
    run_skinning(*task.job, begin, end, task.isa);
  });
}

}  // namespace skinkit
