// SPDX-License-Identifier: GPL-3.0-or-later
// Shared by the fuzz targets: the status contract every C ABI call keeps,
// and generators of well-formed inputs (with the few ways each can be
// broken) from a FuzzedDataProvider.
//
// Buffers handed to the library are std::vectors of exactly the size the
// contract asks for (heap, naturally aligned), so that AddressSanitizer sees
// any read or write past them.
#pragma once

#include <fuzzer/FuzzedDataProvider.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "skinkit_c.h"

namespace fuzz {

[[noreturn]] inline void violated(const char* what, const char* file, int line) {
  std::fprintf(stderr, "\nfuzz: property violated at %s:%d: %s\n", file, line, what);
  std::fflush(stderr);
  __builtin_trap();
}

// SKINKIT_FUZZ_TRACE=1: say what each input was made into (to explain a
// crash input before it is kept in regressions/).
inline bool tracing() {
  static const bool on = std::getenv("SKINKIT_FUZZ_TRACE") != nullptr;
  return on;
}
#define FUZZ_TRACE(...) (::fuzz::tracing() ? (void)std::fprintf(stderr, __VA_ARGS__) : (void)0)

// Not assert(): it must hold in every build, NDEBUG or not.
#define FUZZ_CHECK(cond) ((cond) ? (void)0 : ::fuzz::violated(#cond, __FILE__, __LINE__))

// The status contract (skinkit_c.h): a skinkit_status; a message exactly when
// the call failed. SKINKIT_ERROR_INTERNAL is a status, but one that only a
// bug returns (an exception the library did not plan for), so here it is a
// violation too.
inline int32_t status(int32_t rc, const char* (*last_error)() = skinkit_last_error) {
  const char* message = last_error();
  if (rc == SKINKIT_ERROR_INTERNAL)
    std::fprintf(stderr, "fuzz: internal error: %s\n", message ? message : "(null)");
  FUZZ_CHECK(rc == SKINKIT_OK || rc == SKINKIT_ERROR_INVALID_ARGUMENT ||
             rc == SKINKIT_ERROR_OUT_OF_MEMORY);
  FUZZ_CHECK(message != nullptr);
  if (rc == SKINKIT_OK)
    FUZZ_CHECK(message[0] == '\0');
  else
    FUZZ_CHECK(message[0] != '\0');
  return rc;
}

// True for about one input in `one_in`, by a hash of the whole input: for
// slow cases (big meshes, the thread pool), which the fuzzer's comparison
// tracing would otherwise learn to reach every time.
inline bool rare(const uint8_t* data, size_t size, uint64_t one_in) {
  uint64_t hash = 0xcbf29ce484222325ULL;  // FNV-1a
  for (size_t i = 0; i < size; ++i) hash = (hash ^ data[i]) * 0x100000001b3ULL;
  return size >= 16 && hash % one_in == 7;
}

// What a generated input should get: OK when well-formed, INVALID_ARGUMENT
// when broken on purpose, or either (kAny) where the contract does not say.
enum class Expect { kOk, kInvalid, kAny };

inline void expect(int32_t rc, Expect e, const char* (*last_error)() = skinkit_last_error) {
  if ((e == Expect::kOk && rc != SKINKIT_OK) ||
      (e == Expect::kInvalid && rc != SKINKIT_ERROR_INVALID_ARGUMENT))
    std::fprintf(stderr, "fuzz: status %d, message \"%s\"\n", rc, last_error());
  if (e == Expect::kOk) FUZZ_CHECK(rc == SKINKIT_OK);
  if (e == Expect::kInvalid) FUZZ_CHECK(rc == SKINKIT_ERROR_INVALID_ARGUMENT);
}

// Any int32 from lo up, or up to hi (a count or index out of range).
inline int32_t at_least(FuzzedDataProvider& in, int32_t lo) {
  return in.ConsumeIntegralInRange<int32_t>(lo, std::numeric_limits<int32_t>::max());
}
inline int32_t at_most(FuzzedDataProvider& in, int32_t hi) {
  return in.ConsumeIntegralInRange<int32_t>(std::numeric_limits<int32_t>::min(), hi);
}

template <class T>
T non_finite(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 2)) {
    case 0: return std::numeric_limits<T>::quiet_NaN();
    case 1: return std::numeric_limits<T>::infinity();
    default: return -std::numeric_limits<T>::infinity();
  }
}

