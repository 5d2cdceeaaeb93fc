#include "io/run_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "io/atomic_file.h"
#include "io/funnel_mesh.h"
#include "io/pvtu_writer.h"
#include "io/run_reader.h"
#include "io/vtk_output.h"

namespace fs = std::filesystem;

namespace sp::io {

namespace {

// The files a run writes, removed by RunFolder::create(force = true).
const char* const kRunFiles[] = {"scene.json", "run.json", "energy.csv", "sandpile.pvd", "final_grains.csv",
                                 "funnel.vtp"};

std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

bool isFrameFile(const fs::path& p) {
  const std::string name = p.filename().string();
  return (name.rfind("frame_", 0) == 0 && (p.extension() == ".vtu" || p.extension() == ".pvtu")) || name.find(".tmp.") != std::string::npos;
}

bool removePreviousRun(const fs::path& dir, std::string& error) {
  std::error_code ec;
  for (const char* name : kRunFiles) {
    fs::remove(dir / name, ec);
    if (ec) { error = "cannot remove " + (dir / name).string() + ": " + ec.message(); return false; }
  }
  // Temporary files of an interrupted atomic write.
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.path().filename().string().find(".tmp.") != std::string::npos) fs::remove(entry.path(), ec);
  const fs::path frames = dir / "frames";
  if (fs::is_directory(frames, ec)) {
    for (const auto& entry : fs::directory_iterator(frames, ec)) {
      if (entry.is_regular_file() && isFrameFile(entry.path())) {
        fs::remove(entry.path(), ec);
        if (ec) { error = "cannot remove " + entry.path().string() + ": " + ec.message(); return false; }
      }
    }
  }
  fs::remove_all(dir / "analysis", ec);
  if (ec) { error = "cannot remove " + (dir / "analysis").string() + ": " + ec.message(); return false; }
  return true;
}

}  // namespace

bool finiteSample(const EnergySample& s) {
  bool ok = std::isfinite(s.timeS) && std::isfinite(s.potentialJ) && std::isfinite(s.kineticJ) && std::isfinite(s.maxOverlapRatio) &&
            std::isfinite(s.kineticFlankJ);
  for (int k = 0; k < 3; ++k)
    ok = ok && std::isfinite(s.kineticPileJ[k]) && std::isfinite(s.kineticStreamJ[k]) && std::isfinite(s.rotationalJ[k]);
  return ok;
}

namespace {
bool finite(const Vec3d& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const Vec4d& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w); }
}  // namespace

bool finiteSnapshot(const Snapshot& s) {
  const auto all = [](const auto& values) {
    for (const auto& v : values)
      if (!finite(v)) return false;
    return true;
  };
  for (double r : s.sphereRadiusM)
    if (!std::isfinite(r)) return false;
  return std::isfinite(s.timeS) && all(s.spherePositionM) && all(s.sphereVelocityMps) && all(s.sphereForceN) &&
         all(s.grainPositionM) && all(s.grainVelocityMps) && all(s.grainAngularVelocityRadps) && all(s.grainOrientation);
}

const char* energyCsvHeader() {
  return "time,potential,kinetic,kinetic_pile_x,kinetic_pile_y,kinetic_pile_z,kinetic_stream_x,kinetic_stream_y,"
         "kinetic_stream_z,rotational_x,rotational_y,rotational_z,grains_funnel,grains_stream,grains_pile,"
         "max_overlap_ratio,kinetic_flank,pile_mass,removed_grains,potential_pile";
}

std::string energyCsvRow(const EnergySample& s) {
  std::string row = g17(s.timeS);
  const auto add = [&row](const std::string& field) {
    row += ',';
    row += field;
  };
  add(g17(s.potentialJ));
  add(g17(s.kineticJ));
  for (double v : s.kineticPileJ) add(g17(v));
  for (double v : s.kineticStreamJ) add(g17(v));
  for (double v : s.rotationalJ) add(g17(v));
  for (int v : s.grainsPerRegion) add(std::to_string(v));
  add(g17(s.maxOverlapRatio));
  add(g17(s.kineticFlankJ));
  add(g17(s.pileMassKg));
  add(std::to_string(s.removedGrains));
  add(g17(s.potentialPileJ));
  return row;
}

std::optional<RunFolder> RunFolder::create(const std::string& dir, bool force, std::string& error) {
  std::error_code ec;
  const fs::path p(dir);
  if (fs::exists(p, ec)) {
    if (!fs::is_directory(p, ec)) {
      error = "output folder " + dir + " exists and is not a folder";
      return std::nullopt;
    }
    if (!fs::is_empty(p, ec)) {
      if (!force) {
        error = "output folder " + dir + " exists and is not empty; use --force to replace the previous run";
        return std::nullopt;
      }
      if (!removePreviousRun(p, error)) return std::nullopt;
    }
  }
  fs::create_directories(p / "frames", ec);
  if (ec) {
    error = "cannot create " + (p / "frames").string() + ": " + ec.message();
    return std::nullopt;
  }
  return RunFolder(dir);
}

