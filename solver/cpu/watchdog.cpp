// Stage: the numerical watchdog (non-finite values, overlaps past the limit)
// and the diagnostic it stops a run with.
#include "solver/cpu/kernels.h"

namespace sp::cpu {

// Stage: stop on NaN/Inf or an overlap beyond the allowed fraction of a
// radius. Only awake grains change: a sleeper's position was finite at
// every step while it was awake, and its motion is zero.
template <class Real>
auto CpuSolver<Real>::watchdog() -> void {
  const int na = int(awakeGrains_.size());
  Bits anyBad = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(| : anyBad) if (na > kParallelGrainPass)
  for (int a = 0; a < na; ++a) {
    const int g = awakeGrains_[size_t(a)];
    anyBad |= nonFiniteBits(pos_[g]) | nonFiniteBits(vel_[g]) | nonFiniteBits(angMom_[g]);
  }
  judge(anyBad);
}

// The watchdog's verdict, given the or of the grains' non-finite bits.
template <class Real>
auto CpuSolver<Real>::judge(Bits anyBad) -> void {
  const int ng = int(pos_.size());
  const auto bad = [](const real3& v) { return !std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z); };
  int firstBad = ng;  // the lowest index, so the diagnostic does not depend on the thread count
  if (anyBad)
    for (int g = 0; g < ng && firstBad == ng; ++g)
      if (bad(pos_[g]) || bad(vel_[g]) || bad(angMom_[g])) firstBad = g;
  if (firstBad < ng) {
    const int g = firstBad;
    fail(g, bad(pos_[g]) ? "position" : bad(vel_[g]) ? "velocity" : "angular momentum", std::numeric_limits<double>::quiet_NaN());
  }
  if (!diag_.failed && stepMaxOverlap_ > scene_.integration.maxOverlapRatio) {
    int worst = 0;
    for (size_t s = 0; s < sphereSums_.size(); ++s)
      if (sphereSums_[s].overlapRatio > sphereSums_[worst].overlapRatio) worst = int(s);
    fail(sphereGrain_[worst], "overlap/radius (limit integration.max_overlap_ratio = " +
                                  std::to_string(scene_.integration.maxOverlapRatio) + ")",
         double(sphereSums_[worst].overlapRatio));
  }
}

template <class Real>
auto CpuSolver<Real>::fail(int g, const std::string& quantity, double value) -> void {
  diag_.failed = true;
  diag_.step = steps_ + 1;
  diag_.grainId = id_[g];
  diag_.quantity = quantity;
  diag_.value = value;
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::watchdog() -> void; \
  template auto CpuSolver<Real>::judge(Bits anyBad) -> void; \
  template auto CpuSolver<Real>::fail(int g, const std::string& quantity, double value) -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
