#!/usr/bin/env python3
"""Writes the small glTF files of testdata/gltf: one for each kind of real asset keyfit once got
wrong (Mixamo rigs in centimetres under a 0.01 root, a rig exported in centimetres under an
unscaled root, three.js-style armature scales, node and animated scales, matrix nodes, STEP,
CUBICSPLINE and sparse LINEAR sources, several animations, morph weights, a required extension
keyfit does not know, keys spanning more time than keyfit measures). Standard library only; each file one .gltf with its buffer as a data: URI.

    python3 testdata/gltf/make_gltf.py [OUT_DIR]

The files are the project's own (made here), so they live in the repository; this script is how
they were made. draco_mesh.gltf is made by make_draco.mjs (it needs the Draco encoder)."""

import base64
import json
import math
import os
import struct
import sys

OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))


class Builder:
    def __init__(self):
        self.doc = {"asset": {"version": "2.0", "generator": "keyfit testdata/gltf/make_gltf.py"},
                    "scene": 0, "scenes": [{"nodes": []}], "nodes": [], "accessors": [],
                    "bufferViews": []}
        self.bin = bytearray()

    def node(self, name, parent=None, **fields):
        n = {"name": name}
        n.update(fields)
        self.doc["nodes"].append(n)
        i = len(self.doc["nodes"]) - 1
        if parent is None:
            self.doc["scenes"][0]["nodes"].append(i)
        else:
            self.doc["nodes"][parent].setdefault("children", []).append(i)
        return i

    def view(self, data, target=None):
        while len(self.bin) % 4:
            self.bin.append(0)
        v = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if target:
            v["target"] = target
        self.bin += data
        self.doc["bufferViews"].append(v)
        return len(self.doc["bufferViews"]) - 1

    def floats(self, values, type_, count, min_max=False, target=None):
        f32 = [struct.unpack("<f", struct.pack("<f", x))[0] for x in values]
        view = self.view(struct.pack("<%df" % len(f32), *f32), target)
        a = {"bufferView": view, "componentType": 5126, "count": count, "type": type_}
        if min_max:
            n = len(f32) // count
            a["min"] = [min(f32[i::n]) for i in range(n)]
            a["max"] = [max(f32[i::n]) for i in range(n)]
        self.doc["accessors"].append(a)
        return len(self.doc["accessors"]) - 1

    def shorts(self, values, type_, count, target=None):
        view = self.view(struct.pack("<%dH" % len(values), *values), target)
        self.doc["accessors"].append({"bufferView": view, "componentType": 5123, "count": count,
                                      "type": type_})
        return len(self.doc["accessors"]) - 1

    def cube(self, name, half, targets=0):
        """A cube mesh (8 corners, 12 triangles); with morph targets that move its corners."""
        pos = []
        for k in range(8):
            pos += [half if k & 1 else -half, half if k & 2 else -half, half if k & 4 else -half]
        faces = [0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5]
        prim = {"attributes": {"POSITION": self.floats(pos, "VEC3", 8, True, 34962)},
                "indices": self.shorts(faces, "SCALAR", len(faces), 34963)}
        if targets:
            prim["targets"] = []
            for t in range(targets):
                d = [0.0] * 24
                for k in range(8):
                    d[k * 3 + t % 3] = half * 0.5 * (1 if k & (1 << (t % 3)) else -1)
                prim["targets"].append({"POSITION": self.floats(d, "VEC3", 8, True, 34962)})
        mesh = {"name": name, "primitives": [prim]}
        if targets:
            mesh["weights"] = [0.0] * targets
        self.doc.setdefault("meshes", []).append(mesh)
        return len(self.doc["meshes"]) - 1

    def animation(self, name, channels):
        """channels: (node, path, interpolation, times, values or an accessor, accessor type)."""
        anim = {"name": name, "channels": [], "samplers": []}
        for node, path, interpolation, times, values, type_ in channels:
            inp = self.floats(times, "SCALAR", len(times), True)
            if isinstance(values, int):  # an accessor made by the caller
                out = values
            else:
                count = len(values) // {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[type_]
                out = self.floats(values, type_, count)
            anim["samplers"].append({"input": inp, "output": out, "interpolation": interpolation})
            anim["channels"].append({"sampler": len(anim["samplers"]) - 1,
                                     "target": {"node": node, "path": path}})
        self.doc.setdefault("animations", []).append(anim)

    def write(self, name, extra=None):
        while len(self.bin) % 4:
            self.bin.append(0)
        self.doc["buffers"] = [{"byteLength": len(self.bin), "uri":
                                "data:application/octet-stream;base64," +
                                base64.b64encode(bytes(self.bin)).decode()}]
        if extra:
            self.doc.update(extra)
        with open(os.path.join(OUT, name), "w") as f:
            json.dump(self.doc, f, indent=1)
            f.write("\n")


