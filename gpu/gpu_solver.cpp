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
#include <random>

#include "gpu/gpu_kernels.h"
#include "gpu/gpu_layout.h"
#include "gpu/gpu_storage.h"
#include "gpu/gpu_support.h"
#include "gpu/gpu_watch.h"
#include "solver/contact_law.h"
#include "solver/insertion.h"
#include "solver/kernel_params.h"

namespace sp {
namespace gpu {
namespace {

using LawF = Law<float>;

// grain_update.comp's and latch.comp's uMode: the forces of the initial
// state only (velocity-verlet's first kick needs them), or a whole step.
enum class StepMode : int { InitialForces = 0, Integrate = 1 };

class GpuSolver final : public Backend {
 public:
  GpuSolver(std::shared_ptr<GlContext> context, const Scene& scene)
      : context_(std::move(context)), scene_(scene), kernels_(std::getenv("SANDPILE_GPU_PROFILE") != nullptr) {}

  ~GpuSolver() override {
    if (std::getenv("SANDPILE_GPU_PROFILE") && insertionBatches_)
        std::fprintf(stderr, "  insertion batches: %lld, %.3f s on the host (readback and placement), %lld bytes read back\n",
                   static_cast<long long>(insertionBatches_), insertionSeconds_, static_cast<long long>(insertionReadBytes_));
    if (context_->makeCurrent()) {
      storage_.release();
      kernels_.release();
    }
  }

  bool init(const std::vector<GrainInit>& grains, const ResolvedModel& model, std::string& error) {
    if (!context_->makeCurrent()) {
      error = "cannot make the OpenGL context current";
      return false;
    }
    chooseContactPath(model);
    if (!kernels_.build(contactPath_, error)) return false;
    load(grains, model);
    GLint64 maxBlock = 0;
    glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &maxBlock);
    if (const std::uint64_t slotBytes = bufferBytes(kContactSlots, capacity_); maxBlock > 0 && slotBytes > std::uint64_t(maxBlock)) {
      error = "the scene's contact history needs " + std::to_string(slotBytes) + " bytes in one buffer (" +
              std::to_string(slotRows_) + " slot rows of 16 bytes per sphere, twice), more than the device's "
              "GL_MAX_SHADER_STORAGE_BLOCK_SIZE = " + std::to_string(maxBlock);
      return false;
    }
    GLint maxGroups = 0;
    glGetIntegeri_v(GL_MAX_COMPUTE_WORK_GROUP_COUNT, 0, &maxGroups);
    if ((capacity_.tableEntries + 1 + 255) / 256 > unsigned(maxGroups) || (capacity_.spheres + 255) / 256 > unsigned(maxGroups)) {
      error = "the scene needs more compute work groups (" + std::to_string((capacity_.tableEntries + 256) / 256) +
              ") than the device's GL_MAX_COMPUTE_WORK_GROUP_COUNT[0] = " + std::to_string(maxGroups);
      return false;
    }
    // velocity-verlet needs the forces of the initial state (the CPU backend
    // computes them for every scheme; so does this one).
    computeForces(StepMode::InitialForces);
    latch(StepMode::InitialForces);
    // As the CPU backend: the initial forces are computed, then the history
    // is cleared, so the springs start stretching in the first step.
    if (contactPath_ == ContactPath::PairedWithHistory) clearContactSlots();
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
    addWatchStats(watch_, s);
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
    glUniform1ui(kernels_.uniform(kEnergyFinal, "uGroups"), groups);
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
    storage_.write(kWatch, offsetof(GpuWatch, sampleMaxBits), sizeof zero, &zero);
    watch_.sampleMaxBits = 0;
    return e;
  }

  Snapshot snapshot() override {
    context_->makeCurrent();
    sync();
    Snapshot s;
    s.timeS = time();
    s.step = steps_;
    storage_.download(grainCount_, sphereCount_, s);
    return s;
  }

 private:

  // Loading a run, in named steps: the grains' rows and the run's
  // capacity, the parameters every shader reads, the buffers, the uniforms.
  void load(const std::vector<GrainInit>& grains, const ResolvedModel& model) {
    GrainRows rows;
    const float maxR = takeGrains(grains, model, rows);
    const GpuParams p = packParams(model, maxR);
    GpuWatch w{};
    w.pendingNan = w.pendingOverlap = 0xFFFFFFFFu;
    storage_.allocate(capacity_, rows, p, w, !queue_.empty());
    if (!queue_.empty()) uNearFloor_ = kernels_.uniform(kInsertionNear, "uFloor");
    lookUpUniforms();
    bindAll();
    if (contactPath_ == ContactPath::PairedWithHistory) clearContactSlots();  // nothing remembered yet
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
    capacity_.grains = grains.size();
    capacity_.spheres = capSpheres;
    capacity_.tableEntries = bucketTableEntries(capSpheres);
    capacity_.slotRows = slotRows_;
    slotHalfEntries_ = unsigned(capacity_.slotHalfEntries());
    grainCount_ = rows.grains();
    sphereCount_ = rows.spheres();
    tableSize_ = unsigned(bucketTableEntries(sphereCount_));
    dt_ = float(model.stepS);
    substeps_ = model.substeps;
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
    p.slotStride = unsigned(capacity_.spheres);
    p.scheme = integratorCode(scene_.integration.scheme);
    p.funnelScene = scene_.funnel.enabled && !scene_.hasExplicitGrains ? 1 : 0;
    p.funnel = funnelShapeFor<float>(scene_.funnel);
    for (int k = 0; k < kPairKinds; ++k) p.laws[k] = convertLaw<float>(model.laws[k]);
    return p;
  }

  // The uniforms each kernel sets per dispatch, and the ones set once.
  void lookUpUniforms() {
    updateCounts();
    for (int k = 0; k < kKernelCount; ++k) {
      uMode_[k] = kernels_.uniform(Kernel(k), "uMode");
      uStep_[k] = kernels_.uniform(Kernel(k), "uStep");
    }
    uGateClosed_ = kernels_.uniform(kSphereContacts, "uGateClosed");
    const GLuint contacts = kernels_[kSphereContacts].id();
    glProgramUniform1i(contacts, kernels_.uniform(kSphereContacts, "uRolling"), rolling_ ? 1 : 0);
    glProgramUniform1i(contacts, kernels_.uniform(kSphereContacts, "uRollingRows"), rollingSpring_ ? 1 : 0);
    const ImpactZone zone = impactZone(scene_);
    glProgramUniform3f(kernels_[kEnergyPartial].id(), kernels_.uniform(kEnergyPartial, "uImpactZone"), float(zone.centreXM),
                       float(zone.centreYM), float(zone.radiusM));
    uSlotRead_ = kernels_.uniform(kSphereContacts, "uSlotRead");
    uSlotWrite_ = kernels_.uniform(kSphereContacts, "uSlotWrite");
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
    contactPath_ = history ? ContactPath::PairedWithHistory : rolling_ ? ContactPath::Paired : ContactPath::PerSide;
    slotRows_ = history ? kSlotRows * (rollingSpring_ ? 2u : 1u) : 0u;
  }

  void bindAll() const { storage_.bindAll(); }

  void use(Kernel k) const { kernels_.use(k); }
  void dispatch(unsigned items, unsigned local) const { kernels_.dispatch(items, local); }
  void read(unsigned binding, size_t offset, size_t bytes, void* out) const { storage_.read(binding, offset, bytes, out); }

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
    computeForces(StepMode::Integrate);
    latch(StepMode::Integrate);
    ++substepCount_;
  }