// Any finite value, with the edges of the type more likely than uniform bits.
template <class T>
T wild(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 7)) {
    case 0: return std::numeric_limits<T>::max();
    case 1: return std::numeric_limits<T>::lowest();
    case 2: return std::numeric_limits<T>::denorm_min();
    case 3: return -std::numeric_limits<T>::min();
    case 4: return T(0);
    case 5: return -T(0);
    default: return in.ConsumeFloatingPoint<T>();
  }
}

// A heap block of exactly n elements, what a buffer handed to the library
// is: with n = 0 still a distinct non-null pointer, through which no byte
// may be read.
template <class T>
class Block {
 public:
  explicit Block(size_t n) : n_(n), p_(new T[n]()) {}
  explicit Block(const std::vector<T>& v) : Block(v.size()) {
    std::copy(v.begin(), v.end(), p_.get());
  }
  T* get() const { return p_.get(); }
  size_t size() const { return n_; }
  T& operator[](size_t i) const { return p_[i]; }
  std::vector<T> vector() const { return std::vector<T>(p_.get(), p_.get() + n_); }

 private:
  size_t n_;
  std::unique_ptr<T[]> p_;
};

inline bool finite(const float* p, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(p[i])) return false;
  return true;
}

inline double max_abs(const float* p, size_t n) {
  double m = 0.0;
  for (size_t i = 0; i < n; ++i) m = std::max(m, std::fabs(double(p[i])));
  return m;
}

// --- 4x4 row-major matrices, double ----------------------------------------

inline void matmul4(const double* a, const double* b, double* out) {
  double r[16];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double s = 0.0;
      for (int k = 0; k < 4; ++k) s += a[4 * i + k] * b[4 * k + j];
      r[4 * i + j] = s;
    }
  std::memcpy(out, r, sizeof r);
}

// Gauss-Jordan with partial pivoting; false if singular.
inline bool invert4(const double* m, double* out) {
  double a[4][8];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 8; ++j) a[i][j] = j < 4 ? m[4 * i + j] : (j - 4 == i ? 1.0 : 0.0);
  for (int c = 0; c < 4; ++c) {
    int p = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::fabs(a[r][c]) > std::fabs(a[p][c])) p = r;
    if (!(std::fabs(a[p][c]) > 1e-300)) return false;
    for (int j = 0; j < 8; ++j) std::swap(a[c][j], a[p][j]);
    const double inv = 1.0 / a[c][c];
    for (int j = 0; j < 8; ++j) a[c][j] *= inv;
    for (int r = 0; r < 4; ++r) {
      if (r == c) continue;
      const double f = a[r][c];
      for (int j = 0; j < 8; ++j) a[r][j] -= f * a[c][j];
    }
  }
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) out[4 * i + j] = a[i][j + 4];
  return true;
}

// A well-conditioned transform: rotation, then (unless rigid) a scale per
// axis in [0.05, 20], maybe mirrored, then a translation in [-100, 100]^3.
inline void transform(FuzzedDataProvider& in, bool rigid, double* m) {
  double q[4];
  for (double& x : q) x = in.ConsumeFloatingPointInRange<double>(-1.0, 1.0);
  double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (n < 1e-3) {
    q[0] = 1.0;
    q[1] = q[2] = q[3] = 0.0;
    n = 1.0;
  }
  const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
  const double r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                       2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                       2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
  double s[3] = {1.0, 1.0, 1.0};
  if (!rigid)
    for (double& v : s) {
      v = std::exp(in.ConsumeFloatingPointInRange<double>(-3.0, 3.0));
      if (in.ConsumeIntegralInRange(0, 7) == 0) v = -v;
    }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m[4 * i + j] = r[3 * i + j] * s[j];
    m[4 * i + 3] = in.ConsumeFloatingPointInRange<double>(-100.0, 100.0);
  }
  m[12] = m[13] = m[14] = 0.0;
  m[15] = 1.0;
}