def quat(axis, degrees):
    h = math.radians(degrees) / 2
    n = math.sqrt(sum(a * a for a in axis))
    return [axis[0] / n * math.sin(h), axis[1] / n * math.sin(h), axis[2] / n * math.sin(h),
            math.cos(h)]


def times(fps, seconds):
    return [k / fps for k in range(int(round(fps * seconds)) + 1)]


def rotation_track(ts, axis, amplitude, hz, phase=0.0):
    out = []
    for t in ts:
        out += quat(axis, amplitude * math.sin(2 * math.pi * hz * t + phase))
    return out


def soldier(name, armature_scale, hips_scale=1.0):
    """A Mixamo-like rig in centimetres: Hips 97.94 above the ground, legs, spine, head; a camera
    with a rotation no animation drives; an end bone 1e-7 from identity; a rigid box on the
    spine. hips_scale multiplies the Hips translation keys only (the wrong file keyfit once wrote:
    keys in metres, the rest in centimetres)."""
    b = Builder()
    b.node("Camera", translation=[700, 500, 600], rotation=quat([-0.5, 1, 0.2], 40))
    arm = b.node("Armature", rotation=[0.70710678, 0, 0, 0.70710678],
                 scale=[armature_scale] * 3)
    hips = b.node("Hips", arm, translation=[0, 97.94, 0])
    spine = b.node("Spine", hips, translation=[0, 10, 0], mesh=b.cube("Chest", 15))
    head = b.node("Head", spine, translation=[0, 50, 0])
    b.node("HeadTop_End", head, translation=[0, 20, 0], rotation=[1e-7, 0, 0, 1])
    up = b.node("LeftUpLeg", hips, translation=[9, -6, 0])
    leg = b.node("LeftLeg", up, translation=[0, -42, 0])
    b.node("LeftFoot_End", leg, translation=[0, -40, 0])
    ts = times(30, 2)
    hips_t = []
    for t in ts:
        hips_t += [5 * math.sin(math.pi * t) * hips_scale,
                   (97.94 + 3 * math.sin(2 * math.pi * t)) * hips_scale, 20 * t * hips_scale]
    b.animation("Walk", [
        (hips, "translation", "LINEAR", ts, hips_t, "VEC3"),
        (hips, "rotation", "LINEAR", ts, rotation_track(ts, [0, 1, 0], 10, 0.5), "VEC4"),
        (spine, "rotation", "LINEAR", ts, rotation_track(ts, [1, 0, 0.3], 8, 1), "VEC4"),
        (head, "rotation", "LINEAR", ts, rotation_track(ts, [0, 1, 0.1], 15, 0.7), "VEC4"),
        (up, "rotation", "LINEAR", ts, rotation_track(ts, [1, 0, 0], 30, 1), "VEC4"),
        (leg, "rotation", "LINEAR", ts, rotation_track(ts, [1, 0, 0], 25, 1, 1.2), "VEC4"),
    ])
    b.write(name)


def scales():
    """Three roots: an armature scaled 100 over bones of a hundredth (three.js's examples), one
    scaled 0.00119 over bones in the hundreds (Mixamo characters), one scaled 1.0000144 whose
    child's scale keys are 2e-5 from 1 and which carries a rotating box."""
    b = Builder()
    ts = times(30, 2)
    a = b.node("Big", scale=[100, 100, 100])
    a1 = b.node("Big.1", a, translation=[0, 0.01, 0])
    a2 = b.node("Big.2", a1, translation=[0, 0.012, 0])
    b.node("Big.end", a2, translation=[0, 0.008, 0])
    s = b.node("Small", translation=[3, 0, 0], scale=[0.00119, 0.00119, 0.00119])
    s1 = b.node("Small.1", s, translation=[0, 300, 0])
    s2 = b.node("Small.2", s1, translation=[0, 420, 0])
    b.node("Small.end", s2, translation=[0, 380, 0])
    n = b.node("Near", translation=[-3, 0, 0], scale=[1.0000144, 1, 1])
    g = b.node("Breathing", n, translation=[0, 1, 0], mesh=b.cube("Box", 0.3))
    breath = []
    for t in ts:
        breath += [1 + 2e-5 * math.sin(2 * math.pi * t), 1 - 2e-5 * math.sin(2 * math.pi * t), 1]
    grow = []
    for t in ts:
        grow += [1 + 0.3 * math.sin(math.pi * t)] * 3
    b.animation("Move", [
        (a1, "rotation", "LINEAR", ts, rotation_track(ts, [1, 0, 0], 40, 1), "VEC4"),
        (a2, "rotation", "LINEAR", ts, rotation_track(ts, [0, 0, 1], 30, 1.3), "VEC4"),
        (s1, "rotation", "LINEAR", ts, rotation_track(ts, [1, 0, 0], 35, 0.8), "VEC4"),
        (s2, "scale", "LINEAR", ts, grow, "VEC3"),
        (g, "scale", "LINEAR", ts, breath, "VEC3"),
        (g, "rotation", "LINEAR", ts, rotation_track(ts, [0, 1, 0], 90, 0.5), "VEC4"),
    ])
    b.write("scales.gltf")


