"""Bad input gets a keyfit exception that says what is wrong: never a crash, never a silent
result."""
import numpy as np
import pytest

import keyfit


def samples(**change):
    a = dict(times=np.arange(10) / 30.0, values=np.zeros((10, 2)), names=["a.x", "b.yrotation"])
    a.update(change)
    return keyfit.Samples(**a)


def test_shapes():
    with pytest.raises(keyfit.UsageError, match="9 times for 10 frames"):
        samples(times=np.arange(9) / 30.0)
    with pytest.raises(keyfit.UsageError, match="values must be a 2-D array"):
        samples(values=np.zeros(10))
    with pytest.raises(keyfit.UsageError, match="times must be a 1-D array"):
        samples(times=np.zeros((10, 1)))
    with pytest.raises(keyfit.UsageError, match="3 channel names for 2 columns"):
        samples(names=["a", "b", "c"])
    with pytest.raises(keyfit.UsageError, match="not an array of numbers"):
        samples(values=[["x", "y"]] * 10)


def test_times_nan_and_unsorted():
    t = np.arange(10) / 30.0
    t[4] = np.nan
    with pytest.raises(keyfit.InputError, match="frame 4"):
        samples(times=t)
    t = np.arange(10) / 30.0
    t[[3, 4]] = t[[4, 3]]
    with pytest.raises(keyfit.InputError, match="frame 4"):
        samples(times=t)


def test_options(walk):
    with pytest.raises(keyfit.UsageError, match="unknown option rotaton_tolerance"):
        keyfit.fit(walk, rotaton_tolerance=1)
    for bad in (0, -1, float("nan")):
        with pytest.raises(keyfit.UsageError, match="rotation_tolerance"):
            keyfit.fit(walk, rotation_tolerance=bad)
    with pytest.raises(keyfit.UsageError, match="keys: 'per-frame' is not one of"):
        keyfit.fit(walk, keys="per-frame")
    with pytest.raises(keyfit.UsageError, match="--world-tolerance"):
        keyfit.fit(walk, world_tolerance="1 furlong")
    with pytest.raises(keyfit.UsageError, match="units: 'furlong' is not one of m, cm, mm, in"):
        keyfit.fit(walk, units="furlong")
    with pytest.raises(keyfit.UsageError, match="threads"):
        keyfit.fit(walk, threads=2.5)
    with pytest.raises(keyfit.UsageError, match="not both"):
        keyfit.fit(walk, fps=30, frame_time=0.1)
    with pytest.raises(keyfit.UsageError, match="euler_filter"):
        keyfit.fit(walk, euler_filter="maybe")
    with pytest.raises(keyfit.UsageError, match="--quantize is for glTF"):
        keyfit.fit(walk, quantize=True)
    with pytest.raises(keyfit.UsageError, match="--compress is for glTF"):
        keyfit.fit(walk, compress="meshopt")
    with pytest.raises(keyfit.UsageError, match="is not one of none, meshopt"):
        keyfit.fit(walk, compress="draco")
    with pytest.raises(keyfit.UsageError, match="float32: 'yes' is not True or False"):
        keyfit.fit(walk, float32="yes")
    with pytest.raises(keyfit.UsageError, match="--float32 is for per-channel tolerances"):
        keyfit.fit(walk, float32=True, world_tolerance="1mm")



def test_a_channel_the_skeleton_lacks(walk):
    s = keyfit.read(walk)
    names = s.names
    names[5] = "Nobody.Xrotation"
    arrays = keyfit.Samples(s.times, s.values, names, skeleton=s.skeleton)
    with pytest.raises(keyfit.UsageError, match="Nobody"):
        keyfit.fit(arrays)


def test_files(tmp_path, walk):
    with pytest.raises(keyfit.InputError, match="no_such.bvh"):
        keyfit.read(tmp_path / "no_such.bvh")
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n")
    with pytest.raises(keyfit.InputError, match=r"bad\.bvh:\d+:\d+"):
        keyfit.fit(bad)
    fit = keyfit.fit(walk)
    with pytest.raises(keyfit.UsageError, match="the output must end in"):
        fit.write(tmp_path / "walk.txt")
    with pytest.raises(keyfit.WriteError):
        fit.write(tmp_path / "no_dir" / "walk.keys.json")
    assert not (tmp_path / "no_dir").exists()
    with pytest.raises(keyfit.Error) as e:
        fit.write(walk)  # never over an input
    assert e.value.status == 4 and walk.read_text().startswith("HIERARCHY")


def test_outside_tolerance_carries_its_report(walk, tmp_path):
    fit = keyfit.fit(walk)
    fit.write(tmp_path / "walk.keys.json")
    v = keyfit.verify(walk, tmp_path / "walk.keys.json", rotation_tolerance=0.1)
    assert not v.within and v.report["totals"]["channels_outside"] > 0
    assert keyfit.verify(walk, tmp_path / "walk.keys.json").within


def test_an_fbx_take_by_name(mocap, walk):
    fbx = mocap / "fbx" / "mixamo_jump.fbx"
    named = keyfit.read(fbx, take="mixamo.com")  # its only take
    assert (named.values == keyfit.read(fbx).values).all()
    refused = {
        "its takes: 'mixamo.com'": lambda: keyfit.read(fbx, take="Take 001"),
        "only an FBX has takes": lambda: keyfit.read(walk, take="mixamo.com"),
        "samples are one take already": lambda: keyfit.fit(named, take="mixamo.com"),
        "picks an FBX input's take": lambda: keyfit.fit(walk, take="mixamo.com"),
    }
    for message, call in refused.items():
        with pytest.raises(keyfit.UsageError, match=message):
            call()


def test_a_file_of_no_frames_is_unsupported(tmp_path):
    # A BVH of "Frames: 0" is valid, a skeleton and no motion: nothing to fit, as the command says
    # (exit 5), not a malformed file; and a keyframe file is not samples to read.
    from conftest import TESTDATA
    source = keyfit.read(TESTDATA / "bvh" / "no_frames.bvh")
    with pytest.raises(keyfit.UnsupportedError, match="no_frames.bvh: unsupported: no frames"):
        keyfit.fit(source, tmp_path / "none.keys.json")
    assert not (tmp_path / "none.keys.json").exists()
    keyfit.fit(keyfit.read(TESTDATA / "walk.bvh"), tmp_path / "walk.keys.json")
    with pytest.raises(keyfit.UsageError, match="a keyfit keyframe file, not samples"):
        keyfit.read(tmp_path / "walk.keys.json")
