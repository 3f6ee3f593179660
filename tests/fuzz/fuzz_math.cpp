// SPDX-License-Identifier: GPL-3.0-or-later
// The stateless C ABI: skinkit_apply_deltas, skinkit_local_to_model,
// skinkit_skinning_matrices, skinkit_configure, skinkit_runtime_info,
// skinkit_abi_version and skinkit_last_error. A few calls per input, each
// well-formed or broken in one way. Properties: the status the contract
// predicts; results equal a double-precision reference (to rounding) on
// moderate inputs; configure refuses what it must and changes nothing then,
// runtime_info reports what was configured; the error message belongs to
// the thread that failed.
#include <algorithm>
#include <string>
#include <thread>

#include "fuzz_util.hpp"

namespace {

using fuzz::Block;
using fuzz::Expect;

// A few matrices of any of the kinds a caller may pass.
enum class Kind { kTransform, kWild, kNonFinite, kSingular };

Kind fill_matrices(FuzzedDataProvider& in, Block<double>& m, int32_t count) {
  const int kind = in.ConsumeIntegralInRange(0, 7);
  for (int32_t b = 0; b < count; ++b) fuzz::transform(in, in.ConsumeBool(), &m[16 * size_t(b)]);
  if (count == 0 || kind < 5) return Kind::kTransform;
  double* one = &m[16 * in.ConsumeIntegralInRange<size_t>(0, size_t(count) - 1)];
  if (kind == 5) {
    for (size_t i = 0; i < m.size(); ++i) m[i] = fuzz::wild<double>(in);
    return Kind::kWild;
  }
  if (kind == 6) {
    one[in.ConsumeIntegralInRange(0, 15)] = fuzz::non_finite<double>(in);
    return Kind::kNonFinite;
  }
  one[0] = one[4] = one[8] = 0.0;  // no X axis: exactly singular
  return Kind::kSingular;
}

void op_apply_deltas(FuzzedDataProvider& in, bool bulk) {
  int32_t count = in.ConsumeIntegralInRange<int32_t>(0, 6);
  // Bulk: enough floats for two chunks of the pool (65536 each at least).
  const int32_t nv =
      bulk ? in.ConsumeIntegralInRange(43700, 44000) : in.ConsumeIntegralInRange(0, 64);
  if (bulk) count = std::min(count, 2);
  const size_t n3 = 3 * size_t(nv);
  Block<float> deltas{size_t(count) * n3}, weights{size_t(count)}, base{n3}, out{n3};
  for (size_t i = 0; i < deltas.size(); ++i)
    deltas[i] = bulk ? float(i % 97) * 0.01f : fuzz::coordinate(in, 0);
  for (size_t i = 0; i < base.size(); ++i)
    base[i] = bulk ? float(i % 89) : fuzz::coordinate(in, 0);
  for (size_t i = 0; i < weights.size(); ++i)
    weights[i] = in.ConsumeBool() ? 0.0f : in.ConsumeFloatingPointInRange<float>(-2.0f, 2.0f);
  bool in_place = in.ConsumeBool(), null_deltas = false, null_weights = false, null_base = false,
       null_out = false;
  Expect expect = Expect::kOk;
  int32_t call_count = count, call_nv = nv;
  switch (in.ConsumeIntegralInRange(0, 15)) {
    case 0:
      call_count = fuzz::at_most(in, -1);
      expect = Expect::kInvalid;
      break;
    case 1:
      call_nv = fuzz::at_most(in, -1);
      expect = Expect::kInvalid;
      break;
    case 2:
      if (count > 0 && nv > 0) {
        weights[in.ConsumeIntegralInRange<size_t>(0, weights.size() - 1)] =
            fuzz::non_finite<float>(in);
        expect = Expect::kInvalid;
      }
      break;
    case 3:
      // NaN and infinite deltas are the caller's: they propagate.
      if (!deltas.size()) break;
      deltas[in.ConsumeIntegralInRange<size_t>(0, deltas.size() - 1)] = fuzz::non_finite<float>(in);
      break;
    case 4:
      null_deltas = true;
      if (count > 0 && nv > 0) expect = Expect::kInvalid;
      break;
    case 5:
      null_weights = true;
      if (count > 0 && nv > 0) expect = Expect::kInvalid;
      break;
    case 6:
      null_base = true;
      in_place = false;
      if (nv > 0) expect = Expect::kInvalid;
      break;
    case 7:
      null_out = true;
      in_place = false;
      if (nv > 0) expect = Expect::kInvalid;
      break;
    default:
      break;
  }
  // The reference, in the library's order: base, then each delta whose
  // weight is not zero, in float.
  std::vector<float> want(base.get(), base.get() + n3);
  for (int32_t c = 0; c < count; ++c) {
    if (weights[c] == 0.0f) continue;
    for (size_t i = 0; i < n3; ++i) want[i] += weights[c] * deltas[size_t(c) * n3 + i];
  }
  float* target = in_place ? base.get() : out.get();
  const int32_t rc = fuzz::status(skinkit_apply_deltas(
      call_count, call_nv, null_deltas ? nullptr : deltas.get(),
      null_weights ? nullptr : weights.get(), null_base ? nullptr : base.get(),
      null_out ? nullptr : target));
  FUZZ_TRACE("apply_deltas: %d deltas of %d vertices, in place %d -> %d (%s)\n", call_count,
             call_nv, int(in_place), rc, skinkit_last_error());
  fuzz::expect(rc, expect);
  if (rc != SKINKIT_OK || nv == 0 || call_nv == 0) return;
  for (size_t i = 0; i < n3; ++i) {
    if (std::isnan(want[i])) {
      FUZZ_CHECK(std::isnan(target[i]));
    } else {
      FUZZ_CHECK(std::fabs(double(target[i]) - want[i]) <= 1e-5 * (1.0 + std::fabs(want[i])) ||
                 target[i] == want[i]);
    }
  }
}

void op_local_to_model(FuzzedDataProvider& in) {
  const int32_t nb = in.ConsumeIntegralInRange<int32_t>(0, 24);
  Block<int32_t> parents{size_t(nb)};
  for (int32_t i = 0; i < nb; ++i)
    parents[i] = in.ConsumeIntegralInRange<int32_t>(-1, i - 1);  // valid: -1 or a smaller index
  Block<double> local(16 * size_t(nb)), model(16 * size_t(nb));
  const Kind kind = fill_matrices(in, local, nb);
  Expect expect = Expect::kOk;
  int32_t call_nb = nb;
  bool null_parents = false, null_local = false, null_model = false;
  switch (in.ConsumeIntegralInRange(0, 11)) {
    case 0:
      if (nb > 0) {
        const int32_t i = in.ConsumeIntegralInRange<int32_t>(0, nb - 1);
        parents[i] = in.ConsumeBool()
                         ? fuzz::at_least(in, i)
                         : fuzz::at_most(in, -2);
        expect = Expect::kInvalid;
      }
      break;
    case 1:
      call_nb = fuzz::at_most(in, -1);
      expect = Expect::kInvalid;
      break;
    case 2: null_parents = nb > 0; break;
    case 3: null_local = nb > 0; break;
    case 4: null_model = nb > 0; break;
    default: break;
  }
  if (null_parents || null_local || null_model) expect = Expect::kInvalid;
  const int32_t rc = fuzz::status(skinkit_local_to_model(
      call_nb, null_parents ? nullptr : parents.get(), null_local ? nullptr : local.get(),
      null_model ? nullptr : model.get()));
  fuzz::expect(rc, expect);
  if (rc != SKINKIT_OK || kind != Kind::kTransform) return;
  // model[i] = model[parents[i]] * local[i], in double; `size` is the same
  // product of the entries' magnitudes, what rounding errors scale with.
  std::vector<double> want(16 * size_t(nb)), size(16 * size_t(nb)), local_abs(16);
  for (int32_t i = 0; i < nb; ++i) {
    const double* l = &local[16 * size_t(i)];
    for (int e = 0; e < 16; ++e) local_abs[e] = std::fabs(l[e]);
    if (parents[i] < 0) {
      std::copy(l, l + 16, &want[16 * size_t(i)]);
      std::copy(local_abs.begin(), local_abs.end(), &size[16 * size_t(i)]);
    } else {
      fuzz::matmul4(&want[16 * size_t(parents[i])], l, &want[16 * size_t(i)]);
      fuzz::matmul4(&size[16 * size_t(parents[i])], local_abs.data(), &size[16 * size_t(i)]);
    }
  }
  for (size_t i = 0; i < want.size(); ++i) {
    FUZZ_CHECK(std::isfinite(model[i]));
    FUZZ_CHECK(std::fabs(model[i] - want[i]) <= 1e-13 * (1 + nb) * (1.0 + size[i]));
  }
}

void op_skinning_matrices(FuzzedDataProvider& in) {
  const int32_t nb = in.ConsumeIntegralInRange<int32_t>(0, 24);
  Block<double> pose(16 * size_t(nb)), rest(16 * size_t(nb)), out(16 * size_t(nb));
  const Kind pose_kind = fill_matrices(in, pose, nb);
  const Kind rest_kind = fill_matrices(in, rest, nb);
  Expect expect = Expect::kOk;
  // A rest matrix must be invertible (finite, determinant a normal double);
  // a pose matrix is used as it is (NaN in, NaN out).
  if (rest_kind == Kind::kNonFinite || rest_kind == Kind::kSingular) expect = Expect::kInvalid;
  if (rest_kind == Kind::kWild) expect = Expect::kAny;
  int32_t call_nb = nb;
  bool null_pose = false, null_rest = false, null_out = false;
  switch (in.ConsumeIntegralInRange(0, 11)) {
    case 0:
      call_nb = fuzz::at_most(in, -1);
      break;
    case 1: null_pose = nb > 0; break;
    case 2: null_rest = nb > 0; break;
    case 3: null_out = nb > 0; break;
    default: break;
  }
  if (call_nb < 0 || null_pose || null_rest || null_out) expect = Expect::kInvalid;
  const int32_t rc = fuzz::status(skinkit_skinning_matrices(
      call_nb, null_pose ? nullptr : pose.get(), null_rest ? nullptr : rest.get(),
      null_out ? nullptr : out.get()));
  fuzz::expect(rc, expect);
  if (rc != SKINKIT_OK || pose_kind != Kind::kTransform || rest_kind != Kind::kTransform) return;
  // out[i] * rest[i] = pose[i].
  for (int32_t i = 0; i < nb; ++i) {
    double back[16];
    fuzz::matmul4(&out[16 * size_t(i)], &rest[16 * size_t(i)], back);
    for (int e = 0; e < 16; ++e)
      FUZZ_CHECK(std::fabs(back[e] - pose[16 * size_t(i) + e]) <=
                 1e-7 * (1.0 + std::fabs(pose[16 * size_t(i) + e])));
  }
}

bool cpu_has(int32_t isa) {
  switch (isa) {
    case 0: return true;
    case 1: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case 2:
      return cpu_has(1) && __builtin_cpu_supports("avx512f") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512dq");
    default: return false;
  }
}

// skinkit_c.h: <= 0 means all cores or SKINKIT_THREADS; at most 256.
constexpr int32_t kMaxThreads = 256;
int32_t default_threads() {
  if (const char* env = std::getenv("SKINKIT_THREADS")) {
    const long v = std::strtol(env, nullptr, 10);
    if (v >= 1) return int32_t(std::min<long>(v, kMaxThreads));
  }
  return std::clamp(int32_t(std::thread::hardware_concurrency()), 1, kMaxThreads);
}

void op_configure(FuzzedDataProvider& in) {
  int32_t before_isa = -7, before_threads = -7;
  FUZZ_CHECK(fuzz::status(skinkit_runtime_info(&before_isa, &before_threads)) == SKINKIT_OK);
  FUZZ_CHECK(cpu_has(before_isa));
  FUZZ_CHECK(before_threads >= 1);
  int32_t threads;
  switch (in.ConsumeIntegralInRange(0, 3)) {
    case 0: threads = 0; break;
    case 1: threads = in.ConsumeIntegralInRange<int32_t>(1, 8); break;
    case 2: threads = fuzz::at_most(in, 0); break;
    // Any count: a parallel call starts at most one thread per chunk.
    default: threads = in.ConsumeIntegral<int32_t>(); break;
  }
  const int32_t isa = in.ConsumeBool() ? in.ConsumeIntegralInRange<int32_t>(-1, 2)
                                       : in.ConsumeIntegral<int32_t>();
  const bool valid = isa == -1 || cpu_has(isa);
  const int32_t rc = fuzz::status(skinkit_configure(threads, isa));
  fuzz::expect(rc, valid ? Expect::kOk : Expect::kInvalid);
  // Either any part of it or nothing.
  int32_t got_isa = -7, got_threads = -7;
  const bool null_isa = in.ConsumeBool(), null_threads = in.ConsumeBool();
  FUZZ_CHECK(fuzz::status(skinkit_runtime_info(null_isa ? nullptr : &got_isa,
                                               null_threads ? nullptr : &got_threads)) ==
             SKINKIT_OK);
  if (null_isa) FUZZ_CHECK(got_isa == -7);
  if (null_threads) FUZZ_CHECK(got_threads == -7);
  if (rc != SKINKIT_OK) {
    if (!null_isa) FUZZ_CHECK(got_isa == before_isa);
    if (!null_threads) FUZZ_CHECK(got_threads == before_threads);
    return;
  }
  if (!null_isa) FUZZ_CHECK(isa >= 0 ? got_isa == isa : cpu_has(got_isa));
  if (!null_threads)
    FUZZ_CHECK(got_threads == (threads > 0 ? std::min(threads, kMaxThreads) : default_threads()));
}

// A failed call's message stays this thread's: another thread sees "" (or
// its own), and a success on another thread does not clear it.
void op_thread_local_error() {
  FUZZ_CHECK(fuzz::status(skinkit_local_to_model(-1, nullptr, nullptr, nullptr)) ==
             SKINKIT_ERROR_INVALID_ARGUMENT);
  const std::string mine = skinkit_last_error();
  std::string theirs = "unset";
  std::thread([&] {
    theirs = skinkit_last_error();
    skinkit_abi_version();
    FUZZ_CHECK(fuzz::status(skinkit_local_to_model(0, nullptr, nullptr, nullptr)) == SKINKIT_OK);
  }).join();
  FUZZ_CHECK(theirs.empty());
  FUZZ_CHECK(mine == skinkit_last_error());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  FUZZ_CHECK(skinkit_abi_version() == SKINKIT_ABI_VERSION);
  bool bulk = fuzz::rare(data, size, 256);  // the first apply_deltas only
  for (int i = 0; i < 4 && in.remaining_bytes() > 0; ++i) {
    switch (in.ConsumeIntegralInRange(0, 9)) {
      case 0: case 1: op_apply_deltas(in, bulk); bulk = false; break;
      case 2: case 3: op_local_to_model(in); break;
      case 4: case 5: op_skinning_matrices(in); break;
      case 6: case 7: op_configure(in); break;
      case 8: op_thread_local_error(); break;
      default: FUZZ_CHECK(skinkit_abi_version() == SKINKIT_ABI_VERSION); break;
    }
  }
  // The next input starts from the defaults.
  FUZZ_CHECK(fuzz::status(skinkit_configure(0, -1)) == SKINKIT_OK);
  return 0;
}
