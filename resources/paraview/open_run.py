"""Open a Sandpile run folder in ParaView (docs/paraview.md).

Batch (screenshot / animation):
    xvfb-run -a pvbatch resources/paraview/open_run.py RUN --screenshot RUN/view.png
    xvfb-run -a pvbatch resources/paraview/open_run.py RUN --animation RUN/anim/frame.png
GUI:
    SANDPILE_RUN=RUN paraview --script=resources/paraview/open_run.py
ParaView's Python shell:
    import sys; sys.argv = ['open_run.py', 'RUN']; exec(open('resources/paraview/open_run.py').read())
    # or: import open_run; open_run.open_run('RUN')   (with resources/paraview on sys.path)

Reads RUN/sandpile.pvd (per-sphere .vtu frames, partitioned .pvtu frames or
per-grain frames, detected from the arrays) and RUN/funnel.vtp, draws every
sphere as a Glyph scaled by `radius` (factor 2: diameter), coloured by layer
with the scene's layer colours (categorical lookup table from scene.json,
else the `color` array unmapped), the funnel semi-transparent, and a camera
that shows the funnel and the pile. Per-grain frames (one point per grain
with `orientation` and `child_offsets`) are expanded back into spheres by a
Programmable Filter, so both modes look the same.
"""
import argparse
import builtins
import json
import math
import os
import sys

from paraview.simple import (GetActiveViewOrCreate, GetAnimationScene, GetColorTransferFunction,
                             GetScalarBar, Glyph, Hide, PVDReader, ProgrammableFilter, Render,
                             SaveAnimation, SaveScreenshot, Show, Threshold, XMLPolyDataReader,
                             ColorBy)

# Expands per-grain points into their spheres: world = centre + R(q) offset.
EXPAND_GRAINS = r"""
import numpy as np
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import vtkCellArray, VTK_VERTEX
from vtkmodules.util.numpy_support import vtk_to_numpy, numpy_to_vtk, numpy_to_vtkIdTypeArray
inp = self.GetInputDataObject(0, 0)
out = self.GetOutputDataObject(0)
pd = inp.GetPointData()
n = inp.GetNumberOfPoints()
if n == 0 or pd.GetArray('child_offsets') is None:
    out.ShallowCopy(inp)
else:
    c = vtk_to_numpy(inp.GetPoints().GetData()).astype(np.float64)
    q = vtk_to_numpy(pd.GetArray('orientation')).astype(np.float64)
    q = q / np.maximum(np.linalg.norm(q, axis=1), 1e-300)[:, None]
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    R = np.empty((n, 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z); R[:, 0, 1] = 2 * (x * y - z * w); R[:, 0, 2] = 2 * (x * z + y * w)
    R[:, 1, 0] = 2 * (x * y + z * w); R[:, 1, 1] = 1 - 2 * (x * x + z * z); R[:, 1, 2] = 2 * (y * z - x * w)
    R[:, 2, 0] = 2 * (x * z - y * w); R[:, 2, 1] = 2 * (y * z + x * w); R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    unit = inp.GetFieldData().GetArray('CHILD_OFFSET_SCALE')  # metres per Int16 unit
    scale = unit.GetValue(0) if unit is not None else 1.0
    off = vtk_to_numpy(pd.GetArray('child_offsets')).astype(np.float64).reshape(n, -1, 3) * scale
    m = off.shape[1]
    cnt = vtk_to_numpy(pd.GetArray('child_count')).astype(np.int64) if pd.GetArray('child_count') else np.full(n, m)
    world = c[:, None, :] + np.einsum('nij,nkj->nki', R, off)
    keep = (np.arange(m)[None, :] < cnt[:, None]).ravel()
    pts = np.ascontiguousarray(world.reshape(-1, 3)[keep])
    owner = np.repeat(np.arange(n), m)[keep]
    vp = vtkPoints()
    vp.SetData(numpy_to_vtk(pts, deep=1))
    out.SetPoints(vp)
    ns = pts.shape[0]
    cells = vtkCellArray()
    cells.SetData(numpy_to_vtkIdTypeArray(np.arange(ns + 1, dtype=np.int64), deep=1),
                  numpy_to_vtkIdTypeArray(np.arange(ns, dtype=np.int64), deep=1))
    out.SetCells(VTK_VERTEX, cells)
    opd = out.GetPointData()
    for i in range(pd.GetNumberOfArrays()):
        a = pd.GetArray(i)
        if a is None or a.GetName() in ('child_offsets', 'child_count', 'orientation'):
            continue
        v = vtk_to_numpy(a)
        r = numpy_to_vtk(np.ascontiguousarray(v[owner]), deep=1, array_type=a.GetDataType())
        r.SetName(a.GetName())
        opd.AddArray(r)
    out.GetFieldData().ShallowCopy(inp.GetFieldData())
"""


# ParaView's Programmable Filter runs its script in __main__ with numpy's
# min/max/sum/abs imported over the builtins: use builtins.* explicitly here.


