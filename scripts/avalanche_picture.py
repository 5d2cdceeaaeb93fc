# One avalanche of a run, as its frames show it: the pile of the frame before
# the event in its layer colours, and beside it the same grains coloured by
# how far each moved by the frame after it (matched by grain_id; a grain that
# left over the plate's rim gets the top of the scale).
# Usage: bash scripts/pvbatch.sh scripts/avalanche_picture.py RUN_DIR BEFORE.vtu AFTER.vtu OUT.png
#   (BEFORE and AFTER relative to RUN_DIR, e.g. frames/frame_000893.vtu:
#   report.json's mass_loss events name them as frame_before, frame_after)
import sys

import numpy as np
from paraview import servermanager
from paraview.simple import (ColorBy, CreateRenderView, GetColorTransferFunction, GetScalarBar, Glyph, PVTrivialProducer,
                             Render, SaveScreenshot, Show, XMLUnstructuredGridReader)
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

run, before_name, after_name, out = sys.argv[1:5]


def read(name):
    reader = XMLUnstructuredGridReader(FileName=[run + "/" + name])
    reader.UpdatePipeline()
    return servermanager.Fetch(reader)


before, after = read(before_name), read(after_name)


def centres(grid):
    ids = vtk_to_numpy(grid.GetPointData().GetArray("grain_id"))
    pts = vtk_to_numpy(grid.GetPoints().GetData())
    out = {}
    for g in np.unique(ids):
        out[int(g)] = pts[ids == g].mean(axis=0)
    return ids, out


ids_b, cb = centres(before)
_, ca = centres(after)
top = 1.0  # mm: the top of the colour scale, about two grain sizes
moved = np.array([min(np.linalg.norm(ca[int(g)] - cb[int(g)]) * 1e3, top) if int(g) in ca else top for g in ids_b])
arr = numpy_to_vtk(moved, deep=True)
arr.SetName("displacement_mm")
coloured = before.NewInstance()
coloured.DeepCopy(before)
coloured.GetPointData().AddArray(arr)

view = CreateRenderView()
view.ViewSize = [1400, 700]
view.UseColorPaletteForBackground = 0
view.Background = [1, 1, 1]
view.OrientationAxesVisibility = 0
for grid, shift, colour in ((before, -5e-3, "color"), (coloured, 5e-3, "displacement_mm")):
    src = PVTrivialProducer()
    src.GetClientSideObject().SetOutput(grid)
    glyph = Glyph(Input=src, GlyphType="Sphere")
    glyph.ScaleArray = ["POINTS", "radius"]
    glyph.ScaleFactor = 2.0
    glyph.GlyphMode = "All Points"
    display = Show(glyph, view)
    display.Position = [shift, 0, 0]
    if colour == "color":
        ColorBy(display, ("POINTS", "color"))
        display.MapScalars = 0
    else:
        ColorBy(display, ("POINTS", "displacement_mm"))
        lut = GetColorTransferFunction("displacement_mm")
        lut.ApplyPreset("Viridis (matplotlib)", True)
        lut.RescaleTransferFunction(0.0, top)
        display.SetScalarBarVisibility(view, True)
        bar = GetScalarBar(lut, view)
        bar.Title = "moved by the next frame (mm; left the plate: 1)"
        bar.ComponentTitle = ""
        bar.TitleColor = bar.LabelColor = [0, 0, 0]
# From above and a little to the side: the whole flank in view.
view.CameraPosition = [0, -0.008, 0.03]
view.CameraFocalPoint = [0, 0, 0.0012]
view.CameraViewUp = [0, 1, 0]
view.CameraParallelProjection = 0
Render(view)
SaveScreenshot(out, view, ImageResolution=[1400, 700])
grains = {int(g): m for g, m in zip(ids_b, moved)}
print("wrote", out + ":", sum(1 for m in grains.values() if m > 0.3), "grains moved more than 0.3 mm,",
      sum(1 for g in grains if g not in ca), "left the plate")
