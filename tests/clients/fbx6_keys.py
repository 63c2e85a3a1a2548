#!/usr/bin/env python3
"""python3 fbx6_keys.py IN.fbx OUT.fbx

The shared Blender 2.79 FBX 6.1 ASCII file (a take whose channels hold one key each) made into an
animated one, for the client check of keyfit's reading of FBX 6 takes against the FBX SDK's
(FBX2glTF): the take 2 s long, the Icosphere's channels given keys of every kind an FBX 6 take
holds that keyfit reads (linear "L", constant "C,n" next and "C,s" standard), and a child node
("Tip", a limb 10 along X) so that its rotation shows in world positions. The file's text is read and
rewritten here; nothing of it is kept in the repository.
"""
import re
import sys

TICKS = 46186158000

# channel -> keys (seconds, value, interpolation)
KEYS = {
    ("T", "X"): [(0, 0, "L"), (1, 10, "L"), (2, 5, "L")],
    ("T", "Y"): [(0, 0, "C,n"), (0.5, 4, "C,n"), (1.5, -2, "C,n")],
    ("T", "Z"): [(0, 1, "C,s"), (1, 3, "C,s"), (2, -1, "C,s")],
    ("R", "X"): [(0, -90, "L"), (1, -45, "L"), (2, -120, "L")],
    ("R", "Y"): [(0, 0, "L"), (2, 60, "L")],
    ("R", "Z"): [(0, 0, "C,s"), (1, 30, "C,s")],
}

TIP = """\tModel: "Model::Tip", "Limb" {
\t\tVersion: 232
\t\tProperties60:  {
\t\t\tProperty: "Lcl Translation", "Lcl Translation", "A+",10,0,0
\t\t\tProperty: "Lcl Rotation", "Lcl Rotation", "A+",0,0,0
\t\t\tProperty: "Lcl Scaling", "Lcl Scaling", "A+",1,1,1
\t\t}
\t\tMultiLayer: 0
\t\tMultiTake: 1
\t\tShading: Y
\t\tCulling: "CullingOff"
\t\tTypeFlags: "Skeleton"
\t}
"""


def main():
    text = open(sys.argv[1]).read()
    take = text.index("Takes:  {")
    head, takes = text[:take], text[take:]
    stop = 2 * TICKS
    takes = re.sub(r"(LocalTime|ReferenceTime): 0,\d+", rf"\1: 0,{stop}", takes)
    model = takes.index('Model: "Model::Icosphere"')
    out = takes[:model]
    rest = takes[model:]
    for trs in "TRS":
        at = rest.index(f'Channel: "{trs}"')
        out += rest[:at]
        rest = rest[at:]
        for axis in "XYZ":
            at = rest.index(f'Channel: "{axis}"')
            out += rest[:at]
            rest = rest[at:]
            keys = KEYS.get((trs, axis))
            end = rest.index("Color:")
            if keys:
                block = rest[:end]
                listed = ",".join(f"{round(t * TICKS)},{v},{how}" for t, v, how in keys)
                block = re.sub(r"KeyCount: \d+", f"KeyCount: {len(keys)}", block)
                block = re.sub(r"Key: \s*[^\n]*\n", f"Key: \n\t\t\t\t\t\t\t{listed}\n", block)
                out += block
            else:
                out += rest[:end]
            rest = rest[end:]
    out += rest
    objects_end = head.index("\n}\n", head.index("Objects:  {"))
    head = head[:objects_end + 1] + TIP + head[objects_end + 1:]
    head = head.replace('Connections:  {\n', 'Connections:  {\n\tConnect: "OO", "Model::Tip", '
                        '"Model::Icosphere"\n', 1)
    open(sys.argv[2], "w").write(head + out)
    print(f"fbx: {len(KEYS)} channels keyed, a child node, 2 s")


if __name__ == "__main__":
    main()
