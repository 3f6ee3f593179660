// SPDX-License-Identifier: GPL-3.0-or-later
// Per-frame cost of BoundSkin::deform: #V vertices, 4 random influences, 64
// bones, for every method and kernel variant (rigid, scaled, pivot; with and
// without normals), 1 and 2 threads, every instruction set the CPU has; and,
// interleaved in the same run, the memory floor: the bytes of the user's
// arrays divided by the bandwidth of a one-thread copy.
//
// Run: build/benchmarks/skinkit_bench --benchmark_counters_tabular=true
// Counters (best of the 11 iterations each): best_ms, floor_ms (the user's
// arrays' bytes at the bandwidth of a one-thread 256 MB copy timed in the
// same iterations), x_floor (best_ms / floor_ms), x_own (the same with the
// method's own per-vertex data counted too), copy_GBs. The context lines
// print the instruction sets. Python's benchmarks/deform_floor.py reports
// the same ratios through the API users call.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "skinkit/bound_skin.hpp"
#include "skinkit/parallel.hpp"
#include "skinkit/skeleton.hpp"

namespace {

constexpr int32_t kBones = 64;
constexpr int32_t kInfluences = 4;

struct Scene {
  std::vector<float> positions, normals, centers, factors;
  std::vector<int32_t> offsets, bones;
  std::vector<float> weights;
  std::vector<double> bind, pose;
};

Scene make_scene(int32_t nv) {
  Scene s;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_int_distribution<int32_t> bone(0, kBones - 1);
  for (int32_t v = 0; v < nv; ++v) {
    for (int c = 0; c < 3; ++c) s.positions.push_back(u(rng));
    for (int c = 0; c < 3; ++c) s.centers.push_back(0.5f * s.positions[3 * size_t(v) + c]);
    s.normals.insert(s.normals.end(), {0.0f, 0.0f, 1.0f});
    s.factors.push_back(0.5f);
    s.offsets.push_back(int32_t(s.bones.size()));
    for (int j = 0; j < kInfluences; ++j) {
      s.bones.push_back(bone(rng));
      s.weights.push_back(0.1f + 0.5f * (u(rng) + 1.0f));
    }
  }
  s.offsets.push_back(int32_t(s.bones.size()));
  s.bind.resize(16 * kBones);
  s.pose.resize(16 * kBones);
  for (int32_t b = 0; b < kBones; ++b) {
    const glm::dmat4 rest = glm::translate(glm::dmat4(1.0), glm::dvec3(0, 0.1 * b, 0));
    skinkit::store_row_major(rest, &s.bind[16 * b]);
    const glm::dmat4 posed = glm::rotate(rest, 0.05 * b, glm::dvec3(1, 0.3, 0.2));
    skinkit::store_row_major(posed, &s.pose[16 * b]);
  }
  return s;
}

// Bytes of the arrays a user hands over and gets back per vertex: rest
// position, K bone ids (int32) and weights, the output. The floor of every
// method (what the Python benchmark reports too); "own" adds the method's
// per-vertex data: normals in and out, COR's center, BLEND's factor.
double user_bytes_per_vertex() { return 12 + 12 + kInfluences * (4 + 4); }

double own_bytes_per_vertex(skinkit::Method m, bool normals) {
  double b = user_bytes_per_vertex();
  if (normals) b += 24;
  if (m == skinkit::Method::kCOR) b += 12;
  if (m == skinkit::Method::kBlend) b += 4;
  return b;
}

// One-thread copy of 256 MB: its bandwidth (bytes read + written per second)
// prices the floor. Timed once per benchmark iteration, interleaved with the
// deforms, so that both see the same machine (other processes, clocks).
struct CopyFloor {
  std::vector<char> src = std::vector<char>(size_t(256) << 20, 1);
  std::vector<char> dst = std::vector<char>(size_t(256) << 20, 0);
  double time_once() {
    const auto t0 = std::chrono::steady_clock::now();
    std::memcpy(dst.data(), src.data(), src.size());
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  double bandwidth(double seconds) const { return 2.0 * double(src.size()) / seconds; }
};

CopyFloor& copy_floor() {
  static CopyFloor f;
  return f;
}

const char* method_name(skinkit::Method m) {
  switch (m) {
    case skinkit::Method::kLBS: return "LBS";
    case skinkit::Method::kDQS: return "DQS";
    case skinkit::Method::kBlend: return "BLEND";
    case skinkit::Method::kCOR: return "COR";
  }
  return "?";
}

// Variants of the pose: 0 rigid bones, 1 scaled bones (the "Scaled"
// kernels), 2 scaled bones with pivot-mode DQS/BLEND.
const char* variant_name(int v) { return v == 0 ? "" : v == 1 ? " scaled" : " pivot"; }

// Args: vertices, method, normals, threads, isa (-1 best, 0 scalar, 1 avx2, 2
// avx512), variant. Manual time: each iteration times one frame and, right
// before it, the copy floor; the counters are best-of-iterations ratios.
void BM_Deform(benchmark::State& state) {
  const int32_t nv = int32_t(state.range(0));
  const auto method = static_cast<skinkit::Method>(state.range(1));
  const bool normals = state.range(2) != 0;
  const int32_t threads = int32_t(state.range(3));
  const int32_t isa = int32_t(state.range(4));
  const int variant = int(state.range(5));
  if (isa >= 0 && !skinkit::isa_supported(static_cast<skinkit::Isa>(isa))) {
    state.SkipWithError("instruction set not supported by this CPU");
    for (auto _ : state) {
    }
    return;
  }
  static int32_t scene_size = -1;
  static Scene s;
  if (scene_size != nv) {
    s = make_scene(nv);
    scene_size = nv;
  }
  std::vector<double> pose = s.pose;
  if (variant > 0)
    for (int32_t b = 0; b < kBones; ++b) {
      glm::dmat4 m = skinkit::load_row_major(&pose[16 * b]);
      m = m * glm::scale(glm::dmat4(1.0), glm::dvec3(1.0, 1.0 + 0.01 * b, 1.0));
      skinkit::store_row_major(m, &pose[16 * b]);
    }
  skinkit::BindDesc bind;
  bind.num_vertices = nv;
  bind.rest_positions = s.positions.data();
  bind.rest_normals = s.normals.data();
  bind.num_bones = kBones;
  bind.bind_matrices = s.bind.data();
  bind.influences = {nv, s.offsets.data(), s.bones.data(), s.weights.data()};
  skinkit::BoundSkin skin(bind);
  skin.set_centers(s.centers.data());
  skin.set_blend_factors(s.factors.data());
  std::vector<float> out(3 * size_t(nv)), out_n(3 * size_t(nv));
  skinkit::DeformDesc d;
  d.method = method;
  d.dqs_scale = variant == 2 ? skinkit::DqsScale::kPivot : skinkit::DqsScale::kTwoPhase;
  d.num_bones = kBones;
  d.pose_matrices = pose.data();
  d.out_positions = out.data();
  d.out_normals = normals ? out_n.data() : nullptr;
  d.threads = threads;
  d.isa = isa;
  const skinkit::Isa used = isa < 0 ? skinkit::best_isa() : static_cast<skinkit::Isa>(isa);
  skin.deform(d);  // warm: pages, the pool's threads
  CopyFloor& floor = copy_floor();
  double best_frame = 1e30, best_copy = 1e30;
  for (auto _ : state) {
    best_copy = std::min(best_copy, floor.time_once());
    const auto t0 = std::chrono::steady_clock::now();
    skin.deform(d);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best_frame = std::min(best_frame, t);
    state.SetIterationTime(t);
  }
  const double bw = floor.bandwidth(best_copy);
  const double floor_s = user_bytes_per_vertex() * nv / bw;
  state.counters["best_ms"] = best_frame * 1e3;
  state.counters["floor_ms"] = floor_s * 1e3;
  state.counters["x_floor"] = best_frame / floor_s;
  state.counters["x_own"] = best_frame / (own_bytes_per_vertex(method, normals) * nv / bw);
  state.counters["copy_GBs"] = bw / 1e9;
  state.SetLabel(std::string(method_name(method)) + variant_name(variant) +
                 (normals ? "+normals" : "") + " " + skinkit::isa_name(used) + " " +
                 std::to_string(threads) + "T");
}

void Arguments(benchmark::internal::Benchmark* b) {
  // The best instruction set is in the rows above (-1); every other one the
  // CPU has (the scalar baseline, AVX2 on an AVX-512 machine) once per method.
  std::vector<int64_t> isas;
  for (skinkit::Isa isa : {skinkit::Isa::kScalar, skinkit::Isa::kAvx2, skinkit::Isa::kAvx512})
    if (skinkit::isa_supported(isa) && isa != skinkit::best_isa()) isas.push_back(int64_t(isa));
  for (int64_t t : {1, 2})
    for (int64_t m = 0; m < skinkit::kNumMethods; ++m)
      for (int64_t n : {0, 1}) b->Args({1000000, m, n, t, -1, 0});
  for (int64_t m = 1; m < skinkit::kNumMethods; ++m)
    for (int64_t variant : {1, 2})
      if (variant == 1 || m != 3) b->Args({1000000, m, 0, 2, -1, variant});
  for (int64_t m = 0; m < skinkit::kNumMethods; ++m) {
    for (int64_t isa : isas) b->Args({1000000, m, 0, 1, isa, 0});
    b->Args({50000, m, 0, 2, -1, 0});
  }
}

BENCHMARK(BM_Deform)->Apply(Arguments)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(11);

}  // namespace

int main(int argc, char** argv) {
  // The machine, in the output's context: CPU instruction sets and the one
  // the kernels use.
  benchmark::AddCustomContext("isa_best", skinkit::isa_name(skinkit::best_isa()));
  benchmark::AddCustomContext("cpu_avx2", skinkit::isa_supported(skinkit::Isa::kAvx2) ? "yes" : "no");
  benchmark::AddCustomContext("cpu_avx512",
                              skinkit::isa_supported(skinkit::Isa::kAvx512) ? "yes" : "no");
  benchmark::AddCustomContext("threads_default", std::to_string(skinkit::default_thread_count()));
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
