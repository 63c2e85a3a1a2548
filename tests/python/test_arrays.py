"""Arrays in and out: read -> fit from the arrays -> bake at the source's times is within
tolerance at every sample, checked here with numpy (not with keyfit's measure); keys evaluated
by an evaluator of the test's own; arrays without copies where keyfit owns them."""
import numpy as np
import pytest

import keyfit


def angle_error(a, b):
    d = np.abs(a - b) % 360.0
    return np.minimum(d, 360.0 - d)


def check_within(samples, fit, rotation, position):
    times, baked = fit.bake()
    assert np.array_equal(times, samples.times)
    names = fit.names
    for c, info in enumerate(samples.channels):
        k = names.index(info["name"])
        source, mine = samples.values[:, c], baked[:, k]
        seen = np.isfinite(source)
        if info["unit"] == "deg":
            err = angle_error(source[seen], mine[seen])
            assert err.max(initial=0) <= rotation * (1 + 1e-9), info["name"]
        else:
            err = np.abs(source[seen] - mine[seen])
            assert err.max(initial=0) <= position * (1 + 1e-9), info["name"]


def test_a_bvh_read_refitted_from_its_arrays_is_within_tolerance(walk):
    s = keyfit.read(walk)
    assert s.values.shape == (480, 48) and s.times.shape == (480,)
    assert s.frame_time == 0.0083333  # as the file writes it
    assert s.skeleton.names[0] == "Hips" and s.skeleton.parents[0] == -1
    assert s.skeleton.offsets.shape == (len(s.skeleton), 3)
    assert s.skeleton.rotation_orders[0] == "ZXY"
    # Without a skeleton (as a CSV): every channel on its own.
    arrays = keyfit.Samples(np.array(s.times), np.array(s.values), s.names)
    fit = keyfit.fit(arrays, rotation_tolerance=0.3, position_tolerance=0.05)
    assert fit.within and fit.report["totals"]["frames"] == 480
    check_within(s, fit, 0.3, 0.05)
    # With the skeleton (the Euler filter off, so the channels are the source's own values).
    arrays = keyfit.Samples(s.times, s.values, s.names, skeleton=s.skeleton)
    fit = keyfit.fit(arrays, rotation_tolerance=0.3, position_tolerance=0.05,
                     euler_filter=False, world_tolerance=0.2)
    assert fit.report["totals"]["max_world_distance"] <= 0.2
    check_within(s, fit, 0.3, 0.05)


def test_every_mocap_clip_round_trips_through_arrays(mocap):
    for clip in sorted(mocap.glob("*.bvh")):
        s = keyfit.read(clip)
        fit = keyfit.fit(keyfit.Samples(s.times, s.values, s.names, name=clip.name),
                         position_tolerance=0.1)
        check_within(s, fit, 0.5, 0.1)


def test_marker_gaps_stay_missing(mocap):
    s = keyfit.read(mocap / "other" / "c3dorg_phasespace_30hz.c3d")
    assert np.isnan(s.values).any()  # markers out of sight
    fit = keyfit.fit(keyfit.Samples(s.times, s.values, s.names), position_tolerance=0.5)
    check_within(s, fit, 0.5, 0.5)
    assert fit.report["totals"]["missing_samples"] == int(np.isnan(s.values).sum())


def hermite(keys, t):
    """The test's own evaluation of a channel's keys (fixed slopes; constant ends)."""
    k = np.clip(np.searchsorted(keys.times, t, side="right") - 1, 0, len(keys) - 2)
    t0, t1 = keys.times[k], keys.times[k + 1]
    h = t1 - t0
    u = (t - t0) / h
    p0 = keys.values[k]
    p1 = np.where(np.isnan(keys.in_values[k + 1]), keys.values[k + 1], keys.in_values[k + 1])
    m0, m1 = keys.out_slopes[k] * h, keys.in_slopes[k + 1] * h
    v = ((2 * u**3 - 3 * u**2 + 1) * p0 + (u**3 - 2 * u**2 + u) * m0 +
         (-2 * u**3 + 3 * u**2) * p1 + (u**3 - u**2) * m1)
    v = np.where(t <= keys.times[0], keys.values[0], v)
    return np.where(t >= keys.times[-1], keys.values[-1], v)


def test_evaluate_is_the_keys_hermite_curve_between_samples_too(walk):
    fit = keyfit.fit(walk)
    t = np.linspace(-0.5, 4.5, 2401)  # finer than the samples, and beyond the ends
    values = fit.evaluate(t)
    assert values.shape == (len(t), len(fit.keys))
    for c, keys in enumerate(fit.keys):
        assert set(keys.in_rules) | set(keys.out_rules) <= {"fixed"}
        assert keys.pre == keys.post == "constant"
        np.testing.assert_allclose(values[:, c], hermite(keys, t), rtol=1e-12, atol=1e-9,
                                   err_msg=keys.name)
    # At the keys, the keys' values.
    keys = fit.keys[3]
    np.testing.assert_array_equal(fit.evaluate(keys.times)[:, 3], keys.values)


def test_bake_at_a_rate_and_arrays_keyfit_owns_are_read_only(walk):
    fit = keyfit.fit(walk)
    times, values = fit.bake(fps=240)
    assert times[0] == fit.source.times[0]
    np.testing.assert_allclose(np.diff(times), 1 / 240, rtol=1e-9)
    assert values.shape == (len(times), 48)
    s = keyfit.read(walk)
    with pytest.raises(ValueError):
        s.values[0, 0] = 1.0  # a view of keyfit's samples, not a copy
    assert not s.values.flags.owndata


def test_a_glTF_reads_in_its_curve_space(mocap):
    s = keyfit.read(mocap / "gltf" / "robot_expressive.glb")
    assert s.format == "gltf" and s.values.shape[0] == len(s.times)
    dofs = {c["dof"] for c in s.channels}
    assert {"Wquaternion", "Xquaternion"} <= dofs
    with pytest.raises(keyfit.UsageError, match="refitted from its file"):
        keyfit.fit(s)
