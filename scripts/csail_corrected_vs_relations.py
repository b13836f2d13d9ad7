#!/usr/bin/env python3
# How far does an independent SLAM result sit from the MIT CSAIL benchmark
# relations? The SLAM-corrected CSAIL log (../shared/data/laser/corrected/
# csail-corrected.log.gz) holds 406 of the raw log's 1988 scans with corrected
# poses, but its stamps are printed to 6 digits (1.13486e+09), so each of its
# scans is found in the raw log by its ranges (rounded to 1 cm). Then the
# relations whose two stamps both have a corrected pose are scored for the
# corrected poses and, optionally, for an omnimerge trajectory.txt, with the
# same metric as `omnimerge eval relations` (translational error of the
# relative pose of t2 in t1's frame).
# usage: csail_corrected_vs_relations.py SHARED_DATA_DIR [trajectory.txt]
import gzip, math, sys

data = sys.argv[1]
raw = [l.split() for l in open(data + '/laser/mit-csail.clf') if l.startswith('FLASER')]
cor = [l.split() for l in gzip.open(data + '/laser/corrected/csail-corrected.log.gz', 'rt')
       if l.startswith('FLASER')]

def ranges_key(f):
    n = int(f[1])
    return tuple(round(float(x), 2) for x in f[2:2 + n])

stamp_of = {}
for f in raw:
    stamp_of.setdefault(ranges_key(f), float(f[-3]))
corrected = {}
for f in cor:
    n = int(f[1])
    key = ranges_key(f)
    if key in stamp_of:
        corrected[round(stamp_of[key], 3)] = tuple(map(float, f[2 + n:5 + n]))
print('corrected scans: %d, found in the raw log: %d' % (len(cor), len(corrected)))

def load_trajectory(path):
    poses = {}
    for l in open(path):
        if not l.startswith('#'):
            s, x, y, th = map(float, l.split()[:4])
            poses[round(s, 3)] = (x, y, th)
    return poses

def between(a, b):
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = b[0] - a[0], b[1] - a[1]
    return (c * dx + s * dy, -s * dx + c * dy)

sources = {'corrected log': corrected}
if len(sys.argv) > 2:
    sources['trajectory'] = load_trajectory(sys.argv[2])
errors = {name: [] for name in sources}
for l in open(data + '/laser/mit-csail.relations'):
    v = l.split()
    t1, t2 = round(float(v[0]), 3), round(float(v[1]), 3)
    if t1 not in corrected or t2 not in corrected:
        continue
    for name, poses in sources.items():
        r = between(poses[t1], poses[t2])
        errors[name].append(math.hypot(r[0] - float(v[2]), r[1] - float(v[3])))
for name, e in errors.items():
    print('%s: %d relations, translational error mean %.4f m, median %.4f m' %
          (name, len(e), sum(e) / max(1, len(e)), sorted(e)[len(e) // 2] if e else 0))
