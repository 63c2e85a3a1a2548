"""Import a keyfit keyframe file (.keys.json) into Blender, exactly: one armature, one action whose
F-Curves hold keyfit's keys, one Blender key per keyfit key.

Blender 3.4 and later. As an add-on (File > Import > keyfit keyframes), or headless:

    blender -b --factory-startup --python io/blender/keyfit_import.py -- KEYS.json OUT.blend

which imports and saves (exit 1 with a message on stderr on any error, nothing saved).

Why it is exact (keyfit's docs/blender.md says more):
- A Hermite span is a Bezier span whose handles sit at one third of the span with the key's
  slope: FREE handles (their types set before their coordinates) keep them where they are put.
- Each bone's rest orientation is a signed permutation of the source's axes (bones along the main
  axis towards their child, roll 0; an ASF axis frame is folded in), so every Euler channel maps to
  one F-Curve of rotation_euler, negated or not, and every position channel to one of location,
  linearly; the Euler order becomes the Blender mode that applies the same axes in the same order.
- The BVH-to-Blender axis change (Y up to Z up) is the object's rotation, not applied.
- Source frame k is Blender frame 1 + k (the stock BVH importer's convention); the scene's frame
  rate is the source's.
"""
import json
import math
import os
import sys

import bpy
import mathutils

SUPPORTED_VERSION = 1
BVH_AXES = {"Xrotation": 0, "Yrotation": 1, "Zrotation": 2}
BVH_POSITIONS = {"Xposition": 0, "Yposition": 1, "Zposition": 2}


class KeyfitImportError(Exception):
    """A keyframe file that cannot be imported: the message names the file and the place."""


# --- reading ---------------------------------------------------------------------------------

def read_keyfile(path):
    """A keyframe file with a skeleton and uniform times, checked."""
    return read_keyfile_any(path, require_skeleton=True)


def read_keyfile_any(path, require_skeleton=False):
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except OSError as e:
        raise KeyfitImportError(f"{path}: cannot read the file: {e.strerror}")
    except ValueError as e:
        raise KeyfitImportError(f"{path}: not JSON: {e}")
    if not isinstance(data, dict) or data.get("format") != "keyfit":
        raise KeyfitImportError(f"{path}: not a keyfit keyframe file (no \"format\": \"keyfit\")")
    version = data.get("version")
    if not isinstance(version, int) or version > SUPPORTED_VERSION:
        raise KeyfitImportError(
            f"{path}: version {version}: this add-on reads keyframe files up to version "
            f"{SUPPORTED_VERSION}; update it")
    source = data.get("source", {})
    joints = source.get("skeleton", {}).get("joints")
    if require_skeleton and not joints:
        raise KeyfitImportError(
            f"{path}: source.skeleton: no skeleton (fit a BVH, an ASF/AMC or a CSV with "
            f"--skeleton); Blender needs one for an armature")
    if require_skeleton and not source.get("frame_time_s"):
        raise KeyfitImportError(f"{path}: source.frame_time_s: the source's times are not uniform")
    channels = data.get("channels")
    if not isinstance(channels, list):
        raise KeyfitImportError(f"{path}: channels: missing")
    for i, c in enumerate(channels):
        keys = c.get("keys")
        if not isinstance(keys, list) or not keys:
            raise KeyfitImportError(f"{path}: channels[{i}]: no keys")
        for k, key in enumerate(keys):
            for member in ("t", "v", "in", "out"):
                if not isinstance(key.get(member), (int, float)):
                    raise KeyfitImportError(f"{path}: channels[{i}].keys[{k}].{member}: not a number")
            if k and not key["t"] > keys[k - 1]["t"]:
                raise KeyfitImportError(f"{path}: channels[{i}].keys[{k}]: time not increasing")
    return data


# --- the armature ----------------------------------------------------------------------------

def main_axis(v):
    """The signed unit axis nearest vector v (+Y for a zero vector)."""
    if v.length < 1e-12:
        return mathutils.Vector((0, 1, 0))
    i = max(range(3), key=lambda a: abs(v[a]))
    out = mathutils.Vector((0, 0, 0))
    out[i] = 1 if v[i] > 0 else -1
    return out


def permutation_towards(direction):
    """A rotation matrix, a signed permutation of the axes, taking +Y (a bone's own axis) to
    `direction` (a signed unit axis)."""
    y = direction
    if abs(y[1]) > 0.5:  # +Y: identity; -Y: half a turn about Z
        x = mathutils.Vector((y[1], 0, 0))
        z = mathutils.Vector((0, 0, 1))
    elif abs(y[0]) > 0.5:
        x = mathutils.Vector((0, -y[0], 0))
        z = mathutils.Vector((0, 0, 1))
    else:
        x = mathutils.Vector((1, 0, 0))
        z = mathutils.Vector((0, -y[2], 0))
    return mathutils.Matrix((x, y, z)).transposed()  # columns: the bone's X, Y, Z


