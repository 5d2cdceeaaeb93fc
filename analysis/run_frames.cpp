#include "analysis/run_frames.h"

#include <vtkDataArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>

#include <algorithm>
#include <unordered_map>

#include "analysis/stats.h"
#include "io/run_reader.h"

namespace sp::analysis {

namespace fs = std::filesystem;

FrameGrains readFrameGrains(const fs::path& vtu, double time) {
  std::string error;
  const vtkSmartPointer<vtkUnstructuredGrid> grid = io::readVtuFrame(vtu.string(), error);
  if (!grid) throw AnalysisError(error);  // "PATH: problem"
  FrameGrains g;
  g.time = time;
  const vtkIdType n = grid->GetNumberOfPoints();
  if (n == 0) return g;
  vtkPointData* pd = grid->GetPointData();
  vtkDataArray* ids = pd->GetArray("grain_id");
  vtkDataArray* region = pd->GetArray("region");
  if (!ids || !region)
    throw AnalysisError(vtu.string() + ": the point array '" + (ids ? "region" : "grain_id") + "' is missing");
  // one point per sphere (or per grain): the grain centre is the mean of its points
  std::unordered_map<long long, std::size_t> at;
  std::vector<double> count;
  for (vtkIdType p = 0; p < n; ++p) {
    const auto id = static_cast<long long>(ids->GetTuple1(p));
    double x[3];
    grid->GetPoint(p, x);
    const auto [it, fresh] = at.emplace(id, g.id.size());
    if (fresh) {
      g.id.push_back(id);
      g.x.push_back(0);
      g.y.push_back(0);
      g.z.push_back(0);
      g.region.push_back(static_cast<int>(region->GetTuple1(p)));
      count.push_back(0);
    }
    const std::size_t i = it->second;
    g.x[i] += x[0];
    g.y[i] += x[1];
    g.z[i] += x[2];
    count[i] += 1;
  }
  for (std::size_t i = 0; i < g.id.size(); ++i) {
    g.x[i] /= count[i];
    g.y[i] /= count[i];
    g.z[i] /= count[i];
  }
  return g;
}

FlankCheck checkFlankOfRunFolder(const fs::path& runDir, std::span<const Avalanche> events, double pourStart,
                                 double pourEnd, const FlankOptions& opt) {
  const fs::path pvd = runDir / "sandpile.pvd";
  std::vector<io::PvdFrame> list;
  std::string error;
  if (!io::readPvd(pvd.string(), list, error)) throw AnalysisError(error);
  if (list.size() < 2) throw AnalysisError("flank check: " + pvd.string() + " lists " + std::to_string(list.size()) + " frames, need at least 2");
  for (const io::PvdFrame& f : list)
    if (fs::path(f.file).extension() != ".vtu")
      throw AnalysisError("flank check: frame " + f.file + " is not a single .vtu (partitioned frames are not read)");
  std::vector<FlankFrame> frames;
  std::vector<FlankInterval> intervals;
  FrameGrains prev;
  for (std::size_t i = 0; i < list.size(); ++i) {
    FrameGrains g = readFrameGrains(runDir / list[i].file, list[i].timeS);
    frames.push_back(measureFlankFrame(g, opt));
    if (i > 0) intervals.push_back(compareFlankFrames(prev, frames[i - 1], g, frames[i], opt));
    prev = std::move(g);
  }
  return classifyFlank(std::move(frames), std::move(intervals), events, pourStart, pourEnd, opt);
}

}  // namespace sp::analysis
