#include "gpu/gpu_storage.h"

#include <algorithm>
#include <cstdint>

namespace sp::gpu {

void GrainRows::push(const GrainInit& g, int id, int gi, int firstSphere, const Vec3f& initialForce) {
  const Vec4d q = normalize(g.orientation);
  const Vec3d& I = g.clump.principalInertiaKgM2;
  const Vec3d wb = Law<double>::rotateVectorInverse(q, g.angularVelocityRadps);
  pos.push(Vec3f(g.positionM), float(g.clump.massKg));
  vel.push(Vec3f(g.velocityMps));
  angMom.push(Vec3f(Law<double>::rotateVector(q, Vec3d(wb.x * I.x, wb.y * I.y, wb.z * I.z))));
  omega.push(Vec3f(g.angularVelocityRadps));
  const Vec4f qf(q);
  quat.push(qf.x, qf.y, qf.z, qf.w);
  invInertia.push(Vec3f(float(1.0 / I.x), float(1.0 / I.y), float(1.0 / I.z)));
  force.push(initialForce);
  torque.push(0, 0, 0, 0);
  info.insert(info.end(), {firstSphere, int(g.clump.childOffsetsM.size()), g.region, 1});
  meta.insert(meta.end(), {id, g.layer, 0, 0});
  for (const Vec3d& o : g.clump.childOffsetsM) {
    body.push(Vec3f(o), float(g.clump.sphereRadiusM));
    sphereGrain.push_back(gi);
  }
}

std::size_t bufferBytes(unsigned binding, const StorageCapacity& c) {
  const std::size_t ng = c.grains, ns = c.spheres;
  switch (binding) {
    case kParams: return sizeof(GpuParams);
    case kWatch: return sizeof(GpuWatch);
    case kGrainPos: case kGrainVel: case kGrainAngMom: case kGrainOmega: case kGrainQuat:
    case kGrainInvInertia: case kGrainForce: case kGrainTorque: case kGrainInfo: case kGrainMeta:
      return ng * 16;  // a vec4 or ivec4 per grain
    case kSphereBody: case kSpherePos: case kSphereLever: case kSphereForce: case kSphereTorque: case kSortedPos:
      return ns * 16;  // a vec4 per sphere
    case kSphereGrain: return ns * 4;
    case kSphereCell: case kSorted: case kSortedMeta: return ns * 8;
    case kContactSlots: return c.slotHalfEntries() * 2 * 16;  // two halves of 16-byte entries
    case kBucketStart: return (c.tableEntries + 1) * 4;
    case kBucketCursor: return c.tableEntries * 4;
    case kScanData: return (ng + 1) * 4;  // the reorder's prefix sum of sphere counts
    case kScanSums: return 0;             // bound to the prefix sums' levels
    case kEnergyPartials: return ((ng + 255) / 256) * kEnergyTerms * 8;
    case kEnergyResult: return kEnergyTerms * 8;
    case kReorderKeys: {  // the bitonic sort's keys: a power of two
      std::size_t padded = 1;
      while (padded < ng) padded <<= 1;
      return padded * 8;
    }
    default: return 0;
  }
}

RowsView rowsFor(const GrainRows& r, unsigned binding) {
  const auto grain4 = [&](const Vec4Buffer& b) { return RowsView{b.data.data(), b.data.size() / 4, 16, false}; };
  switch (binding) {
    case kGrainPos: return grain4(r.pos);
    case kGrainVel: return grain4(r.vel);
    case kGrainAngMom: return grain4(r.angMom);
    case kGrainOmega: return grain4(r.omega);
    case kGrainQuat: return grain4(r.quat);
    case kGrainInvInertia: return grain4(r.invInertia);
    case kGrainForce: return grain4(r.force);
    case kGrainTorque: return grain4(r.torque);
    case kGrainInfo: return {r.info.data(), r.info.size() / 4, 16, false};
    case kGrainMeta: return {r.meta.data(), r.meta.size() / 4, 16, false};
    case kSphereBody: return {r.body.data.data(), r.body.data.size() / 4, 16, true};
    case kSphereGrain: return {r.sphereGrain.data(), r.sphereGrain.size(), 4, true};
    default: return {};
  }
}

std::vector<unsigned> scanLevelCounts(std::size_t entries) {
  std::vector<unsigned> counts;
  for (std::size_t n = entries; n > 1; n = (n + 1023) / 1024) counts.push_back(unsigned(n));
  return counts;
}

namespace {
GLuint makeBuffer(std::size_t bytes, bool zeroed) {
  GLuint b = 0;
  glGenBuffers(1, &b);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, b);
  glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(std::max<std::size_t>(bytes, 16)), nullptr, GL_DYNAMIC_COPY);
  if (zeroed) {
    const std::uint32_t zero = 0;
    glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  }
  return b;
}

// Level 0 of a prefix sum is the scanned array itself; each next level holds
// the 1024-entry group totals of the one before.
std::vector<GLuint> makeScanLevels(std::size_t entries) {
  std::vector<GLuint> levels;
  for (std::size_t n = entries; n > 1; n = (n + 1023) / 1024) levels.push_back(makeBuffer(((n + 1023) / 1024) * 4 + 16, false));
  return levels;
}
}  // namespace

