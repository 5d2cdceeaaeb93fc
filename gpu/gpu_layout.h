#pragma once
// Host mirrors of the std430 blocks of gpu/shaders/common.glsl. Every member
// is a 4-byte scalar (or a struct of them), so std430 and C++ agree on every
// offset; the static_asserts pin the sizes.
#include <cstdint>

#include "solver/contact_law.h"

namespace sp::gpu {

struct GpuParams {
  float dt, halfDt;
  float gravityX, gravityY, gravityZ;
  float originX, originY, originZ;
  float cellSize;
  float domainMinX, domainMinY, domainMinZ;
  float domainMaxX, domainMaxY, domainMaxZ;
  float outletHeight, gateZ, gateR, maxOverlapRatio;
  std::uint32_t tableMask, grainCount, sphereCount;
  std::uint32_t slotStride;  // spheres per contact-slot row (the capacity: queued grains' spheres too)
  std::int32_t scheme, funnelScene;
  Law<float>::FunnelShape funnel;
  Law<float>::PairLaw laws[3];
};
static_assert(sizeof(Law<float>::PairLaw) == 19 * 4, "PairLaw must be nineteen 4-byte scalars (std430 match)");
static_assert(sizeof(Law<float>::FunnelShape) == 40, "FunnelShape must be ten 4-byte scalars (std430 match)");
static_assert(sizeof(GpuParams) == 25 * 4 + 40 + 3 * 19 * 4, "GpuParams must match ParamsBlock");

struct GpuWatch {
  std::uint32_t failed, failStep, failGrain, failKind;
  std::uint32_t failValueBits, stepMaxBits, sampleMaxBits, runMaxBits;
  std::uint32_t pendingNan, pendingOverlap, removedGrains, removedSpheres;
  std::uint32_t slotOverflows, contactsLo, contactsHi, substepsLo;
  std::uint32_t substepsHi, sphereStepsLo, sphereStepsHi, pad0;
};
static_assert(sizeof(GpuWatch) == 20 * 4, "GpuWatch must match WatchBlock");

// Binding points of common.glsl and the kernels.
enum Binding : unsigned {
  kParams = 0, kWatch = 1,
  kGrainPos = 2, kGrainVel, kGrainAngMom, kGrainOmega, kGrainQuat, kGrainInvInertia, kGrainForce, kGrainTorque, kGrainInfo,
  kSphereBody = 11, kSphereGrain, kSpherePos, kSphereLever, kSphereForce, kSphereTorque,
  kContactSlots = 17,  // persistent contacts, two halves (common.glsl); the overlap ratios it once held ride in sForce.w
  kSphereCell = 18,
  kBucketStart = 19, kBucketCursor, kSorted, kSortedPos, kSortedMeta,
  kScanData = 24, kScanSums = 25, kEnergyPartials = 26, kEnergyResult = 27,
  kReorderKeys = 28, kGrainMeta = 29,  // grain id, layer (ivec4; the contact kernels make stable uids of it)
  kBindingCount = 30
};

constexpr int kEnergyTerms = 17;      // energy_partial.comp's SP_TERMS
constexpr unsigned kEnergyLanes = 32;  // the energy kernels' local size: one invocation a term, the rest idle

// Persistent contacts (common.glsl's SP_PAIR_SLOTS, SP_WALL_SLOTS): per sphere,
// grain-grain slots and one slot per wall part (floor, funnel, gate).
constexpr unsigned kPairSlots = 16;  // a sphere of a clump meets at most 12 equal spheres: room to spare
constexpr unsigned kWallSlots = 3;
constexpr unsigned kSlotRows = kPairSlots + kWallSlots;  // 16-byte entries per sphere (twice that with epsd)

}  // namespace sp::gpu
