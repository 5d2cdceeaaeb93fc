#pragma once
// The GPU backend's compute kernels: the list of them (one per stage of
// gpu_solver.cpp's step, in gpu/shaders/), building them with the shared
// GLSL (prelude, solver/shared/contact_law.glsl, common), binding one and
// dispatching it behind a storage barrier, and, with SANDPILE_GPU_PROFILE
// set, each kernel's wall time (a glFinish after every dispatch).
#include <epoxy/gl.h>

#include <string>
#include <vector>

#include "gpu/shader_program.h"

namespace sp::gpu {

enum Kernel {
  kBeginStep, kUpdateSpheres, kScanBlocks, kScanAdd, kScatter, kSortBuckets, kSphereContacts, kGrainUpdate, kLatch,
  kEnergyPartial, kEnergyFinal, kReorderKeysKernel, kBitonicStep, kReorderCounts, kReorderCopy, kReorderSpheres,
  kInsertionNear, kKernelCount
};

// sphere_contacts.comp's SP_CONTACT_PATH (SP_PATH_* there): each side of a
// contact on its own (the history-free laws), the CPU's pair orientation
// (rolling couples), and that with history slots (springs).
enum class ContactPath : int { PerSide = 0, Paired = 1, PairedWithHistory = 2 };

class GpuKernels {
 public:
  explicit GpuKernels(bool profile) : profile_(profile) {}
  GpuKernels(const GpuKernels&) = delete;
  GpuKernels& operator=(const GpuKernels&) = delete;
  ~GpuKernels();  // prints the profile (no GL call)

  // Every kernel, the contact kernel for the scene's path only.
  bool build(ContactPath path, std::string& error);
  // Deletes the programs; the context must be current.
  void release() { programs_.clear(); }

  const ShaderProgram& operator[](Kernel k) const { return programs_[std::size_t(k)]; }
  GLint uniform(Kernel k, const char* name) const { return programs_[std::size_t(k)].uniform(name); }
  void use(Kernel k) const;
  // items invocations in groups of `local`, then a storage and buffer-update barrier
  void dispatch(unsigned items, unsigned local) const;
  // Inclusive scan of data in place (scan_blocks, scan_add): counts and
  // levels from scanLevelCounts and the storage's level buffers.
  void prefixSum(GLuint data, const std::vector<unsigned>& counts, const std::vector<GLuint>& levels) const;

 private:
  std::vector<ShaderProgram> programs_;
  GLint uScanBlocksCount_ = -1, uScanAddCount_ = -1;
  bool profile_ = false;
  mutable Kernel current_ = kBeginStep;
  mutable double profileSeconds_[kKernelCount] = {};
  mutable long profileCalls_[kKernelCount] = {};
};

}  // namespace sp::gpu