void GpuStorage::allocate(const StorageCapacity& c, const GrainRows& rows, const GpuParams& params, const GpuWatch& watch,
                          bool insertionReadback) {
  capacity_ = c;
  buffers_.assign(kBindingCount, 0);
  spare_.assign(kBindingCount, 0);
  for (unsigned b = 0; b < kBindingCount; ++b)
    if (const std::size_t bytes = bufferBytes(b, c); bytes > 0) buffers_[b] = makeBuffer(bytes, true);
  write(kParams, 0, sizeof params, &params);
  write(kWatch, 0, sizeof watch, &watch);
  for (unsigned b = 0; b < kBindingCount; ++b)
    if (const RowsView v = rowsFor(rows, b); v.data && v.entries) write(b, 0, v.entries * v.entryBytes, v.data);
  for (unsigned b : kGrainArrays) spare_[b] = makeBuffer(bufferBytes(b, c), false);
  for (unsigned b : kSphereArrays) spare_[b] = makeBuffer(bufferBytes(b, c), false);
  // made for the capacity; the counts follow the active grains and spheres
  scanLevels_ = makeScanLevels(c.tableEntries + 1);
  reorderScanLevels_ = makeScanLevels(c.grains + 1);
  // the insertion batches' readback: a header and one vec4 per sphere
  if (insertionReadback) readback_ = makeBuffer(16 + c.spheres * 16, false);
}

void GpuStorage::append(const GrainRows& rows, unsigned g0, unsigned s0) {
  for (unsigned b = 0; b < kBindingCount; ++b)
    if (const RowsView v = rowsFor(rows, b); v.data && v.entries)
      write(b, std::size_t(v.perSphere ? s0 : g0) * v.entryBytes, v.entries * v.entryBytes, v.data);
  if (capacity_.slotRows == 0) return;
  const std::uint32_t none = 0xFFFFFFFFu;
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kContactSlots]);
  for (std::size_t half = 0; half < 2; ++half)
    for (std::size_t r = 0; r < capacity_.slotRows; ++r)
      glClearBufferSubData(GL_SHADER_STORAGE_BUFFER, GL_R32UI,
                           GLintptr((half * capacity_.slotHalfEntries() + r * capacity_.spheres + s0) * 16),
                           GLsizeiptr(std::size_t(rows.spheres()) * 16), GL_RED_INTEGER, GL_UNSIGNED_INT, &none);
}

void GpuStorage::clearContactSlots() {
  const std::uint32_t none = 0xFFFFFFFFu;
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kContactSlots]);
  glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &none);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
}

void GpuStorage::release() {
  for (std::vector<GLuint>* list : {&buffers_, &spare_, &scanLevels_, &reorderScanLevels_}) {
    for (GLuint b : *list)
      if (b) glDeleteBuffers(1, &b);
    list->clear();
  }
  if (readback_) glDeleteBuffers(1, &readback_);
  readback_ = 0;
}

void GpuStorage::bindAll() const {
  for (unsigned b = 0; b < kBindingCount; ++b)
    if (b != kScanData && b != kScanSums && buffers_[b]) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, b, buffers_[b]);
}

void GpuStorage::read(unsigned binding, std::size_t offset, std::size_t bytes, void* out) const {
  if (bytes == 0) return;
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[binding]);
  glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, GLintptr(offset), GLsizeiptr(bytes), out);
}

void GpuStorage::write(unsigned binding, std::size_t offset, std::size_t bytes, const void* data) const {
  if (bytes == 0) return;
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[binding]);
  glBufferSubData(GL_SHADER_STORAGE_BUFFER, GLintptr(offset), GLsizeiptr(bytes), data);
}

void GpuStorage::download(std::size_t ng, std::size_t ns, Snapshot& s) const {
  std::vector<float> pos(4 * ng), vel(4 * ng), omega(4 * ng), quat(4 * ng), spos(4 * ns), lever(4 * ns), sforce(4 * ns);
  std::vector<int> info(4 * ng), meta(4 * ng);
  read(kGrainMeta, 0, meta.size() * 4, meta.data());
  read(kGrainPos, 0, pos.size() * 4, pos.data());
  read(kGrainVel, 0, vel.size() * 4, vel.data());
  read(kGrainOmega, 0, omega.size() * 4, omega.data());
  read(kGrainQuat, 0, quat.size() * 4, quat.data());
  read(kGrainInfo, 0, info.size() * 4, info.data());
  read(kSpherePos, 0, spos.size() * 4, spos.data());
  read(kSphereLever, 0, lever.size() * 4, lever.data());
  read(kSphereForce, 0, sforce.size() * 4, sforce.data());
  const auto v3 = [](const std::vector<float>& b, std::size_t i) { return Vec3f(b[4 * i], b[4 * i + 1], b[4 * i + 2]); };
  for (std::size_t g = 0; g < ng; ++g) {
    if (info[4 * g + 3] == 0) continue;  // removed
    const int w = int(s.grainId.size());
    s.grainId.push_back(meta[4 * g]);
    s.grainLayer.push_back(meta[4 * g + 1]);
    s.grainRegion.push_back(info[4 * g + 2]);
    s.grainPositionM.push_back(Vec3d(v3(pos, g)));
    s.grainVelocityMps.push_back(Vec3d(v3(vel, g)));
    s.grainAngularVelocityRadps.push_back(Vec3d(v3(omega, g)));
    s.grainOrientation.push_back(Vec4d(Vec4f(quat[4 * g], quat[4 * g + 1], quat[4 * g + 2], quat[4 * g + 3])));
    for (int k = 0; k < info[4 * g + 1]; ++k) {
      const std::size_t i = std::size_t(info[4 * g] + k);
      s.spherePositionM.push_back(Vec3d(v3(spos, i)));
      s.sphereVelocityMps.push_back(Vec3d(v3(vel, g) + Law<float>::cross(v3(omega, g), v3(lever, i))));
      s.sphereRadiusM.push_back(double(spos[4 * i + 3]));
      s.sphereGrain.push_back(w);
      s.sphereForceN.push_back(Vec3d(v3(sforce, i)));
    }
  }
}

}  // namespace sp::gpu
