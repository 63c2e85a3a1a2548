#!/usr/bin/env python3
"""python3 fbx_time_stretch.py N IN.fbx OUT.fbx

A binary FBX played N times slower (N a power of two), the same curves in stretched time: every
key time, the take's and the stack's time spans and the scene's times N times as large, and the
slopes of cubic keys (each key's right slope and its next key's left, stored per second) N times
as small. TCB keys' tension, continuity and bias, a cubic key's weights (fractions of its span)
and linear and constant keys are left as they are. Extrapolation needs nothing.

FBX2glTF, the FBX SDK's reader here, bakes a take at 60 fps at most: its bake of OUT at 60 fps,
its times divided by N again (gltf_time_scale.py), is the SDK's evaluation of IN at 60 N fps.
Exit 1 on a key of a kind this does not know how to stretch (velocities).
"""
import sys

from fbx_records import File, child, props, set_props, walk

CUBIC = 0x00000008
TCB = 0x00000200
VELOCITY = 0x30000000  # eVelocityRight | eVelocityNextLeft




def main():
    n = int(sys.argv[1])
    assert n >= 1 and n & (n - 1) == 0, "N must be a power of two (exact in float32 times)"
    fbx = File(sys.argv[2])
    curves = keys = slopes = spans = 0
    for r in walk(fbx.records):
        name = r["name"]
        if name == b"AnimationCurve":
            curves += 1
            times = child(r, b"KeyTime")
            if times is not None:
                (code, t), = props(times)
                keys += len(t)
                set_props(times, [(code, [x * n for x in t])])
            flags, data = child(r, b"KeyAttrFlags"), child(r, b"KeyAttrDataFloat")
            if flags is None or data is None:
                continue
            (_, f), = props(flags)
            (code, d), = props(data)
            assert len(d) == 4 * len(f), "KeyAttrDataFloat is not 4 floats a KeyAttrFlags"
            for a, flag in enumerate(f):
                if flag & VELOCITY:
                    sys.exit(f"{sys.argv[2]}: a key with velocities, which this does not stretch")
                if flag & CUBIC and not flag & TCB:
                    d[4 * a] /= n  # right slope
                    d[4 * a + 1] /= n  # the next key's left slope
                    slopes += 1
            set_props(data, [(code, d)])
        elif name == b"P":
            values = props(r)  # a KTime property: GlobalSettings' and an AnimationStack's spans
            if len(values) >= 2 and values[1][1] == b"KTime":
                code, v = values[-1]
                assert code == b"L", (name, code)
                values[-1] = (code, v * n)
                set_props(r, values)
                spans += 1
        elif name in (b"LocalTime", b"ReferenceTime"):  # a Take's
            values = props(r)
            set_props(r, [(code, v * n) for code, v in values])
            spans += 1
    if curves == 0:
        sys.exit(f"{sys.argv[2]}: no AnimationCurve")
    fbx.write(sys.argv[3])
    print(f"stretch: x{n}: {curves} curves, {keys} key times, {slopes} slope pairs, {spans} spans")


if __name__ == "__main__":
    main()
