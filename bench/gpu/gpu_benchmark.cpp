// Google Benchmark: GPU backend sphere-steps per second on the dense block,
// 100k and 1M spheres (informational on llvmpipe; few iterations for 1M).
#include <benchmark/benchmark.h>

#include <cstdio>

#include "bench/gpu/dense_block.h"
#include "gpu/gpu_solver.h"

namespace {

void BM_GpuDenseBlock(benchmark::State& state) {
  const long spheres = state.range(0);
  const int stepsPerIteration = int(state.range(1));
  sp::bench::DenseBlock block = sp::bench::denseBlock(spheres, false);
  std::string error;
  std::unique_ptr<sp::Backend> backend = sp::makeGpuBackend(block.scene, block.grains, block.model, error);
  if (!backend) {
    state.SkipWithError(error.c_str());
    return;
  }
  backend->step(2);
  (void)backend->stepCount();  // waits for the GPU
  const std::int64_t before = backend->stats().sphereSteps;
  for (auto _ : state) {
    backend->step(stepsPerIteration);
    benchmark::DoNotOptimize(backend->stepCount());  // reads back: waits for the GPU
  }
  const sp::RunStats s = backend->stats();
  state.counters["sphere_steps_per_s"] = benchmark::Counter(double(s.sphereSteps - before), benchmark::Counter::kIsRate);
  state.counters["spheres"] = double(backend->sphereCount());
  state.counters["contacts_per_step"] = s.contactsPerStep;
  state.SetLabel(backend->device());
}

BENCHMARK(BM_GpuDenseBlock)->Args({100000, 10})->Iterations(3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GpuDenseBlock)->Args({1000000, 2})->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
