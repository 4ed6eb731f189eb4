#!/usr/bin/python3
"""The thermal coverage of a victims run against the fast estimate of the same plan, cell by cell
(docs/thermal-coverage.md, "What the unseen reachable surface is").

    pan_plan_coverage_compare.py FULL_CLASSES EST_CLASSES DUMP

FULL_CLASSES: rc-pan-coverage --map DUMP --classes FULL_CLASSES (the run's mapper map, per point
x y z class as 4 floats); EST_CLASSES: rc-pan-coverage --seed N --classes EST_CLASSES (the
estimate's voxels); DUMP: rc-experiment-victims --coverage-dump (points, temperatures, viewpoints).
Prints, over the run's reachable 5 cm cells: seen / not seen against the estimate's class of the
same cell (or a neighbour), the share of each cell's points with a temperature, the cells lost in
fusion by distance from the path, and how far the cells without an estimated surface lie from one.
Plain Python (no numpy): a building takes seconds."""
import collections
import math
import struct
import sys

CELL = 0.05


def key(x, y, z):
    return (math.floor(x / CELL), math.floor(y / CELL), math.floor(z / CELL))


def classes(path):
    out = {}
    for x, y, z, c in struct.iter_unpack("4f", open(path, "rb").read()):
        out[key(x, y, z)] = int(c)
    return out


def main(full_path, est_path, dump_path):
    full, est = classes(full_path), classes(est_path)
    b = open(dump_path, "rb").read()
    n = struct.unpack_from("Q", b, 0)[0]
    xyz = struct.unpack_from("%df" % (3 * n), b, 8)
    temp = struct.unpack_from("%df" % n, b, 8 + 12 * n)
    nv = struct.unpack_from("Q", b, 8 + 16 * n)[0]
    views = []
    for i in range(nv):
        m = struct.unpack_from("16d", b, 8 + 16 * n + 8 + 128 * i)  # column-major 4 x 4
        if not views or math.dist(views[-1], (m[12], m[13])) > 0.2:
            views.append((m[12], m[13]))
    warm = collections.defaultdict(lambda: [0, 0])
    for i in range(n):
        w = warm[key(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2])]
        w[0] += 1
        w[1] += not math.isnan(temp[i])

    def est_near(k, r):
        best = None
        for dx in range(-r, r + 1):
            for dy in range(-r, r + 1):
                for dz in range(-r, r + 1):
                    q = est.get((k[0] + dx, k[1] + dy, k[2] + dz))
                    if q is not None and (best is None or q > best):
                        best = q
        return best

    def est_distance(k, r=4):
        best = None
        for dx in range(-r, r + 1):
            for dy in range(-r, r + 1):
                for dz in range(-r, r + 1):
                    if (k[0] + dx, k[1] + dy, k[2] + dz) in est:
                        d = math.sqrt(dx * dx + dy * dy + dz * dz) * CELL
                        best = d if best is None else min(best, d)
        return best

    pairs, shares, lost, seen_band, off = (collections.Counter() for _ in range(5))
    for k, c in full.items():
        if c == 0:
            continue
        e = est.get(k)
        if e is None:
            e = est_near(k, 1)
        pairs[(c, e)] += 1
        m, w = warm[k]
        shares[10 if w == m else min(int(10 * w / m), 9)] += 1
        p = ((k[0] + 0.5) * CELL, (k[1] + 0.5) * CELL)
        band = min(int(min(math.dist(p, v) for v in views[::3]) / 0.5), 8)
        if c == 2 and e == 1:
            lost[band] += 1
        elif c == 1:
            seen_band[band] += 1
        if c == 2 and e is None:
            d = est_distance(k)
            off["beyond 0.20 m" if d is None else "%.2f-%.2f m" % (int(d / CELL) * CELL, int(d / CELL) * CELL + CELL)] += 1
    total = sum(pairs.values())
    names = {None: "no cell", 0: "out of reach", 1: "seen", 2: "not seen"}
    print("reachable cells of the run's map: %d" % total)
    for (c, e), k in sorted(pairs.items(), key=lambda t: (t[0][0], -1 if t[0][1] is None else t[0][1])):
        print("  run %-8s / estimate %-12s %6d (%.3f)" % (names[c], names[e], k, k / total))
    print("share of a reachable cell's points with a temperature:")
    for i in range(11):
        print("  %s %6d (%.3f)" % ("%.1f-%.1f" % (i / 10, i / 10 + 0.1) if i < 10 else "1.0    ", shares[i], shares[i] / total))
    print("lost in fusion (run not seen, estimate seen) by distance from the path:")
    for band in range(9):
        t = lost[band] + seen_band[band]
        if t:
            print("  %.1f-%.1f m: lost %5d seen %5d (lost %.3f)" % (band * 0.5, band * 0.5 + 0.5, lost[band], seen_band[band], lost[band] / t))
    print("not seen, no estimated surface within a cell: distance to the nearest one", dict(sorted(off.items())))


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(*sys.argv[1:])
