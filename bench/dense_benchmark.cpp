// Sphere-steps per second of the CPU backend on the dense peer pile of
// `sandpile bench --peers` (40,000 spheres poured and settled in a cylinder,
// Hertz + mindlin, dt 10 us): the workload the peer ratio is measured on,
// here one configuration at a time so that a change can be measured (and
// profiled) without running the peers.
// The state comes from the file named by SANDPILE_DENSE_STATE (default
// bench-results/peers/dense_state.json, which `sandpile bench --peers`
// writes). Arguments: precision (0 double, 1 float), threads.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <string>

#include "bench/harness/bench_peers.h"
#include "solver/backend.h"
#include "solver/fill.h"

namespace {

constexpr int kWarmupSteps = 200;  // the first steps load the contacts' springs

const sp::DensePileState* denseState(std::string& error) {
  static sp::DensePileState state;
  static std::string readError;
  static bool read = false;
  if (!read) {
    read = true;
    const char* env = std::getenv("SANDPILE_DENSE_STATE");
    const std::string path = env && *env ? env : "bench-results/peers/dense_state.json";
    if (!sp::readDensePileState(path, state, readError))
      readError += " (set SANDPILE_DENSE_STATE to a dense_state.json written by `sandpile bench --peers`)";
  }
  error = readError;
  return readError.empty() ? &state : nullptr;
}

void BM_CpuDensePile(benchmark::State& state) {
  std::string error;
  const sp::DensePileState* pile = denseState(error);
  if (!pile) {
    state.SkipWithError(error.c_str());
    return;
  }
  const auto precision = state.range(0) ? sp::Precision::Float : sp::Precision::Double;
  const int threads = int(state.range(1));
  const sp::Scene scene = sp::densePeerScene(*pile);
  const sp::FillResult fill = sp::buildInitialGrains(scene);
  const sp::ResolvedModel model = sp::resolveModel(scene, fill.grains);
  auto backend = sp::makeCpuBackend(scene, fill.grains, model, precision, threads);
  backend->step(kWarmupSteps);
  if (backend->diagnostic().failed) {
    state.SkipWithError(backend->diagnostic().message().c_str());
    return;
  }
  const sp::RunStats start = backend->stats();
  const std::int64_t before = start.sphereSteps, buildsBefore = start.neighbourListBuilds;
  const std::int64_t stepsBefore = backend->stepCount();
  for (auto _ : state) backend->step(20);
  // With SANDPILE_STAGE_TIMES=1: each stage's wall ms a step over the timed
  // steps, and the pair stage's threads' busy ms a step.
  const sp::RunStats end = backend->stats();
  const double timedSteps = double(std::max<std::int64_t>(1, backend->stepCount() - stepsBefore));
  for (size_t k = 0; k < end.stageWallS.size() && k < start.stageWallS.size(); ++k)
    if (end.stageWallS[k].second > start.stageWallS[k].second)
      state.counters["ms_" + end.stageWallS[k].first] = 1e3 * (end.stageWallS[k].second - start.stageWallS[k].second) / timedSteps;
  for (size_t t = 0; t < end.pairStageThreadBusyS.size(); ++t) {
    const double was = t < start.pairStageThreadBusyS.size() ? start.pairStageThreadBusyS[t] : 0.0;
    state.counters["ms_pairStage_busy_thread" + std::to_string(t)] = 1e3 * (end.pairStageThreadBusyS[t] - was) / timedSteps;
  }
  const double sphereSteps = double(backend->stats().sphereSteps - before);
  // Rebuilds are the serial part of a step: a run that has more of them scales worse.
  state.counters["list_builds_per_1000_steps"] =
      1000.0 * double(backend->stats().neighbourListBuilds - buildsBefore) / double(std::max<std::int64_t>(1, backend->stepCount() - stepsBefore));
  state.counters["sphere_steps_per_s"] = benchmark::Counter(sphereSteps, benchmark::Counter::kIsRate);
  state.counters["contacts_per_step"] = backend->stats().contactsPerStep;
  state.SetLabel(backend->name() + " dense pile " + std::to_string(backend->sphereCount()) + " spheres");
}

BENCHMARK(BM_CpuDensePile)
    ->ArgNames({"float", "threads"})
    ->ArgsProduct({{0, 1}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(5.0);

}  // namespace

BENCHMARK_MAIN();
