// sandpile-gpu-bench: sphere-steps per second of the GPU backend on a dense,
// settled-pile-like block. Needs only libEGL/libGL (through libepoxy, shipped
// beside the binary) and libc at run time, so it can be carried to a machine
// with a real GPU. Prints one JSON line.
//
//   sandpile-gpu-bench [--spheres 100000] [--steps 200] [--shape sphere|tetra]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "bench/gpu/dense_block.h"
#include "gpu/gpu_solver.h"

namespace {

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) out += c;
  }
  return out + "\"";
}

int usage(const char* argv0) {
  std::fprintf(stderr, "usage: %s [--spheres N] [--steps N] [--shape sphere|tetra]\n", argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  long spheres = 100000, steps = 200;
  bool tetrahedra = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--spheres" && i + 1 < argc) spheres = std::atol(argv[++i]);
    else if (a == "--steps" && i + 1 < argc) steps = std::atol(argv[++i]);
    else if (a == "--shape" && i + 1 < argc) tetrahedra = std::strcmp(argv[++i], "tetra") == 0;
    else return usage(argv[0]);
  }
  if (spheres <= 0 || steps <= 0) return usage(argv[0]);

  const auto t0 = std::chrono::steady_clock::now();
  sp::bench::DenseBlock block = sp::bench::denseBlock(spheres, tetrahedra);
  std::string error;
  std::shared_ptr<sp::gpu::GlContext> gl = sp::gpu::GlContext::createHeadless(error);
  if (!gl) {
    std::fprintf(stderr, "sandpile-gpu-bench: %s\n", error.c_str());
    return 2;
  }
  std::unique_ptr<sp::Backend> backend = sp::gpu::makeGpuBackend(gl, block.scene, block.grains, block.model, error);
  if (!backend) {
    std::fprintf(stderr, "sandpile-gpu-bench: %s\n", error.c_str());
    return 2;
  }
  const double setupS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Warm-up (kernel JIT, first touches), then the timed steps; stepCount()
  // reads the watch block back, which waits for the GPU to finish.
  backend->step(5);
  (void)backend->stepCount();
  const sp::RunStats before = backend->stats();
  const auto t1 = std::chrono::steady_clock::now();
  backend->step(steps);
  (void)backend->stepCount();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  const sp::RunStats after = backend->stats();
  const double sphereSteps = double(after.sphereSteps - before.sphereSteps);
  const double contacts = after.contactsPerStep;  // mean over the run (warm-up included)
  const sp::Diagnostic& diag = backend->diagnostic();
  std::printf(
      "{\"bench\":\"sandpile-gpu-bench\",\"renderer\":%s,\"gl_version\":%s,\"platform\":%s,\"shape\":\"%s\","
      "\"spheres\":%d,\"grains\":%d,\"steps\":%ld,\"dt_s\":%.3g,\"seconds\":%.6g,\"sphere_steps_per_s\":%.6g,"
      "\"steps_per_s\":%.6g,\"contacts_per_step\":%.6g,\"max_overlap_ratio\":%.4g,\"setup_s\":%.3g,\"failed\":%s}\n",
      jsonString(gl->renderer()).c_str(), jsonString(gl->version()).c_str(), jsonString(gl->platform()).c_str(),
      tetrahedra ? "tetra" : "sphere", backend->sphereCount(), backend->grainCount(), steps, block.model.stepS, seconds,
      sphereSteps / seconds, double(steps) / seconds, contacts, after.maxOverlapRatio, setupS,
      diag.failed ? jsonString(diag.message()).c_str() : "false");
  return diag.failed ? 3 : 0;
}
