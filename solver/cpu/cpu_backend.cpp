// The CPU backend's factories (solver/backend.h): a new run, or one resumed from a checkpoint.
#include "solver/cpu/cpu_solver.h"

namespace sp {
namespace {


bool modelHasHistory(const ResolvedModel& model) {
  for (const PairLawD& law : model.laws)
    if (Law<double>::lawHasHistory(law)) return true;
  return false;
}


}  // namespace

CpuOptions CpuOptions::fromEnvironment() {
  CpuOptions o;
  const char* v = std::getenv("SANDPILE_STAGE_TIMES");
  o.stageTimes = v && std::strcmp(v, "1") == 0;
  return o;
}

std::unique_ptr<Backend> makeCpuBackend(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model,
                                        Precision precision, int threads, const CpuOptions& options) {
  if (precision == Precision::Float) return std::make_unique<cpu::CpuSolver<float>>(scene, grains, model, threads, options);
  return std::make_unique<cpu::CpuSolver<double>>(scene, grains, model, threads, options);
}

std::unique_ptr<Backend> makeCpuBackendFromCheckpoint(const Scene& scene, const std::vector<GrainInit>& grains,
                                                      const ResolvedModel& model, const SolverCheckpoint& c, int threads,
                                                      std::string& error, const CpuOptions& options) {
  size_t queued = 0;
  for (const GrainInit& g : grains) queued += g.queued ? 1 : 0;
  if (c.backend != "cpu-double" && c.backend != "cpu-float") {
    error = "the checkpoint was written by the " + c.backend + " backend; only CPU checkpoints can be resumed";
    return nullptr;
  }
  if (c.insertedGrains < 0 || size_t(c.insertedGrains) > queued) {
    error = "the checkpoint has " + std::to_string(c.insertedGrains) + " grains inserted, the scene queues only " +
            std::to_string(queued) + ": it belongs to another scene";
    return nullptr;
  }
  if (c.pairKey.size() && !(modelHasHistory(model))) {
    error = "the checkpoint holds contact history but the scene's contact law keeps none: it belongs to another scene";
    return nullptr;
  }
  if (c.backend == "cpu-float") return std::make_unique<cpu::CpuSolver<float>>(scene, grains, model, threads, options, &c);
  return std::make_unique<cpu::CpuSolver<double>>(scene, grains, model, threads, options, &c);
}

}  // namespace sp