def build_armature(name, joints, scale):
    """One bone per joint (End Sites are tails); returns the object and, per joint, the rest
    rotation B (armature space) its bone has."""
    arm = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, arm)
    bpy.context.scene.collection.objects.link(obj)
    obj.rotation_euler = (math.pi / 2, 0, 0)  # the source's Y up is Blender's Z up
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    heads, rest = {}, {}
    children = {i: [] for i in range(len(joints))}
    for i, j in enumerate(joints):
        if j.get("parent", -1) >= 0:
            children[j["parent"]].append(i)
    for i, j in enumerate(joints):
        offset = mathutils.Vector(j.get("offset", (0, 0, 0))) * scale
        p = j.get("parent", -1)
        heads[i] = offset if p < 0 else heads[p] + offset
    edit = {}
    for i, j in enumerate(joints):
        if j.get("end_site"):
            continue
        kids = children[i]
        toward = mathutils.Vector(joints[kids[0]]["offset"]) * scale if kids else mathutils.Vector()
        length = max(toward.length, 1e-3 * scale if scale else 1e-3)
        direction = main_axis(toward)
        axis = j.get("axis", [1, 0, 0, 0])
        a = mathutils.Quaternion(axis).to_matrix()
        b = a @ permutation_towards(direction) if j.get("axis") else permutation_towards(direction)
        eb = arm.edit_bones.new(j["name"])
        eb.head, eb.tail = (0, 0, 0), (0, 1, 0)  # a new bone has no length, hence no direction
        m = b.to_4x4()
        m.translation = heads[i]
        eb.matrix = m
        eb.length = length
        if j.get("parent", -1) >= 0 and joints[j["parent"]]["name"] in edit:
            eb.parent = edit[joints[j["parent"]]["name"]]
        edit[j["name"]] = eb
        rest[i] = (b, permutation_towards(direction))
    bpy.ops.object.mode_set(mode="OBJECT")
    return obj, rest


# --- channels to F-Curves --------------------------------------------------------------------

def hermite(p0, m0, p1, m1, dt, u):
    """The Hermite span (slopes per second, dt seconds) at u in [0, 1], and its derivative per
    second."""
    u2, u3 = u * u, u * u * u
    v = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 * dt + (-2 * u3 + 3 * u2) * p1 + \
        (u3 - u2) * m1 * dt
    d = ((6 * u2 - 6 * u) * p0 + (3 * u2 - 4 * u + 1) * m0 * dt + (-6 * u2 + 6 * u) * p1 +
         (3 * u2 - 2 * u) * m1 * dt) / dt
    return v, d


def effective_slopes(keys):
    """Each key's in and out slope as keyfit's Channel computes them from the tangent rules
    (fit/channel.cc, Channel::Precompute): the file's slopes for `fixed`, the rule's otherwise."""
    n = len(keys)
    arriving = [k.get("v_in", k["v"]) for k in keys]
    out = []
    for k, key in enumerate(keys):
        prev, nxt = k > 0, k + 1 < n
        s_in = (arriving[k] - keys[k - 1]["v"]) / (key["t"] - keys[k - 1]["t"]) if prev else None
        s_out = (arriving[k + 1] - key["v"]) / (keys[k + 1]["t"] - key["t"]) if nxt else None
        d_in = s_in if prev else (s_out if nxt else 0.0)
        d_out = s_out if nxt else d_in
        interior = prev and nxt and "v_in" not in key
        catmull = (arriving[k + 1] - keys[k - 1]["v"]) / (keys[k + 1]["t"] - keys[k - 1]["t"]) \
            if interior else 0.0

        def slope(rule, linear, stored):
            if rule in ("flat", "step"):
                return 0.0
            if rule == "linear":
                return linear
            if rule == "smooth":
                return catmull if interior else linear
            if rule == "clamped":
                if not interior:
                    return linear
                if d_in * d_out <= 0:
                    return 0.0
                limit = 3.0 * min(abs(d_in), abs(d_out))
                return math.copysign(min(abs(catmull), limit), d_in)
            return stored

        out.append((slope(key.get("in_rule", "fixed"), d_in, key["in"]),
                    slope(key.get("out_rule", "fixed"), d_out, key["out"])))
    return out


