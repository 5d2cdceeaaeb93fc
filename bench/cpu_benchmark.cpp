// Sphere-steps per second of the CPU backend on a settled pile.
// Arguments: spheres, precision (0 double, 1 float), threads, shape (0 sphere, 1 clump),
// tangential model (0 regularised-coulomb, no history; 1 mindlin with history).
#include <benchmark/benchmark.h>

#include "bench/pile_scene.h"

namespace {

void BM_CpuSettledPile(benchmark::State& state) {
  const int spheres = int(state.range(0));
  const auto precision = state.range(1) ? sp::Precision::Float : sp::Precision::Double;
  const int threads = int(state.range(2));
  const auto shape = state.range(3) ? sp::GrainShapeKind::Tetrahedron : sp::GrainShapeKind::Sphere;
  sp::Scene scene = sp::bench::settledPileScene(spheres, shape);
  const bool mindlin = state.range(4) != 0;
  if (mindlin) scene.contact.tangential = sp::TangentialModel::Mindlin;
  const sp::FillResult fill = sp::buildInitialGrains(scene);
  const sp::ResolvedModel model = sp::resolveModel(scene, fill.grains);
  auto backend = sp::makeCpuBackend(scene, fill.grains, model, precision, threads);
  backend->step(20);  // let the lattice load its contacts
  if (backend->diagnostic().failed) {
    state.SkipWithError(backend->diagnostic().message().c_str());
    return;
  }
  const std::int64_t before = backend->stats().sphereSteps;
  for (auto _ : state) backend->step(10);
  const double sphereSteps = double(backend->stats().sphereSteps - before);
  state.counters["sphere_steps_per_s"] = benchmark::Counter(sphereSteps, benchmark::Counter::kIsRate);
  state.counters["contacts_per_step"] = backend->stats().contactsPerStep;
  state.SetLabel(backend->name() + (shape == sp::GrainShapeKind::Sphere ? " spheres" : " clumps") +
                 (mindlin ? " mindlin" : " regularised-coulomb"));
}

BENCHMARK(BM_CpuSettledPile)
    ->ArgNames({"spheres", "float", "threads", "clump", "mindlin"})
    ->ArgsProduct({{10000, 100000}, {0, 1}, {1, 2}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
