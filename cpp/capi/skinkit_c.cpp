// SPDX-License-Identifier: GPL-3.0-or-later
// The C ABI over the C++ core: every entry point catches everything.
#include "skinkit_c.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <atomic>
#include <new>
#include <string>
#include <vector>

#include <glm/matrix.hpp>

#include "skinkit/auto_weights.hpp"
#include "skinkit/bound_skin.hpp"
#include "skinkit/cor.hpp"
#include "skinkit/deltas.hpp"
#include "skinkit/error.hpp"
#include "skinkit/parallel.hpp"
#include "skinkit/skeleton.hpp"

struct skinkit_skin {
  explicit skinkit_skin(const skinkit::BindDesc& desc) : skin(desc) {}
  skinkit::BoundSkin skin;
};

namespace {

thread_local std::string g_last_error;
std::atomic<int32_t> g_threads{0};
std::atomic<int32_t> g_isa{-1};

int32_t fail(int32_t status, const char* message) {
  try {
    g_last_error = message;
  } catch (...) {
    // Out of memory while recording the message: keep the status only.
  }
  return status;
}

// Runs f, mapping every exception to a status code and a message.
template <class F>
int32_t guarded(F&& f) noexcept {
  try {
    f();
    g_last_error.clear();
    return SKINKIT_OK;
  } catch (const skinkit::InvalidArgument& e) {
    return fail(SKINKIT_ERROR_INVALID_ARGUMENT, e.what());
  } catch (const std::bad_alloc&) {
    return fail(SKINKIT_ERROR_OUT_OF_MEMORY, "out of memory");
  } catch (const std::exception& e) {
    return fail(SKINKIT_ERROR_INTERNAL, e.what());
  } catch (...) {
    return fail(SKINKIT_ERROR_INTERNAL, "unknown internal error");
  }
}

void require(bool condition, const char* message) {
  if (!condition) throw skinkit::InvalidArgument(message);
}

// What skinkit_skin_deform and skinkit_skin_vertex_matrices share: the pose,
// the spaces, the DQS scale rule and the process-wide run settings.
skinkit::DeformDesc frame_desc(int32_t method, int32_t num_bones, const double* pose_matrices,
                               const double* object_to_armature,
                               const double* armature_to_object, uint32_t flags) {
  skinkit::DeformDesc desc;
  desc.method = static_cast<skinkit::Method>(method);
  desc.num_bones = num_bones;
  desc.pose_matrices = pose_matrices;
  desc.object_to_armature = object_to_armature;
  desc.armature_to_object = armature_to_object;
  desc.dqs_scale = (flags & SKINKIT_DEFORM_DQS_SCALE_PIVOT) ? skinkit::DqsScale::kPivot
                                                     : skinkit::DqsScale::kTwoPhase;
  desc.threads = g_threads.load();
  desc.isa = g_isa.load();
  return desc;
}

}  // namespace

