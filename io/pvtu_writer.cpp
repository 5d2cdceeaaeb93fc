#include "io/pvtu_writer.h"

#include <vtkCellArray.h>
#include <vtkFieldData.h>
#include <vtkFloatArray.h>
#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkShortArray.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <regex>

#include "io/atomic_file.h"
#include "io/vtk_output.h"
#include "io/vtk_xml_common.h"

namespace fs = std::filesystem;

namespace sp::io {

namespace {

// The settings of every VTK XML file of ours (io/vtk_xml_common.h).
bool writeGridAtomically(vtkUnstructuredGrid* grid, const std::string& path, std::string& error) {
  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  writer->SetInputData(grid);
  return detail::writeVtkXmlAtomically(writer.Get(), path, error);
}

using detail::namedArray;

/// Rotation matrix of the unit quaternion (x, y, z, w) (normalised here).
std::array<std::array<double, 3>, 3> rotation(const Vec4d& q0) {
  const double n = std::sqrt(q0.x * q0.x + q0.y * q0.y + q0.z * q0.z + q0.w * q0.w);
  const double x = n > 0 ? q0.x / n : 0, y = n > 0 ? q0.y / n : 0, z = n > 0 ? q0.z / n : 0, w = n > 0 ? q0.w / n : 1;
  return {{{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
           {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
           {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}}};
}

std::string readHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string text, line;
  while (std::getline(in, line)) {
    if (line.find("<AppendedData") != std::string::npos) break;
    text += line;
    text += '\n';
  }
  return text;
}

std::string attribute(const std::string& tag, const std::string& name) {
  const std::regex re("\\b" + name + "=\"([^\"]*)\"");
  std::smatch m;
  return std::regex_search(tag, m, re) ? m[1].str() : std::string();
}

/// <PDataArray .../> lines for the DataArray tags of `section` (type, Name,
/// NumberOfComponents, ComponentName*).
std::string pDataArrays(const std::string& section, const std::string& indent) {
  std::string out;
  const std::regex tagRe("<DataArray\\b[^>]*>");
  const std::regex compRe("\\b(ComponentName\\d+)=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(section.begin(), section.end(), tagRe); it != std::sregex_iterator(); ++it) {
    const std::string tag = it->str();
    out += indent + "<PDataArray type=\"" + attribute(tag, "type") + "\" Name=\"" + attribute(tag, "Name") + "\"";
    const std::string nc = attribute(tag, "NumberOfComponents");
    if (!nc.empty()) out += " NumberOfComponents=\"" + nc + "\"";
    for (auto c = std::sregex_iterator(tag.begin(), tag.end(), compRe); c != std::sregex_iterator(); ++c)
      ((((out += ' ') += (*c)[1].str()) += "=\"") += (*c)[2].str()) += '"';
    out += "/>\n";
  }
  return out;
}

std::string between(const std::string& text, const std::string& open, const std::string& close, std::string* tag) {
  const size_t a = text.find(open);
  if (a == std::string::npos) return {};
  const size_t tagEnd = text.find('>', a);
  const size_t b = text.find(close, tagEnd);
  if (tagEnd == std::string::npos || b == std::string::npos) return {};
  if (tag) *tag = text.substr(a, tagEnd + 1 - a);
  return text.substr(tagEnd + 1, b - tagEnd - 1);
}

/// The .pvtu text for pieces whose layout is that of `firstPiece` (a written
/// .vtu), sources relative to the .pvtu's folder.
bool pvtuText(const std::string& firstPiece, const std::vector<std::string>& sources, std::string& xml,
              std::string& error) {
  const std::string header = readHeader(firstPiece);
  std::string pointDataTag;
  const size_t fileAt = header.find("<VTKFile");
  const size_t fileEnd = fileAt == std::string::npos ? fileAt : header.find('>', fileAt);
  const std::string vtkFileTag =
      fileEnd == std::string::npos ? std::string() : header.substr(fileAt, fileEnd + 1 - fileAt);
  const std::string pointData = between(header, "<PointData", "</PointData>", &pointDataTag);
  const std::string points = between(header, "<Points", "</Points>", nullptr);
  if (vtkFileTag.empty() || points.empty()) {
    error = "cannot read the layout of " + firstPiece;
    return false;
  }
  const std::string version = attribute(vtkFileTag, "version");
  const std::string headerType = attribute(vtkFileTag, "header_type");
  xml = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"" +
        (version.empty() ? std::string("1.0") : version) + "\" byte_order=\"" + attribute(vtkFileTag, "byte_order") +
        "\"" + (headerType.empty() ? "" : " header_type=\"" + headerType + "\"") +
        ">\n  <PUnstructuredGrid GhostLevel=\"0\">\n    <PPointData";
  for (const char* role : {"Scalars", "Vectors", "Normals", "Tensors", "TCoords"}) {
    const std::string v = pointDataTag.empty() ? std::string() : attribute(pointDataTag, role);
    if (!v.empty()) xml += std::string(" ") + role + "=\"" + v + "\"";
  }
  xml += ">\n" + pDataArrays(pointData, "      ") + "    </PPointData>\n    <PPoints>\n" +
         pDataArrays(points, "      ") + "    </PPoints>\n";
  for (const std::string& s : sources) xml += "    <Piece Source=\"" + s + "\"/>\n";
  xml += "  </PUnstructuredGrid>\n</VTKFile>\n";
  return true;
}

}  // namespace

namespace {

/// Largest |component| of any sphere's offset from its grain centre in the
/// body frame (the same in every frame up to round-off).
double maxBodyOffset(const Snapshot& s) {
  double m = 0;
  const size_t grains = s.grainId.size();
  for (size_t i = 0; i < s.spherePositionM.size() && i < s.sphereGrain.size(); ++i) {
    const int g = s.sphereGrain[i];
    if (g < 0 || size_t(g) >= grains || size_t(g) >= s.grainPositionM.size()) continue;
    const Vec3d d = s.spherePositionM[i] - s.grainPositionM[size_t(g)];
    // |R^T d| components are bounded by |d|.
    m = std::max(m, length(d));
  }
  return m;
}

/// The metres per Int16 unit of child_offsets for offsets up to maxOffset.
double offsetScale(double maxOffset) { return maxOffset > 0 ? maxOffset / 32000.0 : 1e-9; }

bool writeGrainVtuScaled(const std::string& path, const Snapshot& s, const std::vector<std::array<double, 3>>& colors,
                         const FrameOptions& options, double scale, std::string& error) {
  const size_t n = s.spherePositionM.size();
  const size_t grains = s.grainId.size();
  const bool sizesOk = s.sphereRadiusM.size() == n && s.sphereGrain.size() == n && s.grainLayer.size() == grains &&
                       s.grainRegion.size() == grains && s.grainPositionM.size() == grains &&
                       s.grainAngularVelocityRadps.size() == grains && s.grainOrientation.size() == grains &&
                       (s.grainVelocityMps.size() == grains || s.sphereVelocityMps.size() == n) &&
                       (!options.force || s.sphereForceN.size() == n);
  if (!sizesOk) {
    error = "cannot write " + path + ": the snapshot's arrays have inconsistent sizes";
    return false;
  }
  // The spheres of every grain, in snapshot order.
  std::vector<std::vector<size_t>> children(grains);
  for (size_t i = 0; i < n; ++i) {
    const int g = s.sphereGrain[i];
    if (g < 0 || size_t(g) >= grains) {
      error = "cannot write " + path + ": a sphere refers to grain index " + std::to_string(g) + " of " +
              std::to_string(grains);
      return false;
    }
    children[size_t(g)].push_back(i);
  }
  size_t maxChildren = 1;
  for (const auto& c : children) maxChildren = std::max(maxChildren, c.size());

  const vtkIdType ng = vtkIdType(grains);
  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(ng);
  auto grainId = namedArray<vtkIntArray>("grain_id", 1, ng);
  auto layer = namedArray<vtkIntArray>("layer", 1, ng);
  auto color = namedArray<vtkUnsignedCharArray>("color", 3, ng);
  auto region = namedArray<vtkIntArray>("region", 1, ng);
  auto radius = namedArray<vtkFloatArray>("radius", 1, ng);
  auto velocity = namedArray<vtkFloatArray>("velocity", 3, ng);
  auto omega = namedArray<vtkFloatArray>("angular_velocity", 3, ng);
  auto orientation = namedArray<vtkFloatArray>("orientation", 4, ng);
  auto childCount = namedArray<vtkUnsignedCharArray>("child_count", 1, ng);
  // Int16 in units of CHILD_OFFSET_SCALE (field data, metres): the offsets are
  // shape data, constant in time, and half of a Float32 frame otherwise.
  auto offsets = namedArray<vtkShortArray>("child_offsets", int(3 * maxChildren), ng);
  const char* qNames[4] = {"x", "y", "z", "w"};
  for (int c = 0; c < 4; ++c) orientation->SetComponentName(c, qNames[c]);
  vtkNew<vtkFloatArray> force;
  if (options.force) {
    force->SetName("force");
    force->SetNumberOfComponents(3);
    force->SetNumberOfTuples(ng);
  }
  for (vtkIdType gi = 0; gi < ng; ++gi) {
    const size_t g = size_t(gi);
    const Vec3d& c = s.grainPositionM[g];
    points->SetPoint(gi, c.x, c.y, c.z);
    grainId->SetValue(gi, s.grainId[g]);
    const int l = s.grainLayer[g];
    layer->SetValue(gi, l);
    const std::array<double, 3> rgb =
        l >= 0 && size_t(l) < colors.size() ? colors[size_t(l)] : std::array<double, 3>{0.5, 0.5, 0.5};
    for (int k = 0; k < 3; ++k)
      color->SetComponent(gi, k, double(std::clamp(std::lround(rgb[size_t(k)] * 255.0), 0L, 255L)));
    region->SetValue(gi, s.grainRegion[g]);
    const std::vector<size_t>& ch = children[g];
    radius->SetValue(gi, ch.empty() ? 0.0f : float(s.sphereRadiusM[ch[0]]));
    Vec3d v{0, 0, 0};
    if (s.grainVelocityMps.size() == grains) {
      v = s.grainVelocityMps[g];
    } else if (!ch.empty()) {
      for (size_t i : ch) v = v + s.sphereVelocityMps[i];
      v = v * (1.0 / double(ch.size()));
    }
    velocity->SetTuple3(gi, v.x, v.y, v.z);
    const Vec3d& w = s.grainAngularVelocityRadps[g];
    omega->SetTuple3(gi, w.x, w.y, w.z);
    const Vec4d& q = s.grainOrientation[g];
    orientation->SetTuple4(gi, q.x, q.y, q.z, q.w);
    childCount->SetValue(gi, static_cast<unsigned char>(std::min<size_t>(ch.size(), 255)));
    const auto r = rotation(q);
    for (size_t k = 0; k < maxChildren; ++k) {
      double body[3] = {0, 0, 0};
      if (!ch.empty()) {
        const Vec3d& p = s.spherePositionM[ch[k < ch.size() ? k : 0]];
        const double d[3] = {p.x - c.x, p.y - c.y, p.z - c.z};
        for (int a = 0; a < 3; ++a) body[a] = r[0][size_t(a)] * d[0] + r[1][size_t(a)] * d[1] + r[2][size_t(a)] * d[2];
      }
      for (int a = 0; a < 3; ++a)
        offsets->SetComponent(gi, int(3 * k) + a, double(std::clamp(std::lround(body[a] / scale), -32767L, 32767L)));
    }
    if (options.force) {
      Vec3d f{0, 0, 0};
      for (size_t i : ch) f = f + s.sphereForceN[i];
      force->SetTuple3(gi, f.x, f.y, f.z);
    }
  }
  vtkNew<vtkUnstructuredGrid> grid;
  grid->SetPoints(points);
  vtkNew<vtkCellArray> cells;
  cells->AllocateExact(ng, ng);
  for (vtkIdType i = 0; i < ng; ++i) cells->InsertNextCell(1, &i);
  grid->SetCells(VTK_VERTEX, cells);
  vtkPointData* pd = grid->GetPointData();
  for (vtkDataArray* a : {static_cast<vtkDataArray*>(grainId), static_cast<vtkDataArray*>(layer),
                          static_cast<vtkDataArray*>(color), static_cast<vtkDataArray*>(region),
                          static_cast<vtkDataArray*>(radius), static_cast<vtkDataArray*>(velocity),
                          static_cast<vtkDataArray*>(omega), static_cast<vtkDataArray*>(orientation),
                          static_cast<vtkDataArray*>(childCount), static_cast<vtkDataArray*>(offsets)})
    pd->AddArray(a);
  if (options.force) pd->AddArray(force);
  pd->SetActiveScalars("color");
  pd->SetActiveVectors("velocity");
  auto time = namedArray<vtkDoubleArray>("TIME", 1, 1);
  time->SetValue(0, s.timeS);
  auto step = namedArray<vtkTypeInt64Array>("STEP", 1, 1);
  step->SetValue(0, s.step);
  auto spheres = namedArray<vtkTypeInt64Array>("SPHERES", 1, 1);
  spheres->SetValue(0, vtkTypeInt64(n));
  grid->GetFieldData()->AddArray(time);
  grid->GetFieldData()->AddArray(step);
  auto offsetUnit = namedArray<vtkDoubleArray>("CHILD_OFFSET_SCALE", 1, 1);
  offsetUnit->SetValue(0, scale);
  grid->GetFieldData()->AddArray(spheres);
  grid->GetFieldData()->AddArray(offsetUnit);
  return writeGridAtomically(grid, path, error);
}

}  // namespace

bool writeGrainVtu(const std::string& path, const Snapshot& s, const std::vector<std::array<double, 3>>& colors,
                   const FrameOptions& options, std::string& error) {
  return writeGrainVtuScaled(path, s, colors, options, offsetScale(maxBodyOffset(s)), error);
}

std::vector<int> partitionGrains(const Snapshot& s, int parts) {
  const size_t grains = s.grainId.size();
  std::vector<int> piece(grains, 0);
  if (parts <= 1 || grains == 0) return piece;
  // Longest axis of the spheres' bounding box (grain centres if no spheres).
  const std::vector<Vec3d>& pts = s.spherePositionM.empty() ? s.grainPositionM : s.spherePositionM;
  double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (const Vec3d& p : pts) {
    const double c[3] = {p.x, p.y, p.z};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
  }
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
  // Grain centres: grainPositionM, else the mean of the grain's spheres.
  std::vector<double> key(grains, 0.0);
  std::vector<size_t> weight(grains, 0);
  for (size_t i = 0; i < s.sphereGrain.size(); ++i) {
    const int g = s.sphereGrain[i];
    if (g >= 0 && size_t(g) < grains) ++weight[size_t(g)];
  }
  const auto coord = [axis](const Vec3d& p) { return axis == 0 ? p.x : axis == 1 ? p.y : p.z; };
  if (s.grainPositionM.size() == grains) {
    for (size_t g = 0; g < grains; ++g) key[g] = coord(s.grainPositionM[g]);
  } else {
    for (size_t i = 0; i < s.sphereGrain.size() && i < s.spherePositionM.size(); ++i) {
      const int g = s.sphereGrain[i];
      if (g >= 0 && size_t(g) < grains) key[size_t(g)] += coord(s.spherePositionM[i]) / double(weight[size_t(g)]);
    }
  }
  std::vector<size_t> order(grains);
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&key](size_t a, size_t b) { return key[a] < key[b]; });
  size_t total = 0;
  for (size_t w : weight) total += std::max<size_t>(w, 1);
  size_t before = 0;
  for (size_t g : order) {
    const size_t w = std::max<size_t>(weight[g], 1);
    // The piece holding this grain's middle sphere.
    const size_t mid = before + w / 2;
    piece[g] = std::min(parts - 1, int(mid * size_t(parts) / total));
    before += w;
  }
  return piece;
}

