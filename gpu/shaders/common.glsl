// Buffers and helpers shared by the kernels (after contact_law.glsl).
// Layouts mirror gpu/gpu_layout.h byte for byte (std430, 4-byte scalars).

#define SP_NONE 0xFFFFFFFFu
#define SP_REGION_FUNNEL 0
#define SP_REGION_STREAM 1
#define SP_REGION_PILE 2
#define SP_EULER 0
#define SP_SYMPLECTIC_EULER 1
#define SP_VELOCITY_VERLET 2

layout(std430, binding = 0) readonly buffer ParamsBlock {
  float dt;
  float halfDt;
  float gravityX, gravityY, gravityZ;
  float originX, originY, originZ;
  float cellSize;
  float domainMinX, domainMinY, domainMinZ;
  float domainMaxX, domainMaxY, domainMaxZ;
  float outletHeight;
  float gateZ;
  float gateR;
  float maxOverlapRatio;
  uint tableMask;
  uint grainCount;
  uint sphereCount;
  uint slotStride;  // spheres per slot row: every sphere the run will hold (continuous fill: the queued ones too)
  int scheme;
  int funnelScene;
  FunnelShape funnel;
  PairLaw laws[3];  // grain-grain, grain-funnel, grain-floor
} P;

// The watchdog and run counters (64-bit counters as lo/hi pairs).
layout(std430, binding = 1) coherent buffer WatchBlock {
  uint failed;
  uint failStep;
  uint failGrain;
  uint failKind;  // 0 position, 1 velocity, 2 angular momentum (NaN/Inf), 3 overlap
  uint failValueBits;
  uint stepMaxBits;    // max overlap/radius of this step (float bits, >= 0)
  uint sampleMaxBits;  // since the last sample
  uint runMaxBits;     // whole run
  uint pendingNan;     // min over bad grains of 4 * grain + kind
  uint pendingOverlap; // min sphere index with the step's max ratio, when over the limit
  uint removedGrains;
  uint removedSpheres;
  uint slotOverflows;  // grain-grain contacts with history that found no free slot (their history is dropped)
  uint contactsLo, contactsHi;
  uint substepsLo, substepsHi;
  uint sphereStepsLo, sphereStepsHi;
  uint pad0;
} W;

