"""Compares the check_series.py dumps: the partitioned series read by
`mpiexec -n 2 pvbatch` and the per-grain series (expanded into spheres) must
give the serial series' time steps, point counts and array ranges."""
import json
import sys

serial, parts, grains = (json.load(open(p)) for p in sys.argv[1:4])
fails = []


def close(a, b, rel, absolute):
    return abs(a - b) <= absolute + rel * max(abs(a), abs(b))


def compare(other, label, rel, absolute, arrays):
    if [round(t, 9) for t in other['times']] != [round(t, 9) for t in serial['times']]:
        fails.append('%s: time steps %s differ from serial %s' % (label, other['times'], serial['times']))
        return
    for s, o in zip(serial['steps'], other['steps']):
        if s['points'] != o['points']:
            fails.append('%s t=%g: %d points, serial %d' % (label, s['time'], o['points'], s['points']))
        for k, (x, y) in enumerate(zip(s['bounds'], o['bounds'])):
            if not close(x, y, rel, absolute):
                fails.append('%s t=%g: bounds[%d] %.9g, serial %.9g' % (label, s['time'], k, y, x))
        for name in arrays:
            if name not in s['ranges']:
                continue
            if name not in o['ranges']:
                fails.append('%s: array %s missing' % (label, name))
                continue
            for c, (rs, ro) in enumerate(zip(s['ranges'][name], o['ranges'][name])):
                for x, y in zip(rs, ro):
                    if not close(x, y, rel, absolute):
                        fails.append('%s t=%g: %s[%d] range %s, serial %s' % (label, s['time'], name, c, ro, rs))
                        break


for d in (serial, parts, grains):
    fails += ['%s: %s' % (d['run'], f) for f in d['failures']]
# Partitioned: the very same data, bit for bit.
compare(parts, 'partitioned (mpiexec -n 2)', 0.0, 0.0, list(serial['arrays']))
# Per grain: Float32 positions rebuilt from orientation + offsets; the grain's
# velocity replaces the sphere's (differs by omega x r), so velocity is left out.
compare(grains, 'per-grain', 1e-5, 1e-7, ['grain_id', 'layer', 'color', 'region', 'radius'])
if parts['ranks'] != 2:
    fails.append('the partitioned series was read on %d ranks' % parts['ranks'])
for f in fails:
    print('FAIL: ' + f)
print('compare_series: %d time steps, %s points; %s' % (len(serial['times']), serial['steps'][-1]['points'],
                                                     'FAILED' if fails else 'serial == partitioned == per-grain'))
sys.exit(1 if fails else 0)