// --- a skinned mesh ------------------------------------------------------------

// Well-formed arguments of skinkit_skin_create (handed over as Blocks).
struct Mesh {
  int32_t nv = 0, nb = 0;
  std::vector<float> positions;  // #V by 3
  std::vector<float> normals;    // #V by 3, or empty: bound without normals
  std::vector<double> bind;      // #B by 16
  bool rigid_bind = true;        // every bind matrix a rotation + translation
  bool moderate = true;          // coordinates in [-1e4, 1e4] (finite results promised)
  std::vector<int32_t> offsets;  // #V + 1
  std::vector<int32_t> bones;
  std::vector<float> weights;
  int32_t max_influences = 0;
  uint32_t flags = 0;
};

inline float coordinate(FuzzedDataProvider& in, int extent) {
  switch (extent) {
    case 0: return in.ConsumeFloatingPointInRange<float>(-100.0f, 100.0f);
    case 1: return in.ConsumeFloatingPointInRange<float>(-1e-3f, 1e-3f);
    case 2: return 5000.0f + in.ConsumeFloatingPointInRange<float>(-0.01f, 0.01f);  // far off
    default: return wild<float>(in);
  }
}

inline Mesh make_mesh(FuzzedDataProvider& in, int32_t max_vertices, int32_t max_bones,
                      int32_t min_vertices = 0) {
  Mesh m;
  m.nv = in.ConsumeIntegralInRange<int32_t>(min_vertices, max_vertices);
  m.nb = in.ConsumeIntegralInRange<int32_t>(0, max_bones);
  const int extent = in.ConsumeIntegralInRange(0, 3);
  m.moderate = extent != 3;
  m.positions.resize(3 * size_t(m.nv));
  for (float& x : m.positions) x = coordinate(in, extent);
  if (in.ConsumeBool()) {
    m.normals.resize(3 * size_t(m.nv));
    for (float& x : m.normals) x = in.ConsumeFloatingPointInRange<float>(-1.0f, 1.0f);
  }
  m.rigid_bind = in.ConsumeBool();
  m.bind.resize(16 * size_t(m.nb));
  for (int32_t b = 0; b < m.nb; ++b) transform(in, m.rigid_bind, &m.bind[16 * size_t(b)]);
  m.offsets.push_back(0);
  for (int32_t v = 0; v < m.nv; ++v) {
    const int count = m.nb > 0 ? in.ConsumeIntegralInRange(0, 6) : 0;
    for (int j = 0; j < count; ++j) {
      m.bones.push_back(in.ConsumeIntegralInRange<int32_t>(0, m.nb - 1));
      float w;
      switch (in.ConsumeIntegralInRange(0, 5)) {
        case 0: w = 0.0f; break;
        case 1: w = in.ConsumeFloatingPointInRange<float>(0.0f, 1e-4f); break;
        case 2: w = std::fabs(wild<float>(in)); break;
        default: w = in.ConsumeFloatingPointInRange<float>(0.0f, 1.0f); break;
      }
      m.weights.push_back(w);
    }
    m.offsets.push_back(int32_t(m.bones.size()));
  }
  static const int32_t kMaxInfluences[] = {0,  -1, 1, 2, 3, 4, 8,
                                           std::numeric_limits<int32_t>::max()};
  m.max_influences = kMaxInfluences[in.ConsumeIntegralInRange(0, 7)];
  m.flags = in.ConsumeBool() ? uint32_t(SKINKIT_BIND_SMOOTH_PRUNING) : 0u;
  return m;
}

