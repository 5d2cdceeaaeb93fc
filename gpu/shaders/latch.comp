// One invocation after each step: turns the step's watchdog flags into the
// diagnostic (first failing step only), folds the step's max overlap into the
// sample and run maxima and advances the run counters. uMode 0 (after the
// initial force evaluation) only folds the maxima.
SP_SPHERE_GRAIN
SP_SPHERE_FORCE  // w: the sphere's max overlap ratio of the step
layout(local_size_x = 1) in;
uniform int uMode;
uniform uint uStep;

void main() {
  if (W.failed != 0u) return;
  uint stepMax = W.stepMaxBits;
  W.sampleMaxBits = max(W.sampleMaxBits, stepMax);
  W.runMaxBits = max(W.runMaxBits, stepMax);
  W.stepMaxBits = 0u;
  if (uMode == 0) return;
  uint lo = W.substepsLo, hi = W.substepsHi;
  addCounter64(lo, hi, 1u);
  W.substepsLo = lo;
  W.substepsHi = hi;
  lo = W.sphereStepsLo;
  hi = W.sphereStepsHi;
  addCounter64(lo, hi, P.sphereCount - W.removedSpheres);
  W.sphereStepsLo = lo;
  W.sphereStepsHi = hi;
  if (W.pendingNan != SP_NONE) {
    W.failed = 1u;
    W.failStep = uStep;
    W.failGrain = W.pendingNan / 4u;
    W.failKind = W.pendingNan % 4u;
    W.failValueBits = 0x7FC00000u;  // NaN
  } else if (W.pendingOverlap != SP_NONE) {
    W.failed = 1u;
    W.failStep = uStep;
    W.failGrain = uint(sGrain[W.pendingOverlap]);
    W.failKind = 3u;
    W.failValueBits = floatBitsToUint(sForce[W.pendingOverlap].w);
  }
  W.pendingNan = SP_NONE;
  W.pendingOverlap = SP_NONE;
}
