// The GPU backend. One step is the CPU reference's ordered list of stages,
// each a compute dispatch over shader storage buffers, separated by memory
// barriers; nothing is read back during a step:
//
//   begin_step (removeEscaped, [velocity-verlet: kick, drift])
//   -> update_spheres (+ bucket counts) -> scan_blocks/scan_add (prefix sum)
//   -> scatter -> sort_buckets (sphere-index order: deterministic)
//   -> sphere_contacts (+ walls) -> grain_update (reduce, integrate, regions,
//   watchdog flags) -> latch (diagnostic of the step, counters)
//
// sample() runs energy_partial/energy_final (fixed-order sums in double)
// and reads back 16 doubles and the 80-byte watch block.
//
// Persistent contacts (contact.tangential mindlin / linear-spring, rolling
// epsd) keep their springs in one buffer of two halves on the GPU: the
// contact kernel reads the previous step's half and writes the other, the
// host swaps which is which (two uniforms), the reorder moves the slots with
// their spheres; nothing of it is read back (docs/gpu.md).
//
// Continuous fill (fill.mode continuous): the buffers hold every grain the
// run will pour from the start; the queued ones are appended behind the
// active count at insertion batches, by solver/insertion.h's rule (the CPU
// backend's). A batch reads back the spheres near the insertion band
// (insertion_near), nothing else.
#include "gpu/gpu_solver.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "gpu/gpu_layout.h"
#include "gpu/shader_sources.h"
#include "solver/contact_law.h"
#include "solver/insertion.h"
#include "solver/kernel_params.h"

namespace sp {
namespace gpu {
namespace {

using LawF = Law<float>;
using Vec3f = Vec3<float>;
using Vec4f = Vec4<float>;

constexpr const char* kPreamble =
    "#define real float\n#define real3 vec3\n#define real4 vec4\n#define SP_FN\n#define SP_CONST const\n"
    // one contact per invocation: a lane is a real, a lane mask a bool
    "#define lane real\n#define lane3 real3\n#define lane4 real4\n#define lmask bool\n"
    "real ifElse(bool c, real a, real b) { return c ? a : b; }\n"
    "real3 ifElse(bool c, real3 a, real3 b) { return c ? a : b; }\n";

struct Vec4Buffer {
  std::vector<float> data;
  void push(float x, float y, float z, float w) { data.insert(data.end(), {x, y, z, w}); }
  void push(const Vec3f& v, float w = 0.f) { push(v.x, v.y, v.z, w); }
};

enum Kernel {
  kBeginStep, kUpdateSpheres, kScanBlocks, kScanAdd, kScatter, kSortBuckets, kSphereContacts, kGrainUpdate, kLatch,
  kEnergyPartial, kEnergyFinal, kReorderKeysKernel, kBitonicStep, kReorderCounts, kReorderCopy, kReorderSpheres,
  kInsertionNear, kKernelCount
};
constexpr const char* kKernelFiles[kKernelCount] = {
    "gpu/shaders/begin_step.comp",     "gpu/shaders/update_spheres.comp", "gpu/shaders/scan_blocks.comp",
    "gpu/shaders/scan_add.comp",       "gpu/shaders/scatter.comp",        "gpu/shaders/sort_buckets.comp",
    "gpu/shaders/sphere_contacts.comp", "gpu/shaders/grain_update.comp",  "gpu/shaders/latch.comp",
    "gpu/shaders/energy_partial.comp", "gpu/shaders/energy_final.comp",   "gpu/shaders/reorder_keys.comp",
    "gpu/shaders/bitonic_step.comp",   "gpu/shaders/reorder_counts.comp", "gpu/shaders/reorder_copy.comp",
    "gpu/shaders/reorder_spheres.comp", "gpu/shaders/insertion_near.comp"};

// The arrays that follow the grain order (double-buffered for the reorder).
constexpr unsigned kGrainArrays[] = {kGrainPos, kGrainVel, kGrainAngMom, kGrainOmega, kGrainQuat,
                                     kGrainInvInertia, kGrainForce, kGrainTorque, kGrainInfo, kGrainMeta};
constexpr unsigned kSphereArrays[] = {kSphereBody, kSphereGrain};

// Entries of the bucket table for n spheres (as the CPU backend sizes it).
size_t tableEntriesFor(size_t n) {
  size_t table = 64;
  while (table < 4 * n) table <<= 1;
  return table;
}

// Entries of each level of the multi-level prefix sum of `entries` values.
std::vector<unsigned> scanLevelCounts(size_t entries) {
  std::vector<unsigned> counts;
  for (size_t n = entries; n > 1; n = (n + 1023) / 1024) counts.push_back(unsigned(n));
  return counts;
}

// Host rows of grains about to be uploaded: the grain arrays (one entry per
// grain) and the sphere arrays (one per child), in upload order.
struct GrainRows {
  Vec4Buffer pos, vel, angMom, omega, quat, invInertia, force, torque, body;
  std::vector<int> info, meta, sphereGrain;
  unsigned grains() const { return unsigned(meta.size() / 4); }
  unsigned spheres() const { return unsigned(sphereGrain.size()); }

  // Grain g at index gi of the grain arrays, its spheres from firstSphere on.
  void push(const GrainInit& g, int id, int gi, int firstSphere, const Vec3f& initialForce) {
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
};

class GpuSolver final : public Backend {
 public:
  GpuSolver(std::shared_ptr<GlContext> context, const Scene& scene)
      : context_(std::move(context)), scene_(scene), profile_(std::getenv("SANDPILE_GPU_PROFILE") != nullptr) {}

