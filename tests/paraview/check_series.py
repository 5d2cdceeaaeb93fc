"""pvbatch check of one frame series (tests/paraview/run_pv_test.sh parallel).

Reads RUN/sandpile.pvd the way ParaView does (per-sphere .vtu, partitioned
.pvtu, or per-grain frames expanded back into spheres by open_run.py's
filter), asserts the number of MPI ranks and that every rank got points, and
dumps per time step the point count, bounds and array ranges to --dump (JSON)
for compare_series.py.
"""
import argparse
import json
import os
import re
import sys

from paraview import servermanager
from paraview.simple import PVDReader, ProgrammableFilter

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'resources', 'paraview'))
import open_run  # noqa: E402

p = argparse.ArgumentParser()
p.add_argument('run_dir')
p.add_argument('--dump', required=True)
p.add_argument('--ranks', type=int, default=1)
p.add_argument('--pieces', type=int, default=0, help='expect .pvtu frames with this many pieces')
a = p.parse_args()

fails = []
ranks = servermanager.vtkProcessModule.GetProcessModule().GetNumberOfLocalPartitions()
print('check_series: %s on %d rank(s)' % (a.run_dir, ranks))
if ranks != a.ranks:
    fails.append('pvbatch runs on %d ranks, expected %d (is pvbatch built with MPI?)' % (ranks, a.ranks))

pvd = os.path.join(a.run_dir, 'sandpile.pvd')
text = open(pvd).read()
files = re.findall(r'file="([^"]+)"', text)
if a.pieces:
    for f in files:
        if not f.endswith('.pvtu'):
            fails.append('%s lists %s, expected .pvtu frames' % (pvd, f))
            continue
        pieces = re.findall(r'<Piece Source="([^"]+)"', open(os.path.join(a.run_dir, f)).read())
        if len(pieces) != a.pieces:
            fails.append('%s has %d pieces, expected %d' % (f, len(pieces), a.pieces))
        for s in pieces:
            if not os.path.isfile(os.path.join(a.run_dir, os.path.dirname(f), s)):
                fails.append('%s: piece %s missing' % (f, s))

reader = PVDReader(FileName=pvd)
reader.UpdatePipelineInformation()
times = list(reader.TimestepValues)
reader.UpdatePipeline(times[0])
per_grain = 'child_offsets' in reader.PointData.keys()
src = reader
if per_grain:
    src = ProgrammableFilter(Input=reader)
    src.Script = open_run.EXPAND_GRAINS
    src.CopyArrays = 0
tagged = ProgrammableFilter(Input=src)
tagged.CopyArrays = 0
tagged.Script = r"""
import numpy as np
from vtkmodules.vtkParallelCore import vtkMultiProcessController
from vtkmodules.util.numpy_support import numpy_to_vtk
inp = self.GetInputDataObject(0, 0)
out = self.GetOutputDataObject(0)
out.ShallowCopy(inp)
c = vtkMultiProcessController.GetGlobalController()
r = c.GetLocalProcessId() if c is not None else 0
arr = numpy_to_vtk(np.full(out.GetNumberOfPoints(), r, dtype=np.int32), deep=1)
arr.SetName('mpi_rank')
out.GetPointData().AddArray(arr)
"""
steps = []
arrays = {}
ranks_seen = set()
for t in times:
    tagged.UpdatePipeline(t)
    info = tagged.GetDataInformation()
    ranges = {}
    for name in tagged.PointData.keys():
        pa = tagged.PointData[name]
        arrays[name] = pa.GetNumberOfComponents()
        if name == 'mpi_rank':
            lo, hi = pa.GetRange(0)
            ranks_seen.update(range(int(lo), int(hi) + 1))
            continue
        ranges[name] = [list(pa.GetRange(k)) for k in range(pa.GetNumberOfComponents())]
        if pa.GetNumberOfComponents() > 1:
            ranges[name].append(list(pa.GetRange(-1)))
    steps.append({'time': t, 'points': info.GetNumberOfPoints(), 'bounds': list(info.GetBounds()),
                  'ranges': ranges})
    print('  t = %.4f s: %d points' % (t, info.GetNumberOfPoints()))
if len(ranks_seen) != a.ranks:
    fails.append('points came from ranks %s, expected all of 0..%d' % (sorted(ranks_seen), a.ranks - 1))
json.dump({'run': a.run_dir, 'per_grain': per_grain, 'ranks': ranks, 'ranks_seen': sorted(ranks_seen),
           'times': times, 'arrays': arrays, 'steps': steps, 'failures': fails}, open(a.dump, 'w'), indent=1)
for f in fails:
    print('FAIL: ' + f)
# No sys.exit / os._exit: under mpiexec rank 0 must end normally (MPI_Finalize);
# compare_series.py fails on the failures recorded in the dump.
