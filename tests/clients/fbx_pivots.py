#!/usr/bin/env python3
"""python3 fbx_pivots.py IN.fbx OUT.fbx

A binary FBX with rotation and scaling pivots and offsets put on every node (Model): the records
parsed and written back as they were (32-bit offsets below 7.5, 64-bit from it; every null record
where the file had one), each Model's Properties70 given RotationOffset, RotationPivot,
ScalingOffset and ScalingPivot records (a few units, different per node and axis; any such
record already there replaced). For the client check of keyfit's reading of pivots against the
FBX SDK's (FBX2glTF): no file here has them, and keyfit writes none.
"""
import struct
import sys


def parse(data, at, wide):
    """The records from `at` to the null record that ends the list: (records, offset after)."""
    head = "<QQQ" if wide else "<III"
    size = struct.calcsize(head)
    out = []
    while True:
        end, count, length = struct.unpack_from(head, data, at)
        name_length = data[at + size]
        if end == 0:  # the null record
            return out, at + size + 1
        name = data[at + size + 1:at + size + 1 + name_length]
        props_at = at + size + 1 + name_length
        props = data[props_at:props_at + length]
        children, nested = [], props_at + length < end
        if nested:
            children, after = parse(data, props_at + length, wide)
            assert after == end, (name, after, end)
        out.append({"name": name, "count": count, "props": props, "children": children,
                    "nested": nested})
        at = end


def encode(records, start, wide):
    """The records' bytes, the list's null record included, written from offset `start`."""
    head = "<QQQ" if wide else "<III"
    size = struct.calcsize(head)
    out = bytearray()
    for r in records:
        at = start + len(out)
        body = bytes([len(r["name"])]) + r["name"] + r["props"]
        inner = b""
        if r["nested"]:
            inner = encode(r["children"], at + size + len(body), wide)
        end = at + size + len(body) + len(inner)
        out += struct.pack(head, end, r["count"], len(r["props"])) + body + inner
    out += b"\0" * (size + 1)
    return bytes(out)


def string(s):
    b = s.encode()
    return b"S" + struct.pack("<I", len(b)) + b


def vector_record(name, v):
    props = string(name) + string("Vector3D") + string("Vector") + string("")
    props += b"".join(b"D" + struct.pack("<d", x) for x in v)
    return {"name": b"P", "count": 7, "props": props, "children": [], "nested": False}


def property_name(record):
    props = record["props"]
    if not props or props[:1] != b"S":
        return b""
    (n,) = struct.unpack_from("<I", props, 1)
    return props[5:5 + n]


PIVOTS = (b"RotationOffset", b"RotationPivot", b"ScalingOffset", b"ScalingPivot")


def main():
    data = open(sys.argv[1], "rb").read()
    assert data[:21] == b"Kaydara FBX Binary  \0", "not a binary FBX"
    (version,) = struct.unpack_from("<I", data, 23)
    wide = version >= 7500
    records, after = parse(data, 27, wide)
    footer = data[after:]
    models = 0
    for top in records:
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
    body = encode(records, 27, wide)
    # The footer: its padding aligns what follows it to 16 bytes from the file's start.
    footer_id = footer[:16]
    rest = footer[16:]
    tail = rest[rest.index(struct.pack("<I", version), 4):] if len(rest) > 4 else rest
    out = bytearray(data[:27]) + body + footer_id + b"\0" * 4
    pad = (-len(out)) % 16
    out += b"\0" * (pad if pad else 16)
    out += tail
    open(sys.argv[2], "wb").write(bytes(out))
    print(f"fbx: {models} nodes given pivots and offsets")


if __name__ == "__main__":
    main()
