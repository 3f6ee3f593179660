// SPDX-License-Identifier: GPL-3.0-or-later
// The analytic IK part of the C ABI over skinkit/ik.hpp: every entry point
// catches everything, checks the whole batch before writing any output.
#include "skinkit_ik.h"

#include <new>
#include <string>

#include "capi_internal.hpp"
#include "skinkit/error.hpp"
#include "skinkit/ik.hpp"

namespace {

template <class F>
int32_t guarded(F&& f) noexcept {
  try {
    f();
    skinkit_capi_clear();
    return SKINKIT_OK;
  } catch (const skinkit::InvalidArgument& e) {
    return skinkit_capi_fail(SKINKIT_ERROR_INVALID_ARGUMENT, e.what());
  } catch (const std::bad_alloc&) {
    return skinkit_capi_fail(SKINKIT_ERROR_OUT_OF_MEMORY, "out of memory");
  } catch (const std::exception& e) {
    return skinkit_capi_fail(SKINKIT_ERROR_INTERNAL, e.what());
  } catch (...) {
    return skinkit_capi_fail(SKINKIT_ERROR_INTERNAL, "unknown internal error");
  }
}

void require(bool condition, const char* message) {
  if (!condition) throw skinkit::InvalidArgument(message);
}

[[noreturn]] void fail_entry(const char* message, int32_t i) {
  throw skinkit::InvalidArgument(std::string(message) + " (entry " + std::to_string(i) + ")");
}

glm::dvec3 load3(const double* p, int32_t i) {
  p += 3 * static_cast<size_t>(i);
  return glm::dvec3(p[0], p[1], p[2]);
}

glm::dquat load_quat(const double* p, int32_t i) {
  p += 4 * static_cast<size_t>(i);
  return glm::dquat(p[0], p[1], p[2], p[3]);  // w, x, y, z
}

void store3(const glm::dvec3& v, double* p, int32_t i) {
  p += 3 * static_cast<size_t>(i);
  p[0] = v.x;
  p[1] = v.y;
  p[2] = v.z;
}

void store_quat(const glm::dquat& q, double* p, int32_t i) {
  p += 4 * static_cast<size_t>(i);
  p[0] = q.w;
  p[1] = q.x;
  p[2] = q.y;
  p[3] = q.z;
}

}  // namespace

extern "C" {

int32_t skinkit_two_bone_ik(int32_t count, const double* root, const double* mid,
                            const double* end, const double* target, const double* pole,
                            const double* bend_axis, const skinkit_two_bone_ik_params* params,
                            double* out_mid, double* out_end, double* out_root_rotation,
                            double* out_mid_rotation, double* out_stretch,
                            int32_t* out_reached) {
  return guarded([&] {
    require(count >= 0, "count: negative");
    if (count == 0) return;
    require(root != nullptr, "root: null pointer");
    require(mid != nullptr, "mid: null pointer");
    require(end != nullptr, "end: null pointer");
    require(target != nullptr, "target: null pointer");
    require(pole != nullptr, "pole: null pointer");
    require(out_mid != nullptr, "out_mid: null pointer");
    require(out_end != nullptr, "out_end: null pointer");

    glm::dvec3 new_mid, new_end;
    glm::dquat root_rotation, mid_rotation;
    double stretch = 1.0;
    bool reached = false;
    auto job_at = [&](int32_t i) {
      skinkit::TwoBoneIKJob job;
      job.root = load3(root, i);
      job.mid = load3(mid, i);
      job.end = load3(end, i);
      job.target = load3(target, i);
      job.pole = load3(pole, i);
      if (bend_axis) job.bend_axis = load3(bend_axis, i);
      if (params) {
        job.soften = params[i].soften;
        job.max_stretch = params[i].max_stretch;
        job.weight = params[i].weight;
        job.twist = params[i].twist;
      }
      job.out_mid = &new_mid;
      job.out_end = &new_end;
      if (out_root_rotation) job.out_root_rotation = &root_rotation;
      if (out_mid_rotation) job.out_mid_rotation = &mid_rotation;
      job.out_stretch = &stretch;
      job.out_reached = &reached;
      return job;
    };
    for (int32_t i = 0; i < count; ++i)
      if (const char* message = job_at(i).validate()) fail_entry(message, i);
    for (int32_t i = 0; i < count; ++i) {
      job_at(i).run();
      store3(new_mid, out_mid, i);
      store3(new_end, out_end, i);
      if (out_root_rotation) store_quat(root_rotation, out_root_rotation, i);
      if (out_mid_rotation) store_quat(mid_rotation, out_mid_rotation, i);
      if (out_stretch) out_stretch[i] = stretch;
      if (out_reached) out_reached[i] = reached ? 1 : 0;
    }
  });
}

int32_t skinkit_aim(int32_t count, const double* joint, const double* joint_rotation,
                    const double* target, const double* forward, const double* up,
                    const double* pole, const double* offset, const double* weight,
                    double* out_rotation, int32_t* out_reached) {
  return guarded([&] {
    require(count >= 0, "count: negative");
    if (count == 0) return;
    require(joint != nullptr, "joint: null pointer");
    require(target != nullptr, "target: null pointer");
    require(forward != nullptr, "forward: null pointer");
    require(up != nullptr, "up: null pointer");
    require(pole != nullptr, "pole: null pointer");
    require(out_rotation != nullptr, "out_rotation: null pointer");

    glm::dquat rotation;
    bool reached = false;
    auto job_at = [&](int32_t i) {
      skinkit::AimJob job;
      job.joint = load3(joint, i);
      if (joint_rotation) job.joint_rotation = load_quat(joint_rotation, i);
      job.target = load3(target, i);
      job.forward = load3(forward, i);
      job.up = load3(up, i);
      job.pole = load3(pole, i);
      if (offset) job.offset = load3(offset, i);
      if (weight) job.weight = weight[i];
      job.out_rotation = &rotation;
      job.out_reached = &reached;
      return job;
    };
    for (int32_t i = 0; i < count; ++i)
      if (const char* message = job_at(i).validate()) fail_entry(message, i);
    for (int32_t i = 0; i < count; ++i) {
      job_at(i).run();
      store_quat(rotation, out_rotation, i);
      if (out_reached) out_reached[i] = reached ? 1 : 0;
    }
  });
}

}  // extern "C"
