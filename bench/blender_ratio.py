#!/usr/bin/python3
"""keyfit fit against Blender 3.4's F-Curve decimate on one clip, side by side: ROUNDS times, one
Blender decimate (../shared/peers/blender/blender_decimate.sh, its decimation time alone) then
RUNS keyfit commands (the whole process, one thread); prints each round's times and ratio, and
the median round's ratio. The issue 24 target is 100x.

usage: bench/blender_ratio.py [--keyfit build/keyfit] [--rounds 6] [--runs 8] [--margin 0.00873]
                              [CLIP.bvh]
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.join(HERE, "..", "..", "shared")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("clip", nargs="?",
                    default=os.path.join(SHARED, "mocap", "cmu_01_01_jumps_fairmotion.bvh"))
    ap.add_argument("--keyfit", default=os.path.join(HERE, "..", "build", "keyfit"))
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--margin", default="0.00873")  # 0.5 degrees in radians
    a = ap.parse_args()
    decimate = os.path.join(SHARED, "peers", "blender", "blender_decimate.sh")
    ratios = []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.rounds):
            b = subprocess.run([decimate, a.clip, a.margin, os.path.join(tmp, "decimated")],
                               capture_output=True, text=True)
            m = re.search(r"decimate=([0-9.]+)s", b.stdout + b.stderr)
            if not m:
                sys.exit(f"no decimate time from Blender:\n{b.stdout}{b.stderr}")
            blender = float(m.group(1))
            times = []
            for _ in range(a.runs):
                t = time.perf_counter()
                subprocess.run([a.keyfit, "fit", a.clip, "-o", os.path.join(tmp, "k.keys.json"),
                                "--threads", "1", "-q"], check=True)
                times.append(time.perf_counter() - t)
            keyfit = statistics.median(times)
            ratios.append(blender / keyfit)
            print(f"round {r}: Blender decimate {blender:.2f} s, keyfit median of {a.runs} "
                  f"{keyfit:.4f} s (min {min(times):.4f}), {blender / keyfit:.0f}x", flush=True)
    print(f"median round: {statistics.median(ratios):.0f}x (target 100x)")


if __name__ == "__main__":
    sys.exit(main())