namespace {

// The frame index of frames/frame_NNNNNN.vtu, .pvtu or a piece frame_NNNNNN_K.vtu; -1 for other files.
long frameIndexOf(const std::string& name) {
  if (name.rfind("frame_", 0) != 0 || name.size() < 12) return -1;
  long index = 0;
  for (size_t i = 6; i < 12; ++i) {
    if (name[i] < '0' || name[i] > '9') return -1;
    index = index * 10 + (name[i] - '0');
  }
  return index;
}

}  // namespace

std::optional<RunFolder> RunFolder::resume(const std::string& dir, double timeS, std::int64_t energyBytes, std::int64_t energyRows,
                                           std::int64_t frameCount, std::string& error) {
  RunFolder folder(dir);
  std::error_code ec;
  if (!fs::is_directory(fs::path(dir) / "frames", ec)) {
    error = dir + " is not a run folder (no frames/ folder)";
    return std::nullopt;
  }
  // energy.csv: the header, then rows up to the checkpoint. Rows are
  // appended, so a kill may have cut the last one: only the bytes the
  // checkpoint counts are read, and everything after them goes.
  const std::string energyPath = folder.path("energy.csv");
  std::ifstream energy(energyPath, std::ios::binary);
  std::string line;
  if (!energy || !std::getline(energy, line) || line != energyCsvHeader()) {
    const std::string header = energyCsvHeader();
    if (!line.empty() && header.rfind(line + ",", 0) == 0)  // the columns of an older version, then ours
      error = energyPath + ": written by an older sandpile (this version adds the columns " + header.substr(line.size() + 1) +
              "): --resume continues only folders this version wrote; run the scene again";
    else
      error = energyPath + ": missing, or not the header of a sandpile energy.csv";
    return std::nullopt;
  }
  std::int64_t keptBytes = std::int64_t(line.size()) + 1, keptRows = 0;
  double lastTime = -1;
  for (size_t row = 2; keptBytes < energyBytes && std::getline(energy, line); ++row) {
    const bool whole = !energy.eof();  // ended by a newline
    char* end = nullptr;
    const double t = std::strtod(line.c_str(), &end);
    if (line.empty() || !whole || end == line.c_str() || *end != ',' || !std::isfinite(t)) {
      error = energyPath + ":" + std::to_string(row) + ": the row does not start with a time";
      return std::nullopt;
    }
    keptBytes += std::int64_t(line.size()) + 1;
    ++keptRows;
    lastTime = t;
  }
  if (keptRows == 0) {
    error = energyPath + ": no row at or before the checkpoint time " + g17(timeS) + " s";
    return std::nullopt;
  }
  if ((keptBytes != energyBytes || keptRows != energyRows || lastTime != timeS)) {
    error = energyPath + ": holds " + std::to_string(keptRows) + " rows in its first " + std::to_string(keptBytes) +
            " bytes, the last at t = " + g17(lastTime) + " s; the checkpoint counts " + std::to_string(energyRows) + " rows in " +
            std::to_string(energyBytes) + " bytes up to t = " + g17(timeS) + " s: the file does not belong to this checkpoint";
    return std::nullopt;
  }
  energy.close();
  if (::truncate(energyPath.c_str(), off_t(keptBytes)) != 0) {
    error = "cannot truncate " + energyPath + ": " + std::strerror(errno);
    return std::nullopt;
  }
  folder.energyBytesOnDisk_ = keptBytes;
  folder.energyRowsOnDisk_ = keptRows;
  // sandpile.pvd: the frames the checkpoint counts; later frames' files go, and so do files of frames past them that a kill
  // stopped before the .pvd listed them.
  std::vector<PvdFrame> frames;
  if (!readPvd(folder.path("sandpile.pvd"), frames, error)) return std::nullopt;
  if (std::int64_t(frames.size()) < frameCount) {
    error = folder.path("sandpile.pvd") + ": lists " + std::to_string(frames.size()) + " frames, the checkpoint counts " +
            std::to_string(frameCount) + ": the file does not belong to this checkpoint";
    return std::nullopt;
  }
  for (const PvdFrame& f : frames)
    if (std::int64_t(folder.frames_.size()) < frameCount) folder.frames_.emplace_back(f.timeS, f.file);
  const long firstDropped = long(folder.frames_.size());
  for (const auto& e : fs::directory_iterator(fs::path(dir) / "frames", ec)) {
    const long index = frameIndexOf(e.path().filename().string());
    if (index >= firstDropped) fs::remove(e.path(), ec);
  }
  // Temporaries of an atomic write that a kill interrupted.
  for (const fs::path& d : {fs::path(dir), fs::path(dir) / "frames"})
    for (const auto& e : fs::directory_iterator(d, ec)) {
      const std::string name = e.path().filename().string();
      if (name.size() > 1 && name[0] == '.' && name.find(".tmp.") != std::string::npos) fs::remove(e.path(), ec);
    }
  folder.writePvd();
  return folder;
}

