#include "ui/grain_data.h"

#include <algorithm>
#include <cmath>

#include <vtkDataArray.h>
#include <vtkDataSet.h>
#include <vtkFloatArray.h>
#include <vtkIntArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnsignedCharArray.h>

namespace sp::ui {
namespace {

struct Arrays {
  vtkSmartPointer<vtkPoints> points = vtkSmartPointer<vtkPoints>::New();
  vtkSmartPointer<vtkFloatArray> radius = vtkSmartPointer<vtkFloatArray>::New();
  vtkSmartPointer<vtkUnsignedCharArray> rgb = vtkSmartPointer<vtkUnsignedCharArray>::New();
  vtkSmartPointer<vtkFloatArray> speed = vtkSmartPointer<vtkFloatArray>::New();
  vtkSmartPointer<vtkIntArray> region = vtkSmartPointer<vtkIntArray>::New();
  vtkSmartPointer<vtkIntArray> layer = vtkSmartPointer<vtkIntArray>::New();

  explicit Arrays(vtkIdType n) {
    points->SetDataTypeToFloat();
    points->SetNumberOfPoints(n);
    radius->SetName("radius");
    radius->SetNumberOfValues(n);
    rgb->SetName("rgb");
    rgb->SetNumberOfComponents(3);
    rgb->SetNumberOfTuples(n);
    speed->SetName("speed");
    speed->SetNumberOfValues(n);
    region->SetName("region");
    region->SetNumberOfValues(n);
    layer->SetName("layer");
    layer->SetNumberOfValues(n);
  }
  void setColour(vtkIdType i, const std::array<double, 3>& c) {
    for (int k = 0; k < 3; ++k)
      rgb->SetTypedComponent(i, k, static_cast<unsigned char>(std::clamp(std::lround(c[size_t(k)] * 255.0), 0L, 255L)));
  }
  vtkSmartPointer<vtkPolyData> finish() {
    auto pd = vtkSmartPointer<vtkPolyData>::New();
    pd->SetPoints(points);
    pd->GetPointData()->AddArray(radius);
    pd->GetPointData()->AddArray(rgb);
    pd->GetPointData()->AddArray(speed);
    pd->GetPointData()->AddArray(region);
    pd->GetPointData()->AddArray(layer);
    return pd;
  }
};

std::array<double, 3> colourOf(const LayerColours& colours, int layer) {
  if (layer >= 0 && size_t(layer) < colours.size()) return colours[size_t(layer)];
  return {0.5, 0.5, 0.5};
}

Vec3d rotate(const Vec4d& q, const Vec3d& v) {
  // q = (x, y, z, w): v' = v + 2 w (u x v) + 2 u x (u x v)
  const Vec3d u(q.x, q.y, q.z);
  const Vec3d t = cross(u, v) * 2.0;
  return v + t * q.w + cross(u, t);
}

}  // namespace

vtkSmartPointer<vtkPolyData> grainsFromSnapshot(const Snapshot& s, const LayerColours& colours) {
  const vtkIdType n = vtkIdType(s.spherePositionM.size());
  Arrays a(n);
  for (vtkIdType i = 0; i < n; ++i) {
    const Vec3d& p = s.spherePositionM[size_t(i)];
    a.points->SetPoint(i, p.x, p.y, p.z);
    a.radius->SetValue(i, float(s.sphereRadiusM[size_t(i)]));
    const int g = s.sphereGrain[size_t(i)];
    const int layer = g >= 0 && size_t(g) < s.grainLayer.size() ? s.grainLayer[size_t(g)] : -1;
    a.setColour(i, colourOf(colours, layer));
    a.layer->SetValue(i, layer);
    const Vec3d v = i < vtkIdType(s.sphereVelocityMps.size()) ? s.sphereVelocityMps[size_t(i)] : Vec3d(0, 0, 0);
    a.speed->SetValue(i, float(length(v)));
    a.region->SetValue(i, g >= 0 && size_t(g) < s.grainRegion.size() ? s.grainRegion[size_t(g)] : 0);
  }
  return a.finish();
}

vtkSmartPointer<vtkPolyData> grainsFromInit(const std::vector<GrainInit>& grains, const LayerColours& colours) {
  // Queued grains (fill.mode continuous) are not there at t = 0.
  vtkIdType n = 0;
  for (const GrainInit& g : grains)
    if (!g.queued) n += vtkIdType(g.clump.childOffsetsM.size());
  Arrays a(n);
  vtkIdType i = 0;
  for (const GrainInit& g : grains) {
    if (g.queued) continue;
    const auto c = colourOf(colours, g.layer);
    for (const Vec3d& o : g.clump.childOffsetsM) {
      const Vec3d p = g.positionM + rotate(g.orientation, o);
      a.points->SetPoint(i, p.x, p.y, p.z);
      a.radius->SetValue(i, float(g.clump.sphereRadiusM));
      a.setColour(i, c);
      a.layer->SetValue(i, g.layer);
      a.speed->SetValue(i, float(length(g.velocityMps)));
      a.region->SetValue(i, g.region);
      ++i;
    }
  }
  return a.finish();
}

vtkSmartPointer<vtkPolyData> grainsFromRunFrame(vtkDataSet* frame) {
  const vtkIdType n = frame ? frame->GetNumberOfPoints() : 0;
  Arrays a(n);
  if (n == 0) return a.finish();
  vtkPointData* pd = frame->GetPointData();
  vtkDataArray* radius = pd->GetArray("radius");
  vtkDataArray* color = pd->GetArray("color");
  vtkDataArray* speed = pd->GetArray("speed");
  vtkDataArray* region = pd->GetArray("region");
  vtkDataArray* layer = pd->GetArray("layer");
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    frame->GetPoint(i, p);
    a.points->SetPoint(i, p);
    a.radius->SetValue(i, radius ? float(radius->GetComponent(i, 0)) : 125e-6f);
    if (color && color->GetNumberOfComponents() >= 3) {
      for (int k = 0; k < 3; ++k) a.rgb->SetTypedComponent(i, k, static_cast<unsigned char>(color->GetComponent(i, k)));
    } else {
      a.setColour(i, {0.5, 0.5, 0.5});
    }
    a.speed->SetValue(i, speed ? float(speed->GetComponent(i, 0)) : 0.f);
    a.region->SetValue(i, region ? int(region->GetComponent(i, 0)) : 0);
    a.layer->SetValue(i, layer ? int(layer->GetComponent(i, 0)) : 0);
  }
  return a.finish();
}

std::vector<int> spheresPerLayer(vtkPolyData* grains) {
  std::vector<int> counts;
  if (!grains) return counts;
  vtkDataArray* layer = grains->GetPointData()->GetArray("layer");
  if (!layer) return counts;
  for (vtkIdType i = 0; i < layer->GetNumberOfTuples(); ++i) {
    const int l = int(layer->GetComponent(i, 0));
    if (l < 0) continue;
    if (size_t(l) >= counts.size()) counts.resize(size_t(l) + 1, 0);
    ++counts[size_t(l)];
  }
  return counts;
}

}  // namespace sp::ui
