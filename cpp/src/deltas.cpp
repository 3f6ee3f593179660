// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/deltas.hpp"

#include <algorithm>
#include <cstddef>

#include "skinkit/parallel.hpp"

namespace skinkit {

void apply_deltas(int32_t count, int64_t n, const float* deltas, const float* weights,
                  const float* base, float* out, int32_t threads) {
  parallel_for(n, 1 << 16, threads, [=](int64_t begin, int64_t end) {
    // Blocks that stay in cache while every delta is added to them.
    constexpr int64_t kBlock = 4096;
    for (int64_t b = begin; b < end; b += kBlock) {
      const int64_t e = std::min(end, b + kBlock);
      if (out != base) std::copy(base + b, base + e, out + b);
      for (int32_t c = 0; c < count; ++c) {
        const float w = weights[c];
        if (w == 0.0f) continue;
        const float* d = deltas + static_cast<size_t>(c) * static_cast<size_t>(n);
        for (int64_t i = b; i < e; ++i) out[i] += w * d[i];
      }
    }
  });
}

}  // namespace skinkit
