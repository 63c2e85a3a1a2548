#!/usr/bin/python3
"""Keys against the lower bound: fits every clip with `keyfit fit`, counts spans (keys - 1 per
channel, 1 for a one-key channel) and divides by what ../shared/tools/lower_bound.py reports for
the same tolerances (the fewest spans any piecewise cubic needs, even a discontinuous one).
The Euler filter is off: the bound is of the file's own channel values.

usage: bench/key_ratio.py [--keyfit build/keyfit] [--rot 0.5] [--pos 0.1] [--cache DIR] [FILE.bvh ...]
Needs python3-numpy and python3-scipy for lower_bound.py; lower bounds are cached in --cache.
"""
import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.join(HERE, "..", "..", "shared")


def lower_bound(path, rot, pos, cache):
    os.makedirs(cache, exist_ok=True)
    out = os.path.join(cache, f"{os.path.basename(path)}.{rot}.{pos}.json")
    if not os.path.exists(out):
        subprocess.run(["/usr/bin/python3", os.path.join(SHARED, "tools", "lower_bound.py"), path,
                        str(rot), str(pos), "--json", out], check=True, stdout=subprocess.DEVNULL)
    return json.load(open(out))["lower_bound_spans"]


def spans(keyfit, path, rot, pos, extra):
    with tempfile.TemporaryDirectory() as tmp:
        keys = os.path.join(tmp, "k.json")
        subprocess.run([keyfit, "fit", path, "-o", keys, "-q", "--euler-filter", "off",
                        "--rotation-tolerance", str(rot),
                        "--position-tolerance", str(pos)] + extra, check=True)
        doc = json.load(open(keys))
        return sum(max(1, len(c["keys"]) - 1) for c in doc["channels"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("files", nargs="*")
    ap.add_argument("--keyfit", default=os.path.join(HERE, "..", "build", "keyfit"))
    ap.add_argument("--rot", type=float, default=0.5)
    ap.add_argument("--pos", type=float, default=0.1)
    ap.add_argument("--cache", default=os.path.join(HERE, "..", "build", "lower_bound"))
    ap.add_argument("--extra", default="", help="more keyfit fit options, e.g. '--tangents smooth'")
    a = ap.parse_args()
    files = a.files or sorted(glob.glob(os.path.join(SHARED, "mocap", "*.bvh")))
    total_s = total_lb = 0
    print(f"{'clip':44} {'spans':>7} {'bound':>7} {'ratio':>6}")
    for f in files:
        s = spans(a.keyfit, f, a.rot, a.pos, a.extra.split())
        lb = lower_bound(f, a.rot, a.pos, a.cache)
        total_s += s
        total_lb += lb
        print(f"{os.path.basename(f)[:44]:44} {s:7d} {lb:7d} {s / lb:6.2f}")
    print(f"{'total':44} {total_s:7d} {total_lb:7d} {total_s / total_lb:6.2f}")


if __name__ == "__main__":
    sys.exit(main())