Snapshot selectPiece(const Snapshot& s, const std::vector<int>& piece, int k) {
  Snapshot out;
  out.timeS = s.timeS;
  out.step = s.step;
  const size_t grains = s.grainId.size();
  std::vector<int> index(grains, -1);
  const auto take = [](auto& dst, const auto& src, size_t i, size_t size) {
    if (src.size() == size) dst.push_back(src[i]);
  };
  for (size_t g = 0; g < grains; ++g) {
    if (g >= piece.size() || piece[g] != k) continue;
    index[g] = int(out.grainId.size());
    take(out.grainId, s.grainId, g, grains);
    take(out.grainLayer, s.grainLayer, g, grains);
    take(out.grainRegion, s.grainRegion, g, grains);
    take(out.grainPositionM, s.grainPositionM, g, grains);
    take(out.grainVelocityMps, s.grainVelocityMps, g, grains);
    take(out.grainAngularVelocityRadps, s.grainAngularVelocityRadps, g, grains);
    take(out.grainOrientation, s.grainOrientation, g, grains);
  }
  const size_t n = s.spherePositionM.size();
  for (size_t i = 0; i < n && i < s.sphereGrain.size(); ++i) {
    const int g = s.sphereGrain[i];
    if (g < 0 || size_t(g) >= grains || index[size_t(g)] < 0) continue;
    out.spherePositionM.push_back(s.spherePositionM[i]);
    take(out.sphereVelocityMps, s.sphereVelocityMps, i, n);
    take(out.sphereRadiusM, s.sphereRadiusM, i, n);
    take(out.sphereForceN, s.sphereForceN, i, n);
    out.sphereGrain.push_back(index[size_t(g)]);
  }
  return out;
}

bool writePartitionedFrame(const std::string& pvtuPath, const Snapshot& s,
                           const std::vector<std::array<double, 3>>& colors, const FrameOptions& options,
                           std::string& error) {
  const int parts = std::max(1, options.partitions);
  const fs::path pvtu(pvtuPath);
  const std::string stem = pvtu.stem().string();
  const std::vector<int> piece = partitionGrains(s, parts);
  // One offset unit for all pieces: a serial reader keeps one piece's field data.
  const double scale = offsetScale(maxBodyOffset(s));
  std::vector<std::string> sources;
  for (int k = 0; k < parts; ++k) {
    const std::string source = stem + "_" + std::to_string(k) + ".vtu";
    const std::string path = (pvtu.parent_path() / source).string();
    const Snapshot sub = selectPiece(s, piece, k);
    const bool ok = options.perGrain ? writeGrainVtuScaled(path, sub, colors, options, scale, error)
                                     : writeSnapshotVtu(path, sub, colors, options, error);
    if (!ok) return false;
    sources.push_back(source);
  }
  std::string xml;
  if (!pvtuText((pvtu.parent_path() / sources.front()).string(), sources, xml, error)) return false;
  return writeFileAtomically(pvtuPath, xml, error);
}

}  // namespace sp::io