// The per-element buffers. Every std430 block a kernel declares counts as
// active (GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS is 16 on llvmpipe and
// NVIDIA), so each kernel declares only the ones it uses, by these macros.
// Grains.
#define SP_GRAIN_POS layout(std430, binding = 2) buffer GrainPos { vec4 gPos[]; };          // xyz, w = mass
#define SP_GRAIN_VEL layout(std430, binding = 3) buffer GrainVel { vec4 gVel[]; };
#define SP_GRAIN_ANG_MOM layout(std430, binding = 4) buffer GrainAngMom { vec4 gAngMom[]; };
#define SP_GRAIN_OMEGA layout(std430, binding = 5) buffer GrainOmega { vec4 gOmega[]; };
#define SP_GRAIN_QUAT layout(std430, binding = 6) buffer GrainQuat { vec4 gQuat[]; };
#define SP_GRAIN_INV_INERTIA layout(std430, binding = 7) buffer GrainInvInertia { vec4 gInvInertia[]; };
#define SP_GRAIN_FORCE layout(std430, binding = 8) buffer GrainForce { vec4 gForce[]; };
#define SP_GRAIN_TORQUE layout(std430, binding = 9) buffer GrainTorque { vec4 gTorque[]; };
#define SP_GRAIN_INFO layout(std430, binding = 10) buffer GrainInfo { ivec4 gInfo[]; };      // first sphere, count, region, active
// Spheres.
#define SP_SPHERE_BODY layout(std430, binding = 11) buffer SphereBody { vec4 sBody[]; };      // body-frame offset, w = radius
#define SP_SPHERE_GRAIN layout(std430, binding = 12) buffer SphereGrain { int sGrain[]; };
#define SP_SPHERE_POS layout(std430, binding = 13) buffer SpherePos { vec4 sPos[]; };        // world centre, w = radius
#define SP_SPHERE_LEVER layout(std430, binding = 14) buffer SphereLever { vec4 sLever[]; };
#define SP_SPHERE_FORCE layout(std430, binding = 15) buffer SphereForce { vec4 sForce[]; };        // w = max overlap / radius
#define SP_SPHERE_TORQUE layout(std430, binding = 16) buffer SphereTorque { vec4 sTorque[]; };  // w = 1 when touching floor / pile
// Persistent contacts (binding 17, once the overlap ratios; they now ride in
// sForce.w): see contactSlot() below.
#define SP_CONTACT_SLOTS layout(std430, binding = 17) buffer ContactSlots { uvec4 slots[]; };
#define SP_SPHERE_CELL layout(std430, binding = 18) buffer SphereCell { uvec2 sCell[]; };     // cell key, bucket (SP_NONE: not in the grid)
// Grid.
#define SP_BUCKET_START layout(std430, binding = 19) buffer BucketStart { uint bucketStart[]; };  // table + 1 entries
#define SP_BUCKET_CURSOR layout(std430, binding = 20) buffer BucketCursor { uint bucketCursor[]; };
#define SP_SORTED layout(std430, binding = 21) buffer Sorted { uvec2 sorted[]; };           // sphere index, stable uid per slot
#define SP_SORTED_POS layout(std430, binding = 22) buffer SortedPos { vec4 sortedPos[]; };
#define SP_SORTED_META layout(std430, binding = 23) buffer SortedMeta { uvec2 sortedMeta[]; };   // grain, cell key
#define SP_GRAIN_META layout(std430, binding = 29) buffer GrainMeta { ivec4 gMeta[]; };       // grain id, layer

// A sphere's stable identity, the CPU's sphereUid: grain id * 4 + child
// index. It survives the renumbering (the grain id and the child order move
// with the grain). Needs SP_GRAIN_META and SP_GRAIN_INFO.
#define sphereUid(s, g) (uint(gMeta[g].x) * 4u + uint((s) - gInfo[g].x))

// ---- Persistent contacts (contact.tangential mindlin / linear-spring,
// contact.rolling epsd) ----------------------------------------------------
// Every sphere owns SP_PAIR_SLOTS grain-grain slots and SP_WALL_SLOTS wall
// slots (floor, funnel, gate: CpuSolver's kWallFloor..kWallGate). A slot is
// one uvec4 "row" entry A = (tangential spring xyz as float bits, key) and,
// when the rolling model keeps a spring (epsd), a second entry B = (rolling
// spring xyz, unused). Key: the partner's stable uid for grain-grain slots,
// 0 for a wall slot in use; SP_NONE marks an empty slot (and ends the
// grain-grain slots of a sphere). Entries are slot-major (row r of all
// spheres is contiguous: neighbouring threads read neighbouring memory);
// the buffer holds two halves, the history read this step and the one
// written (swapped by the host every step, no copy, no readback).
#define SP_PAIR_SLOTS 16
#define SP_WALL_SLOTS 3
#define SP_SLOT_ROWS (SP_PAIR_SLOTS + SP_WALL_SLOTS)  // A rows; the B rows follow them
// Index of row `row` of sphere s in the half that starts at entry `base`.
uint contactSlot(uint base, uint row, int s) { return base + row * P.slotStride + uint(s); }

// Needs SP_GRAIN_INFO.
#define grainActive(g) (gInfo[g].w != 0)

int cellCoord(float x, float o) {
  float c = floor((x - o) / P.cellSize);
  return int(clamp(c, -1e6, 1e6));
}

vec3 gravity() { return vec3(P.gravityX, P.gravityY, P.gravityZ); }

// 64-bit counter as two uints.
void addCounter64(inout uint lo, inout uint hi, uint add) {
  uint before = lo;
  lo = before + add;
  if (lo < before) hi += 1u;
}
