"""keyfit.fit(path).write(out) writes what `keyfit fit path -o out` writes, byte for byte, for
every clip of ../shared/mocap (BVH, ASF/AMC, C3D, FBX, glTF) and testdata's walk, with default and
other options; where the command refuses, the package raises the error of the same status."""
import subprocess

import pytest

import keyfit


def command(cli, inputs, out, flags):
    return subprocess.run([cli, "fit", *map(str, inputs), "-o", str(out), "-q", *flags],
                          capture_output=True, text=True)


def same(cli, tmp_path, source, out_name, flags, **options):
    """Each writes out_name in a directory of its own (a .gltf names its .bin)."""
    (tmp_path / "command").mkdir(exist_ok=True)
    (tmp_path / "package").mkdir(exist_ok=True)
    theirs = tmp_path / "command" / out_name
    ran = command(cli, [source] if not isinstance(source, list) else source, theirs, flags)
    mine = tmp_path / "package" / out_name
    try:
        if isinstance(source, list):  # an ASF, then its AMC
            fit = keyfit.fit(source[1], skeleton=source[0], **options)
        elif out_name.endswith((".glb", ".gltf")) and (
                str(source).endswith((".glb", ".gltf")) or "compress" in options
                or "quantize" in options):
            # glTF options (a refit, --compress, --quantize) are for a fit with its output, as the
            # command's
            fit = keyfit.fit(source, output=mine, **options)
        else:
            fit = keyfit.fit(source, **options)
        if not mine.exists():
            fit.write(mine)
    except keyfit.Error as e:
        assert ran.returncode == e.status, (source, ran.stderr, str(e))
        assert str(e) in ran.stderr, (ran.stderr, str(e))
        return
    assert ran.returncode == 0, (source, ran.stderr)
    assert mine.read_bytes() == theirs.read_bytes(), source


def test_every_bvh_clip_keys_and_gltf(cli, mocap, walk, tmp_path):
    for clip in sorted(mocap.glob("*.bvh")) + [walk]:
        same(cli, tmp_path, clip, clip.stem + ".keys.json", [])
        same(cli, tmp_path, clip, clip.stem + ".other.keys.json",
             ["--rotation-tolerance", "0.25", "--keys", "per-joint", "--euler-filter", "off"],
             rotation_tolerance=0.25, keys="per-joint", euler_filter=False)
        # The command's refusal where the unit is unknown is the package's too.
        same(cli, tmp_path, clip, clip.stem + ".glb", ["--world-tolerance", "2mm"],
             world_tolerance="2mm")
        same(cli, tmp_path, clip, clip.stem + ".cm.glb",
             ["--units", "cm", "--world-tolerance", "2mm", "--interpolation", "linear"],
             units="cm", world_tolerance="2mm", interpolation="linear")
    same(cli, tmp_path, walk, "walk.meshopt.glb",
         ["--units", "cm", "--world-tolerance", "2mm", "--compress", "meshopt"],
         units="cm", world_tolerance="2mm", compress="meshopt")
    # --quantize under a world bound: int8 rotations among the int16 ones.
    same(cli, tmp_path, walk, "walk.int8.glb",
         ["--units", "cm", "--world-tolerance", "5mm", "--quantize"],
         units="cm", world_tolerance="5mm", quantize=True)
    assert b'"componentType":5120' in (tmp_path / "package" / "walk.int8.glb").read_bytes()


def test_asf_amc_c3d_and_gltf(cli, mocap, tmp_path):
    other = mocap / "other"
    same(cli, tmp_path, [other / "cmu_01.asf", other / "cmu_01_01.amc"], "amc.keys.json",
         ["--rotation-error", "joint"],
         rotation_error="joint")
    for c3d in sorted(other.glob("*.c3d")):
        same(cli, tmp_path, c3d, c3d.stem + ".keys.json", [])
        same(cli, tmp_path, c3d, c3d.stem + ".tol.keys.json", ["--position-tolerance", "0.5mm"],
             position_tolerance="0.5mm")
    for gltf in sorted(mocap.glob("gltf/*.glb")) + sorted(mocap.glob("gltf/*/*.gltf")):
        same(cli, tmp_path, gltf, gltf.stem + ".glb", [])
        same(cli, tmp_path, gltf, gltf.stem + ".linear.glb", ["--interpolation", "linear"],
             interpolation="linear")
        same(cli, tmp_path, gltf, gltf.stem + ".meshopt.glb", ["--compress", "meshopt"],
             compress="meshopt")


