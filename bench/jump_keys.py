#!/usr/bin/python3
"""Jump keys and keys with and without the Euler filter (`keyfit fit --euler-filter on|off`), on
every clip in ../shared/mocap (or the files given), at the default tolerances.

usage: bench/jump_keys.py [--keyfit build/keyfit] [FILE.bvh ...]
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


def fit(keyfit, path, mode):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "k.json")
        subprocess.run([keyfit, "fit", path, "-o", out, "-q", "--euler-filter", mode], check=True)
        doc = json.load(open(out))
        keys = sum(len(c["keys"]) for c in doc["channels"])
        jumps = sum(1 for c in doc["channels"] for k in c["keys"] if "v_in" in k)
        return keys, jumps, len(doc["source"].get("euler_filtered_joints", []))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("files", nargs="*")
    ap.add_argument("--keyfit", default=os.path.join(HERE, "..", "build", "keyfit"))
    a = ap.parse_args()
    files = a.files or sorted(glob.glob(os.path.join(SHARED, "mocap", "*.bvh")))
    print(f"{'clip':40} {'keys off':>8} {'jumps off':>9} {'keys on':>8} {'jumps on':>8} {'filtered joints':>15}")
    for f in files:
        k0, j0, _ = fit(a.keyfit, f, "off")
        k1, j1, n = fit(a.keyfit, f, "on")
        print(f"{os.path.basename(f)[:40]:40} {k0:8d} {j0:9d} {k1:8d} {j1:8d} {n:15d}")


if __name__ == "__main__":
    sys.exit(main())