def blender_keys(keys, start, frame_time):
    """keyfit keys as Blender keys: (frame, value, in slope per frame, out slope per frame,
    constant after). A jump becomes a CONSTANT key at the last frame before it (the arriving span
    cut there: a sub-span of a cubic is a cubic) and the key at the jump."""
    slopes = effective_slopes(keys)
    keys = [dict(key, **{"in": i, "out": o}) for key, (i, o) in zip(keys, slopes)]
    out = []
    for k, key in enumerate(keys):
        t = key["t"]
        step_after = key.get("out_rule") == "step" or (
            k + 1 < len(keys) and keys[k + 1].get("in_rule") == "step")
        if "v_in" in key and k > 0 and out:
            prev = keys[k - 1]
            frame_before = math.ceil((t - start) / frame_time - 1e-9) - 1  # last frame before t
            t_before = start + frame_before * frame_time
            if t_before > prev["t"] and not out[-1][4]:
                dt = t - prev["t"]
                v, d = hermite(prev["v"], prev["out"], key["v_in"], key["in"], dt,
                               (t_before - prev["t"]) / dt)
                out.append([1 + frame_before, v, d * frame_time, 0.0, True])
            else:
                out[-1][4] = True  # no frame in the arriving span: hold the previous key
        out.append([1 + (t - start) / frame_time, key["v"], key["in"] * frame_time,
                    key["out"] * frame_time, step_after])
    return out


def fill_fcurve(fc, bkeys, sign, offset, pre, post):
    n = len(bkeys)
    fc.keyframe_points.add(n)
    for i, (frame, v, din, dout, constant) in enumerate(bkeys):
        kp = fc.keyframe_points[i]
        kp.interpolation = "CONSTANT" if constant else "BEZIER"
        kp.handle_left_type = "FREE"
        kp.handle_right_type = "FREE"
        value = sign * (v - offset)
        kp.co = (frame, value)
        left = (frame - bkeys[i - 1][0]) / 3 if i > 0 else 1.0
        right = (bkeys[i + 1][0] - frame) / 3 if i + 1 < n else 1.0
        # Outer handles give linear extrapolation its slope; a constant end's is flat.
        sl = sign * din if (i > 0 or pre == "linear") else 0.0
        sr = sign * dout if (i + 1 < n or post == "linear") else 0.0
        kp.handle_left = (frame - left, value - sl * left)
        kp.handle_right = (frame + right, value + sr * right)
    fc.extrapolation = "LINEAR" if "linear" in (pre, post) else "CONSTANT"
    modes = {"cycle": "REPEAT", "cycle_offset": "REPEAT_OFFSET", "bounce": "MIRROR"}
    if pre in modes or post in modes:
        mod = fc.modifiers.new("CYCLES")
        mod.mode_before = modes.get(pre, "NONE")
        mod.mode_after = modes.get(post, "NONE")


def open_cycles(channels):
    """The channels that cycle after their keys with different first and last values. keyfit's
    cycle is its first value at each period boundary after the keys (t = last + k * period); Blender's
    Cycles modifier evaluates a boundary at the last key, and nothing in Blender moves it (the
    Cycles modifier must be first in the stack, and every later modifier sees the cycled time, so
    it cannot tell a boundary from the last key itself). Those frames, and only those, differ."""
    return [c["name"] for c in channels if c.get("post") == "cycle" and len(c["keys"]) > 1
            and c["keys"][0]["v"] != c["keys"][-1]["v"]]


