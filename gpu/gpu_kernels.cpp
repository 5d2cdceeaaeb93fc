#include "gpu/gpu_kernels.h"

#include <chrono>
#include <cstdio>

#include "gpu/gpu_layout.h"
#include "gpu/gpu_solver.h"
#include "gpu/shader_sources.h"

namespace sp::gpu {

namespace {

constexpr const char* kPreamble =
    "#define real float\n#define real3 vec3\n#define real4 vec4\n#define SP_FN\n#define SP_CONST const\n"
    // one contact per invocation: a lane is a real, a lane mask a bool
    "#define lane real\n#define lane3 real3\n#define lane4 real4\n#define lmask bool\n"
    "real ifElse(bool c, real a, real b) { return c ? a : b; }\n"
    "real3 ifElse(bool c, real3 a, real3 b) { return c ? a : b; }\n";

constexpr const char* kKernelFiles[kKernelCount] = {
    "gpu/shaders/begin_step.comp",     "gpu/shaders/update_spheres.comp", "gpu/shaders/scan_blocks.comp",
    "gpu/shaders/scan_add.comp",       "gpu/shaders/scatter.comp",        "gpu/shaders/sort_buckets.comp",
    "gpu/shaders/sphere_contacts.comp", "gpu/shaders/grain_update.comp",  "gpu/shaders/latch.comp",
    "gpu/shaders/energy_partial.comp", "gpu/shaders/energy_final.comp",   "gpu/shaders/reorder_keys.comp",
    "gpu/shaders/bitonic_step.comp",   "gpu/shaders/reorder_counts.comp", "gpu/shaders/reorder_copy.comp",
    "gpu/shaders/reorder_spheres.comp", "gpu/shaders/insertion_near.comp"};

}  // namespace

GpuKernels::~GpuKernels() {
  if (!profile_) return;
  std::fprintf(stderr, "[gpu profile] kernel: calls, total s, us/call (glFinish after each dispatch)\n");
  for (int k = 0; k < kKernelCount; ++k)
    if (profileCalls_[k])
      std::fprintf(stderr, "  %-36s %8ld %9.3f %9.1f\n", kKernelFiles[k], profileCalls_[k], profileSeconds_[k],
                   1e6 * profileSeconds_[k] / double(profileCalls_[k]));
}

bool GpuKernels::build(ContactPath path, std::string& error) {
  programs_.clear();
  for (int k = 0; k < kKernelCount; ++k) {
    const char* body = embeddedShader(kKernelFiles[k]);
    if (!body) {
      error = std::string("kernel ") + kKernelFiles[k] + " is not embedded in this build";
      return false;
    }
    ShaderProgram p;
    // The contact kernel is compiled for the scene's path only: with the
    // history code present but branched around, llvmpipe ran the
    // history-free path at half speed (register pressure of one big loop).
    const std::string defines =
        k == kSphereContacts ? "#define SP_CONTACT_PATH " + std::to_string(static_cast<int>(path)) + "\n" : "";
    if (!buildKernel(kKernelFiles[k], body, p, error, defines)) return false;
    programs_.push_back(std::move(p));
  }
  uScanBlocksCount_ = uniform(kScanBlocks, "uCount");
  uScanAddCount_ = uniform(kScanAdd, "uCount");
  return true;
}

void GpuKernels::use(Kernel k) const {
  glUseProgram(programs_[std::size_t(k)].id());
  current_ = k;
}

void GpuKernels::dispatch(unsigned items, unsigned local) const {
  if (items == 0) return;
  const auto t0 = profile_ ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point();
  glDispatchCompute((items + local - 1) / local, 1, 1);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
  if (profile_) {
    glFinish();
    profileSeconds_[current_] += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    profileCalls_[current_]++;
  }
}

// Scan each level's 1024-blocks, recurse on the block totals, add them back
// on the way down.
void GpuKernels::prefixSum(GLuint data, const std::vector<unsigned>& counts, const std::vector<GLuint>& levels) const {
  const std::size_t n = counts.size();
  for (std::size_t l = 0; l < n; ++l) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanData, l == 0 ? data : levels[l - 1]);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanSums, levels[l]);
    use(kScanBlocks);
    glUniform1ui(uScanBlocksCount_, counts[l]);
    dispatch((counts[l] + 1023) / 1024 * 64, 64);
    if (counts[l] <= 1024) break;
  }
  for (std::size_t l = n; l-- > 0;) {
    if (counts[l] <= 1024) continue;
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanData, l == 0 ? data : levels[l - 1]);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanSums, levels[l]);
    use(kScanAdd);
    glUniform1ui(uScanAddCount_, counts[l]);
    dispatch(counts[l], 256);
  }
}

bool buildKernel(const std::string& kernelName, const std::string& body, ShaderProgram& program, std::string& error,
                 const std::string& defines) {
  static const char* const kShared[] = {"gpu/shaders/prelude.glsl", "solver/shared/contact_law.glsl", "gpu/shaders/common.glsl"};
  std::vector<ShaderPart> parts;
  for (const char* name : kShared) {
    const char* text = embeddedShader(name);
    if (!text) {
      error = std::string(name) + " is not embedded in this build";
      return false;
    }
    parts.push_back({name, text});
  }
  parts.push_back({kernelName, body});
  return program.build(kernelName, kPreamble + defines, parts, error);
}

}  // namespace sp::gpu
