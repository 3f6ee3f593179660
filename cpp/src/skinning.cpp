// SPDX-License-Identifier: GPL-3.0-or-later
// The baseline (x86-64, SSE2) kernels and the run-time choice of instruction
// set. The AVX2 and AVX-512 builds of the same loops are skinning_avx2.cpp
// and skinning_avx512.cpp.
#include "skinkit/skinning.hpp"

#include <cstdlib>
#include <cstring>
#include <initializer_list>

#define SKINKIT_ISA_NS isa_scalar
#include "skinning_kernels.inl"
#undef SKINKIT_ISA_NS

namespace skinkit {
namespace isa_avx2 {
void run(const SkinningJob& job, int64_t begin, int64_t end);
}
namespace isa_avx512 {
void run(const SkinningJob& job, int64_t begin, int64_t end);
}

bool isa_supported(Isa isa) {
#if defined(__x86_64__) || defined(__i386__)
  switch (isa) {
    case Isa::kScalar: return true;
    case Isa::kAvx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case Isa::kAvx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
             isa_supported(Isa::kAvx2);
  }
#endif
  return isa == Isa::kScalar;
}

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::kScalar: return "scalar";
    case Isa::kAvx2: return "avx2";
    case Isa::kAvx512: return "avx512";
  }
  return "?";
}

Isa best_isa() {
  static const Isa best = [] {
    Isa cap = Isa::kAvx512;
    if (const char* env = std::getenv("SKINKIT_ISA")) {
      if (!std::strcmp(env, "scalar")) cap = Isa::kScalar;
      else if (!std::strcmp(env, "avx2")) cap = Isa::kAvx2;
    }
    for (Isa isa : {Isa::kAvx512, Isa::kAvx2})
      if (static_cast<int32_t>(isa) <= static_cast<int32_t>(cap) && isa_supported(isa)) return isa;
    return Isa::kScalar;
  }();
  return best;
}

void run_vertex_matrices(const SkinningJob& job, int64_t begin, int64_t end) {
  isa_scalar::run_vertex_matrices(job, begin, end);
}

void run_skinning(const SkinningJob& job, int64_t begin, int64_t end, Isa isa) {
  switch (isa) {
    case Isa::kAvx512: return isa_avx512::run(job, begin, end);
    case Isa::kAvx2: return isa_avx2::run(job, begin, end);
    case Isa::kScalar: break;
  }
  isa_scalar::run(job, begin, end);
}

}  // namespace skinkit