def import_keyfile(path, context=None, warn=None):
    """Imports path; returns the armature object. Raises KeyfitImportError, leaving nothing.
    warn(message) hears what Blender will play differently (open cycles); default: stderr."""
    data = read_keyfile(path)
    if warn is None:
        def warn(message):
            print(f"keyfit import: warning: {message}", file=sys.stderr)
    source = data["source"]
    joints = source["skeleton"]["joints"]
    frame_time = source["frame_time_s"]
    start = source.get("start_time_s", 0.0)
    by_dof = {}  # (joint, BVH keyword) -> channel: an ASF's are named bone.rx, a BVH's Joint.Xrotation
    for i, c in enumerate(data["channels"]):
        by_dof[(c.get("joint"), c.get("dof"))] = (i, c)
    # Check everything before creating anything.
    plan = []
    for ji, j in enumerate(joints):
        if j.get("end_site"):
            continue
        rotations = [ch for ch in j.get("channels", []) if ch in BVH_AXES]
        if len(set(rotations)) != len(rotations):
            raise KeyfitImportError(f"{path}: joint '{j['name']}': a rotation axis repeats")
        if j.get("axis") and any(ch in BVH_POSITIONS for ch in j.get("channels", [])):
            raise KeyfitImportError(
                f"{path}: joint '{j['name']}': position channels under an axis frame")
        for ch in j.get("channels", []):
            if (j["name"], ch) not in by_dof:
                raise KeyfitImportError(
                    f"{path}: joint '{j['name']}': no channel '{j['name']}.{ch}' (its {ch})")
            plan.append((ji, ch, by_dof[(j["name"], ch)][1]))
    name = os.path.splitext(os.path.splitext(os.path.basename(path))[0])[0]
    scene = bpy.context.scene
    fps = 1.0 / frame_time
    scene.render.fps = max(1, round(fps))
    scene.render.fps_base = scene.render.fps / fps
    obj, rest = build_armature(name, joints, 1.0)
    mapping = {}
    try:
        obj.animation_data_create()
        action = bpy.data.actions.new(name)
        obj.animation_data.action = action
        frames = source.get("frame_count", 1)
        scene.frame_start = 1
        scene.frame_end = max(1, frames)
        for ji, j in enumerate(joints):
            if j.get("end_site"):
                continue
            pb = obj.pose.bones[j["name"]]
            _, p = rest[ji]
            pinv = p.transposed()  # the bone's axes in the source's (or axis frame's) terms
            rotations = [ch for ch in j.get("channels", []) if ch in BVH_AXES]
            order = []
            for ch in rotations:
                axis = mathutils.Vector((0, 0, 0))
                axis[BVH_AXES[ch]] = 1
                local = pinv @ axis
                i = max(range(3), key=lambda a: abs(local[a]))
                order.append((ch, i, 1.0 if local[i] > 0 else -1.0))
            used = [i for _, i, _ in order]
            missing = [i for i in range(3) if i not in used]
            # Listed Z X Y is R = Rz Rx Ry: Y applied first; Blender's mode names the first first.
            axes_first_first = [i for _, i, _ in reversed(order)] + missing
            pb.rotation_mode = "".join("XYZ"[i] for i in axes_first_first) if rotations else "XYZ"
            for ji2, ch, c in [x for x in plan if x[0] == ji]:
                keys = blender_keys(c["keys"], start, frame_time)
                pre, post = c.get("pre", "constant"), c.get("post", "constant")
                if ch in BVH_AXES:
                    _, i, sign = next(o for o in order if o[0] == ch)
                    fc = action.fcurves.new(f'pose.bones["{j["name"]}"].rotation_euler',
                                            index=i, action_group=j["name"])
                    fill_fcurve(fc, keys, sign * math.pi / 180, 0.0, pre, post)
                    mapping[c["name"]] = (fc.data_path, i, sign * math.pi / 180, 0.0)
                else:
                    a = BVH_POSITIONS[ch]
                    axis = mathutils.Vector((0, 0, 0))
                    axis[a] = 1
                    local = pinv @ axis
                    i = max(range(3), key=lambda q: abs(local[q]))
                    fc = action.fcurves.new(f'pose.bones["{j["name"]}"].location', index=i,
                                            action_group=j["name"])
                    sign = 1.0 if local[i] > 0 else -1.0
                    fill_fcurve(fc, keys, sign, j["offset"][a], pre, post)
                    mapping[c["name"]] = (fc.data_path, i, sign, j["offset"][a])
        obj["keyfit_source"] = source.get("file", "")
        # Channel name -> F-Curve (data path, index) and the map value = sign * (keyfit - offset).
        obj["keyfit_channels"] = json.dumps(mapping)
        opened = open_cycles(data["channels"])
        obj["keyfit_open_cycles"] = json.dumps(opened)
        if opened:
            shown = ", ".join(opened[:5]) + (f" and {len(opened) - 5} more" if len(opened) > 5 else "")
            warn(f"{path}: {len(opened)} channel(s) cycle after their keys with different first and "
                 f"last values ({shown}): at each period boundary Blender plays the last value, "
                 f"keyfit the first (Blender's Cycles modifier cannot be told otherwise); every "
                 f"other frame is exact")
    except Exception:
        bpy.data.objects.remove(obj)
        raise
    return obj


def main(argv):
    if len(argv) != 2:
        print("usage: blender -b --factory-startup --python keyfit_import.py -- KEYS.json OUT.blend",
              file=sys.stderr)
        return 2
    keys, out = argv
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    try:
        import_keyfile(keys)
    except KeyfitImportError as e:
        print(f"keyfit import: {e}", file=sys.stderr)
        return 1
    bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(out))
    return 0


if __name__ == "__main__":
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    sys.exit(main(args))
