// SPDX-License-Identifier: GPL-3.0-or-later
// Weighted sums of per-vertex deltas (pose-space correctives, applied in
// bind space before skinning): out = base + sum_c weights[c] * deltas[c].
#pragma once

#include <cstdint>

namespace skinkit {

// count deltas of n floats each (#V by 3 flattened), contiguous; base and
// out n floats (may alias). Deltas whose weight is zero are skipped. In
// parallel over the floats; threads <= 0: default_thread_count(). No checks
// (the C ABI checks).
void apply_deltas(int32_t count, int64_t n, const float* deltas, const float* weights,
                  const float* base, float* out, int32_t threads);

}  // namespace skinkit
