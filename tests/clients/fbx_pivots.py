#!/usr/bin/env python3
"""python3 fbx_pivots.py IN.fbx OUT.fbx

A binary FBX with rotation and scaling pivots and offsets put on every node (Model): the records
parsed and written back as they were (fbx_records.py), each Model's Properties70 given
RotationOffset, RotationPivot, ScalingOffset and ScalingPivot records (a few units, different per
node and axis; any such record already there replaced). For the client check of keyfit's reading of pivots against the
FBX SDK's (FBX2glTF): no file here has them, and keyfit writes none.
"""
import struct
import sys

from fbx_records import File, property_name, string


def vector_record(name, v):
    props = string(name) + string("Vector3D") + string("Vector") + string("")
    props += b"".join(b"D" + struct.pack("<d", x) for x in v)
    return {"name": b"P", "count": 7, "props": props, "children": [], "nested": False}


PIVOTS = (b"RotationOffset", b"RotationPivot", b"ScalingOffset", b"ScalingPivot")


def main():
    fbx = File(sys.argv[1])
    models = 0
    for top in fbx.records:
        if top["name"] != b"Objects":
            continue
        for model in top["children"]:
            if model["name"] != b"Model":
                continue
            p70 = next((c for c in model["children"] if c["name"] == b"Properties70"), None)
            if p70 is None:
                p70 = {"name": b"Properties70", "count": 0, "props": b"", "children": [],
                       "nested": True}
                model["children"].insert(0, p70)
                model["nested"] = True
            p70["children"] = [c for c in p70["children"] if property_name(c) not in PIVOTS]
            k = models + 1
            for i, name in enumerate(PIVOTS):
                v = [((k * 7 + i * 3 + axis * 5) % 11 - 5) * 0.6 for axis in range(3)]
                p70["children"].append(vector_record(name.decode(), v))
            p70["nested"] = True
            models += 1
    assert models, "no Model in the file"
    fbx.write(sys.argv[2])
    print(f"fbx: {models} nodes given pivots and offsets")


if __name__ == "__main__":
    main()