  ~GpuSolver() override {
    if (profile_) {
      std::fprintf(stderr, "[gpu profile] kernel: calls, total s, us/call (glFinish after each dispatch)\n");
      for (int k = 0; k < kKernelCount; ++k)
        if (profileCalls_[k])
          std::fprintf(stderr, "  %-36s %8ld %9.3f %9.1f\n", kKernelFiles[k], profileCalls_[k], profileSeconds_[k],
                       1e6 * profileSeconds_[k] / double(profileCalls_[k]));
      if (insertionBatches_)
        std::fprintf(stderr, "  insertion batches: %lld, %.3f s on the host (readback and placement), %lld bytes read back\n",
                     static_cast<long long>(insertionBatches_), insertionSeconds_, static_cast<long long>(insertionReadBytes_));
    }
    if (context_->makeCurrent()) {
      for (GLuint b : buffers_)
        if (b) glDeleteBuffers(1, &b);
      for (GLuint b : spare_)
        if (b) glDeleteBuffers(1, &b);
      for (GLuint b : scanLevels_) glDeleteBuffers(1, &b);
      for (GLuint b : reorderScanLevels_) glDeleteBuffers(1, &b);
      if (nearBuffer_) glDeleteBuffers(1, &nearBuffer_);
      programs_.clear();
    }
  }

  bool init(const std::vector<GrainInit>& grains, const ResolvedModel& model, std::string& error) {
    if (!context_->makeCurrent()) {
      error = "cannot make the OpenGL context current";
      return false;
    }
    chooseContactPath(model);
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
      const std::string defines = k == kSphereContacts ? "#define SP_CONTACT_PATH " + std::to_string(contactPath_) + "\n" : "";
      if (!buildKernel(kKernelFiles[k], body, p, error, defines)) return false;
      programs_.push_back(std::move(p));
    }
    load(grains, model);
    GLint64 maxBlock = 0;
    glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &maxBlock);
    if (const std::uint64_t slotBytes = std::uint64_t(slotHalfEntries_) * 2 * 16; maxBlock > 0 && slotBytes > std::uint64_t(maxBlock)) {
      error = "the scene's contact history needs " + std::to_string(slotBytes) + " bytes in one buffer (" +
              std::to_string(slotRows_) + " slot rows of 16 bytes per sphere, twice), more than the device's "
              "GL_MAX_SHADER_STORAGE_BLOCK_SIZE = " + std::to_string(maxBlock);
      return false;
    }
    GLint maxGroups = 0;
    glGetIntegeri_v(GL_MAX_COMPUTE_WORK_GROUP_COUNT, 0, &maxGroups);
    if ((capTable_ + 1 + 255) / 256 > unsigned(maxGroups) || (capSpheres_ + 255) / 256 > unsigned(maxGroups)) {
      error = "the scene needs more compute work groups (" + std::to_string((capTable_ + 256) / 256) +
              ") than the device's GL_MAX_COMPUTE_WORK_GROUP_COUNT[0] = " + std::to_string(maxGroups);
      return false;
    }
    // velocity-verlet needs the forces of the initial state (the CPU backend
    // computes them for every scheme; so does this one).
    computeForces(0);
    latch(0);
    // As the CPU backend: the initial forces are computed, then the history
    // is cleared, so the springs start stretching in the first step.
    if (contactPath_ == kPathPairedWithHistory) clearContactSlots();
    if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
      error = "OpenGL error " + std::to_string(e) + " while setting up the GPU backend";
      return false;
    }
    return true;
  }

  // ---- Backend ----------------------------------------------------------------
  void step(std::int64_t n) override {
    if (n <= 0 || !context_->makeCurrent()) return;
    if (synced_ && diag_.failed) return;
    bindAll();
    for (std::int64_t s = 0; s < n; ++s) {
      for (int k = 0; k < substeps_; ++k) integrationStep();
      ++steps_;
    }
    synced_ = false;
  }
  double time() const override { return double(steps_) * double(dt_) * substeps_; }
  std::int64_t stepCount() const override {
    sync();
    return steps_;
  }
  int grainCount() const override {
    sync();
    return int(grainCount_ - watch_.removedGrains);
  }
  int sphereCount() const override {
    sync();
    return int(sphereCount_ - watch_.removedSpheres);
  }
  const Diagnostic& diagnostic() const override {
    sync();
    return diag_;
  }
  std::string name() const override { return "gpu-float"; }
  std::string device() const override { return context_->description(); }
  RunStats stats() const override {
    sync();
    RunStats s;
    s.steps = steps_;
    s.sphereSteps = std::int64_t((std::uint64_t(watch_.sphereStepsHi) << 32) | watch_.sphereStepsLo);
    const double substeps = double((std::uint64_t(watch_.substepsHi) << 32) | watch_.substepsLo);
    const double contacts = double((std::uint64_t(watch_.contactsHi) << 32) | watch_.contactsLo);
    s.contactsPerStep = substeps > 0 ? contacts / substeps : 0.0;
    s.removedGrains = int(watch_.removedGrains);
    s.maxOverlapRatio = double(bitsToFloat(watch_.runMaxBits));
    s.contactSlotOverflows = std::int64_t(watch_.slotOverflows);
    s.plannedInsertions = int(queue_.size());
    s.insertedGrains = int(nextQueued_);
    s.insertionWaitSteps = insertionWaits_;
    s.lastInsertionTimeS = lastInsertionS_;
    return s;
  }