def matrix_nodes():
    """A root given as a matrix (Sketchfab's exports): translated, turned 90 degrees about X,
    scaled by a half; not animated; its children are."""
    b = Builder()
    c, s = 0.0, 1.0  # cos, sin of 90 degrees
    h = 0.5
    m = [h, 0, 0, 0, 0, h * c, h * s, 0, 0, -h * s, h * c, 0, 1, 2, 3, 1]  # column-major
    root = b.node("Sketchfab_model", matrix=m)
    arm = b.node("Arm", root, translation=[0, 1, 0])
    hand = b.node("Hand", arm, translation=[0, 1.5, 0], mesh=b.cube("Palm", 0.2))
    ts = times(24, 2)
    tr = []
    for t in ts:
        tr += [0.2 * math.sin(math.pi * t), 1, 0]
    b.animation("Swing", [
        (arm, "rotation", "LINEAR", ts, rotation_track(ts, [0, 0, 1], 45, 0.5), "VEC4"),
        (arm, "translation", "LINEAR", ts, tr, "VEC3"),
        (hand, "rotation", "LINEAR", ts, rotation_track(ts, [1, 0, 0], 30, 1), "VEC4"),
    ])
    b.write("matrix_nodes.gltf")


def step():
    """STEP rotations and translations (a flip book), a LINEAR child below them."""
    b = Builder()
    root = b.node("Base")
    arm = b.node("Arm", root, translation=[0, 1, 0])
    tip = b.node("Tip", arm, translation=[0, 1, 0], mesh=b.cube("Tip", 0.1))
    ts = [0, 0.5, 1, 1.25, 1.5, 2, 2.5, 3]
    rot, tr = [], []
    for k, t in enumerate(ts):
        rot += quat([0, 0, 1], [0, 60, 60, -45, 170, -170, 20, 20][k])
        tr += [0.3 * (k % 3), 0, 0]
    lt = times(30, 3)
    b.animation("Flip", [
        (root, "rotation", "STEP", ts, rot, "VEC4"),
        (root, "translation", "STEP", ts, tr, "VEC3"),
        (arm, "rotation", "LINEAR", lt, rotation_track(lt, [1, 0, 0], 20, 1), "VEC4"),
    ])
    b.write("step.gltf")


def cubic():
    """CUBICSPLINE keys a second apart with steep tangents: between its keys the curve is far
    from any straight line through them."""
    b = Builder()
    root = b.node("Root")
    arm = b.node("Arm", root, translation=[0, 1, 0])
    b.node("Arm.end", arm, translation=[0, 1, 0])
    ts = [0, 1, 2, 3]
    rot, tr = [], []
    for k, t in enumerate(ts):
        q = quat([1, 0, 0], [0, 30, -30, 0][k])
        tangent = [3.0 * (-1) ** k, 0, 0, 0]  # per second, in quaternion units
        rot += [x for x in tangent] + q + [x for x in tangent]
        v = [0, 0.5 * k, 0]
        tt = [2.0 * (-1) ** k, 0, 0]
        tr += tt + v + tt
    # The first in-tangent and the last out-tangent zero, as the specification recommends.
    for i in range(4):
        rot[i] = 0
        rot[-1 - i] = 0
    for i in range(3):
        tr[i] = 0
        tr[-1 - i] = 0
    b.animation("Bend", [
        (arm, "rotation", "CUBICSPLINE", ts, rot, "VEC4"),
        (root, "translation", "CUBICSPLINE", ts, tr, "VEC3"),
    ])
    b.write("cubic.gltf")


