"""pvbatch check of a `sandpile run` folder (ctest paraview_run_check).

    pvbatch check_run.py RUN --baseline tests/baselines/paraview_X.png --out WORKDIR

Asserts, the way ParaView reads the run: the number of time steps (scene's
duration / frame interval + 1), the points per step (run.json's spheres),
the point arrays with their components and ranges, the field data TIME; then
renders RUN with resources/paraview/open_run.py and compares the PNG with the
baseline within a tolerance, writing WORKDIR/render.png and, on failure,
WORKDIR/diff.png. Without a baseline it fails and says where the render is.
"""
import argparse
import builtins
import json
import os
import sys

from paraview.simple import PVDReader, SaveScreenshot

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'resources', 'paraview'))
import open_run  # noqa: E402

p = argparse.ArgumentParser()
p.add_argument('run_dir')
p.add_argument('--baseline', required=True)
p.add_argument('--out', required=True)
p.add_argument('--resolution', default='640x480')
p.add_argument('--max-bad-pixels', type=float, default=0.01, help='fraction of pixels that may differ by > 32')
p.add_argument('--max-mean', type=float, default=2.0, help='allowed mean absolute difference (0..255)')
a = p.parse_args()
fails = []


def check(ok, message):
    if not ok:
        fails.append(message)
        print('FAIL: ' + message)


scene = json.load(open(os.path.join(a.run_dir, 'scene.json')))
run = json.load(open(os.path.join(a.run_dir, 'run.json')))
integ = scene['integration']
expected_steps = int(builtins.round(integ['duration_s'] / integ['frame_interval_s'])) + 1
spheres = int(run['spheres'])
layers = len(scene['fill']['layers'])

reader = PVDReader(FileName=os.path.join(a.run_dir, 'sandpile.pvd'))
reader.UpdatePipelineInformation()
times = [float(t) for t in reader.TimestepValues]
check(len(times) == expected_steps, 'time steps: %d, expected %d (%s)' % (len(times), expected_steps, times))
for k, t in enumerate(times):
    check(builtins.abs(t - k * integ['frame_interval_s']) < 1e-9, 'time step %d is %g s' % (k, t))

expected = {'grain_id': 1, 'layer': 1, 'color': 3, 'radius': 1, 'velocity': 3, 'angular_velocity': 3,
            'speed': 1, 'region': 1}
r_sphere = 0.5 * scene['grain_shape']['sphere_diameter_m']
dom = scene['domain']
for t in times:
    reader.UpdatePipeline(t)
    info = reader.GetDataInformation()
    check(info.GetNumberOfPoints() == spheres, 't=%g: %d points, expected %d' % (t, info.GetNumberOfPoints(), spheres))
    check(info.GetNumberOfCells() == spheres, 't=%g: %d cells, expected %d' % (t, info.GetNumberOfCells(), spheres))
    pd = reader.PointData
    for name, nc in expected.items():
        check(name in pd.keys(), 't=%g: point array %s missing' % (t, name))
        if name in pd.keys():
            check(pd[name].GetNumberOfComponents() == nc, '%s has %d components, expected %d' %
                  (name, pd[name].GetNumberOfComponents(), nc))
    if fails:
        break
    rng = lambda name, c=0: pd[name].GetRange(c)  # noqa: E731
    check(rng('layer') == (0.0, layers - 1.0), 't=%g: layer range %s, expected (0, %d)' % (t, rng('layer'), layers - 1))
    check(builtins.abs(rng('radius')[0] - r_sphere) < 1e-12 and builtins.abs(rng('radius')[1] - r_sphere) < 1e-12,
          't=%g: radius range %s, expected %g' % (t, rng('radius'), r_sphere))
    check(rng('grain_id')[0] >= 0 and rng('grain_id')[1] < run['grains'], 't=%g: grain_id range %s' % (t, rng('grain_id')))
    check(0 <= rng('region')[0] and rng('region')[1] <= 2, 't=%g: region range %s' % (t, rng('region')))
    for c in range(3):
        check(0 <= rng('color', c)[0] and rng('color', c)[1] <= 255, 't=%g: color range' % t)
    # Free fall from rest for at most t: |v| <= g t (+ collisions, small here).
    vmax = 9.81 * t * 1.5 + 0.05
    check(0 <= rng('speed')[0] and rng('speed')[1] <= vmax, 't=%g: speed range %s, expected <= %g' % (t, rng('speed'), vmax))
    check(rng('velocity', 2)[1] <= 0.5, 't=%g: upward velocity %g' % (t, rng('velocity', 2)[1]))
    b = info.GetBounds()
    for k in range(3):
        check(dom['min_m'][k] <= b[2 * k] and b[2 * k + 1] <= dom['max_m'][k], 't=%g: points outside the domain: %s' % (t, b))
    # Field data TIME of the frame.
    tf = reader.FieldData['TIME'].GetRange(0) if 'TIME' in reader.FieldData.keys() else None
    check(tf is not None and builtins.abs(tf[0] - t) < 1e-12 and builtins.abs(tf[1] - t) < 1e-12,
          't=%g: field data TIME %s' % (t, tf))
