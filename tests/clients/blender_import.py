"""keyfit's Blender add-on, checked inside Blender: a keyframe file imported with
io/blender/keyfit_import.py must play, at every source frame, as keyfit's own evaluation of the
keys (its baked BVH): every bone's head and every joint's rotation, by Blender's own pose
evaluation, against forward kinematics of the baked BVH computed here.

  blender -b --factory-startup -noaudio --python-exit-code 3 --python blender_import.py -- \
      KEYS.json BAKED.bvh [FRAMES_BEFORE BAKED.csv]

FRAMES_BEFORE: BAKED.bvh starts that many frames before the source (extrapolation before and,
baked far enough, after). BAKED.csv (the same frames as a CSV of every channel): every F-Curve is
also compared with its channel at every frame. One difference is known and allowed there: at an
exact period boundary after the keys, a `cycle` channel whose first and last values differ is
its first value in keyfit and its last in Blender (the Cycles modifier's REPEAT); the import must
have warned of each such channel.
"""
import csv
import json
import math
import os
import sys

import bpy
import mathutils

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "io", "blender"))
import keyfit_import  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:]
keys_path, baked_path = args[0], args[1]
outside = int(args[2]) if len(args) > 2 else 0


def parse_bvh(path):
    tokens = open(path).read().split()
    i, joints, stack = 0, [], []
    while tokens[i] != "MOTION":
        t = tokens[i]
        i += 1
        if t in ("ROOT", "JOINT"):
            joints.append({"name": tokens[i], "parent": stack[-1] if stack else -1, "channels": []})
            i += 1
        elif t == "End":
            joints.append({"name": None, "parent": stack[-1], "channels": [], "end": True})
            i += 1
        elif t == "{":
            stack.append(len(joints) - 1)
        elif t == "}":
            stack.pop()
        elif t == "OFFSET":
            joints[-1]["offset"] = [float(x) for x in tokens[i:i + 3]]
            i += 3
        elif t == "CHANNELS":
            n = int(tokens[i])
            joints[-1]["channels"] = tokens[i + 1:i + 1 + n]
            i += 1 + n
    frames = int(tokens[i + 2])
    per = sum(len(j["channels"]) for j in joints)
    values = [float(x) for x in tokens[i + 6:i + 6 + frames * per]]
    return joints, frames, per, values


def fk(joints, row):
    pos, rot, c = [], [], 0
    for j in joints:
        t = mathutils.Vector(j["offset"])
        r = mathutils.Matrix.Identity(3)
        for ch in j["channels"]:
            v = row[c]
            c += 1
            if ch.endswith("position"):
                t["XYZ".index(ch[0])] = v
            else:
                r = r @ mathutils.Matrix.Rotation(math.radians(v), 3, ch[0])
        if j["parent"] < 0:
            pos.append(t)
            rot.append(r)
        else:
            pos.append(pos[j["parent"]] + rot[j["parent"]] @ t)
            rot.append(rot[j["parent"]] @ r)
    return pos, rot


for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
obj = keyfit_import.import_keyfile(keys_path)
joints, frames, per, values = parse_bvh(baked_path)
channel_failures, skip = [], set()
if len(args) > 3:
    rows = list(csv.reader(open(args[3])))
    head, rows = rows[0], [[float(x) for x in r] for r in rows[1:]]
    data = json.load(open(keys_path))
    ft = data["source"]["frame_time_s"]
    mapping = json.loads(obj["keyfit_channels"])
    action = obj.animation_data.action
    boundaries = 0
    boundary_channels = set()
    for c in data["channels"]:
        path, index, sign, offset = mapping[c["name"]]
        fc = action.fcurves.find(path, index=index)
        col = head.index(c["name"])
        first, last = c["keys"][0], c["keys"][-1]
        period = last["t"] - first["t"]
        for r in rows:
            t = r[0]
            want, got = sign * (r[col] - offset), fc.evaluate(1 + t / ft)
            if abs(got - want) <= 1e-4 * max(1.0, abs(want)):
                continue
            k = (t - first["t"]) / period
            # After the keys only: before them both give the first value at a boundary.
            at_boundary = abs(k - round(k)) < 1e-6 and k > 1
            if at_boundary and c.get("post") == "cycle" and first["v"] != last.get("v"):
                boundaries += 1
                boundary_channels.add(c["name"])
                skip.add(round(t / ft))
                continue
            channel_failures.append(f"{c['name']} at {t:.3g} s: Blender {got:.6g}, keyfit {want:.6g}")
    warned = set(json.loads(obj["keyfit_open_cycles"]))
    print(f"blender: {len(data['channels'])} F-Curves x {len(rows)} frames against keyfit's "
          f"channels: {len(channel_failures)} differ ({boundaries} at cycle boundaries of "
          f"{len(boundary_channels)} open cycles, all of them warned of: {sorted(warned)})")
    if boundary_channels - warned:
        channel_failures.append(f"not warned of: {sorted(boundary_channels - warned)}")
    if not boundary_channels:
        channel_failures.append("the synthetic file has no open cycle boundary on a frame")
    for f in channel_failures[:10]:
        print("FAIL " + f)

scene = bpy.context.scene
worst_d, worst_a, where_d, where_a = 0.0, 0.0, "", ""
for f in range(frames):
    if f - outside in skip:
        continue
    # Blender frame 1 + k is source frame k; the baked range may start `outside` frames early.
    scene.frame_set(1 + f - outside)
    pos, rot = fk(joints, values[f * per:(f + 1) * per])
    for k, j in enumerate(joints):
        if j.get("end"):
            continue
        pb = obj.pose.bones[j["name"]]
        d = (pb.head - pos[k]).length
        joint_rot = pb.matrix.to_3x3() @ pb.bone.matrix_local.to_3x3().inverted()
        # The angle of the difference from its quaternion: acos of the trace loses half the
        # digits of Blender's float32 matrices near 0.
        q = (joint_rot.transposed() @ rot[k]).to_quaternion()
        a = math.degrees(2 * math.atan2(math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z), abs(q.w)))
        if d > worst_d:
            worst_d, where_d = d, f"{j['name']}, frame {f - outside}"
        if a > worst_a:
            worst_a, where_a = a, f"{j['name']}, frame {f - outside}"
print(f"blender: {len(obj.pose.bones)} bones x {frames} frames against keyfit's baked BVH: "
      f"worst head {worst_d:.3g} units ({where_d}), worst rotation {worst_a:.3g} deg ({where_a})")
size = max(1.0, max(abs(x) for p in pos for x in p))
ok = worst_d <= 1e-3 * max(1.0, size / 100) and worst_a <= 1e-3 and not channel_failures
sys.exit(0 if ok else 1)
