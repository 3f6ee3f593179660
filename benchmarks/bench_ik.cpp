// SPDX-License-Identifier: GPL-3.0-or-later
// Two-bone IK solves per second on one core: the C++ job (positions only,
// and with the rotation outputs) and the batched C ABI (all outputs).
// Run: build/benchmarks/skinkit_bench_ik
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "skinkit/ik.hpp"
#include "skinkit_c.h"

namespace {

struct Chains {
  std::vector<double> root, mid, end, target, pole;
};

Chains make_chains(int n) {
  Chains c;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const double r[3] = {u(rng), u(rng), u(rng)};
    for (int k = 0; k < 3; ++k) {
      c.root.push_back(r[k]);
      c.mid.push_back(r[k] + (k == 1 ? 1.0 : 0.0));
      c.end.push_back(r[k] + (k == 1 ? 2.0 : 0.0) + (k == 2 ? 0.1 : 0.0));
      c.target.push_back(r[k] + 1.2 * u(rng));
      c.pole.push_back(r[k] + (k == 2 ? 3.0 : 0.0));
    }
  }
  return c;
}

glm::dvec3 at(const std::vector<double>& v, int i) { return {v[3 * i], v[3 * i + 1], v[3 * i + 2]}; }

void BM_TwoBoneJob(benchmark::State& state) {
  const int n = 4096;
  const bool rotations = state.range(0) != 0;
  const Chains c = make_chains(n);
  glm::dvec3 out_mid, out_end;
  glm::dquat r0, r1;
  int64_t solves = 0;
  for (auto _ : state) {
    for (int i = 0; i < n; ++i) {
      skinkit::TwoBoneIKJob job;
      job.root = at(c.root, i);
      job.mid = at(c.mid, i);
      job.end = at(c.end, i);
      job.target = at(c.target, i);
      job.pole = at(c.pole, i);
      job.out_mid = &out_mid;
      job.out_end = &out_end;
      if (rotations) {
        job.out_root_rotation = &r0;
        job.out_mid_rotation = &r1;
      }
      job.run();
      benchmark::DoNotOptimize(out_end);
    }
    solves += n;
  }
  state.counters["solves/s"] = benchmark::Counter(double(solves), benchmark::Counter::kIsRate);
  state.SetLabel(rotations ? "job, positions + rotations" : "job, positions");
}

void BM_TwoBoneCApi(benchmark::State& state) {
  const int n = 1 << 16;
  const Chains c = make_chains(n);
  std::vector<double> mid(3 * n), end(3 * n), r0(4 * n), r1(4 * n), stretch(n);
  std::vector<int32_t> reached(n);
  int64_t solves = 0;
  for (auto _ : state) {
    const int32_t rc = skinkit_two_bone_ik(n, c.root.data(), c.mid.data(), c.end.data(),
                                           c.target.data(), c.pole.data(), nullptr, nullptr,
                                           mid.data(), end.data(), r0.data(), r1.data(),
                                           stretch.data(), reached.data());
    if (rc != SKINKIT_OK) state.SkipWithError(skinkit_last_error());
    benchmark::DoNotOptimize(end.data());
    solves += n;
  }
  state.counters["solves/s"] = benchmark::Counter(double(solves), benchmark::Counter::kIsRate);
  state.SetLabel("C ABI batch, all outputs");
}

BENCHMARK(BM_TwoBoneJob)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TwoBoneCApi)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