def linear25():
    """LINEAR keys at 25 fps (the fox of the glTF samples): a CUBICSPLINE fit of them must not
    overshoot between the keys."""
    b = Builder()
    root = b.node("Tail")
    prev = root
    chain = [root]
    for k in range(1, 5):
        prev = b.node("Tail.%d" % k, prev, translation=[0, 0, -0.6])
        chain.append(prev)
    b.node("Tail.end", prev, translation=[0, 0, -0.6])
    ts = times(25, 2)
    b.animation("Wag", [(j, "rotation", "LINEAR", ts,
                         rotation_track(ts, [0, 1, 0], 25, 1.7, 0.6 * k), "VEC4")
                        for k, j in enumerate(chain)])
    b.write("linear25.gltf")


def two_animations():
    """Two animations on one rig, and a third of scale only."""
    b = Builder()
    root = b.node("Root")
    arm = b.node("Arm", root, translation=[0, 1, 0])
    head = b.node("Head", root, translation=[0, 1.6, 0], mesh=b.cube("Head", 0.15))
    ts = times(30, 1.5)
    grow = []
    for t in ts:
        grow += [1 + 0.2 * t] * 3
    b.animation("Wave", [(arm, "rotation", "LINEAR", ts, rotation_track(ts, [0, 0, 1], 50, 1),
                          "VEC4")])
    b.animation("Nod", [(head, "rotation", "LINEAR", ts, rotation_track(ts, [1, 0, 0], 20, 2),
                         "VEC4")])
    b.animation("Grow", [(root, "scale", "LINEAR", ts, grow, "VEC3")])
    b.write("two_animations.gltf")


def morph():
    """Morph weights beside a rotation: three targets, the weights a sparse accessor (zero but
    where a target is on) in one animation and dense in another."""
    b = Builder()
    face = b.node("Face", mesh=b.cube("Face", 0.5, targets=3))
    ts = times(30, 2)
    weights = []
    for t in ts:
        weights += [max(0, math.sin(math.pi * t)), 0.5 + 0.5 * math.sin(3 * t), 0]
    # Sparse: the third weight is always 0; only the first two are stored.
    count = len(weights)
    indices, values = [], []
    for i, w in enumerate(weights):
        if i % 3 != 2:
            indices.append(i)
            values.append(w)
    iv = b.view(struct.pack("<%dH" % len(indices), *indices))
    vv = b.view(struct.pack("<%df" % len(values), *values))
    b.doc["accessors"].append({"componentType": 5126, "count": count, "type": "SCALAR",
                               "sparse": {"count": len(indices),
                                          "indices": {"bufferView": iv, "componentType": 5123},
                                          "values": {"bufferView": vv}}})
    sparse = len(b.doc["accessors"]) - 1
    b.animation("Talk", [
        (face, "weights", "LINEAR", ts, sparse, "SCALAR"),
        (face, "rotation", "LINEAR", ts, rotation_track(ts, [0, 1, 0], 30, 0.5), "VEC4"),
    ])
    b.animation("Smile", [(face, "weights", "LINEAR", ts, weights, "SCALAR")])
    b.write("morph.gltf")


def unknown_required():
    """Valid, but requires an extension keyfit does not know: unsupported, never malformed."""
    b = Builder()
    n = b.node("Node")
    ts = times(10, 1)
    b.animation("Spin", [(n, "rotation", "LINEAR", ts, rotation_track(ts, [0, 1, 0], 90, 1),
                          "VEC4")])
    b.write("unknown_required.gltf", {"extensionsUsed": ["EXT_keyfit_test_unknown"],
                                      "extensionsRequired": ["EXT_keyfit_test_unknown"]})


def long_span():
    """Valid, but its keys span 1e6 s (11.6 days): more times than keyfit measures at 120 a
    second, so unsupported (it once ran out of memory)."""
    b = Builder()
    n = b.node("Node")
    b.animation("Long", [(n, "rotation", "LINEAR", [0, 1, 1e6],
                          quat([0, 1, 0], 0) + quat([0, 1, 0], 30) + quat([0, 1, 0], 60), "VEC4")])
    b.write("long_span.gltf")


if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    soldier("soldier_mixamo.gltf", 0.01)
    soldier("soldier_cm.gltf", 1.0)
    soldier("soldier_cm_wrong_unit.gltf", 1.0, hips_scale=0.01)
    scales()
    matrix_nodes()
    step()
    cubic()
    linear25()
    two_animations()
    morph()
    unknown_required()
    long_span()
