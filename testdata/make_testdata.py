#!/usr/bin/env python3
"""Writes keyfit's own test data: the procedural walk used by `make demo`, small BVH/CSV files
with the quirks real exporters produce, and one malformed file per error in bad/.

Everything here is made by this script (no third-party motion). Run it from anywhere:
    python3 testdata/make_testdata.py
"""
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def write(rel, text, newline="\n"):
    path = os.path.join(HERE, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", newline="") as f:
        f.write(text.replace("\n", newline))


class Lcg:
    """A fixed-seed generator, so the files are the same on every run."""

    def __init__(self, seed):
        self.s = seed

    def uniform(self):
        self.s = (self.s * 6364136223846793005 + 1442695040888963407) % (1 << 64)
        return (self.s >> 11) / float(1 << 53)

    def noise(self, amp):
        return (self.uniform() * 2 - 1) * amp


# --- the walk -------------------------------------------------------------------------------
# 15 joints: hips (6 channels), spine, chest, neck, head, two legs (up, knee, foot) and two arms
# (upper, fore). 120 fps for 4 s. The hips turn through +-180 degrees of yaw (written wrapped),
# and every channel carries a little capture noise.
JOINTS = [
    # name, parent, offset, channels
    ("Hips", None, (0, 90, 0), "Xposition Yposition Zposition Zrotation Xrotation Yrotation"),
    ("Spine", "Hips", (0, 10, 0), "Zrotation Xrotation Yrotation"),
    ("Chest", "Spine", (0, 15, 0), "Zrotation Xrotation Yrotation"),
    ("Neck", "Chest", (0, 20, 0), "Zrotation Xrotation Yrotation"),
    ("Head", "Neck", (0, 8, 0), "Zrotation Xrotation Yrotation"),
    ("LeftUpLeg", "Hips", (9, -5, 0), "Zrotation Xrotation Yrotation"),
    ("LeftLeg", "LeftUpLeg", (0, -42, 0), "Zrotation Xrotation Yrotation"),
    ("LeftFoot", "LeftLeg", (0, -40, 0), "Zrotation Xrotation Yrotation"),
    ("RightUpLeg", "Hips", (-9, -5, 0), "Zrotation Xrotation Yrotation"),
    ("RightLeg", "RightUpLeg", (0, -42, 0), "Zrotation Xrotation Yrotation"),
    ("RightFoot", "RightLeg", (0, -40, 0), "Zrotation Xrotation Yrotation"),
    ("LeftArm", "Chest", (17, 18, 0), "Zrotation Xrotation Yrotation"),
    ("LeftForeArm", "LeftArm", (28, 0, 0), "Zrotation Xrotation Yrotation"),
    ("RightArm", "Chest", (-17, 18, 0), "Zrotation Xrotation Yrotation"),
    ("RightForeArm", "RightArm", (-28, 0, 0), "Zrotation Xrotation Yrotation"),
]
END_SITES = {"Head": (0, 10, 0), "LeftFoot": (0, -4, 14), "RightFoot": (0, -4, 14),
             "LeftForeArm": (25, 0, 0), "RightForeArm": (-25, 0, 0)}


def fmt(x):
    s = f"{x:.6f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def hierarchy(joints, end_sites, indent="\t"):
    children = {}
    for j in joints:
        children.setdefault(j[1], []).append(j)
    out = ["HIERARCHY"]

    def emit(j, depth):
        name, parent, off, ch = j
        pad = indent * depth
        out.append(f"{pad}{'ROOT' if parent is None else 'JOINT'} {name}")
        out.append(pad + "{")
        out.append(f"{pad}{indent}OFFSET {' '.join(fmt(o) for o in off)}")
        out.append(f"{pad}{indent}CHANNELS {len(ch.split())} {ch}")
        for c in children.get(name, []):
            emit(c, depth + 1)
        if name in end_sites:
            out.append(f"{pad}{indent}End Site")
            out.append(pad + indent + "{")
            out.append(f"{pad}{indent}{indent}OFFSET {' '.join(fmt(o) for o in end_sites[name])}")
            out.append(pad + indent + "}")
        out.append(pad + "}")

    for root in children[None]:
        emit(root, 0)
    return "\n".join(out) + "\n"


def walk_frame(t, rng):
    phase = 2 * math.pi * t / 1.1  # one stride every 1.1 s
    yaw = -170 + 90 * t            # turning: crosses +180 at t = 3.9 s
    yaw = (yaw + 180) % 360 - 180  # written wrapped, as exporters do
    v = {}
    v["Hips"] = [20 * math.sin(2 * math.pi * t / 4), 90 + 2 * math.cos(2 * phase), 60 * t,
                 3 * math.sin(phase), 4 * math.cos(2 * phase), yaw]
    v["Spine"] = [2 * math.sin(phase), 3 + math.cos(2 * phase), 5 * math.sin(phase + 0.3)]
    v["Chest"] = [1.5 * math.sin(phase), 2, 6 * math.sin(phase + 0.5)]
    v["Neck"] = [0.5 * math.sin(phase), -2, -4 * math.sin(phase + 0.5)]
    v["Head"] = [0.3 * math.sin(2 * phase), 5 + math.sin(phase), 2 * math.sin(phase)]
    for side, s in (("Left", 1), ("Right", -1)):
        p = phase if s == 1 else phase + math.pi
        v[side + "UpLeg"] = [2 * s, 30 * math.sin(p), 5 * s * math.sin(p)]
        v[side + "Leg"] = [0, 35 + 30 * math.sin(p - 1.2) + 10 * math.sin(2 * p), 0]
        v[side + "Foot"] = [0, -10 * math.sin(p + 0.8), 2 * s]
        v[side + "Arm"] = [-75 * s + 5 * math.sin(p), -25 * math.sin(p), 10 * s]
        v[side + "ForeArm"] = [0, 0, -20 * s - 15 * s * math.sin(p + 0.4)]
    row = []
    for name, _, _, ch in JOINTS:
        for x in v[name]:
            row.append(x + rng.noise(0.02))
    return row


def walk():
    rng = Lcg(2024)
    fps, seconds = 120, 4
    frames = [walk_frame(i / fps, rng) for i in range(fps * seconds)]
    text = hierarchy(JOINTS, END_SITES)
    text += f"MOTION\nFrames: {len(frames)}\nFrame Time: {1 / fps:.7f}\n"
    text += "".join(" ".join(fmt(x) for x in r) + "\n" for r in frames)
    write("walk.bvh", text)


# --- quirks ---------------------------------------------------------------------------------
def small_rows(n, channels, rng, scale=10):
    return [[scale * math.sin(0.1 * i + c) + rng.noise(0.01) for c in range(channels)]
            for i in range(n)]


def quirks():
    rng = Lcg(7)
    # CRLF, tabs, a tab after "Frames:", ".0083333" (no leading zero), scientific notation,
    # leading and trailing whitespace on rows, no final newline.
    joints = [("Hips", None, (0, 0, 0), "Xposition Yposition Zposition Zrotation Yrotation Xrotation"),
              ("Spine", "Hips", (0, 5.5, 0), "Zrotation Yrotation Xrotation")]
    text = hierarchy(joints, {"Spine": (0, 3, 0)})
    rows = small_rows(5, 9, rng)
    text += "MOTION\nFrames:\t5\nFrame Time:\t.0083333\n"
    lines = []
    for i, r in enumerate(rows):
        vals = [f"{x:.6e}" if c % 3 == 0 else fmt(x) for c, x in enumerate(r)]
        lines.append(("  " if i % 2 else "\t") + " ".join(vals) + " \t")
    text += "\n".join(lines)  # no final newline
    write("bvh/crlf_tabs.bvh", text, newline="\r\n")

    # Two roots, several rotation orders, 6 channels on every joint, names with ':', a zero End
    # Site offset, 119.998 fps, spaces for indentation.
    six = "Xposition Yposition Zposition {}"
    joints = [("mixamorig:Hips", None, (0, 1, 0), six.format("Xrotation Yrotation Zrotation")),
              ("mixamorig:Spine", "mixamorig:Hips", (0, 2, 0), six.format("Zrotation Xrotation Yrotation")),
              ("mixamorig:Head", "mixamorig:Spine", (0, 3, 0), six.format("Yrotation Zrotation Xrotation")),
              ("Prop", None, (5, 0, 0), six.format("Zrotation Yrotation Xrotation"))]
    text = hierarchy(joints, {"mixamorig:Head": (0, 0, 0), "Prop": (0, 0, 0)}, indent="  ")
    rows = small_rows(4, 24, rng)
    text += "MOTION\nFrames: 4\nFrame Time: 0.00833347222\n"
    text += "".join(" ".join(fmt(x) for x in r) + "\n" for r in rows)
    write("bvh/multiroot_orders.bvh", text)

    # One joint, one frame.
    write("bvh/one_joint.bvh",
          "HIERARCHY\nROOT Only\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
          "MOTION\nFrames: 1\nFrame Time: 0.04\n1.5 -2.25 3\n")
    # No frames: valid, a skeleton and no motion (unsupported: nothing to fit).
    write("bvh/no_frames.bvh",
          "HIERARCHY\nROOT Only\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
          "MOTION\nFrames: 0\nFrame Time: 0.04\n")

    # CSV: quoted names, CRLF; no time column; non-uniform times.
    write("csv/quoted_crlf.csv",
          '"time","Hips.Xposition","Hips.Zrotation","a ""quoted"", name"\n'
          "0,1,170,5\n0.5,1.5,-175,5.5\n1,2,-160,6\n", newline="\r\n")
    write("csv/no_time.csv", "Root.Yrotation,Root.Xposition\n0,1\n10,2\n20,3\n30,4\n")
    write("csv/nonuniform.csv", "time,x,yrotation\n0,0,0\n0.1,1,10\n0.35,2,20\n0.4,2.5,25\n1,3,30\n")


# --- malformed files, one per error ---------------------------------------------------------
GOOD_HEAD = ("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n"
             "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
             "\tJOINT Spine\n\t{\n\t\tOFFSET 0 1 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t}\n\t}\n}\n")
ROWS = "0 1 2 3 4 5 6 7 8\n1 2 3 4 5 6 7 8 9\n"


def bad():
    b = {}
    b["empty.bvh"] = ""
    b["no_hierarchy.bvh"] = GOOD_HEAD.replace("HIERARCHY\n", "")
    b["no_root.bvh"] = "HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 0.1\n"
    b["no_motion.bvh"] = GOOD_HEAD
    b["unclosed_joint.bvh"] = GOOD_HEAD.replace("\t}\n}\n", "\t}\n") + "MOTION\nFrames: 2\nFrame Time: 0.1\n" + ROWS
    b["extra_brace.bvh"] = GOOD_HEAD + "}\nMOTION\nFrames: 2\nFrame Time: 0.1\n" + ROWS
    b["unknown_keyword.bvh"] = GOOD_HEAD.replace("\t\tOFFSET 0 1 0\n\t\tCHANNELS", "\t\tOFFSETS 0 1 0\n\t\tCHANNELS") + "MOTION\nFrames: 2\nFrame Time: 0.1\n" + ROWS
    b["unknown_channel.bvh"] = GOOD_HEAD.replace("CHANNELS 3 Zrotation Xrotation", "CHANNELS 3 Zrot Xrotation") + "MOTION\nFrames: 2\nFrame Time: 0.1\n" + ROWS
    b["channels_too_few_names.bvh"] = GOOD_HEAD.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Xrotation") + "MOTION\nFrames: 2\nFrame Time: 0.1\n" + ROWS
    b["channels_too_many_names.bvh"] = GOOD_HEAD.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 2 Zrotation Xrotation Yrotation") + "MOTION\nFrames: 2\nFrame Time: 0.1\n" + ROWS
    b["duplicate_joint.bvh"] = GOOD_HEAD.replace("JOINT Spine", "JOINT Hips") + "MOTION\nFrames: 2\nFrame Time: 0.1\n" + ROWS
    b["offset_two_numbers.bvh"] = GOOD_HEAD.replace("\t\tOFFSET 0 1 0\n\t\tCHANNELS", "\t\tOFFSET 0 1\n\t\tCHANNELS") + "MOTION\nFrames: 2\nFrame Time: 0.1\n" + ROWS
    b["frames_negative.bvh"] = GOOD_HEAD + "MOTION\nFrames: -2\nFrame Time: 0.1\n" + ROWS
    b["frames_not_a_number.bvh"] = GOOD_HEAD + "MOTION\nFrames: two\nFrame Time: 0.1\n" + ROWS
    b["frame_time_missing.bvh"] = GOOD_HEAD + "MOTION\nFrames: 2\n" + ROWS
    b["frame_time_zero.bvh"] = GOOD_HEAD + "MOTION\nFrames: 2\nFrame Time: 0\n" + ROWS
    b["frame_time_negative.bvh"] = GOOD_HEAD + "MOTION\nFrames: 2\nFrame Time: -0.1\n" + ROWS
    b["frame_time_nan.bvh"] = GOOD_HEAD + "MOTION\nFrames: 2\nFrame Time: nan\n" + ROWS
    b["row_too_short.bvh"] = GOOD_HEAD + "MOTION\nFrames: 2\nFrame Time: 0.1\n0 1 2 3 4 5 6 7 8\n1 2 3 4 5 6 7\n"
    b["row_too_long.bvh"] = GOOD_HEAD + "MOTION\nFrames: 2\nFrame Time: 0.1\n0 1 2 3 4 5 6 7 8 9\n1 2 3 4 5 6 7 8 9\n"
    b["value_not_a_number.bvh"] = GOOD_HEAD + "MOTION\nFrames: 2\nFrame Time: 0.1\n0 1 2 3 4 5 6 7 8\n1 2 3 x4 5 6 7 8 9\n"
    b["value_nan.bvh"] = GOOD_HEAD + "MOTION\nFrames: 2\nFrame Time: 0.1\n0 1 2 3 4 5 6 7 8\n1 2 3 nan 5 6 7 8 9\n"
    b["value_overflow.bvh"] = GOOD_HEAD + "MOTION\nFrames: 2\nFrame Time: 0.1\n0 1 2 3 4 5 6 7 8\n1 2 3 1e400 5 6 7 8 9\n"
    b["fewer_rows.bvh"] = GOOD_HEAD + "MOTION\nFrames: 3\nFrame Time: 0.1\n" + ROWS
    b["lying_frames.bvh"] = GOOD_HEAD + "MOTION\nFrames: 999999999999\nFrame Time: 0.1\n" + ROWS
    b["more_rows.bvh"] = GOOD_HEAD + "MOTION\nFrames: 1\nFrame Time: 0.1\n" + ROWS
    b["ragged.csv"] = "time,a,b\n0,1,2\n0.1,1\n"
    b["not_a_number.csv"] = "time,a,b\n0,1,2\n0.1,1,two\n"
    b["time_backwards.csv"] = "time,a\n0,1\n0.2,2\n0.1,3\n"
    b["no_rows.csv"] = "time,a,b\n"
    b["no_time_column.csv"] = "a,b\n1,2\n"
    b["invalid_json.keys.json"] = '{\n  "format": "keyfit",\n  "version": 1,\n  "channels": [,]\n}\n'
    key = '{{"t":{},"v":{},"in":0,"out":0,"in_rule":"fixed","out_rule":"fixed"}}'
    src = '"source": {"file":"x.csv","format":"csv","frame_time_s":0.5,"frame_count":3,"start_time_s":0}'
    b["missing_member.keys.json"] = ('{"format":"keyfit","version":1,' + src + ',"channels":[{"name":"a","keys":['
                                     + key.format(0, 1) + ',{"t":1,"in":0,"out":0,"in_rule":"fixed","out_rule":"fixed"}]}]}\n')
    b["unsorted_keys.keys.json"] = ('{"format":"keyfit","version":1,' + src + ',"channels":[{"name":"a","keys":['
                                    + key.format(1, 1) + "," + key.format(0.5, 2) + ']}]}\n')
    b["future_version.keys.json"] = '{"format":"keyfit","version":2,' + src + ',"channels":[]}\n'
    b["not_keyfit.keys.json"] = '{"format":"something else","version":1}\n'
    # Numbers beyond double range: the JSON library's overflow must become keyfit's error.
    b["frame_time_overflow.keys.json"] = ('{"format":"keyfit","version":1,\n"source": {"file":"x.csv","format":"csv",'
                                          '"frame_time_s":1e999,"frame_count":3},"channels":[]}\n')
    b["value_overflow.keys.json"] = ('{"format":"keyfit","version":1,' + src + ',"channels":[{"name":"a","keys":[\n  '
                                     + key.format(0, "1e400") + ']}]}\n')
    for name, text in b.items():
        write("bad/" + name, text)


TINY_ASF = """# a tiny ASF: a root, a spine of two bones and an arm
:version 1.10
:name tiny
:units
  mass 1.0
  length 1.0
  angle deg
:documentation
  made by keyfit's make_testdata.py
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name spine
     direction 0 1 0
     length 10
     axis 0 0 0  XYZ
    dof rx ry rz
    limits (-180.0 180.0)
           (-180.0 180.0)
           (-180.0 180.0)
  end
  begin
     id 2
     name neck
     direction 0 1 0
     length 5
     axis 0 0 30  XYZ
    dof rx rz
    limits (-180.0 180.0)
           (-180.0 180.0)
  end
  begin
     id 3
     name arm
     direction 1 0 0
     length 8
     axis 0 0 -90  XYZ
    dof rx
    limits (-180.0 180.0)
  end
:hierarchy
  begin
    root spine
    spine neck arm
  end
"""


def tiny_amc(frames):
    lines = ["# a tiny AMC", ":FULLY-SPECIFIED", ":DEGREES"]
    for f in range(frames):
        t = f / 120.0
        lines.append(str(f + 1))
        lines.append("root %s %s %s %s %s %s" % tuple(fmt(x) for x in (
            10 * math.sin(t), 90 + math.sin(2 * t), 3 * t, 5 * math.sin(t), 20 * math.sin(0.5 * t), 2 * math.cos(t))))
        lines.append("spine %s %s %s" % tuple(fmt(x) for x in (15 * math.sin(1.5 * t), 10 * math.cos(t), 5 * math.sin(3 * t))))
        lines.append("neck %s %s" % (fmt(20 * math.sin(2 * t)), fmt(8 * math.cos(1.3 * t))))
        lines.append("arm %s" % fmt(45 * math.sin(t)))
    return "\n".join(lines) + "\n"


def asf_amc():
    write("asf/tiny.asf", TINY_ASF)
    write("asf/tiny.amc", tiny_amc(240))
    bad = {
        "bad_angle_unit.asf": TINY_ASF.replace("angle deg", "angle grad"),
        "bad_hierarchy.asf": TINY_ASF.replace("spine neck arm", "spine neck leg"),
        "bad_dof.asf": TINY_ASF.replace("dof rx rz", "dof rx l"),
    }
    for name, text in bad.items():
        write("bad/" + name, text)
    amc = tiny_amc(2).split("\n")
    write("bad/unknown_bone.amc", "\n".join(amc).replace("arm 0", "leg 0", 1))
    write("bad/dof_count.amc", "\n".join(l if not l.startswith("neck") else l + " 1" for l in amc))


# --- markers: C3D and CSV with gaps -------------------------------------------------------------
# Three markers at 100 Hz for 3 s, in mm, moving smoothly; LHEE is out of sight for frames
# 100..149 (50 frames). The C3D is written here from the C3D User Guide's layout: Intel int16 with
# a scale and 2 analog channels (skipped by keyfit), SGI float, and DEC int16.
MARKERS = ["LHEE", "RHEE", "C7"]


def marker_frames():
    rows = []
    for f in range(300):
        t = f / 100.0
        row = []
        for m in range(3):
            x = 200 * math.sin(1.3 * t + m) + 100 * m
            y = 150 * math.cos(0.7 * t + 2 * m) + 800
            z = 50 * math.sin(2.1 * t + m * m) + 900 + 10 * m
            hidden = m == 0 and 100 <= f < 150
            row.append(None if hidden else (round(x * 8) / 8, round(y * 8) / 8, round(z * 8) / 8))
        rows.append(row)
    return rows


def c3d_bytes(processor, floats, analog=0, first_frame=1, zero_blocks=False):
    import struct
    big = processor == 86
    e = ">" if big else "<"

    def word(v):
        return struct.pack(e + "h", v)

    def real(v):
        if processor == 85:  # DEC: times 4, 16-bit words swapped
            b = struct.pack("<f", v * 4)
            return b[2:4] + b[0:2]
        return struct.pack(e + "f", v)

    scale = 0.125
    rows = marker_frames()
    records = []

    def record(gid, name, body):
        records.append((gid, name.encode(), body))

    def param(gid, name, kind, dims, data):
        record(gid, name, struct.pack("bB", kind, len(dims)) + bytes(dims) + data + b"\0")

    record(-1, "POINT", b"\0")
    param(1, "USED", 2, [], word(3))
    param(1, "SCALE", 4, [], real(-1.0 if floats else scale))
    param(1, "RATE", 4, [], real(100.0))
    param(1, "DATA_START", 2, [], word(3))
    param(1, "FRAMES", 2, [], word(len(rows)))
    param(1, "LABELS", -1, [4, 3], b"".join(m.ljust(4).encode() for m in MARKERS))
    param(1, "UNITS", -1, [2], b"mm")
    record(-2, "ANALOG", b"\0")
    param(2, "USED", 2, [], word(analog))
    param(2, "RATE", 4, [], real(200.0))
    section = b""
    for i, (gid, name, body) in enumerate(records):
        last = i == len(records) - 1
        section += struct.pack("bb", len(name), gid) + name
        section += word(0 if last else 2 + len(body)) + body
    params = bytes([1, 0x50, 0 if zero_blocks else 1, processor]) + section
    assert len(params) <= 512
    header = bytearray(512)
    header[0:2] = bytes([2, 0x50])
    header[2:4] = word(3)
    header[4:6] = word(analog * 2)
    header[6:8] = word(first_frame)
    header[8:10] = word(first_frame + len(rows) - 1)
    header[12:16] = real(-1.0 if floats else scale)
    header[16:18] = word(3)
    header[18:20] = word(2 if analog else 0)
    header[20:24] = real(100.0)
    data = b""
    for row in rows:
        for p in row:
            if floats:
                data += b"".join(real(v) for v in (p or (0, 0, 0))) + real(-1.0 if p is None else 1.0)
            else:
                data += b"".join(word(round(v / scale)) for v in (p or (0, 0, 0))) + word(-1 if p is None else 4)
        for a in range(analog * 2):
            data += real(0.5) if floats else word(100 + a)
    out = bytes(header) + params.ljust(512, b"\0") + data
    return out + bytes(-len(out) % 512)


def write_bytes(rel, data):
    path = os.path.join(HERE, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data)


def markers():
    lines = ["time," + ",".join(f"{m}.{a}" for m in MARKERS for a in "xyz")]
    for f, row in enumerate(marker_frames()):
        cells = []
        for p in row:
            cells += ["", "", ""] if p is None else [fmt(v) for v in p]
        lines.append(fmt(f / 100.0) + "," + ",".join(cells))
    write("csv/markers_gap.csv", "\n".join(lines) + "\n")
    write_bytes("c3d/markers_intel_int16.c3d", c3d_bytes(84, False, analog=2))
    write_bytes("c3d/markers_sgi_float.c3d", c3d_bytes(86, True))
    write_bytes("c3d/markers_dec_int16.c3d", c3d_bytes(85, False, zero_blocks=True))
    good = c3d_bytes(84, True)
    write_bytes("bad/truncated_header.c3d", good[:300])
    write_bytes("bad/params_past_end.c3d", bytes([40]) + good[1:])
    lying = bytearray(good)
    lying[8:10] = (60000).to_bytes(2, "little")
    write_bytes("bad/lying_frames.c3d", bytes(lying))


if __name__ == "__main__":
    walk()
    quirks()
    bad()
    asf_amc()
    markers()
