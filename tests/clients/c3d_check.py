"""A C3D keyfit baked, read by a reader written here from the C3D User Guide (not keyfit's): the
header, the parameter section (POINT:USED, SCALE, RATE, LABELS, UNITS, DATA_START) and the float
points with their residuals, compared with keyfit's CSV bake of the same keys: the same labels,
frames and rate, every point within float32 rounding of the CSV, and missing (residual -1)
exactly where the CSV cell is empty.

  python3 c3d_check.py BAKED.c3d BAKED.csv
"""
import csv
import math
import struct
import sys


def read_c3d(path):
    b = open(path, "rb").read()
    assert b[1] == 0x50, "not a C3D"
    p = (b[0] - 1) * 512
    assert b[p + 3] == 84, f"processor {b[p + 3]}: this reader reads Intel files"
    groups, params, at = {}, {}, p + 4
    while True:
        n, gid = abs(struct.unpack_from("b", b, at)[0]), struct.unpack_from("b", b, at + 1)[0]
        if n == 0:
            break
        name = b[at + 2:at + 2 + n].decode().upper()
        offset = struct.unpack_from("<h", b, at + 2 + n)[0]
        body = at + 4 + n
        if gid < 0:
            groups[-gid] = name
        else:
            kind, nd = struct.unpack_from("bB", b, body)
            dims = list(b[body + 2:body + 2 + nd])
            data = body + 2 + nd
            params[(gid, name)] = (kind, dims, data)
        if offset == 0:
            break
        at += 2 + n + offset
    named = {(groups[g], n): v for (g, n), v in params.items() if g in groups}

    def number(key):
        kind, _, data = named[key]
        return struct.unpack_from({2: "<h", 4: "<f"}[kind], b, data)[0]

    def strings(key):
        _, dims, data = named[key]
        length, count = dims[0], (dims[1] if len(dims) > 1 else 1)
        return [b[data + i * length:data + (i + 1) * length].decode().strip() for i in range(count)]

    points = int(number(("POINT", "USED")))
    scale, rate = number(("POINT", "SCALE")), number(("POINT", "RATE"))
    assert scale < 0, "keyfit writes float points"
    first, last = struct.unpack_from("<HH", b, 6)
    start = (int(number(("POINT", "DATA_START"))) - 1) * 512
    frames = []
    for f in range(last - first + 1):
        row = []
        for k in range(points):
            x, y, z, residual = struct.unpack_from("<4f", b, start + (f * points + k) * 16)
            row.append(None if residual < 0 else (x, y, z))
        frames.append(row)
    units = strings(("POINT", "UNITS"))[0] if ("POINT", "UNITS") in named else "unknown units"
    return strings(("POINT", "LABELS"))[:points], units, rate, first, frames


labels, units, rate, first, frames = read_c3d(sys.argv[1])
rows = list(csv.reader(open(sys.argv[2])))
head, rows = rows[0], rows[1:]
failures = []
if head[1:] != [f"{m}.{a}" for m in labels for a in "xyz"]:
    failures.append(f"labels {labels} against the CSV's {head[1:4]}...")
if len(rows) != len(frames):
    failures.append(f"{len(frames)} frames against the CSV's {len(rows)}")
dt = float(rows[1][0]) - float(rows[0][0])
if abs(rate * dt - 1) > 1e-5 or abs((first - 1) / rate - float(rows[0][0])) > 1e-6:
    failures.append(f"rate {rate} first frame {first} against the CSV's times")
worst, missing = 0.0, 0
for row, points in zip(rows, frames):
    for k, p in enumerate(points):
        cells = row[1 + 3 * k:4 + 3 * k]
        if p is None or "" in cells:
            missing += p is None
            if not (p is None and cells == ["", "", ""]):
                failures.append(f"{labels[k]} at {row[0]} s: missing in one file only")
            continue
        for v, c in zip(p, cells):
            worst = max(worst, abs(v - float(c)) / max(1.0, abs(float(c))))
if worst > 2 ** -23:
    failures.append(f"a point differs from the CSV by {worst:.3g} (relative)")
print(f"c3d: {len(labels)} markers x {len(frames)} frames at {rate:g} Hz in {units}, {missing} "
      f"missing as in the CSV, worst relative difference {worst:.3g} (float32)")
for f in failures[:10]:
    print("FAIL " + f)
sys.exit(1 if failures else 0)
