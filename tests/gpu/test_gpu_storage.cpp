// The GPU backend's storage tables and refusals, without an OpenGL context:
// every binding the kernels read has a size for a run's capacity, the grain
// rows land in the arrays the kernels read them from, the bucket table is
// the CPU's, and the features the backend cannot run are refused by name.
#include <gtest/gtest.h>

#include <set>

#include "gpu/gpu_storage.h"
#include "gpu/gpu_support.h"
#include "solver/fill.h"
#include "solver/kernel_params.h"

namespace sp::gpu {
namespace {

GrainInit tetrahedron() {
  GrainInit g;
  g.clump.massKg = 1e-7;
  g.clump.sphereRadiusM = 125e-6;
  g.clump.principalInertiaKgM2 = Vec3d(1e-15, 1e-15, 1e-15);
  g.clump.childOffsetsM = {Vec3d(1e-4, 0, 0), Vec3d(-1e-4, 0, 0), Vec3d(0, 1e-4, 0), Vec3d(0, 0, 1e-4)};
  return g;
}

TEST(GpuStorage, EveryBindingHasASizeAndTheRowsGoWhereTheKernelsReadThem) {
  StorageCapacity c;
  c.grains = 300;
  c.spheres = 1200;
  c.tableEntries = bucketTableEntries(c.spheres);
  c.slotRows = kSlotRows;
  for (unsigned b = 0; b < kBindingCount; ++b) {
    if (b == kScanSums) {
      EXPECT_EQ(bufferBytes(b, c), 0u);  // bound to the prefix sums' levels
      continue;
    }
    EXPECT_GT(bufferBytes(b, c), 0u) << "binding " << b;
  }
  EXPECT_EQ(bufferBytes(kContactSlots, c), 2 * kSlotRows * 1200 * 16u);  // two halves
  EXPECT_EQ(bufferBytes(kReorderKeys, c), 512 * 8u);                      // the next power of two
  EXPECT_EQ(bufferBytes(kBucketStart, c), (c.tableEntries + 1) * 4);
  // two grains of four spheres, the second behind the first
  GrainRows rows;
  rows.push(tetrahedron(), 7, 0, 0, Vec3f(0.f));
  rows.push(tetrahedron(), 8, 1, 4, Vec3f(0.f, 0.f, -1e-6f));
  ASSERT_EQ(rows.grains(), 2u);
  ASSERT_EQ(rows.spheres(), 8u);
  std::set<unsigned> filled;
  for (unsigned b = 0; b < kBindingCount; ++b) {
    const RowsView v = rowsFor(rows, b);
    if (!v.data) continue;
    filled.insert(b);
    EXPECT_EQ(v.entries, v.perSphere ? 8u : 2u) << "binding " << b;
    // a row's entry is the buffer's entry: the buffer holds one per grain or sphere of the capacity
    EXPECT_EQ(v.entryBytes * (v.perSphere ? c.spheres : c.grains), bufferBytes(b, c)) << "binding " << b;
  }
  // every array the reorder permutes comes from the rows, and nothing else
  // but the reordered arrays does
  std::set<unsigned> reordered(std::begin(kGrainArrays), std::end(kGrainArrays));
  reordered.insert(std::begin(kSphereArrays), std::end(kSphereArrays));
  EXPECT_EQ(filled, reordered);
  EXPECT_EQ(rows.meta[4], 8);  // the second grain's id
  EXPECT_EQ(rows.info[4], 4);  // its first sphere
}

TEST(GpuStorage, TheBucketTableIsTheCpusPowerOfTwo) {
  EXPECT_EQ(bucketTableEntries(0), 64u);
  EXPECT_EQ(bucketTableEntries(16), 64u);
  EXPECT_EQ(bucketTableEntries(17), 128u);
  EXPECT_EQ(bucketTableEntries(1000), 4096u);
}

TEST(GpuSupport, RefusesWhatOnlyTheCpuRunsByItsKey) {
  ResolvedModel model;
  Scene s;
  const std::vector<GrainInit> grains = {tetrahedron()};
  EXPECT_EQ(gpuRefusal(s, grains, model), "");
  EXPECT_NE(gpuRefusal(s, {}, model).find("no grains"), std::string::npos);
  Scene plate = s;
  plate.plate.radiusM = 4e-3;
  EXPECT_NE(gpuRefusal(plate, grains, model).find("plate.radius_m"), std::string::npos);
  ResolvedModel refused;
  refused.refusal = "the model says no";
  EXPECT_EQ(gpuRefusal(s, grains, refused), "the model says no");
}

}  // namespace
}  // namespace sp::gpu
