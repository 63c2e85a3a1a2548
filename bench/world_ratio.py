#!/usr/bin/python3
"""Keys with --world-tolerance against the best single per-channel rotation tolerance that
reaches the same world error.

For each clip: D = --height-share of the skeleton's rest extent (keyfit info), in file units.
keyfit fits once with --world-tolerance D; then a bisection over --rotation-tolerance (position
channels at D / sqrt 3, the most a translation may err) finds the loosest uniform tolerance whose
fit keeps every joint and End Site within D, measured by keyfit's forward kinematics on the file
as written. Prints both key counts and their ratio (target: <= 0.6).

--distance D (file units) in place of --height-share: D itself on every clip (0.1 on clips in cm is
1 mm).

usage: bench/world_ratio.py [--keyfit build/keyfit] [--height-share 0.005 | --distance D] [FILE.bvh ...]
"""
import argparse
import glob
import json
import math
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.join(HERE, "..", "..", "shared")


def fit(keyfit, path, args):
    with tempfile.TemporaryDirectory() as tmp:
        keys, report = os.path.join(tmp, "k.json"), os.path.join(tmp, "r.json")
        subprocess.run([keyfit, "fit", path, "-o", keys, "-q", "--report", report] + args,
                       check=True)
        totals = json.load(open(report))["files"][0]["totals"]
        return totals["keys"], totals["max_world_distance"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("files", nargs="*")
    ap.add_argument("--keyfit", default=os.path.join(HERE, "..", "build", "keyfit"))
    ap.add_argument("--height-share", type=float, default=0.005)
    ap.add_argument("--distance", type=float, default=0.0)
    ap.add_argument("--position-per-degree", type=float, default=0.0)
    ap.add_argument("--steps", type=int, default=12)
    a = ap.parse_args()
    files = a.files or sorted(glob.glob(os.path.join(SHARED, "mocap", "*.bvh")))
    print(f"{'clip':40} {'D':>9} {'world keys':>10} {'uniform deg':>11} {'uniform keys':>12} {'ratio':>6}")
    total_w = total_u = 0
    for f in files:
        info = subprocess.run([a.keyfit, "info", f], check=True, capture_output=True, text=True).stdout
        extent = float(re.search(r"rest extent: ([0-9.eE+-]+)", info).group(1))
        d = a.distance if a.distance > 0 else a.height_share * extent
        pos = ["--position-tolerance", f"{d / math.sqrt(3):.9g}"]
        world_keys, world_err = fit(a.keyfit, f, ["--world-tolerance", f"{d:.9g}"])
        assert world_err <= d, (f, world_err, d)
        lo, hi = 1e-4, 10.0  # lo reaches D (assumed), hi does not
        best = None
        for _ in range(a.steps):
            mid = math.sqrt(lo * hi)
            if a.position_per_degree > 0:
                pos = ["--position-tolerance", f"{mid * a.position_per_degree:.9g}"]
            keys, err = fit(a.keyfit, f, ["--rotation-tolerance", f"{mid:.9g}"] + pos)
            if err <= d:
                lo, best = mid, keys
            else:
                hi = mid
        if best is None:
            if a.position_per_degree > 0:
                pos = ["--position-tolerance", f"{lo * a.position_per_degree:.9g}"]
            best, _ = fit(a.keyfit, f, ["--rotation-tolerance", f"{lo:.9g}"] + pos)
        total_w += world_keys
        total_u += best
        print(f"{os.path.basename(f)[:40]:40} {d:9.4g} {world_keys:10d} {lo:11.4g} {best:12d} "
              f"{world_keys / best:6.2f}")
    print(f"{'total':40} {'':9} {total_w:10d} {'':11} {total_u:12d} {total_w / total_u:6.2f}")


if __name__ == "__main__":
    sys.exit(main())
