#include "io/vtk_output.h"

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "io/atomic_file.h"
#include "io/vtk_xml_common.h"

namespace sp::io {

using detail::namedArray;

bool writeSnapshotVtu(const std::string& path, const Snapshot& s, const std::vector<std::array<double, 3>>& colors,
                      const FrameOptions& options, std::string& error) {
  const size_t n = s.spherePositionM.size();
  const size_t grains = s.grainId.size();
  const bool sizesOk = s.sphereVelocityMps.size() == n && s.sphereRadiusM.size() == n && s.sphereGrain.size() == n &&
                       s.grainLayer.size() == grains && s.grainRegion.size() == grains &&
                       s.grainAngularVelocityRadps.size() == grains &&
                       (!options.force || s.sphereForceN.size() == n) &&
                       (!options.orientation || s.grainOrientation.size() == grains);
  if (!sizesOk) {
    error = "cannot write " + path + ": the snapshot's arrays have inconsistent sizes";
    return false;
  }
  for (int g : s.sphereGrain) {
    if (g < 0 || size_t(g) >= grains) {
      error = "cannot write " + path + ": a sphere refers to grain index " + std::to_string(g) + " of " +
              std::to_string(grains);
      return false;
    }
  }
  const vtkIdType np = vtkIdType(n);
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(np);
  auto grainId = namedArray<vtkIntArray>("grain_id", 1, np);
  auto layer = namedArray<vtkIntArray>("layer", 1, np);
  auto color = namedArray<vtkUnsignedCharArray>("color", 3, np);
  auto radius = namedArray<vtkDoubleArray>("radius", 1, np);
  auto velocity = namedArray<vtkDoubleArray>("velocity", 3, np);
  auto omega = namedArray<vtkDoubleArray>("angular_velocity", 3, np);
  auto speed = namedArray<vtkDoubleArray>("speed", 1, np);
  auto region = namedArray<vtkIntArray>("region", 1, np);
  for (vtkIdType i = 0; i < np; ++i) {
    const Vec3d& p = s.spherePositionM[size_t(i)];
    const Vec3d& v = s.sphereVelocityMps[size_t(i)];
    const size_t g = size_t(s.sphereGrain[size_t(i)]);
    const int l = s.grainLayer[g];
    const std::array<double, 3> rgb =
        l >= 0 && size_t(l) < colors.size() ? colors[size_t(l)] : std::array<double, 3>{0.5, 0.5, 0.5};
    const Vec3d& w = s.grainAngularVelocityRadps[g];
    points->SetPoint(i, p.x, p.y, p.z);
    grainId->SetValue(i, s.grainId[g]);
    layer->SetValue(i, l);
    for (int c = 0; c < 3; ++c)
      color->SetComponent(i, c, std::clamp(std::lround(rgb[size_t(c)] * 255.0), 0L, 255L));
    radius->SetValue(i, s.sphereRadiusM[size_t(i)]);
    velocity->SetTuple3(i, v.x, v.y, v.z);
    omega->SetTuple3(i, w.x, w.y, w.z);
    speed->SetValue(i, length(v));
    region->SetValue(i, s.grainRegion[g]);
  }
  vtkNew<vtkUnstructuredGrid> grid;
  grid->SetPoints(points);
  vtkNew<vtkCellArray> cells;
  cells->AllocateExact(np, np);
  for (vtkIdType i = 0; i < np; ++i) cells->InsertNextCell(1, &i);
  grid->SetCells(VTK_VERTEX, cells);
  vtkPointData* pd = grid->GetPointData();
  for (vtkDataArray* a : {static_cast<vtkDataArray*>(grainId), static_cast<vtkDataArray*>(layer),
                          static_cast<vtkDataArray*>(color), static_cast<vtkDataArray*>(radius),
                          static_cast<vtkDataArray*>(velocity), static_cast<vtkDataArray*>(omega),
                          static_cast<vtkDataArray*>(speed), static_cast<vtkDataArray*>(region)})
    pd->AddArray(a);
  pd->SetActiveScalars("color");
  pd->SetActiveVectors("velocity");
  if (options.force) {
    auto force = namedArray<vtkDoubleArray>("force", 3, np);
    for (vtkIdType i = 0; i < np; ++i) {
      const Vec3d& f = s.sphereForceN[size_t(i)];
      force->SetTuple3(i, f.x, f.y, f.z);
    }
    pd->AddArray(force);
  }
  if (options.orientation) {
    auto q = namedArray<vtkDoubleArray>("orientation", 4, np);
    const char* names[4] = {"x", "y", "z", "w"};
    for (int c = 0; c < 4; ++c) q->SetComponentName(c, names[c]);
    for (vtkIdType i = 0; i < np; ++i) {
      const Vec4d& o = s.grainOrientation[size_t(s.sphereGrain[size_t(i)])];
      q->SetTuple4(i, o.x, o.y, o.z, o.w);
    }
    pd->AddArray(q);
  }
  auto time = namedArray<vtkDoubleArray>("TIME", 1, 1);
  time->SetValue(0, s.timeS);
  auto step = namedArray<vtkTypeInt64Array>("STEP", 1, 1);
  step->SetValue(0, s.step);
  grid->GetFieldData()->AddArray(time);
  grid->GetFieldData()->AddArray(step);

  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  writer->SetInputData(grid);
  return detail::writeVtkXmlAtomically(writer.Get(), path, error);
}

bool writeGeometryVtp(const std::string& path, const TriangleMesh& funnel,
                      const std::array<std::array<double, 3>, 4>& floor, std::string& error) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  for (const auto& p : funnel.points) points->InsertNextPoint(p[0], p[1], p[2]);
  const vtkIdType floorBase = points->GetNumberOfPoints();
  for (const auto& p : floor) points->InsertNextPoint(p[0], p[1], p[2]);
  vtkNew<vtkCellArray> polys;
  vtkNew<vtkIntArray> part;
  part->SetName("part");
  for (size_t t = 0; t < funnel.triangles.size(); ++t) {
    const vtkIdType ids[3] = {funnel.triangles[t][0], funnel.triangles[t][1], funnel.triangles[t][2]};
    polys->InsertNextCell(3, ids);
    part->InsertNextValue(t < funnel.part.size() ? funnel.part[t] : 0);
  }
  const vtkIdType quad[4] = {floorBase, floorBase + 1, floorBase + 2, floorBase + 3};
  polys->InsertNextCell(4, quad);
  part->InsertNextValue(1);
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetPolys(polys);
  poly->GetCellData()->AddArray(part);
  poly->GetCellData()->SetActiveScalars("part");
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetInputData(poly);
  return detail::writeVtkXmlAtomically(writer.Get(), path, error);
}

}  // namespace sp::io
