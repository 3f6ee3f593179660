// SPDX-License-Identifier: GPL-3.0-or-later
// Per-frame cost of BoundSkin::deform: #V vertices, 4 influences, 64 bones,
// for every method, 1 and 2 threads, the best instruction set and the scalar
// baseline; and, in the same run, the memory floor: the bytes one frame
// must touch divided by the bandwidth of a plain parallel copy on the same
// threads.
//
// Run: build/benchmarks/skinkit_bench --benchmark_counters_tabular=true
// Counters: floor_ms (the memory floor), x_floor (time / floor; 1 is the
// bandwidth limit), Mvert/s.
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

// Bytes one frame reads and writes per vertex: rest position, K bone ids and
// weights, the output; normals in and out; COR's center, BLEND's factor.
double bytes_per_vertex(skinkit::Method m, bool normals) {
  double b = 12 + 12 + kInfluences * (4 + 4);
  if (normals) b += 24;
  if (m == skinkit::Method::kCOR) b += 12;
  if (m == skinkit::Method::kBlend) b += 4;
  return b;
}

// Bandwidth (bytes read + written per second) of a plain copy of 256 MB on
// `threads` threads, best of 5; measured once per thread count.
double copy_bandwidth_on(int32_t threads) {
  static double cached[3] = {0, 0, 0};
  double& bw = cached[std::min(threads, 2)];
  if (bw > 0) return bw;
  const size_t n = size_t(256) << 20;
  std::vector<char> src(n, 1), dst(n, 0);
  double best = 1e30;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    skinkit::parallel_for(int64_t(n), 1 << 20, threads, [&](int64_t b, int64_t e) {
      std::memcpy(dst.data() + b, src.data() + b, size_t(e - b));
    });
    benchmark::DoNotOptimize(dst.data());
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  bw = 2.0 * double(n) / best;
  return bw;
}

// The best copy bandwidth on up to `threads` threads (on a shared VM two
// threads can copy slower than one): the floor is what memory can deliver.
double copy_bandwidth(int32_t threads) {
  double best = copy_bandwidth_on(1);
  for (int32_t t = 2; t <= threads; ++t) best = std::max(best, copy_bandwidth_on(t));
  return best;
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

// Args: vertices, method, normals, threads, isa (-1 best, 0 scalar).
void BM_Deform(benchmark::State& state) {
  const int32_t nv = int32_t(state.range(0));
  const auto method = static_cast<skinkit::Method>(state.range(1));
  const bool normals = state.range(2) != 0;
  const int32_t threads = int32_t(state.range(3));
  const int32_t isa = int32_t(state.range(4));
  static int32_t scene_size = -1;
  static Scene s;
  if (scene_size != nv) {
    s = make_scene(nv);
    scene_size = nv;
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
  d.num_bones = kBones;
  d.pose_matrices = s.pose.data();
  d.out_positions = out.data();
  d.out_normals = normals ? out_n.data() : nullptr;
  d.threads = threads;
  d.isa = isa;
  const skinkit::Isa used = isa < 0 ? skinkit::best_isa() : static_cast<skinkit::Isa>(isa);
  for (auto _ : state) {
    skin.deform(d);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  const double floor_s = bytes_per_vertex(method, normals) * nv / copy_bandwidth(threads);
  state.counters["floor_ms"] = floor_s * 1e3;
  state.counters["x_floor"] = benchmark::Counter(
      double(state.iterations()) * floor_s, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["Mvert/s"] =
      benchmark::Counter(double(nv) * state.iterations() / 1e6, benchmark::Counter::kIsRate);
  state.SetLabel(std::string(method_name(method)) + (normals ? "+normals" : "") + " " +
                 skinkit::isa_name(used) + " " + std::to_string(threads) + "T");
}

void Arguments(benchmark::internal::Benchmark* b) {
  for (int64_t v : {50000, 1000000})
    for (int64_t m = 0; m < skinkit::kNumMethods; ++m)
      for (int64_t t : {1, 2}) b->Args({v, m, 0, t, -1});
  for (int64_t m = 0; m < skinkit::kNumMethods; ++m) {
    b->Args({1000000, m, 1, 2, -1});  // with normals
    b->Args({1000000, m, 0, 1, 0});   // the scalar baseline
  }
}

BENCHMARK(BM_Deform)->Apply(Arguments)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
