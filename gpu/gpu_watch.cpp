#include "gpu/gpu_watch.h"

#include <cstring>
#include <limits>
#include <string>

namespace sp::gpu {

float bitsToFloat(std::uint32_t bits) {
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

void addWatchStats(const GpuWatch& w, RunStats& s) {
  s.sphereSteps = std::int64_t((std::uint64_t(w.sphereStepsHi) << 32) | w.sphereStepsLo);
  const double substeps = double((std::uint64_t(w.substepsHi) << 32) | w.substepsLo);
  const double contacts = double((std::uint64_t(w.contactsHi) << 32) | w.contactsLo);
  s.contactsPerStep = substeps > 0 ? contacts / substeps : 0.0;
  s.removedGrains = int(w.removedGrains);
  s.maxOverlapRatio = double(bitsToFloat(w.runMaxBits));
  s.contactSlotOverflows = std::int64_t(w.slotOverflows);
}

Diagnostic diagnosticOf(const GpuWatch& w, int grainId, double maxOverlapRatio) {
  Diagnostic d;
  d.failed = true;
  d.step = std::int64_t(w.failStep);
  d.grainId = grainId;
  static const char* const kinds[] = {"position", "velocity", "angular momentum"};
  if (w.failKind < 3) {
    d.quantity = kinds[w.failKind];
    d.value = std::numeric_limits<double>::quiet_NaN();
  } else {
    d.quantity = "overlap/radius (limit integration.max_overlap_ratio = " + std::to_string(maxOverlapRatio) + ")";
    d.value = double(bitsToFloat(w.failValueBits));
  }
  return d;
}

}  // namespace sp::gpu