  EnergySample sample() override {
    // Every entry point makes its context current and rebinds: another
    // backend or the app may have used the thread's GL since.
    context_->makeCurrent();
    sync();
    bindAll();
    EnergySample e;
    e.timeS = time();
    const GLuint groups = (grainCount_ + 255) / 256;
    use(kEnergyPartial);
    dispatch(groups * kEnergyLanes, kEnergyLanes);
    use(kEnergyFinal);
    glUniform1ui(programs_[kEnergyFinal].uniform("uGroups"), groups);
    dispatch(kEnergyLanes, kEnergyLanes);
    double r[kEnergyTerms];
    read(kEnergyResult, 0, sizeof r, r);
    e.potentialJ = r[0];
    e.kineticJ = r[1];
    for (int a = 0; a < 3; ++a) {
      e.kineticPileJ[a] = r[2 + a];
      e.kineticStreamJ[a] = r[5 + a];
      e.rotationalJ[a] = r[8 + a];
      e.grainsPerRegion[a] = int(std::lround(r[11 + a]));
    }
    e.kineticFlankJ = r[14];
    e.pileMassKg = r[15];
    e.potentialPileJ = r[16];
    e.removedGrains = int(watch_.removedGrains);
    e.maxOverlapRatio = double(bitsToFloat(watch_.sampleMaxBits));
    const std::uint32_t zero = 0;
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kWatch]);
    glBufferSubData(GL_SHADER_STORAGE_BUFFER, offsetof(GpuWatch, sampleMaxBits), sizeof zero, &zero);
    watch_.sampleMaxBits = 0;
    return e;
  }

  Snapshot snapshot() override {
    context_->makeCurrent();
    sync();
    Snapshot s;
    s.timeS = time();
    s.step = steps_;
    const size_t ng = grainCount_, ns = sphereCount_;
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
    const auto v3 = [](const std::vector<float>& b, size_t i) { return Vec3f(b[4 * i], b[4 * i + 1], b[4 * i + 2]); };
    // Inactive (removed) grains are left out, as the CPU backend compacts them away.
    for (size_t g = 0; g < ng; ++g) {
      if (info[4 * g + 3] == 0) continue;
      const int w = int(s.grainId.size());
      s.grainId.push_back(meta[4 * g]);
      s.grainLayer.push_back(meta[4 * g + 1]);
      s.grainRegion.push_back(info[4 * g + 2]);
      s.grainPositionM.push_back(Vec3d(v3(pos, g)));
      s.grainVelocityMps.push_back(Vec3d(v3(vel, g)));
      s.grainAngularVelocityRadps.push_back(Vec3d(v3(omega, g)));
      s.grainOrientation.push_back(Vec4d(Vec4f(quat[4 * g], quat[4 * g + 1], quat[4 * g + 2], quat[4 * g + 3])));
      for (int k = 0; k < info[4 * g + 1]; ++k) {
        const size_t i = size_t(info[4 * g] + k);
        s.spherePositionM.push_back(Vec3d(v3(spos, i)));
        s.sphereVelocityMps.push_back(Vec3d(v3(vel, g) + LawF::cross(v3(omega, g), v3(lever, i))));
        s.sphereRadiusM.push_back(double(spos[4 * i + 3]));
        s.sphereGrain.push_back(w);
        s.sphereForceN.push_back(Vec3d(v3(sforce, i)));
      }
    }
    return s;
  }

 private:
  static float bitsToFloat(std::uint32_t b) {
    float f;
    std::memcpy(&f, &b, 4);
    return f;
  }

  // Loading a run, in named steps: the grains' rows and the run's
  // capacity, the parameters every shader reads, the buffers, the uniforms.
  void load(const std::vector<GrainInit>& grains, const ResolvedModel& model) {
    GrainRows rows;
    const float maxR = takeGrains(grains, model, rows);
    const GpuParams p = packParams(model, maxR);
    allocateBuffers(rows, p);
    lookUpUniforms();
    bindAll();
    if (contactPath_ == kPathPairedWithHistory) clearContactSlots();  // nothing remembered yet
  }

  // The grains present now as rows (queued ones wait in queue_), the
  // capacity of every array (all grains the run will hold), the clocks of
  // the gate and the continuous fill. Returns the largest sphere radius.
  float takeGrains(const std::vector<GrainInit>& grains, const ResolvedModel& model, GrainRows& rows) {
    float maxR = 0;
    size_t capSpheres = 0;
    for (const GrainInit& g : grains) {
      // The cell fits every grain the run will hold, queued ones too (as the CPU backend's).
      maxR = std::max(maxR, float(g.clump.sphereRadiusM));
      capSpheres += g.clump.childOffsetsM.size();
      if (g.queued) {
        queue_.push_back(g);
        continue;
      }
      rows.push(g, nextId_++, int(rows.grains()), int(rows.spheres()), Vec3f(0.f));
    }
    capGrains_ = unsigned(grains.size());
    capSpheres_ = unsigned(capSpheres);
    grainCount_ = rows.grains();
    sphereCount_ = rows.spheres();
    capTable_ = unsigned(tableEntriesFor(capSpheres_));
    tableSize_ = unsigned(tableEntriesFor(sphereCount_));
    dt_ = float(model.stepS);
    substeps_ = model.substeps;
    slotHalfEntries_ = slotRows_ * capSpheres_;
    gateOpen_ = !(scene_.funnel.enabled && !scene_.hasExplicitGrains && scene_.fill.mode == FillMode::Gate &&
                  scene_.fill.gateOpenTimeS > 0);
    if (!queue_.empty()) insertion_ = insertionRegion(scene_);
    insertionEverySteps_ = insertionIntervalSteps(scene_, model.stepS);
    insertionRng_.seed(insertionSeed(scene_));
    return maxR;
  }

  // The parameters every shader reads (the std430 block GpuParams).
  GpuParams packParams(const ResolvedModel& model, float maxR) const {
    GpuParams p{};
    p.dt = dt_;
    p.halfDt = 0.5f * dt_;
    p.gravityX = float(scene_.gravityMps2.x);
    p.gravityY = float(scene_.gravityMps2.y);
    p.gravityZ = float(scene_.gravityMps2.z);
    p.originX = float(scene_.domain.minM.x);
    p.originY = float(scene_.domain.minM.y);
    p.originZ = float(scene_.domain.minM.z);
    p.cellSize = float(2.0 * std::max(double(maxR), 1e-9));
    p.domainMinX = float(scene_.domain.minM.x);
    p.domainMinY = float(scene_.domain.minM.y);
    p.domainMinZ = float(scene_.domain.minM.z);
    p.domainMaxX = float(scene_.domain.maxM.x);
    p.domainMaxY = float(scene_.domain.maxM.y);
    p.domainMaxZ = float(scene_.domain.maxM.z);
    p.outletHeight = float(scene_.funnel.outletHeightM);
    p.gateZ = float(scene_.funnel.outletHeightM);
    p.gateR = float(scene_.funnel.outletRadiusM + scene_.funnel.wallThicknessM);
    p.maxOverlapRatio = float(scene_.integration.maxOverlapRatio);
    p.tableMask = tableSize_ - 1;
    p.grainCount = grainCount_;
    p.sphereCount = sphereCount_;
    p.slotStride = capSpheres_;
    p.scheme = integratorCode(scene_.integration.scheme);
    p.funnelScene = scene_.funnel.enabled && !scene_.hasExplicitGrains ? 1 : 0;
    p.funnel = funnelShapeFor<float>(scene_.funnel);
    for (int k = 0; k < kPairKinds; ++k) p.laws[k] = convertLaw<float>(model.laws[k]);
    return p;
  }

  // Every buffer, sized for the run's capacity (all grains, queued ones
  // too), zeroed, with the present grains' rows at its start.
  void allocateBuffers(const GrainRows& rows, const GpuParams& p) {
    GpuWatch w{};
    w.pendingNan = w.pendingOverlap = 0xFFFFFFFFu;

    buffers_.assign(kBindingCount, 0);
    const auto make = [&](unsigned binding, size_t bytes, const void* data = nullptr, size_t dataBytes = 0) {
      glGenBuffers(1, &buffers_[binding]);
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[binding]);
      glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(std::max<size_t>(bytes, 16)), nullptr, GL_DYNAMIC_COPY);
      const std::uint32_t zero = 0;
      glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
      if (data && dataBytes) glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, GLsizeiptr(dataBytes), data);
    };
    const size_t ng = capGrains_, ns = capSpheres_;
    make(kParams, sizeof p, &p, sizeof p);
    make(kWatch, sizeof w, &w, sizeof w);
    const auto grainArray = [&](unsigned binding, const Vec4Buffer& b) { make(binding, ng * 16, b.data.data(), b.data.size() * 4); };
    grainArray(kGrainPos, rows.pos);
    grainArray(kGrainVel, rows.vel);
    grainArray(kGrainAngMom, rows.angMom);
    grainArray(kGrainOmega, rows.omega);
    grainArray(kGrainQuat, rows.quat);
    grainArray(kGrainInvInertia, rows.invInertia);
    grainArray(kGrainForce, rows.force);
    grainArray(kGrainTorque, rows.torque);
    make(kGrainInfo, ng * 16, rows.info.data(), rows.info.size() * 4);
    make(kSphereBody, ns * 16, rows.body.data.data(), rows.body.data.size() * 4);
    make(kSphereGrain, ns * 4, rows.sphereGrain.data(), rows.sphereGrain.size() * 4);
    make(kSpherePos, ns * 16);
    make(kSphereLever, ns * 16);
    make(kSphereForce, ns * 16);
    make(kSphereTorque, ns * 16);
    make(kContactSlots, size_t(slotHalfEntries_) * 2 * 16);
    make(kSphereCell, ns * 8);
    make(kBucketStart, (size_t(capTable_) + 1) * 4);
    make(kBucketCursor, size_t(capTable_) * 4);
    make(kSorted, ns * 8);
    make(kSortedPos, ns * 16);
    make(kSortedMeta, ns * 8);
    make(kEnergyPartials, ((ng + 255) / 256) * kEnergyTerms * 8);
    make(kEnergyResult, kEnergyTerms * 8);
    make(kGrainMeta, ng * 16, rows.meta.data(), rows.meta.size() * 4);
    unsigned capPadded = 1;
    while (capPadded < capGrains_) capPadded <<= 1;
    make(kReorderKeys, size_t(capPadded) * 8);
    // Second copies of the arrays the reorder permutes.
    spare_.assign(kBindingCount, 0);
    for (unsigned b : kGrainArrays) {
      glGenBuffers(1, &spare_[b]);
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, spare_[b]);
      glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(std::max<size_t>(ng * 16, 16)), nullptr, GL_DYNAMIC_COPY);
    }
    for (unsigned b : kSphereArrays) {
      glGenBuffers(1, &spare_[b]);
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, spare_[b]);
      glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(std::max<size_t>(ns * (b == kSphereBody ? 16 : 4), 16)), nullptr,
                   GL_DYNAMIC_COPY);
    }
    make(kScanData, (ng + 1) * 4);  // the reorder's prefix sum of sphere counts
    // Prefix-sum levels: level 0 is the scanned array itself, each next level
    // holds the 1024-entry group totals of the one before. Made for the
    // capacity; the counts follow the active grains and spheres.
    makeScanLevels(size_t(capTable_) + 1, scanLevels_);
    makeScanLevels(ng + 1, reorderScanLevels_);
    if (!queue_.empty()) {
      // The insertion batches' readback: a header and one vec4 per sphere.
      glGenBuffers(1, &nearBuffer_);
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, nearBuffer_);
      glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(16 + ns * 16), nullptr, GL_DYNAMIC_COPY);
      uNearFloor_ = programs_[kInsertionNear].uniform("uFloor");
    }
  }

  // The uniforms each kernel sets per dispatch, and the ones set once.
  void lookUpUniforms() {
    updateCounts();
    for (int k = 0; k < kKernelCount; ++k) {
      uMode_[k] = programs_[size_t(k)].uniform("uMode");
      uStep_[k] = programs_[size_t(k)].uniform("uStep");
      uCount_[k] = programs_[size_t(k)].uniform("uCount");
    }
    uGateClosed_ = programs_[kSphereContacts].uniform("uGateClosed");
    const GLuint contacts = programs_[kSphereContacts].id();
    glProgramUniform1i(contacts, programs_[kSphereContacts].uniform("uRolling"), rolling_ ? 1 : 0);
    glProgramUniform1i(contacts, programs_[kSphereContacts].uniform("uRollingRows"), rollingSpring_ ? 1 : 0);
    const ImpactZone zone = impactZone(scene_);
    glProgramUniform3f(programs_[kEnergyPartial].id(), programs_[kEnergyPartial].uniform("uImpactZone"), float(zone.centreXM),
                       float(zone.centreYM), float(zone.radiusM));
    uSlotRead_ = programs_[kSphereContacts].uniform("uSlotRead");
    uSlotWrite_ = programs_[kSphereContacts].uniform("uSlotWrite");
  }


  // Which way sphere_contacts.comp evaluates a contact: the history-free
  // laws keep the original per-side evaluation (0); springs and rolling
  // couples take the CPU's pair orientation (1), with history slots (2).
  void chooseContactPath(const ResolvedModel& model) {
    bool history = false;
    rolling_ = rollingSpring_ = false;
    for (int k = 0; k < kPairKinds; ++k) {
      history = history || Law<double>::lawHasHistory(model.laws[k]);
      rolling_ = rolling_ || model.laws[k].rollingModel != Law<double>::kRollingNone;
      rollingSpring_ = rollingSpring_ || model.laws[k].rollingModel == Law<double>::kRollingEpsd;
    }
    contactPath_ = history ? kPathPairedWithHistory : rolling_ ? kPathPaired : kPathPerSide;
    slotRows_ = history ? kSlotRows * (rollingSpring_ ? 2u : 1u) : 0u;
  }

  static void makeScanLevels(size_t entries, std::vector<GLuint>& levels) {
    for (size_t n = entries; n > 1; n = (n + 1023) / 1024) {
      GLuint b = 0;
      glGenBuffers(1, &b);
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, b);
      glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(((n + 1023) / 1024) * 4 + 16), nullptr, GL_DYNAMIC_COPY);
      levels.push_back(b);
    }
  }

  void bindAll() const {
    for (unsigned b = 0; b < kScanData; ++b) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, b, buffers_[b]);
    for (unsigned b : {kEnergyPartials, kEnergyResult, kReorderKeys, kGrainMeta})
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, b, buffers_[b]);
  }

  void use(Kernel k) const {
    glUseProgram(programs_[size_t(k)].id());
    current_ = k;
  }
  void dispatch(unsigned items, unsigned local) const {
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
  void read(unsigned binding, size_t offset, size_t bytes, void* out) const {
    if (bytes == 0) return;
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[binding]);
    glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, GLintptr(offset), GLsizeiptr(bytes), out);
  }

  // ---- one integration step ------------------------------------------------------
  void integrationStep() {
    if (!gateOpen_ && time() + double(dt_) * 0.5 >= scene_.fill.gateOpenTimeS) gateOpen_ = true;
    // CpuSolver::removeEscaped: renumber every kReorderInterval steps. (The
    // CPU does not count a step in which it removed grains; this host does
    // not know of removals until it reads them back, so after a removal the
    // two may reorder at different steps.)
    if (++stepsSinceReorder_ >= kReorderInterval) {
      stepsSinceReorder_ = 0;
      reorder();
    }
    // CpuSolver::insertDue (after its removal, here before begin_step's: a
    // grain leaving the domain box is far from the funnel top).
    if (!queue_.empty()) insertDue();
    use(kBeginStep);  // removeEscaped, [velocity-verlet: kick, drift]
    dispatch(grainCount_, 256);
    computeForces(1);
    latch(1);
    ++substepCount_;
  }

  // The active counts changed (load, an insertion batch): the bucket table
  // sized for them as the CPU sizes its own, the sorts' and scans' extents,
  // and the parameter block's counts.
  void updateCounts() {
    tableSize_ = unsigned(tableEntriesFor(sphereCount_));
    padded_ = 1;
    while (padded_ < grainCount_) padded_ <<= 1;
    scanCounts_ = scanLevelCounts(size_t(tableSize_) + 1);
    reorderScanCounts_ = scanLevelCounts(size_t(grainCount_) + 1);
    const std::uint32_t counts[3] = {tableSize_ - 1, grainCount_, sphereCount_};
    static_assert(offsetof(GpuParams, grainCount) == offsetof(GpuParams, tableMask) + 4 &&
                  offsetof(GpuParams, sphereCount) == offsetof(GpuParams, tableMask) + 8);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kParams]);
    glBufferSubData(GL_SHADER_STORAGE_BUFFER, offsetof(GpuParams, tableMask), sizeof counts, counts);
  }

  // Stage (fill.mode continuous), CpuSolver::insertDue's rule through the
  // same code (solver/insertion.h): at a batch step with a grain due, the
  // spheres near the insertion band are read back (insertion_near), the due
  // grains are placed on the host from the insertion stream, and their rows
  // are appended behind the active ones, with empty contact slots.
  void insertDue() {
    if (!insertionBatchStep(substepCount_, insertionEverySteps_)) return;
    const double now = insertionStepTime(substepCount_, double(dt_));
    const double dueBy = insertionDueBy(substepCount_, double(dt_));
    if (nextQueued_ >= queue_.size() || queue_[nextQueued_].dueTimeS > dueBy) return;
    const auto t0 = std::chrono::steady_clock::now();
    ++insertionBatches_;
    std::vector<InsertionObstacle> near;
    const bool frozen = !readNear(near);
    if (!frozen) {
      const unsigned g0 = grainCount_, s0 = sphereCount_;
      const Vec3f gravity(scene_.gravityMps2);
      GrainRows rows;
      const size_t inserted =
          insertDueGrains(queue_, nextQueued_, dueBy, insertion_, near, insertionRng_, insertionWaits_, [&](const GrainInit& g) {
            // Gravity is the whole force on a grain that touches nothing (as the CPU's appendGrain).
            rows.push(g, nextId_++, int(g0 + rows.grains()), int(s0 + rows.spheres()), gravity * float(g.clump.massKg));
            // Its spheres as insertion_near will see them (update_spheres' float expression).
            const Vec4f q(normalize(g.orientation));
            const Vec3f x(g.positionM);
            for (const Vec3d& o : g.clump.childOffsetsM)
              near.push_back(InsertionObstacle(Vec4f(x + LawF::rotateVector(q, Vec3f(o)), float(g.clump.sphereRadiusM))));
          });
      if (inserted > 0) {
        lastInsertionS_ = now;
        appendRows(rows);
      }
    }
    insertionSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  // The current poses of the active spheres whose top reaches the insertion
  // band's reach (obstacleFloorM); false when the watchdog has frozen the run.
  bool readNear(std::vector<InsertionObstacle>& near) {
    const std::uint32_t header[4] = {0, 0, 0, 0};
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, nearBuffer_);
    glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, sizeof header, header);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanSums, nearBuffer_);
    use(kInsertionNear);
    glUniform1f(uNearFloor_, float(obstacleFloorM(insertion_)));
    dispatch(std::max(sphereCount_, 1u), 256);  // invocation 0 reports the failed flag
    std::uint32_t got[4];
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, nearBuffer_);
    glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, sizeof got, got);
    insertionReadBytes_ += std::int64_t(sizeof got);
    if (got[1] != 0) return false;
    const size_t n = std::min<size_t>(got[0], sphereCount_);
    std::vector<float> v(4 * n);
    if (n) glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 16, GLsizeiptr(v.size() * 4), v.data());
    insertionReadBytes_ += std::int64_t(v.size() * 4);
    near.reserve(n + 64);
    for (size_t i = 0; i < n; ++i) near.push_back(InsertionObstacle(v[4 * i], v[4 * i + 1], v[4 * i + 2], v[4 * i + 3]));
    return true;
  }

  // Uploads new grains behind the active ones and makes them active. Their
  // contact slots (both halves) are emptied: a new sphere remembers nothing.
  void appendRows(const GrainRows& rows) {
    const unsigned g0 = grainCount_, s0 = sphereCount_, ng = rows.grains(), ns = rows.spheres();
    const auto upload = [&](unsigned binding, size_t first, size_t elementBytes, const void* data, size_t count) {
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[binding]);
      glBufferSubData(GL_SHADER_STORAGE_BUFFER, GLintptr(first * elementBytes), GLsizeiptr(count * elementBytes), data);
    };
    upload(kGrainPos, g0, 16, rows.pos.data.data(), ng);
    upload(kGrainVel, g0, 16, rows.vel.data.data(), ng);
    upload(kGrainAngMom, g0, 16, rows.angMom.data.data(), ng);
    upload(kGrainOmega, g0, 16, rows.omega.data.data(), ng);
    upload(kGrainQuat, g0, 16, rows.quat.data.data(), ng);
    upload(kGrainInvInertia, g0, 16, rows.invInertia.data.data(), ng);
    upload(kGrainForce, g0, 16, rows.force.data.data(), ng);
    upload(kGrainTorque, g0, 16, rows.torque.data.data(), ng);
    upload(kGrainInfo, g0, 16, rows.info.data(), ng);
    upload(kGrainMeta, g0, 16, rows.meta.data(), ng);
    upload(kSphereBody, s0, 16, rows.body.data.data(), ns);
    upload(kSphereGrain, s0, 4, rows.sphereGrain.data(), ns);
    if (slotRows_ > 0) {
      const std::uint32_t none = 0xFFFFFFFFu;
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kContactSlots]);
      for (unsigned half = 0; half < 2; ++half)
        for (unsigned r = 0; r < slotRows_; ++r)
          glClearBufferSubData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GLintptr((size_t(half) * slotHalfEntries_ + size_t(r) * capSpheres_ + s0) * 16),
                               GLsizeiptr(size_t(ns) * 16), GL_RED_INTEGER, GL_UNSIGNED_INT, &none);
    }
    grainCount_ += ng;
    sphereCount_ += ns;
    updateCounts();
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    bindAll();
  }

  // updateSpheres -> buildGrid -> sphereContacts -> reduceToGrains (+ integrate
  // ... removal when mode is 1).
  void computeForces(int mode) {
    const std::uint32_t zero = 0;
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kBucketStart]);
    glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kBucketCursor]);
    glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    use(kUpdateSpheres);
    dispatch(sphereCount_, 256);
    prefixSum(buffers_[kBucketStart], scanCounts_, scanLevels_);
    use(kScatter);
    dispatch(sphereCount_, 256);
    use(kSortBuckets);
    dispatch(tableSize_, 256);
    use(kSphereContacts);
    glUniform1i(uGateClosed_, gateOpen_ ? 0 : 1);
    if (contactPath_ == kPathPairedWithHistory) {
      glUniform1ui(uSlotRead_, slotRead_ * slotHalfEntries_);
      glUniform1ui(uSlotWrite_, (1u - slotRead_) * slotHalfEntries_);
    }
    dispatch(sphereCount_, 256);
    slotRead_ = contactPath_ == kPathPairedWithHistory ? 1u - slotRead_ : slotRead_;  // what was written is read next
    use(kGrainUpdate);
    glUniform1i(uMode_[kGrainUpdate], mode);
    dispatch(grainCount_, 256);
  }

  // Inclusive scan in place: scan each level's 1024-blocks, recurse on the
  // block totals, add them back on the way down.
  void prefixSum(GLuint data, const std::vector<unsigned>& counts, const std::vector<GLuint>& levels) {
    const size_t n = counts.size();
    for (size_t l = 0; l < n; ++l) {
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanData, l == 0 ? data : levels[l - 1]);
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanSums, levels[l]);
      use(kScanBlocks);
      glUniform1ui(uCount_[kScanBlocks], counts[l]);
      dispatch((counts[l] + 1023) / 1024 * 64, 64);
      if (counts[l] <= 1024) break;
    }
    for (size_t l = n; l-- > 0;) {
      if (counts[l] <= 1024) continue;
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanData, l == 0 ? data : levels[l - 1]);
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanSums, levels[l]);
      use(kScanAdd);
      glUniform1ui(uCount_[kScanAdd], counts[l]);
      dispatch(counts[l], 256);
    }
  }

  // CpuSolver::removeEscaped's periodic renumbering of grains along the grid:
  // sort keys, a bitonic sort, then every grain array gathered into the new
  // order and the spheres moved after their grains. About 60 dispatches
  // every 200 steps.
  void reorder() {
    use(kReorderKeysKernel);
    glUniform1ui(programs_[kReorderKeysKernel].uniform("uPadded"), padded_);
    dispatch(padded_, 256);
    use(kBitonicStep);
    const GLint uK = programs_[kBitonicStep].uniform("uK"), uJ = programs_[kBitonicStep].uniform("uJ");
    glUniform1ui(programs_[kBitonicStep].uniform("uPadded"), padded_);
    for (unsigned k = 2; k <= padded_; k <<= 1)
      for (unsigned j = k >> 1; j > 0; j >>= 1) {
        glUniform1ui(uK, k);
        glUniform1ui(uJ, j);
        dispatch(padded_, 256);
      }
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanData, buffers_[kScanData]);
    use(kReorderCounts);
    dispatch(grainCount_, 256);
    prefixSum(buffers_[kScanData], reorderScanCounts_, reorderScanLevels_);
    use(kReorderCopy);
    for (unsigned b : kGrainArrays) {
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanData, buffers_[b]);
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanSums, spare_[b]);
      dispatch(grainCount_, 256);
      std::swap(buffers_[b], spare_[b]);
    }
    for (unsigned b : kSphereArrays) std::swap(buffers_[b], spare_[b]);
    bindAll();
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanData, buffers_[kScanData]);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanSums, spare_[kSphereBody]);  // the old sphere bodies
    use(kReorderSpheres);
    const ShaderProgram& spheres = programs_[kReorderSpheres];
    glUniform1ui(spheres.uniform("uSlotRows"), slotRows_);
    glUniform1ui(spheres.uniform("uSlotFrom"), slotRead_ * slotHalfEntries_);
    glUniform1ui(spheres.uniform("uSlotTo"), (1u - slotRead_) * slotHalfEntries_);
    dispatch(grainCount_, 256);
    if (slotRows_ > 0) slotRead_ = 1u - slotRead_;  // the renumbered copy is the current history
  }

  // Every contact slot empty (key SP_NONE in every word: the spring words
  // of an empty slot are never read).
  void clearContactSlots() {
    const std::uint32_t none = 0xFFFFFFFFu;
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[kContactSlots]);
    glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &none);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    slotRead_ = 0;
  }

  void latch(int mode) {
    use(kLatch);
    glUniform1i(uMode_[kLatch], mode);
    glUniform1ui(uStep_[kLatch], GLuint(steps_ + 1));
    dispatch(1, 1);
  }

  // Reads the watch block once after steps were dispatched (lazily: only
  // when something asks), and turns a latched failure into the diagnostic.
  void sync() const {
    if (synced_) return;
    if (!context_->makeCurrent()) return;
    read(kWatch, 0, sizeof watch_, &watch_);
    synced_ = true;
    if (watch_.slotOverflows > overflowsReported_) {
      std::fprintf(stderr,
                   "warning: GPU backend: %u grain-grain contact-steps found no free history slot (%u per sphere) and "
                   "lost their tangential/rolling spring so far; the springs of those contacts restart from zero\n",
                   watch_.slotOverflows, kPairSlots);
      overflowsReported_ = watch_.slotOverflows;
    }
    if (watch_.failed && !diag_.failed) {
      diag_.failed = true;
      diag_.step = std::int64_t(watch_.failStep);
      int id[4] = {int(watch_.failGrain), 0, 0, 0};  // the grain's current slot -> its id
      if (watch_.failGrain < grainCount_) read(kGrainMeta, size_t(watch_.failGrain) * 16, sizeof id, id);
      diag_.grainId = id[0];
      static const char* const kinds[] = {"position", "velocity", "angular momentum"};
      if (watch_.failKind < 3) {
        diag_.quantity = kinds[watch_.failKind];
        diag_.value = std::numeric_limits<double>::quiet_NaN();
      } else {
        diag_.quantity = "overlap/radius (limit integration.max_overlap_ratio = " +
                         std::to_string(scene_.integration.maxOverlapRatio) + ")";
        diag_.value = double(bitsToFloat(watch_.failValueBits));
      }
      // The kernels froze the state at the failing step, as the CPU stops there.
      steps_ = std::min(steps_, diag_.step);
    }
  }

  std::shared_ptr<GlContext> context_;
  Scene scene_;
  std::vector<ShaderProgram> programs_;
  std::vector<GLuint> buffers_, scanLevels_;
  std::vector<unsigned> scanCounts_;
  GLint uMode_[kKernelCount] = {}, uStep_[kKernelCount] = {}, uCount_[kKernelCount] = {}, uGateClosed_ = -1;
  // persistent contacts: 0 history-free, 1 pair orientation, 2 with history slots
  // sphere_contacts.comp's SP_CONTACT_PATH (SP_PATH_* there): each side on
  // its own (the history-free laws), the CPU's pair orientation, and that
  // with history slots.
  static constexpr int kPathPerSide = 0, kPathPaired = 1, kPathPairedWithHistory = 2;
  // GpuParams::scheme, common.glsl's SP_EULER, SP_SYMPLECTIC_EULER, SP_VELOCITY_VERLET.
  static int integratorCode(Integrator i) { return i == Integrator::Euler ? 0 : i == Integrator::SymplecticEuler ? 1 : 2; }
  int contactPath_ = kPathPerSide;
  bool rolling_ = false, rollingSpring_ = false;  // a rolling couple; epsd springs (B rows)
  unsigned slotRows_ = 0, slotHalfEntries_ = 0;  // rows per sphere; entries per half
  unsigned slotRead_ = 0;                        // the half holding the current history
  GLint uSlotRead_ = -1, uSlotWrite_ = -1;
  mutable std::uint32_t overflowsReported_ = 0;
  std::vector<GLuint> spare_, reorderScanLevels_;
  std::vector<unsigned> reorderScanCounts_;
  unsigned padded_ = 1;
  int stepsSinceReorder_ = 0;
  unsigned grainCount_ = 0, sphereCount_ = 0, tableSize_ = 0;  // active (present and inserted so far)
  unsigned capGrains_ = 0, capSpheres_ = 0, capTable_ = 0;     // what the buffers hold: the whole run
  // continuous fill: the grains still to pour (in order), where they go, the
  // shared rule's state (solver/insertion.h), and the readback's cost
  std::vector<GrainInit> queue_;
  size_t nextQueued_ = 0;
  InsertionRegion insertion_;
  std::mt19937_64 insertionRng_;
  int nextId_ = 0;  // ids are history keys: never reused
  std::int64_t insertionWaits_ = 0, insertionEverySteps_ = 1, substepCount_ = 0;
  double lastInsertionS_ = -1;
  GLuint nearBuffer_ = 0;
  GLint uNearFloor_ = -1;
  std::int64_t insertionBatches_ = 0, insertionReadBytes_ = 0;
  double insertionSeconds_ = 0;
  float dt_ = 0;
  int substeps_ = 1;
  bool gateOpen_ = true;
  // SANDPILE_GPU_PROFILE=1: per-kernel wall time, printed at destruction.
  bool profile_ = false;
  mutable Kernel current_ = kBeginStep;
  mutable double profileSeconds_[kKernelCount] = {};
  mutable long profileCalls_[kKernelCount] = {};
  mutable std::int64_t steps_ = 0;
  mutable bool synced_ = false;
  mutable GpuWatch watch_{};
  mutable Diagnostic diag_;
};

}  // namespace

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

