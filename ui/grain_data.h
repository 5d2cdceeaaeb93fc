#pragma once
// Grain point sets for the viewport: one point per sphere with the arrays
// `radius` (float, m), `rgb` (unsigned char x3, the layer colour), `speed`
// (float, m/s), `region` (int: 0 funnel, 1 stream, 2 pile) and `layer` (int).
#include <array>
#include <vector>

#include <vtkSmartPointer.h>

#include "solver/backend.h"
#include "solver/fill.h"

class vtkPolyData;
class vtkDataSet;

namespace sp::ui {

using LayerColours = std::vector<std::array<double, 3>>;

vtkSmartPointer<vtkPolyData> grainsFromSnapshot(const Snapshot& s, const LayerColours& colours);
/// The initial grains of a scene (children placed from each grain's orientation).
vtkSmartPointer<vtkPolyData> grainsFromInit(const std::vector<GrainInit>& grains, const LayerColours& colours);
/// A frame read back from a run folder (the point arrays of io/vtk_output: radius, color, speed, region, layer).
vtkSmartPointer<vtkPolyData> grainsFromRunFrame(vtkDataSet* frame);

/// Grains per layer in a grain point set (counting spheres / spheres per grain is not needed: counts spheres).
std::vector<int> spheresPerLayer(vtkPolyData* grains);

}  // namespace sp::ui