def test_fbx_keys_and_fbx(cli, mocap, walk, tmp_path):
    for fbx in sorted(mocap.glob("fbx/mixamo_*.fbx")) + sorted(mocap.glob("fbx/ufbx_maya_anim_*.fbx")):
        same(cli, tmp_path, fbx, fbx.stem + ".keys.json", [])
        same(cli, tmp_path, fbx, fbx.stem + ".fbx", [])
        same(cli, tmp_path, fbx, fbx.stem + ".1mm.fbx", ["--world-tolerance", "1mm"],
             world_tolerance="1mm")
    same(cli, tmp_path, walk, "walk.fbx", ["--units", "cm"], units="cm")
    # Nothing animated: the command's exit 5 (unsupported) is the package's UnsupportedError.
    same(cli, tmp_path, mocap / "fbx" / "ufbx_maya_human_ik_7400_binary.fbx", "none.fbx", [])


def test_float32_is_the_command_s(cli, walk, tmp_path):
    # --float32 refits channels of the walk (one key fewer in total): the package's are the same.
    same(cli, tmp_path, walk, "walk.keys.json", ["--float32"], float32=True)
    plain = keyfit.fit(walk)
    assert keyfit.fit(walk, float32=True).report["totals"]["keys"] != plain.report["totals"]["keys"]


def test_a_glb_from_a_fit_in_memory_is_the_command_s(cli, walk, tmp_path):
    fit = keyfit.fit(walk, world_tolerance="1mm", keys="per-joint")
    (tmp_path / "package").mkdir()
    (tmp_path / "command").mkdir()
    report = fit.write(tmp_path / "package" / "walk.gltf")
    ran = command(cli, [walk], tmp_path / "command" / "walk.gltf",
                  ["--world-tolerance", "1mm", "--keys", "per-joint"])
    assert ran.returncode == 0, ran.stderr
    for name in ("walk.gltf", "walk.bin"):
        assert (tmp_path / "package" / name).read_bytes() == \
            (tmp_path / "command" / name).read_bytes()
    assert report["totals"]["within"]
    assert report["output"].endswith("walk.gltf")


def test_gltf_into_fbx(cli, mocap, tmp_path):
    """A glTF fitted to FBX, each animation to its own file where there are several (the robot's
    14): the package's files are the command's, name for name and byte for byte."""
    for gltf in sorted(mocap.glob("gltf/*.glb")) + sorted(mocap.glob("gltf/*/*.gltf")):
        theirs, mine = tmp_path / gltf.stem / "command", tmp_path / gltf.stem / "package"
        theirs.mkdir(parents=True)
        mine.mkdir()
        ran = command(cli, [gltf], theirs / "out.fbx", ["--world-tolerance", "1mm"])
        try:
            keyfit.fit(gltf, output=mine / "out.fbx", world_tolerance="1mm")
        except keyfit.Error as e:
            assert ran.returncode == e.status, (gltf, ran.stderr, str(e))
            assert str(e) in ran.stderr, (ran.stderr, str(e))
            continue
        assert ran.returncode == 0, (gltf, ran.stderr)
        names = sorted(p.name for p in theirs.iterdir())
        assert names and names == sorted(p.name for p in mine.iterdir()), gltf
        for name in names:
            assert (mine / name).read_bytes() == (theirs / name).read_bytes(), (gltf, name)


def test_an_fbx_read_then_fitted_is_measured_against_its_curves(cli, mocap, tmp_path):
    """keyfit.read(fbx) keeps the take's curves between frames: its fits to glTF and FBX (with an
    output, written from memory, and again from the fit's source) are the command's, byte for
    byte, and verify against the FBX (its curves) finds them within. Measured against its frames
    slerped instead, mixamo_jump's glTF was 3.0 degrees off a 0.5-degree bound there."""
    for fbx in sorted(mocap.glob("fbx/mixamo_*.fbx")):
        for name in ("out.glb", "out.fbx"):
            theirs = tmp_path / fbx.stem / "command" / name
            theirs.parent.mkdir(parents=True, exist_ok=True)
            ran = command(cli, [fbx], theirs, [])
            assert ran.returncode == 0, (fbx, ran.stderr)
            mine = tmp_path / fbx.stem / "package"
            mine.mkdir(exist_ok=True)
            source = keyfit.read(fbx)
            fitted = keyfit.fit(source, output=mine / name)
            assert "the source's own curves" in fitted.report["measured_at"], fitted.report
            assert (mine / name).read_bytes() == theirs.read_bytes(), (fbx, name)
            if name.endswith(".fbx"):
                held = keyfit.fit(source)
                held.write(mine / ("held." + name))
                assert (mine / ("held." + name)).read_bytes() == theirs.read_bytes(), fbx
                keyfit.fit(held.source, output=mine / ("again." + name))
                assert (mine / ("again." + name)).read_bytes() == theirs.read_bytes(), fbx
            assert keyfit.verify(fbx, mine / name).within, (fbx, name)