print('check_run: %d time steps, %d points each, arrays %s' % (len(times), spheres, sorted(reader.PointData.keys())))

# Render and compare with the baseline.
w, h = (int(v) for v in a.resolution.split('x'))
os.makedirs(a.out, exist_ok=True)
render = os.path.join(a.out, 'render.png')
r = open_run.open_run(a.run_dir, resolution=(w, h))
SaveScreenshot(render, r['view'], ImageResolution=[w, h])

import numpy as np  # noqa: E402
from vtkmodules.vtkIOImage import vtkPNGReader, vtkPNGWriter  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy, numpy_to_vtk  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData  # noqa: E402


def load(path):
    rd = vtkPNGReader()
    rd.SetFileName(path)
    rd.Update()
    img = rd.GetOutput()
    dims = img.GetDimensions()
    arr = vtk_to_numpy(img.GetPointData().GetScalars())
    return arr.reshape(dims[1], dims[0], -1)[:, :, :3].astype(np.int32)


if not os.path.isfile(a.baseline):
    check(False, 'no baseline %s: look at %s and copy it there if it is right' % (a.baseline, render))
else:
    got, want = load(render), load(a.baseline)
    if got.shape != want.shape:
        check(False, 'render %s is %s, baseline %s' % (render, got.shape, want.shape))
    else:
        d = np.abs(got - want).max(axis=2)
        bad = float((d > 32).mean())
        mean = float(np.abs(got - want).mean())
        print('image: %.4f of pixels differ by > 32, mean difference %.3f' % (bad, mean))
        if bad > a.max_bad_pixels or mean > a.max_mean:
            diff = np.clip(d * 4, 0, 255).astype(np.uint8)
            img = vtkImageData()
            img.SetDimensions(d.shape[1], d.shape[0], 1)
            arr = numpy_to_vtk(np.repeat(diff.reshape(-1, 1), 3, axis=1), deep=1)
            img.GetPointData().SetScalars(arr)
            wr = vtkPNGWriter()
            wr.SetFileName(os.path.join(a.out, 'diff.png'))
            wr.SetInputData(img)
            wr.Write()
            check(False, 'render %s differs from %s (%.4f bad pixels > %.4f or mean %.3f > %.3f); diff image %s' %
                  (render, a.baseline, bad, a.max_bad_pixels, mean, a.max_mean, os.path.join(a.out, 'diff.png')))
# os._exit: pvbatch can abort in its X/GLX teardown after sys.exit (seen with
# Debian's ParaView 5.11 under Xvfb), which would hide the result.
sys.stdout.flush()
sys.stderr.flush()
os._exit(1 if fails else 0)