std::unique_ptr<Backend> makeGpuBackend(std::shared_ptr<GlContext> context, const Scene& scene,
                                        const std::vector<GrainInit>& grains, const ResolvedModel& model, std::string& error) {
  error.clear();
  if (!context) {
    error = "GPU backend: no OpenGL context";
    return nullptr;
  }
  if (!model.refusal.empty()) {
    error = model.refusal;
    return nullptr;
  }
  if (scene.gravityTilt.enabled()) {
    error = "GPU backend: gravity_tilt is CPU-only (run it with --backend cpu)";
    return nullptr;
  }
  if (scene.plate.bounded()) {
    error = "GPU backend: a bounded plate (plate.radius_m > 0) is CPU-only (run it with --backend cpu)";
    return nullptr;
  }
  if (scene.fill.apexFeed()) {
    error = "GPU backend: fill.source.kind \"apex\" is CPU-only (run it with --backend cpu)";
    return nullptr;
  }
  if (grains.empty()) {
    error = "GPU backend: the scene has no grains";
    return nullptr;
  }
  if (std::any_of(grains.begin(), grains.end(), [](const GrainInit& g) { return g.queued; })) {
    if (const InsertionRegion r = insertionRegion(scene); !r.error.empty()) {
      error = r.error;
      return nullptr;
    }
  }
  auto solver = std::make_unique<GpuSolver>(std::move(context), scene);
  if (!solver->init(grains, model, error)) return nullptr;
  return solver;
}

}  // namespace gpu

std::unique_ptr<Backend> makeGpuBackend(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model,
                                        std::string& error) {
  std::shared_ptr<gpu::GlContext> context = gpu::GlContext::createHeadless(error);
  if (!context) {
    error = "GPU backend unavailable: " + error;
    return nullptr;
  }
  return gpu::makeGpuBackend(std::move(context), scene, grains, model, error);
}

}  // namespace sp
