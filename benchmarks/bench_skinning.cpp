// SPDX-License-Identifier: GPL-3.0-or-later
// Per-frame cost of BoundSkin::deform: #V vertices, 4 influences, 64 bones.
// Run: build/benchmarks/skinkit_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "skinkit/bound_skin.hpp"
#include "skinkit/skeleton.hpp"

namespace {

struct Scene {
  std::vector<float> positions, normals;
  std::vector<int32_t> offsets, bones;
  std::vector<float> weights;
  std::vector<double> bind, pose;
};

Scene make_scene(int32_t nv, int32_t nb) {
  Scene s;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_int_distribution<int32_t> bone(0, nb - 1);
  for (int32_t v = 0; v < nv; ++v) {
    for (int c = 0; c < 3; ++c) s.positions.push_back(u(rng));
    s.normals.insert(s.normals.end(), {0.0f, 0.0f, 1.0f});
    s.offsets.push_back(int32_t(s.bones.size()));
    for (int j = 0; j < 4; ++j) {
      s.bones.push_back(bone(rng));
      s.weights.push_back(0.1f + 0.5f * (u(rng) + 1.0f));
    }
  }
  s.offsets.push_back(int32_t(s.bones.size()));
  s.bind.resize(16 * nb);
  s.pose.resize(16 * nb);
  for (int32_t b = 0; b < nb; ++b) {
    const glm::dmat4 rest = glm::translate(glm::dmat4(1.0), glm::dvec3(0, 0.1 * b, 0));
    skinkit::store_row_major(rest, &s.bind[16 * b]);
    const glm::dmat4 posed = glm::rotate(rest, 0.05 * b, glm::dvec3(1, 0.3, 0.2));
    skinkit::store_row_major(posed, &s.pose[16 * b]);
  }
  return s;
}

void BM_Deform(benchmark::State& state) {
  const int32_t nv = int32_t(state.range(0));
  const auto method = static_cast<skinkit::Method>(state.range(1));
  const bool normals = state.range(2) != 0;
  const int32_t nb = 64;
  Scene s = make_scene(nv, nb);
  skinkit::BindDesc bind;
  bind.num_vertices = nv;
  bind.rest_positions = s.positions.data();
  bind.rest_normals = s.normals.data();
  bind.num_bones = nb;
  bind.bind_matrices = s.bind.data();
  bind.influences = {nv, s.offsets.data(), s.bones.data(), s.weights.data()};
  skinkit::BoundSkin skin(bind);
  std::vector<float> out(3 * size_t(nv)), out_n(3 * size_t(nv));
  skinkit::DeformDesc d;
  d.method = method;
  d.num_bones = nb;
  d.pose_matrices = s.pose.data();
  d.out_positions = out.data();
  d.out_normals = normals ? out_n.data() : nullptr;
  for (auto _ : state) {
    skin.deform(d);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["Mvert/s"] =
      benchmark::Counter(double(nv) * state.iterations() / 1e6, benchmark::Counter::kIsRate);
  state.SetLabel(std::string(method == skinkit::Method::kLBS ? "LBS" : "DQS") +
                 (normals ? "+normals" : ""));
}

BENCHMARK(BM_Deform)
    ->ArgsProduct({{50000, 1000000}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