def _layers(run_dir):
    """[(name, (r, g, b))] of scene.json's layers, or [] when unreadable."""
    try:
        with open(os.path.join(run_dir, 'scene.json')) as f:
            scene = json.load(f)
        out = []
        for i, layer in enumerate(scene.get('fill', {}).get('layers', [])):
            c = layer.get('color', [0.8, 0.7, 0.4])
            if isinstance(c, str) and c.startswith('#') and len(c) == 7:
                c = [int(c[k:k + 2], 16) / 255.0 for k in (1, 3, 5)]
            out.append((layer.get('name', 'layer %d' % i), tuple(float(v) for v in c)))
        return out
    except (OSError, ValueError, TypeError):
        return []


def _union(a, b):
    return [builtins.min(a[0], b[0]), builtins.max(a[1], b[1]), builtins.min(a[2], b[2]), builtins.max(a[3], b[3]), builtins.min(a[4], b[4]), builtins.max(a[5], b[5])]


def _valid(b):
    return b is not None and b[0] <= b[1] and b[2] <= b[3] and b[4] <= b[5]


def open_run(run_dir, per_grain=None, time=None, resolution=(1280, 960), legend=True, sphere_resolution=10):
    """Builds the pipeline and view; returns a dict of its proxies.

    per_grain: None = detect from the arrays, True = require per-grain frames,
    False = require per-sphere frames. time: simulation time to show (default:
    the last frame)."""
    run_dir = os.path.abspath(run_dir)
    pvd = os.path.join(run_dir, 'sandpile.pvd')
    if not os.path.isfile(pvd):
        raise SystemExit('open_run: %s not found (is %s a Sandpile run folder?)' % (pvd, run_dir))
    view = GetActiveViewOrCreate('RenderView')
    view.ViewSize = list(resolution)
    view.Background = [1.0, 1.0, 1.0]
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    view.OrientationAxesVisibility = 0

    frames = PVDReader(registrationName='sandpile.pvd', FileName=pvd)
    frames.UpdatePipelineInformation()
    tv = frames.TimestepValues
    try:
        times = [float(v) for v in tv]
    except TypeError:  # a single time step comes as a number
        times = [float(tv)]
    if not times:
        times = [0.0]
    scene = GetAnimationScene()
    scene.UpdateAnimationUsingDataTimeSteps()
    t = times[-1] if time is None else builtins.min(times, key=lambda v: builtins.abs(v - time))
    scene.AnimationTime = t
    frames.UpdatePipeline(t)
    arrays = frames.PointData.keys()
    grains = 'child_offsets' in arrays
    if per_grain is True and not grains:
        raise SystemExit('open_run: --per-grain given but %s has per-sphere frames' % pvd)
    if per_grain is False and grains:
        raise SystemExit('open_run: %s has per-grain frames' % pvd)
    spheres = frames
    if grains:
        spheres = ProgrammableFilter(registrationName='spheres', Input=frames)
        spheres.Script = EXPAND_GRAINS
        spheres.CopyArrays = 0

    glyph = Glyph(registrationName='grains', Input=spheres, GlyphType='Sphere')
    glyph.ScaleArray = ['POINTS', 'radius']
    glyph.ScaleFactor = 2.0  # radius -> diameter of the unit-diameter sphere source
    glyph.GlyphMode = 'All Points'
    glyph.OrientationArray = ['POINTS', 'No orientation array']
    glyph.GlyphType.ThetaResolution = sphere_resolution
    glyph.GlyphType.PhiResolution = builtins.max(4, sphere_resolution * 2 // 3)
    gd = Show(glyph, view)
    layers = _layers(run_dir)
    if layers:
        ColorBy(gd, ('POINTS', 'layer'))
        lut = GetColorTransferFunction('layer')
        lut.InterpretValuesAsCategories = 1
        lut.AnnotationsInitialized = 1
        ann, cols = [], []
        for i, (name, rgb) in enumerate(layers):
            ann += [str(i), name]
            cols += list(rgb)
        lut.Annotations = ann
        lut.IndexedColors = cols
        gd.SetScalarBarVisibility(view, bool(legend))
        if legend:
            bar = GetScalarBar(lut, view)
            bar.Title = 'layer'
            bar.ComponentTitle = ''
            bar.TitleColor = [0.1, 0.1, 0.1]
            bar.LabelColor = [0.1, 0.1, 0.1]
    else:
        ColorBy(gd, ('POINTS', 'color'))
        gd.MapScalars = 0
    gd.Specular = 0.2

    geometry = None
    vtp = os.path.join(run_dir, 'funnel.vtp')
    bounds = None
    if os.path.isfile(vtp):
        geometry = XMLPolyDataReader(registrationName='funnel.vtp', FileName=[vtp])
        funnel = Threshold(registrationName='funnel', Input=geometry)
        funnel.Scalars = ['CELLS', 'part']
        floor = Threshold(registrationName='floor', Input=geometry)
        floor.Scalars = ['CELLS', 'part']
        try:
            funnel.LowerThreshold, funnel.UpperThreshold = 0, 0
            floor.LowerThreshold, floor.UpperThreshold = 1, 1
        except AttributeError:  # ParaView < 5.10
            funnel.ThresholdRange = [0, 0]
            floor.ThresholdRange = [1, 1]
        fd = Show(funnel, view)
        ColorBy(fd, None)
        fd.DiffuseColor = fd.AmbientColor = [0.55, 0.58, 0.62]
        fd.Opacity = 0.18
        ld = Show(floor, view)
        ColorBy(ld, None)
        ld.DiffuseColor = ld.AmbientColor = [0.86, 0.84, 0.80]
        funnel.UpdatePipeline()
        fb = funnel.GetDataInformation().GetBounds()
        if _valid(fb):
            bounds = list(fb)
            # The floor below the funnel down to z = floor level.
            floor.UpdatePipeline()
            lb = floor.GetDataInformation().GetBounds()
            if _valid(lb):
                bounds[4] = builtins.min(bounds[4], lb[4])
    # The grains over the whole run (pile spreading past the funnel rim).
    glyph.UpdatePipeline(times[-1])
    gb = glyph.GetDataInformation().GetBounds()
    glyph.UpdatePipeline(times[0])
    g0 = glyph.GetDataInformation().GetBounds()
    for b in (gb, g0):
        if _valid(b):
            bounds = list(b) if bounds is None else _union(bounds, b)
    if bounds is None:
        bounds = [-0.01, 0.01, -0.01, 0.01, 0.0, 0.02]
    centre = [(bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2, (bounds[4] + bounds[5]) / 2]
    radius = 0.5 * math.sqrt((bounds[1] - bounds[0]) ** 2 + (bounds[3] - bounds[2]) ** 2 +
                             (bounds[5] - bounds[4]) ** 2)
    angle = 30.0
    distance = radius / math.sin(math.radians(angle / 2)) * 1.02
    direction = [0.0, -1.0, 0.2]
    norm = math.sqrt(builtins.sum(d * d for d in direction))
    Render(view)  # the first Render resets the camera: set ours after it
    view.CameraFocalPoint = centre
    view.CameraPosition = [centre[i] + distance * direction[i] / norm for i in range(3)]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    view.CameraViewAngle = angle
    view.CameraParallelProjection = 0
    scene.AnimationTime = t
    view.ViewTime = t
    Render(view)
    return {'view': view, 'frames': frames, 'spheres': spheres, 'glyph': glyph, 'geometry': geometry,
            'times': times, 'time': t, 'per_grain': grains}


def main(argv):
    p = argparse.ArgumentParser(prog='open_run.py', description='Open a Sandpile run folder in ParaView.')
    p.add_argument('run_dir', nargs='?', default=os.environ.get('SANDPILE_RUN'),
                   help='run folder (default: $SANDPILE_RUN)')
    p.add_argument('--screenshot', metavar='PNG', help='save one image (at --time, default the last frame)')
    p.add_argument('--animation', metavar='PNG', help='save every frame as PNG.NNNN.png')
    p.add_argument('--time', type=float, help='simulation time to show [s] (nearest frame)')
    p.add_argument('--per-grain', action='store_true', help='require per-grain frames (default: detect)')
    p.add_argument('--per-sphere', action='store_true', help='require per-sphere frames (default: detect)')
    p.add_argument('--resolution', default='1280x960', help='image size WxH')
    p.add_argument('--no-legend', action='store_true', help='no layer legend')
    p.add_argument('--sphere-resolution', type=int, default=10, help='glyph sphere theta resolution')
    args, _ = p.parse_known_args(argv)
    if not args.run_dir:
        raise SystemExit('open_run: give the run folder (argument or $SANDPILE_RUN)')
    w, h = (int(v) for v in args.resolution.lower().split('x'))
    per_grain = True if args.per_grain else (False if args.per_sphere else None)
    r = open_run(args.run_dir, per_grain=per_grain, time=args.time, resolution=(w, h),
                 legend=not args.no_legend, sphere_resolution=args.sphere_resolution)
    if args.screenshot:
        SaveScreenshot(args.screenshot, r['view'], ImageResolution=[w, h])
        print('open_run: wrote %s (t = %g s, %s frames)' %
              (args.screenshot, r['time'], 'per-grain' if r['per_grain'] else 'per-sphere'))
    if args.animation:
        SaveAnimation(args.animation, r['view'], ImageResolution=[w, h], FrameWindow=[0, len(r['times']) - 1])
        print('open_run: wrote %d frames as %s' % (len(r['times']), args.animation))
    return r


if __name__ in ('__main__', '__vtkconsole__') or os.environ.get('SANDPILE_RUN') and __name__ != 'open_run':
    main(sys.argv[1:] if len(sys.argv) > 1 else [])
