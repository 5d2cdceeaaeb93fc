#include "io/checkpoint_file.h"

#include <cstring>
#include <fstream>
#include <sstream>
#include <type_traits>

#include "io/atomic_file.h"

namespace sp::io {
namespace {

constexpr char kMagic[8] = {'S', 'P', 'C', 'K', 'P', 'T', '\n', '\0'};
// 2: the neighbour lists as built, and the run folder's progress (RunProgress).
constexpr std::uint32_t kVersion = 2;
// Arrays longer than this are a corrupted length, not a real run.
constexpr std::uint64_t kMaxElements = std::uint64_t(1) << 34;

std::uint64_t fnv1a(const char* data, size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < n; ++i) {
    h ^= std::uint8_t(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

// x86-64 and aarch64 are little-endian; the format is defined as that.
static_assert(sizeof(double) == 8 && sizeof(Vec3d) == 24 && sizeof(Vec4d) == 32, "checkpoint layout");

class Writer {
 public:
  template <class T>
  void scalar(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T>
  void array(const std::vector<T>& v) {
    scalar(std::uint64_t(v.size()));
    if (!v.empty()) out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void text(const std::string& s) {
    scalar(std::uint64_t(s.size()));
    out_ += s;
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(const std::string& b, size_t end) : b_(b), end_(end) {}
  template <class T>
  void scalar(T& v) {
    if (!need(sizeof v)) return;
    std::memcpy(&v, b_.data() + at_, sizeof v);
    at_ += sizeof v;
  }
  template <class T>
  void array(std::vector<T>& v, const char* what) {
    std::uint64_t n = 0;
    scalar(n);
    if (!ok_) return;
    if (n > kMaxElements || !need(n * sizeof(T))) {
      fail(std::string("array ") + what + " of " + std::to_string(n) + " elements runs past the end of the file");
      return;
    }
    v.resize(n);
    if (n) std::memcpy(v.data(), b_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
  }
  void text(std::string& s) {
    std::uint64_t n = 0;
    scalar(n);
    if (!ok_ || n > kMaxElements || !need(n)) return;
    s.assign(b_.data() + at_, n);
    at_ += n;
  }
  bool ok() const { return ok_; }
  size_t at() const { return at_; }
  const std::string& error() const { return error_; }
  void fail(const std::string& e) {
    if (ok_) error_ = e + " (at byte " + std::to_string(at_) + ")";
    ok_ = false;
  }

 private:
  bool need(std::uint64_t n) {
    if (!ok_) return false;
    if (n > end_ - at_) {
      fail("truncated");
      return false;
    }
    return true;
  }
  const std::string& b_;
  size_t end_;
  size_t at_ = 0;
  bool ok_ = true;
  std::string error_;
};

// One list of fields for both directions, so writer and reader cannot drift.
template <class IO>
void fields(IO& io, SolverCheckpoint& c) {
  const auto arr = [&](auto& v, const char* what) {
    if constexpr (std::is_same_v<IO, Writer>) {
      (void)what;
      io.array(v);
    } else {
      io.array(v, what);
    }
  };
  io.text(c.backend);
  io.scalar(c.step);
  io.scalar(c.substepCount);
  arr(c.grainId, "grain_id");
  arr(c.layer, "layer");
  arr(c.region, "region");
  arr(c.firstSphere, "first_sphere");
  arr(c.sphereCount, "sphere_count");
  arr(c.position, "position");
  arr(c.velocity, "velocity");
  arr(c.angularMomentum, "angular_momentum");
  arr(c.angularVelocity, "angular_velocity");
  arr(c.force, "force");
  arr(c.torque, "torque");
  arr(c.inverseInertia, "inverse_inertia");
  arr(c.orientation, "orientation");
  arr(c.mass, "mass");
  arr(c.boundingRadius, "bounding_radius");
  arr(c.stillTime, "still_time");
  arr(c.asleep, "asleep");
  arr(c.bodyOffset, "body_offset");
  arr(c.radius, "radius");
  arr(c.pairKey, "pair_key");
  arr(c.pairSpring, "pair_spring");
  arr(c.pairRollingSpring, "pair_rolling_spring");
  arr(c.wallSpring, "wall_spring");
  arr(c.wallRollingSpring, "wall_rolling_spring");
  arr(c.listPosition, "list_position");
  io.scalar(c.listGateOpen);
  arr(c.pairHeld, "pair_held");
  arr(c.wallHeld, "wall_held");
  arr(c.wallGap, "wall_gap");
  arr(c.wallCheckPosition, "wall_check_position");
  io.scalar(c.stepsSinceReorder);
  io.scalar(c.nextGrainId);
  io.scalar(c.removedGrains);
  io.scalar(c.gateOpen);
  io.scalar(c.sphereSteps);
  io.scalar(c.contactSum);
  io.scalar(c.awakeSphereSteps);
  io.scalar(c.funnelTestsSkipped);
  io.scalar(c.listBuilds);
  io.scalar(c.wakeUps);
  io.scalar(c.runMaxOverlap);
  io.scalar(c.sampleMaxOverlap);
  io.scalar(c.insertedGrains);
  io.scalar(c.insertionWaitSteps);
  io.scalar(c.lastInsertionTimeS);
  io.text(c.insertionRngState);
}

template <class IO>
void progressFields(IO& io, RunProgress& p) {
  io.scalar(p.energyBytes);
  io.scalar(p.energyRows);
  io.scalar(p.frames);
  io.scalar(p.flowReported);
  io.scalar(p.flowOpened);
  io.scalar(p.flowLastLeftS);
  io.scalar(p.flowLastInFunnel);
  io.text(p.eventsJson);
}

// Sizes that must agree for the state to be usable at all.
std::string consistency(const SolverCheckpoint& c) {
  const size_t ng = c.grainId.size(), ns = c.radius.size();
  const auto same = [&](size_t n, size_t want, const char* what) -> std::string {
    return n == want ? "" : std::string(what) + " has " + std::to_string(n) + " entries, expected " + std::to_string(want);
  };
  for (const std::string& e :
       {same(c.layer.size(), ng, "layer"), same(c.region.size(), ng, "region"), same(c.firstSphere.size(), ng, "first_sphere"),
        same(c.sphereCount.size(), ng, "sphere_count"), same(c.position.size(), ng, "position"),
        same(c.velocity.size(), ng, "velocity"), same(c.angularMomentum.size(), ng, "angular_momentum"),
        same(c.angularVelocity.size(), ng, "angular_velocity"), same(c.force.size(), ng, "force"),
        same(c.torque.size(), ng, "torque"), same(c.inverseInertia.size(), ng, "inverse_inertia"),
        same(c.orientation.size(), ng, "orientation"), same(c.mass.size(), ng, "mass"),
        same(c.boundingRadius.size(), ng, "bounding_radius"), same(c.stillTime.size(), ng, "still_time"),
        same(c.asleep.size(), ng, "asleep"), same(c.bodyOffset.size(), ns, "body_offset"),
        same(c.pairSpring.size(), c.pairKey.size(), "pair_spring"),
        same(c.pairRollingSpring.size(), c.pairKey.size(), "pair_rolling_spring"),
        same(c.wallRollingSpring.size(), c.wallSpring.size(), "wall_rolling_spring"),
        same(c.wallCheckPosition.size(), c.wallGap.size(), "wall_check_position")})
    if (!e.empty()) return e;
  if (!c.wallSpring.empty() && c.wallSpring.size() != 3 * ns) return "wall_spring must hold 3 entries per sphere";
  size_t spheres = 0;
  for (size_t g = 0; g < ng; ++g) {
    if (c.firstSphere[g] != std::int32_t(spheres) || c.sphereCount[g] < 1 || c.sphereCount[g] > 4)
      return "grain " + std::to_string(g) + " has an inconsistent sphere range";
    spheres += size_t(c.sphereCount[g]);
  }
  if (spheres != ns) return "the grains' sphere counts do not add up to the spheres stored";
  if (!c.listPosition.empty() && c.listPosition.size() != ns) return "list_position must hold one entry per sphere";
  if (!c.wallHeld.empty() && c.wallHeld.size() != ns) return "wall_held must hold one entry per sphere";
  if (!c.wallGap.empty() && c.wallGap.size() != ns) return "wall_gap must hold one entry per sphere";
  if (c.step < 0 || c.substepCount < c.step) return "negative or inconsistent step counts";
  return "";
}

}  // namespace

std::string encodeCheckpoint(const SolverCheckpoint& in, const RunProgress& progress) {
  Writer w;
  w.bytes().append(kMagic, sizeof kMagic);
  w.scalar(kVersion);
  SolverCheckpoint c = in;  // fields() takes a mutable reference for both directions
  fields(w, c);
  RunProgress p = progress;
  progressFields(w, p);
  const std::uint64_t sum = fnv1a(w.bytes().data(), w.bytes().size());
  w.scalar(sum);
  return std::move(w.bytes());
}

std::optional<SolverCheckpoint> decodeCheckpoint(const std::string& bytes, std::string& error, RunProgress* progress) {
  if (bytes.size() < sizeof kMagic + 4 + 8 || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    error = "not a sandpile checkpoint (bad magic or too short)";
    return std::nullopt;
  }
  const size_t body = bytes.size() - 8;
  std::uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + body, 8);
  if (stored != fnv1a(bytes.data(), body)) {
    error = "checksum mismatch: the file is truncated or corrupted";
    return std::nullopt;
  }
  Reader r(bytes, body);
  std::string magic(sizeof kMagic, '\0');
  for (char& ch : magic) r.scalar(ch);
  std::uint32_t version = 0;
  r.scalar(version);
  if (version != kVersion) {
    error = "checkpoint version " + std::to_string(version) + ", this program reads version " + std::to_string(kVersion) +
            (version < kVersion ? " (written by an older sandpile: run the scene again)" : "");
    return std::nullopt;
  }
  SolverCheckpoint c;
  fields(r, c);
  RunProgress p;
  progressFields(r, p);
  if (r.ok() && r.at() != body) r.fail("trailing bytes after the last field");
  if (!r.ok()) {
    error = r.error();
    return std::nullopt;
  }
  if (const std::string e = consistency(c); !e.empty()) {
    error = e;
    return std::nullopt;
  }
  if (p.energyBytes < 0 || p.energyRows < 0 || p.frames < 0 || (p.energyRows > 0 && p.energyBytes <= 0)) {
    error = "negative or inconsistent run-folder counts";
    return std::nullopt;
  }
  if (progress) *progress = p;
  return c;
}

void writeCheckpointFile(const std::string& path, const SolverCheckpoint& c, const RunProgress& progress) {
  writeFileAtomically(path, encodeCheckpoint(c, progress));
}

std::optional<SolverCheckpoint> readCheckpointFile(const std::string& path, std::string& error, RunProgress* progress) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    error = path + ": cannot open";
    return std::nullopt;
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  std::string why;
  std::optional<SolverCheckpoint> c = decodeCheckpoint(ss.str(), why, progress);
  if (!c) error = path + ": " + why;
  return c;
}

}  // namespace sp::io
