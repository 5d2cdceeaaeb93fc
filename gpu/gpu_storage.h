#pragma once
// The GPU backend's storage: every shader storage buffer of gpu_layout.h's
// Binding list, sized from one table (bufferBytes) for the capacity of a
// run, the grains' rows uploaded into them from one table (rowsFor), the
// second copies the reorder permutes into, the prefix sums' level buffers
// and the insertion batches' readback. The kernels and the stage order live
// in gpu_solver.cpp; this is only where the data are.
#include <epoxy/gl.h>

#include <cstddef>
#include <vector>

#include "gpu/gpu_layout.h"
#include "solver/backend.h"
#include "solver/contact_law.h"
#include "solver/fill.h"

namespace sp::gpu {

using Vec3f = Vec3<float>;
using Vec4f = Vec4<float>;

struct Vec4Buffer {
  std::vector<float> data;
  void push(float x, float y, float z, float w) { data.insert(data.end(), {x, y, z, w}); }
  void push(const Vec3f& v, float w = 0.f) { push(v.x, v.y, v.z, w); }
};

// Host rows of grains about to be uploaded: the grain arrays (one entry per
// grain) and the sphere arrays (one per child), in upload order.
struct GrainRows {
  Vec4Buffer pos, vel, angMom, omega, quat, invInertia, force, torque, body;
  std::vector<int> info, meta, sphereGrain;
  unsigned grains() const { return unsigned(meta.size() / 4); }
  unsigned spheres() const { return unsigned(sphereGrain.size()); }
  // Grain g at index gi of the grain arrays, its spheres from firstSphere on.
  void push(const GrainInit& g, int id, int gi, int firstSphere, const Vec3f& initialForce);
};

// What the buffers hold: the whole run (queued grains too).
struct StorageCapacity {
  std::size_t grains = 0, spheres = 0;
  std::size_t tableEntries = 0;     // the bucket table (bucketTableEntries of the spheres)
  std::size_t slotRows = 0;         // contact-history rows per sphere (0: no history)
  std::size_t slotHalfEntries() const { return slotRows * spheres; }
};

// The bytes of binding's buffer for a run of capacity c (0: the binding has
// no buffer of its own; kScanSums is bound to the prefix sums' levels).
std::size_t bufferBytes(unsigned binding, const StorageCapacity& c);

// The part of rows that goes into binding: its data, entries and bytes per
// entry, and whether it is a sphere array (else a grain array); data null
// for a binding that no row fills.
struct RowsView {
  const void* data = nullptr;
  std::size_t entries = 0, entryBytes = 0;
  bool perSphere = false;
};
RowsView rowsFor(const GrainRows& rows, unsigned binding);

// The arrays that follow the grain order, with a second copy each for the
// reorder: the grain arrays are gathered into theirs, the sphere arrays
// written by reorder_spheres.
inline constexpr unsigned kGrainArrays[] = {kGrainPos,        kGrainVel,   kGrainAngMom,  kGrainOmega, kGrainQuat,
                                            kGrainInvInertia, kGrainForce, kGrainTorque, kGrainInfo,  kGrainMeta};
inline constexpr unsigned kSphereArrays[] = {kSphereBody, kSphereGrain};

// Entries of each level of the multi-level prefix sum of `entries` values.
std::vector<unsigned> scanLevelCounts(std::size_t entries);

class GpuStorage {
 public:
  GpuStorage() = default;
  GpuStorage(const GpuStorage&) = delete;
  GpuStorage& operator=(const GpuStorage&) = delete;

  // Every buffer for capacity c, zeroed, with params, watch and the present
  // grains' rows at their starts; the prefix-sum levels for the bucket table
  // and the grains; the readback buffer when insertions will read back.
  void allocate(const StorageCapacity& c, const GrainRows& rows, const GpuParams& params, const GpuWatch& watch,
                bool insertionReadback);
  // Uploads rows behind grain g0 and sphere s0, and empties the new spheres'
  // contact slots in both halves (a new sphere remembers nothing).
  void append(const GrainRows& rows, unsigned g0, unsigned s0);
  // Every contact slot empty (key SP_NONE in every word).
  void clearContactSlots();
  // Deletes every buffer; the context must be current.
  void release();

  GLuint operator[](unsigned binding) const { return buffers_[binding]; }
  GLuint spare(unsigned binding) const { return spare_[binding]; }
  void swapWithSpare(unsigned binding) { std::swap(buffers_[binding], spare_[binding]); }
  const std::vector<GLuint>& bucketScanLevels() const { return scanLevels_; }
  const std::vector<GLuint>& reorderScanLevels() const { return reorderScanLevels_; }
  GLuint readback() const { return readback_; }

  // Binds every buffer that stays at its binding point (the prefix sums'
  // two move between passes).
  void bindAll() const;
  void read(unsigned binding, std::size_t offset, std::size_t bytes, void* out) const;
  void write(unsigned binding, std::size_t offset, std::size_t bytes, const void* data) const;
  // The first `grains` grains and `spheres` spheres into s (the grain and
  // sphere arrays, sphere velocities from their grain's motion), the
  // inactive (removed) grains left out as the CPU backend compacts them away.
  void download(std::size_t grains, std::size_t spheres, Snapshot& s) const;

 private:
  StorageCapacity capacity_;
  std::vector<GLuint> buffers_, spare_, scanLevels_, reorderScanLevels_;
  GLuint readback_ = 0;
};

}  // namespace sp::gpu
