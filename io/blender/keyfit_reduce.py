"""Reduce an action's keys with keyfit, in place: every F-Curve of the action is sampled at every
frame, fitted by the `keyfit` command (as a CSV: one column per F-Curve), and replaced by the
fitted keys, converted exactly as keyfit_import does. Euler rotations are fitted in degrees to the
rotation tolerance, locations to the position tolerance (in Blender units), every other property
to the position tolerance as it is.

Headless: reduce_action(obj, keyfit="keyfit", rotation_tolerance=0.5, position_tolerance="")
returns (keys before, keys after, the report's worst errors) or raises ReduceError.
"""
import csv
import json
import math
import os
import shutil
import subprocess
import tempfile

import bpy

try:
    from . import keyfit_import
except ImportError:  # run as a plain module (tests, headless scripts)
    import keyfit_import


class ReduceError(Exception):
    """Why an action could not be reduced; the action is then unchanged."""


def find_keyfit(setting=""):
    path = setting or shutil.which("keyfit")
    if not path or not os.access(path, os.X_OK):
        raise ReduceError(
            f"the keyfit command was not found ({setting or 'not on PATH'}): set its path in the "
            f"add-on's preferences")
    return path


def column_name(fc, i):
    """A CSV column keyfit reads with the right kind: BONE.Xrotation for an Euler angle (degrees),
    BONE.Xposition for a location; the rest as they are."""
    bone = fc.data_path.split('"')[1] if '"' in fc.data_path else fc.data_path
    axis = "XYZW"[fc.array_index] if fc.array_index < 4 else str(fc.array_index)
    if fc.data_path.endswith("rotation_euler"):
        return f"{bone}.{axis}rotation"
    if fc.data_path.endswith("location"):
        return f"{bone}.{axis}position"
    return f"{bone}.{fc.data_path.rsplit('.', 1)[-1]}_{axis}_{i}"


def reduce_action(obj, keyfit="", rotation_tolerance=0.5, position_tolerance="", frame_range=None):
    action = obj.animation_data.action if obj.animation_data else None
    if action is None or not action.fcurves:
        raise ReduceError(f"{obj.name} has no action with F-Curves to reduce")
    exe = find_keyfit(keyfit)
    scene = bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base
    first, last = frame_range or (int(math.floor(action.frame_range[0])),
                                  int(math.ceil(action.frame_range[1])))
    frames = list(range(first, last + 1))
    fcurves = list(action.fcurves)
    names = [column_name(fc, i) for i, fc in enumerate(fcurves)]
    if len(set(names)) != len(names):
        raise ReduceError("two F-Curves would share a channel name")
    before = sum(len(fc.keyframe_points) for fc in fcurves)
    times = [(frame - first) / fps for frame in frames]
    columns = []
    for fc in fcurves:
        degrees = fc.data_path.endswith("rotation_euler")
        columns.append([math.degrees(fc.evaluate(f)) if degrees else fc.evaluate(f)
                        for f in frames])
    with tempfile.TemporaryDirectory(prefix="keyfit_reduce_") as tmp:
        src = os.path.join(tmp, "action.csv")
        with open(src, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time"] + names)
            for r, t in enumerate(times):
                w.writerow([repr(t)] + [repr(col[r]) for col in columns])
        keys = os.path.join(tmp, "action.keys.json")
        report = os.path.join(tmp, "report.json")

        # Blender keeps keys and handles as float32 and evaluates them in float: --float32
        # leaves room for that in each channel that needs it.
        cmd = [exe, "fit", src, "-o", keys, "--report", report, "-q", "--float32",
               "--rotation-tolerance", str(rotation_tolerance)]
        if position_tolerance:
            cmd += ["--position-tolerance", str(position_tolerance)]
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0:
            raise ReduceError(f"keyfit fit failed (exit {run.returncode}): {run.stderr.strip()}")
        with open(report) as f:
            totals = json.load(f)["files"][0]
        data = keyfit_import.read_keyfile_any(keys)
    by_name = {c["name"]: c for c in data["channels"]}
    ft = 1.0 / fps
    start = 0.0
    for fc, name in zip(fcurves, names):
        c = by_name[name]
        scale = math.pi / 180 if fc.data_path.endswith("rotation_euler") else 1.0
        bkeys = keyfit_import.blender_keys(c["keys"], start, ft)
        for k in bkeys:
            k[0] += first - 1  # keyfit's frame 0 is the action's first frame
        fc.keyframe_points.clear()
        for m in list(fc.modifiers):
            fc.modifiers.remove(m)
        keyfit_import.fill_fcurve(fc, bkeys, scale, 0.0, c.get("pre", "constant"),
                                  c.get("post", "constant"))
    after = sum(len(fc.keyframe_points) for fc in fcurves)
    worst = max((ch["max_error"] / ch["tolerance"] for ch in totals["channels"]
                 if ch.get("tolerance")), default=0.0)
    return before, after, worst
