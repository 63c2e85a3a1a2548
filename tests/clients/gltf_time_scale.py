#!/usr/bin/env python3
"""python3 gltf_time_scale.py N IN.glb OUT.glb

The .glb with every animation's key times divided by N (a power of two, so float32 times stay
exact): FBX2glTF's bake of an FBX stretched N times (fbx_time_stretch.py) back on the source's
clock. Each sampler input accessor (float, scalar, tightly packed in the binary chunk) is
rewritten once, its min and max with it.
"""
import json
import struct
import sys


def main():
    n = int(sys.argv[1])
    assert n >= 1 and n & (n - 1) == 0, "N must be a power of two"
    data = bytearray(open(sys.argv[2], "rb").read())
    magic, version, _ = struct.unpack_from("<III", data, 0)
    assert magic == 0x46546C67 and version == 2, f"{sys.argv[2]}: not a glTF 2 binary"
    json_length, json_type = struct.unpack_from("<II", data, 12)
    assert json_type == 0x4E4F534A
    gltf = json.loads(data[20:20 + json_length])
    bin_at = 20 + json_length
    bin_length, bin_type = struct.unpack_from("<II", data, bin_at)
    assert bin_type == 0x004E4942
    binary = bytearray(data[bin_at + 8:bin_at + 8 + bin_length])
    inputs = {s["input"] for a in gltf.get("animations", []) for s in a["samplers"]}
    if not inputs:
        sys.exit(f"{sys.argv[2]}: no animation")
    keys = 0
    for i in sorted(inputs):
        acc = gltf["accessors"][i]
        assert acc["componentType"] == 5126 and acc["type"] == "SCALAR", acc
        view = gltf["bufferViews"][acc["bufferView"]]
        assert view.get("byteStride", 4) == 4 and view.get("buffer", 0) == 0, view
        at = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        count = acc["count"]
        times = struct.unpack_from(f"<{count}f", binary, at)
        struct.pack_into(f"<{count}f", binary, at, *(t / n for t in times))
        acc["min"] = [min(times) / n]
        acc["max"] = [max(times) / n]
        keys += count
    text = json.dumps(gltf, separators=(",", ":")).encode()
    text += b" " * ((-len(text)) % 4)
    out = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(binary))
    out += struct.pack("<II", len(text), 0x4E4F534A) + text
    out += struct.pack("<II", len(binary), 0x004E4942) + binary
    open(sys.argv[3], "wb").write(out)
    print(f"time scale: 1/{n}: {len(inputs)} accessors, {keys} key times")


if __name__ == "__main__":
    main()