  // The active counts changed (load, an insertion batch): the bucket table
  // sized for them as the CPU sizes its own, the sorts' and scans' extents,
  // and the parameter block's counts.
  void updateCounts() {
    tableSize_ = unsigned(bucketTableEntries(sphereCount_));
    padded_ = 1;
    while (padded_ < grainCount_) padded_ <<= 1;
    scanCounts_ = scanLevelCounts(size_t(tableSize_) + 1);
    reorderScanCounts_ = scanLevelCounts(size_t(grainCount_) + 1);
    const std::uint32_t counts[3] = {tableSize_ - 1, grainCount_, sphereCount_};
    static_assert(offsetof(GpuParams, grainCount) == offsetof(GpuParams, tableMask) + 4 &&
                  offsetof(GpuParams, sphereCount) == offsetof(GpuParams, tableMask) + 8);
    storage_.write(kParams, offsetof(GpuParams, tableMask), sizeof counts, counts);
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
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, storage_.readback());
    glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, sizeof header, header);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanSums, storage_.readback());
    use(kInsertionNear);
    glUniform1f(uNearFloor_, float(obstacleFloorM(insertion_)));
    dispatch(std::max(sphereCount_, 1u), 256);  // invocation 0 reports the failed flag
    std::uint32_t got[4];
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, storage_.readback());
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

  // Uploads new grains behind the active ones and makes them active.
  void appendRows(const GrainRows& rows) {
    storage_.append(rows, grainCount_, sphereCount_);
    grainCount_ += rows.grains();
    sphereCount_ += rows.spheres();
    updateCounts();
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    bindAll();
  }

  // updateSpheres -> buildGrid -> sphereContacts -> reduceToGrains (+ integrate
  // ... removal when mode is 1).
  void computeForces(StepMode mode) {
    const std::uint32_t zero = 0;
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, storage_[kBucketStart]);
    glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, storage_[kBucketCursor]);
    glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    use(kUpdateSpheres);
    dispatch(sphereCount_, 256);
    kernels_.prefixSum(storage_[kBucketStart], scanCounts_, storage_.bucketScanLevels());
    use(kScatter);
    dispatch(sphereCount_, 256);
    use(kSortBuckets);
    dispatch(tableSize_, 256);
    use(kSphereContacts);
    glUniform1i(uGateClosed_, gateOpen_ ? 0 : 1);
    if (contactPath_ == ContactPath::PairedWithHistory) {
      glUniform1ui(uSlotRead_, slotRead_ * slotHalfEntries_);
      glUniform1ui(uSlotWrite_, (1u - slotRead_) * slotHalfEntries_);
    }
    dispatch(sphereCount_, 256);
    slotRead_ = contactPath_ == ContactPath::PairedWithHistory ? 1u - slotRead_ : slotRead_;  // what was written is read next
    use(kGrainUpdate);
    glUniform1i(uMode_[kGrainUpdate], static_cast<int>(mode));
    dispatch(grainCount_, 256);
  }

  // CpuSolver::removeEscaped's periodic renumbering of grains along the grid:
  // sort keys, a bitonic sort, then every grain array gathered into the new
  // order and the spheres moved after their grains. About 60 dispatches
  // every 200 steps.
  void reorder() {
    use(kReorderKeysKernel);
    glUniform1ui(kernels_.uniform(kReorderKeysKernel, "uPadded"), padded_);
    dispatch(padded_, 256);
    use(kBitonicStep);
    const GLint uK = kernels_.uniform(kBitonicStep, "uK"), uJ = kernels_.uniform(kBitonicStep, "uJ");
    glUniform1ui(kernels_.uniform(kBitonicStep, "uPadded"), padded_);
    for (unsigned k = 2; k <= padded_; k <<= 1)
      for (unsigned j = k >> 1; j > 0; j >>= 1) {
        glUniform1ui(uK, k);
        glUniform1ui(uJ, j);
        dispatch(padded_, 256);
      }
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanData, storage_[kScanData]);
    use(kReorderCounts);
    dispatch(grainCount_, 256);
    kernels_.prefixSum(storage_[kScanData], reorderScanCounts_, storage_.reorderScanLevels());
    use(kReorderCopy);
    for (unsigned b : kGrainArrays) {
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanData, storage_[b]);
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanSums, storage_.spare(b));
      dispatch(grainCount_, 256);
      storage_.swapWithSpare(b);
    }
    for (unsigned b : kSphereArrays) storage_.swapWithSpare(b);
    bindAll();
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanData, storage_[kScanData]);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kScanSums, storage_.spare(kSphereBody));  // the old sphere bodies
    use(kReorderSpheres);
    const ShaderProgram& spheres = kernels_[kReorderSpheres];
    glUniform1ui(spheres.uniform("uSlotRows"), slotRows_);
    glUniform1ui(spheres.uniform("uSlotFrom"), slotRead_ * slotHalfEntries_);
    glUniform1ui(spheres.uniform("uSlotTo"), (1u - slotRead_) * slotHalfEntries_);
    dispatch(grainCount_, 256);
    if (slotRows_ > 0) slotRead_ = 1u - slotRead_;  // the renumbered copy is the current history
  }

  // Every contact slot empty (key SP_NONE in every word: the spring words
  // of an empty slot are never read).
  void clearContactSlots() {
    storage_.clearContactSlots();
    slotRead_ = 0;
  }

  void latch(StepMode mode) {
    use(kLatch);
    glUniform1i(uMode_[kLatch], static_cast<int>(mode));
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
      int id[4] = {int(watch_.failGrain), 0, 0, 0};  // the grain's current slot -> its id
      if (watch_.failGrain < grainCount_) read(kGrainMeta, size_t(watch_.failGrain) * 16, sizeof id, id);
      diag_ = diagnosticOf(watch_, id[0], scene_.integration.maxOverlapRatio);
      // The kernels froze the state at the failing step, as the CPU stops there.
      steps_ = std::min(steps_, diag_.step);
    }
  }

  std::shared_ptr<GlContext> context_;
  Scene scene_;
  GpuKernels kernels_;
  GpuStorage storage_;
  StorageCapacity capacity_;
  std::vector<unsigned> scanCounts_;
  GLint uMode_[kKernelCount] = {}, uStep_[kKernelCount] = {}, uGateClosed_ = -1;
  // GpuParams::scheme, common.glsl's SP_EULER, SP_SYMPLECTIC_EULER, SP_VELOCITY_VERLET.
  static int integratorCode(Integrator i) { return i == Integrator::Euler ? 0 : i == Integrator::SymplecticEuler ? 1 : 2; }
  ContactPath contactPath_ = ContactPath::PerSide;
  bool rolling_ = false, rollingSpring_ = false;  // a rolling couple; epsd springs (B rows)
  unsigned slotRows_ = 0, slotHalfEntries_ = 0;  // rows per sphere; entries per half
  unsigned slotRead_ = 0;                        // the half holding the current history
  GLint uSlotRead_ = -1, uSlotWrite_ = -1;
  mutable std::uint32_t overflowsReported_ = 0;
  std::vector<unsigned> reorderScanCounts_;
  unsigned padded_ = 1;
  int stepsSinceReorder_ = 0;
  unsigned grainCount_ = 0, sphereCount_ = 0, tableSize_ = 0;  // active (present and inserted so far)
  // continuous fill: the grains still to pour (in order), where they go, the
  // shared rule's state (solver/insertion.h), and the readback's cost
  std::vector<GrainInit> queue_;
  size_t nextQueued_ = 0;
  InsertionRegion insertion_;
  std::mt19937_64 insertionRng_;
  int nextId_ = 0;  // ids are history keys: never reused
  std::int64_t insertionWaits_ = 0, insertionEverySteps_ = 1, substepCount_ = 0;
  double lastInsertionS_ = -1;
  GLint uNearFloor_ = -1;
  std::int64_t insertionBatches_ = 0, insertionReadBytes_ = 0;
  double insertionSeconds_ = 0;
  float dt_ = 0;
  int substeps_ = 1;
  bool gateOpen_ = true;
  mutable std::int64_t steps_ = 0;
  mutable bool synced_ = false;
  mutable GpuWatch watch_{};
  mutable Diagnostic diag_;
};

}  // namespace

std::unique_ptr<Backend> makeGpuBackend(std::shared_ptr<GlContext> context, const Scene& scene,
                                        const std::vector<GrainInit>& grains, const ResolvedModel& model, std::string& error) {
  error.clear();
  if (!context) {
    error = "GPU backend: no OpenGL context";
    return nullptr;
  }
  error = gpuRefusal(scene, grains, model);
  if (!error.empty()) return nullptr;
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