// What skinkit_skin_info must report for a mesh (skinkit_c.h: zero weights
// dropped, duplicates summed, K heaviest kept, a total <= 1e-4 stays at
// rest). `exact` is false where a total is too near 1e-4, or so large that
// the library's float sums may round differently from these double ones.
struct Packing {
  int32_t per_vertex = 1, pruned = 0, rest = 0;
  bool exact = true;
  std::vector<char> at_rest;  // per vertex
};

inline Packing expected_packing(const Mesh& m) {
  Packing p;
  p.at_rest.assign(size_t(m.nv), 0);
  std::vector<int32_t> distinct(size_t(m.nv), 0);
  std::vector<double> total(size_t(m.nv), 0.0);
  int32_t max_count = 0;
  for (int32_t v = 0; v < m.nv; ++v) {
    std::vector<int32_t> seen;
    for (int32_t j = m.offsets[v]; j < m.offsets[v + 1]; ++j) {
      if (!(m.weights[j] > 0.0f)) continue;
      total[v] += m.weights[j];
      if (m.weights[j] > 1e30f) p.exact = false;
      if (std::find(seen.begin(), seen.end(), m.bones[j]) == seen.end()) seen.push_back(m.bones[j]);
    }
    distinct[v] = int32_t(seen.size());
    max_count = std::max(max_count, distinct[v]);
    if (total[v] > 0.5e-4 && total[v] < 2e-4) p.exact = false;
  }
  int32_t k = m.max_influences > 0 ? std::min(m.max_influences, max_count) : max_count;
  p.per_vertex = std::max(k, 1);
  for (int32_t v = 0; v < m.nv; ++v) {
    if (!(total[v] > 1e-4)) {
      p.at_rest[v] = 1;
      ++p.rest;
    } else if (distinct[v] > p.per_vertex) {
      ++p.pruned;
    }
  }
  return p;
}

// Binds a well-formed mesh; the handle or null (on OUT_OF_MEMORY).
inline skinkit_skin* bind(const Mesh& m) {
  skinkit_skin* skin = nullptr;
  const Block<float> positions(m.positions), normals(m.normals), weights(m.weights);
  const Block<double> bind(m.bind);
  const Block<int32_t> offsets(m.offsets), bones(m.bones);
  const int32_t rc = status(skinkit_skin_create(
      m.nv, positions.get(), m.normals.empty() ? nullptr : normals.get(), m.nb, bind.get(),
      offsets.get(), bones.get(), weights.get(), m.max_influences, m.flags, &skin));
  if (rc == SKINKIT_ERROR_OUT_OF_MEMORY) return nullptr;
  FUZZ_CHECK(rc == SKINKIT_OK);
  FUZZ_CHECK(skin != nullptr);
  return skin;
}

// LBS with every bone at its bind matrix and identity spaces succeeds, and
// (for moderate coordinates, where float rounding of the bind inverse cannot
// overflow) each vertex comes out where it went in.
inline void check_rest_pose(skinkit_skin* skin, const Mesh& m) {
  const Block<double> pose(m.bind);
  const Block<float> out(3 * size_t(m.nv));
  FUZZ_CHECK(status(skinkit_skin_deform(skin, SKINKIT_METHOD_LBS, m.nb, pose.get(), nullptr,
                                        nullptr, nullptr, 0, out.get(), nullptr, nullptr,
                                        nullptr)) == SKINKIT_OK);
  if (!m.moderate) return;
  for (size_t i = 0; i < out.size(); i += 3) {
    const double scale = 1.0 + max_abs(&m.positions[i], 3);
    FUZZ_TRACE("rest pose: vertex %zu (%g %g %g) -> (%g %g %g)\n", i / 3, m.positions[i],
               m.positions[i + 1], m.positions[i + 2], out[i], out[i + 1], out[i + 2]);
    for (size_t c = 0; c < 3; ++c)
      FUZZ_CHECK(std::fabs(double(out[i + c]) - m.positions[i + c]) <= 1e-4 * scale);
  }
}

}  // namespace fuzz
