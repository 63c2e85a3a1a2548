"""Writes a synthetic keyframe file for the Blender add-on's test: one joint (a root with position
and rotation channels, a child, an End Site) whose channels use every tangent rule, broken
tangents, a jump between frames, a key between frames, and every extrapolation mode on either
side.

  python3 make_synthetic_keys.py OUT.keys.json
"""
import json
import sys

rules = ["flat", "linear", "smooth", "fixed", "clamped"]
modes = ["constant", "linear", "cycle", "cycle_offset", "bounce"]


def key(t, v, i, o, ir="fixed", orule="fixed", **extra):
    k = {"t": t, "v": v, "in": i, "out": o, "in_rule": ir, "out_rule": orule}
    k.update(extra)
    return k


channels = []
names = [("Root", "Xposition", "units"), ("Root", "Yposition", "units"), ("Root", "Zposition", "units"),
         ("Root", "Zrotation", "deg"), ("Root", "Xrotation", "deg"), ("Root", "Yrotation", "deg"),
         ("Arm", "Xrotation", "deg"), ("Arm", "Yrotation", "deg"), ("Arm", "Zrotation", "deg")]
for n, (joint, dof, unit) in enumerate(names):
    pre, post = modes[n % 5], modes[(n + 2) % 5]
    rule = rules[n % 5]
    keys = [key(0.0, 1.0 + n, 0.0, 20.0, rule, rule),
            # between frames (frame time 0.1 s), broken tangents
            key(0.35, 5.0 - n, -8.0, 15.0, rule, rules[(n + 1) % 5]),
            key(0.8, 2.0, 3.0, -4.0)]
    if n % 3 == 0:  # a jump between the frames at 1.0 s and 1.1 s
        keys.append(key(1.05, 9.0, 2.0, -6.0, v_in=-3.0))
    if n % 4 == 1:  # a step: the value holds to the next key
        keys[-1]["out_rule"] = "step"
    keys.append(key(1.6, 4.0 + 0.5 * n, 1.0, 0.0))
    channels.append({"name": f"{joint}.{dof}", "joint": joint, "dof": dof, "unit": unit,
                     "pre": pre, "post": post, "keys": keys})

data = {
    "format": "keyfit", "version": 1,
    "source": {"file": "synthetic.bvh", "format": "bvh", "frame_count": 17, "frame_time_s": 0.1,
               "start_time_s": 0.0, "length_unit": "cm",
               "skeleton": {"joints": [
                   {"name": "Root", "parent": -1, "offset": [0.0, 10.0, 0.0],
                    "channels": ["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"]},
                   {"name": "Arm", "parent": 0, "offset": [5.0, 0.0, 0.0],
                    "channels": ["Xrotation", "Yrotation", "Zrotation"]},
                   {"name": "End Site", "parent": 1, "offset": [0.0, 0.0, -4.0], "end_site": True}]}},
    "channels": channels,
}
json.dump(data, open(sys.argv[1], "w"), indent=1)