std::string RunFolder::path(const std::string& name) const { return (fs::path(dir_) / name).string(); }

void RunFolder::writeText(const std::string& name, const std::string& text) { writeFileAtomically(path(name), text); }

void RunFolder::writeScene(const nlohmann::json& scene) { writeText("scene.json", scene.dump(2) + "\n"); }

void RunFolder::writeRunInfo(const nlohmann::json& info) { writeText("run.json", info.dump(2) + "\n"); }

void RunFolder::appendEnergy(const EnergySample& sample) {
  if (!finiteSample(sample)) {
    ++skippedNonFinite_;
    return;
  }
  (pendingEnergy_ += energyCsvRow(sample)) += '\n';
  ++pendingRows_;
}

void RunFolder::flushEnergy() {
  const std::string energyPath = path("energy.csv");
  if (energyBytesOnDisk_ == 0) {  // the first flush: the header, atomically, then rows are appended
    const std::string header = std::string(energyCsvHeader()) + "\n";
    writeText("energy.csv", header);
    energyBytesOnDisk_ = std::int64_t(header.size());
  }
  if (pendingEnergy_.empty()) return;
  // One open, write and sync a frame: a kill leaves the rows up to some
  // byte, and resume keeps only what the checkpoint counts.
  const int fd = ::open(energyPath.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot append to " + energyPath + ": " + std::strerror(errno));
  size_t done = 0;
  while (done < pendingEnergy_.size()) {
    const ssize_t n = ::write(fd, pendingEnergy_.data() + done, pendingEnergy_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw std::runtime_error("cannot append to " + energyPath + ": " + why);
    }
    done += size_t(n);
  }
  if (::fdatasync(fd) != 0 || ::close(fd) != 0) throw std::runtime_error("cannot sync " + energyPath + ": " + std::strerror(errno));
  energyBytesOnDisk_ += std::int64_t(pendingEnergy_.size());
  energyRowsOnDisk_ += pendingRows_;
  pendingEnergy_.clear();
  pendingRows_ = 0;
  wrote("energy");
}

std::string RunFolder::writeFrame(const Snapshot& snapshot, const std::vector<std::array<double, 3>>& colors,
                                  const FrameOptions& options) {
  char name[64];
  if (options.partitions < 1) throw std::runtime_error("frame partitions must be at least 1");
  const bool partitioned = options.partitions > 1;
  std::snprintf(name, sizeof name, partitioned ? "frames/frame_%06zu.pvtu" : "frames/frame_%06zu.vtu", frames_.size());
  const std::string full = path(name);
  if (!finiteSnapshot(snapshot)) {
    ++skippedNonFinite_;
    return {};
  }
  std::string error;
  const bool ok = partitioned        ? writePartitionedFrame(full, snapshot, colors, options, error)
                  : options.perGrain ? writeGrainVtu(full, snapshot, colors, options, error)
                                     : writeSnapshotVtu(full, snapshot, colors, options, error);
  if (!ok) throw std::runtime_error(error);
  wrote("frame");
  frames_.emplace_back(snapshot.timeS, name);
  writePvd();
  wrote("pvd");
  return full;
}

void RunFolder::writePvd() {
  std::string xml =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (const auto& [time, file] : frames_)
    xml += "    <DataSet timestep=\"" + g17(time) + "\" group=\"\" part=\"0\" file=\"" + file + "\"/>\n";
  xml += "  </Collection>\n</VTKFile>\n";
  writeText("sandpile.pvd", xml);
}

void RunFolder::writeFinalGrains(const Snapshot& s) {
  const size_t n = s.grainId.size();
  if (s.grainPositionM.size() != n || s.grainLayer.size() != n || s.grainRegion.size() != n)
    throw std::runtime_error("cannot write " + path("final_grains.csv") + ": the snapshot's grain arrays differ in size");
  if (!finiteSnapshot(s)) {
    ++skippedNonFinite_;
    return;
  }
  std::string text = "grain_id,x,y,z,layer,region\n";
  text.reserve(text.size() + n * 80);
  for (size_t i = 0; i < n; ++i) {
    const Vec3d& p = s.grainPositionM[i];
    text += std::to_string(s.grainId[i]) + "," + g17(p.x) + "," + g17(p.y) + "," + g17(p.z) + "," +
            std::to_string(s.grainLayer[i]) + "," + std::to_string(s.grainRegion[i]) + "\n";
  }
  writeText("final_grains.csv", text);
}

void RunFolder::writeFunnelGeometry(const Scene& scene) {
  std::string error;
  if (!writeGeometryVtp(path("funnel.vtp"), funnelMesh(scene.funnel), floorQuad(scene.domain), error))
    throw std::runtime_error(error);
}

std::vector<std::array<double, 3>> layerColors(const Scene& scene) {
  std::vector<std::array<double, 3>> c;
  for (const Layer& l : scene.fill.layers) c.push_back(l.colorRgb);
  return c;
}

}  // namespace sp::io