extern "C" {

int32_t skinkit_abi_version(void) { return SKINKIT_ABI_VERSION; }

const char* skinkit_last_error(void) { return g_last_error.c_str(); }

int32_t skinkit_skin_create(int32_t num_vertices, const float* rest_positions,
                            const float* rest_normals, int32_t num_bones,
                            const double* bind_matrices, const int32_t* influence_offsets,
                            const int32_t* influence_bones, const float* influence_weights,
                            int32_t max_influences, uint32_t flags, skinkit_skin** out_skin) {
  return guarded([&] {
    require(out_skin != nullptr, "out_skin: null pointer");
    *out_skin = nullptr;
    require((flags & ~static_cast<uint32_t>(SKINKIT_BIND_SMOOTH_PRUNING)) == 0,
            "flags: unknown bind flags");
    require(num_vertices == 0 || influence_offsets != nullptr, "influence_offsets: null pointer");
    skinkit::BindDesc desc;
    desc.num_vertices = num_vertices;
    desc.rest_positions = rest_positions;
    desc.rest_normals = rest_normals;
    desc.num_bones = num_bones;
    desc.bind_matrices = bind_matrices;
    desc.influences.num_vertices = num_vertices;
    desc.influences.offsets = influence_offsets;
    desc.influences.bones = influence_bones;
    desc.influences.weights = influence_weights;
    desc.max_influences = max_influences;
    desc.smooth_pruning = (flags & SKINKIT_BIND_SMOOTH_PRUNING) != 0;
    desc.threads = g_threads.load();
    *out_skin = new skinkit_skin(desc);
  });
}

int32_t skinkit_skin_set_blend_factors(skinkit_skin* skin, int32_t num_vertices,
                                       const float* factors) {
  return guarded([&] {
    require(skin != nullptr, "skin: null handle");
    require(num_vertices == skin->skin.num_vertices(),
            "blend_factors: the count differs from the bound vertex count");
    skin->skin.set_blend_factors(factors);
  });
}

int32_t skinkit_skin_set_centers(skinkit_skin* skin, int32_t num_vertices, const float* centers) {
  return guarded([&] {
    require(skin != nullptr, "skin: null handle");
    require(num_vertices == skin->skin.num_vertices(),
            "centers: the count differs from the bound vertex count");
    skin->skin.set_centers(centers);
  });
}

int32_t skinkit_skin_compute_centers(skinkit_skin* skin, int32_t num_triangles,
                                     const int32_t* triangles, float sigma, float* out_centers,
                                     int32_t* out_fallback_vertices) {
  return guarded([&] {
    require(skin != nullptr, "skin: null handle");
    const skinkit::BoundSkin& s = skin->skin;
    const skinkit::PackedInfluences& infl = s.influences();
    skinkit::CorDesc desc;
    desc.num_vertices = s.num_vertices();
    desc.rest_positions = s.rest_positions();
    desc.num_triangles = num_triangles;
    desc.triangles = triangles;
    desc.influences_per_vertex = infl.per_vertex;
    desc.bones = infl.bones.data();
    desc.weights = infl.weights.data();
    if (sigma > 0.0f) desc.sigma = sigma;
    desc.threads = g_threads.load();
    std::vector<float> centers(3 * static_cast<size_t>(s.num_vertices()));
    const skinkit::CorResult result = skinkit::compute_cor_centers(desc, centers.data());
    skin->skin.set_centers(centers.data());
    if (out_centers) std::copy(centers.begin(), centers.end(), out_centers);
    if (out_fallback_vertices) *out_fallback_vertices = result.fallback_vertices;
  });
}

void skinkit_skin_destroy(skinkit_skin* skin) { delete skin; }

int32_t skinkit_skin_info(const skinkit_skin* skin, int32_t* num_vertices, int32_t* num_bones,
                          int32_t* influences_per_vertex, int32_t* pruned_vertices,
                          int32_t* rest_vertices) {
  return guarded([&] {
    require(skin != nullptr, "skin: null handle");
    if (num_vertices) *num_vertices = skin->skin.num_vertices();
    if (num_bones) *num_bones = skin->skin.num_bones();
    if (influences_per_vertex) *influences_per_vertex = skin->skin.influences_per_vertex();
    if (pruned_vertices) *pruned_vertices = skin->skin.pruned_vertices();
    if (rest_vertices) *rest_vertices = skin->skin.rest_vertices();
  });
}

int32_t skinkit_skin_deform(skinkit_skin* skin, int32_t method, int32_t num_bones,
                            const double* pose_matrices, const double* object_to_armature,
                            const double* armature_to_object, const float* rest_positions,
                            uint32_t flags, float* out_positions, float* out_normals,
                            const float* rest_tangents, float* out_tangents) {
  return guarded([&] {
    require(skin != nullptr, "skin: null handle");
    require((flags & ~static_cast<uint32_t>(SKINKIT_DEFORM_OUTPUT_OFFSETS | SKINKIT_DEFORM_DQS_SCALE_PIVOT)) == 0,
            "flags: unknown bits");
    skinkit::DeformDesc desc = frame_desc(method, num_bones, pose_matrices, object_to_armature,
                                          armature_to_object, flags);
    desc.rest_positions = rest_positions;
    desc.output_offsets = (flags & SKINKIT_DEFORM_OUTPUT_OFFSETS) != 0;
    desc.out_positions = out_positions;
    desc.out_normals = out_normals;
    desc.rest_tangents = rest_tangents;
    desc.out_tangents = out_tangents;
    skin->skin.deform(desc);
  });
}

int32_t skinkit_auto_weights(int32_t num_vertices, const float* positions, int32_t num_triangles,
                             const int32_t* triangles, int32_t num_bones, const float* bone_heads,
                             const float* bone_tails, const int32_t* bone_parents,
                             int32_t max_influences, int32_t smoothing,
                             uint32_t flags, int32_t* out_bones, float* out_weights,
                             int32_t* out_report) {
  return guarded([&] {
    require((flags & ~static_cast<uint32_t>(SKINKIT_AUTO_WEIGHTS_NO_VISIBILITY)) == 0,
            "flags: unknown bits");
    skinkit::AutoWeightsDesc d;
    d.num_vertices = num_vertices;
    d.positions = positions;
    d.num_triangles = num_triangles;
    d.triangles = triangles;
    d.num_bones = num_bones;
    d.bone_heads = bone_heads;
    d.bone_tails = bone_tails;
    d.bone_parents = bone_parents;
    d.max_influences = max_influences;
    d.smoothing = smoothing;
    d.visibility = (flags & SKINKIT_AUTO_WEIGHTS_NO_VISIBILITY) == 0;
    d.threads = g_threads.load();
    const skinkit::AutoWeightsReport r = skinkit::compute_auto_weights(d, out_bones, out_weights);
    if (out_report) {
      const int32_t values[7] = {r.welded_vertices,  r.dropped_triangles, r.components,
                                 r.hidden_components, r.copied_vertices,  r.unseen_vertices,
                                 r.visibility_ignored};
      std::copy(values, values + 7, out_report);
    }
  });
}

int32_t skinkit_skin_vertex_matrices(skinkit_skin* skin, int32_t method, int32_t num_bones,
                                     const double* pose_matrices, const double* object_to_armature,
                                     const double* armature_to_object, uint32_t flags,
                                     float* out_matrices) {
  return guarded([&] {
    require(skin != nullptr, "skin: null handle");
    require((flags & ~static_cast<uint32_t>(SKINKIT_DEFORM_DQS_SCALE_PIVOT)) == 0, "flags: unknown bits");
    require(skin->skin.num_vertices() == 0 || out_matrices != nullptr,
            "out_matrices: null pointer");
    skinkit::DeformDesc desc = frame_desc(method, num_bones, pose_matrices, object_to_armature,
                                          armature_to_object, flags);
    desc.out_matrices = out_matrices;
    skin->skin.deform(desc);
  });
}

int32_t skinkit_apply_deltas(int32_t count, int32_t num_vertices, const float* deltas,
                             const float* weights, const float* base, float* out_positions) {
  return guarded([&] {
    require(count >= 0, "count: negative");
    require(num_vertices >= 0, "num_vertices: negative");
    if (num_vertices == 0) return;
    require(base != nullptr, "base: null pointer");
    require(out_positions != nullptr, "out_positions: null pointer");
    require(count == 0 || deltas != nullptr, "deltas: null pointer");
    require(count == 0 || weights != nullptr, "weights: null pointer");
    for (int32_t c = 0; c < count; ++c)
      require(std::isfinite(weights[c]), "weights: not finite");
    skinkit::apply_deltas(count, 3 * static_cast<int64_t>(num_vertices), deltas, weights, base,
                          out_positions, g_threads.load());
  });
}

int32_t skinkit_configure(int32_t threads, int32_t isa) {
  return guarded([&] {
    require(isa >= -1 && isa <= static_cast<int32_t>(skinkit::Isa::kAvx512),
            "isa: must be -1 (best), 0 (scalar), 1 (AVX2) or 2 (AVX-512)");
    require(isa < 0 || skinkit::isa_supported(static_cast<skinkit::Isa>(isa)),
            "isa: this CPU does not support that instruction set");
    g_threads.store(threads > 0 ? std::min(threads, skinkit::kMaxThreads) : 0);
    g_isa.store(isa);
  });
}

int32_t skinkit_equal_bytes(const void* a, const void* b, int64_t num_bytes, int32_t* out_equal) {
  return guarded([&] {
    require(num_bytes >= 0, "num_bytes: negative");
    require(out_equal != nullptr, "out_equal: null pointer");
    require(num_bytes == 0 || (a != nullptr && b != nullptr), "a, b: null pointer");
    // Blocks of 1 MB claimed by the threads; one that finds a difference
    // stops the others' remaining blocks.
    constexpr int64_t kBlock = 1 << 20;
    std::atomic<bool> differ{false};
    const char* pa = static_cast<const char*>(a);
    const char* pb = static_cast<const char*>(b);
    skinkit::parallel_for_blocks(num_bytes, kBlock, 2 * kBlock, g_threads.load(),
                                 [&](int64_t begin, int64_t end) {
                                   if (differ.load(std::memory_order_relaxed)) return;
                                   if (std::memcmp(pa + begin, pb + begin, end - begin) != 0)
                                     differ.store(true, std::memory_order_relaxed);
                                 });
    *out_equal = differ.load() ? 0 : 1;
  });
}

int32_t skinkit_runtime_info(int32_t* isa, int32_t* threads) {
  return guarded([&] {
    const int32_t i = g_isa.load();
    if (isa) *isa = static_cast<int32_t>(i >= 0 ? static_cast<skinkit::Isa>(i) : skinkit::best_isa());
    const int32_t t = g_threads.load();
    if (threads) *threads = t > 0 ? t : skinkit::default_thread_count();
  });
}

int32_t skinkit_local_to_model(int32_t num_bones, const int32_t* parents, const double* local,
                               double* out_armature) {
  return guarded([&] {
    require(num_bones >= 0, "num_bones: negative");
    if (num_bones == 0) return;
    require(parents != nullptr, "parents: null pointer");
    require(local != nullptr, "local: null pointer");
    require(out_armature != nullptr, "out_armature: null pointer");
    skinkit::validate_parents(parents, num_bones);
    std::vector<int32_t> p(parents, parents + num_bones);
    std::vector<glm::dmat4> l(num_bones), m(num_bones);
    for (size_t i = 0; i < p.size(); ++i) l[i] = skinkit::load_row_major(local + 16 * i);
    skinkit::local_to_model(p, l.data(), m.data());
    for (size_t i = 0; i < p.size(); ++i) skinkit::store_row_major(m[i], out_armature + 16 * i);
  });
}

int32_t skinkit_skinning_matrices(int32_t num_bones, const double* pose_armature,
                                  const double* rest_armature, double* out_matrices) {
  return guarded([&] {
    require(num_bones >= 0, "num_bones: negative");
    if (num_bones == 0) return;
    require(pose_armature != nullptr, "pose_armature: null pointer");
    require(rest_armature != nullptr, "rest_armature: null pointer");
    require(out_matrices != nullptr, "out_matrices: null pointer");
    std::vector<glm::dmat4> pose(num_bones), inv(num_bones), s(num_bones);
    for (size_t i = 0; i < size_t(num_bones); ++i) {
      pose[i] = skinkit::load_row_major(pose_armature + 16 * i);
      const glm::dmat4 rest = skinkit::load_row_major(rest_armature + 16 * i);
      if (!skinkit::is_invertible(rest))
        throw skinkit::InvalidArgument("rest_matrices[" + std::to_string(i) +
                                       "] is singular or not finite");
      inv[i] = glm::inverse(rest);
    }
    skinkit::skinning_matrices(num_bones, pose.data(), inv.data(), s.data());
    for (size_t i = 0; i < size_t(num_bones); ++i) skinkit::store_row_major(s[i], out_matrices + 16 * i);
  });
}

}  // extern "C"

// For the other C ABI files (capi_internal.hpp): one thread-local message.
int32_t skinkit_capi_fail(int32_t status, const char* message) noexcept {
  return fail(status, message);
}
void skinkit_capi_clear() noexcept { g_last_error.clear(); }
