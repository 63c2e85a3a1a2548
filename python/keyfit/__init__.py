"""keyfit: sampled motion to compact keyframe curves, within a tolerance it proves.

The same engine as the ``keyfit`` command, from Python: ``keyfit.fit(path).write(out)`` writes the
bytes ``keyfit fit path -o out`` writes. Samples in and out are numpy arrays (float64; angles in
degrees, lengths in the file's units, times in seconds).

    import keyfit
    fit = keyfit.fit("walk.bvh", world_tolerance="1mm")  # every joint within 1 mm
    print(fit.report["totals"]["keys"], fit.within)
    values = fit.evaluate(fit.source.times)             # frames x channels
    fit.write("walk.glb")                               # or .keys.json, .fbx, .bvh, .csv, .c3d, .html

Errors are ``keyfit.Error`` subclasses whose message names the file and the place, and whose
``status`` is the command's exit code: ``UsageError`` (2: options that do not fit together or do
not fit the file), ``InputError`` (3: unreadable or malformed input), ``WriteError`` (4),
``UnsupportedError`` (5: a valid file keyfit cannot carry, or with nothing to fit),
``OutsideToleranceError`` (1: a written file would miss a bound; nothing is written; its
``report`` says where).
"""

from __future__ import annotations

import json as _json
import os as _os
from typing import Any, Dict, Iterable, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as _np

from . import _keyfit
from ._keyfit import (  # noqa: F401 (re-exported)
    Error,
    InputError,
    OutsideToleranceError,
    UnsupportedError,
    UsageError,
    WriteError,
)

__version__: str = _keyfit.__version__

__all__ = [
    "Error", "InputError", "OutsideToleranceError", "UnsupportedError", "UsageError",
    "WriteError", "Fit", "Keys", "Samples", "Skeleton", "Verification", "fit", "read",
    "verify", "__version__",
]

Path = Union[str, "_os.PathLike[str]"]
Length = Union[str, float]  # "1mm", "0.5cm", "0.002m", "0.1in", or a number in the file's units


class Skeleton:
    """A skeleton as read from a file: joints in file order (End Sites included).

    names: joint names ("End Site" for End Sites); parents: each joint's parent index (-1 for
    a root); offsets: (joints x 3) float64 array, each joint's offset from its parent in the
    file's length unit; rotation_orders: each joint's rotation order as its channels list it
    ("ZXY"; "" for none); channels: each joint's DOF names in file order ("Xposition",
    "Zrotation", ...); end_sites: which joints are End Sites.
    """

    def __init__(self, handle: "_keyfit.Skeleton"):
        self._handle = handle

    names = property(lambda self: self._handle.names)
    parents = property(lambda self: self._handle.parents)
    offsets = property(lambda self: self._handle.offsets)
    rotation_orders = property(lambda self: self._handle.rotation_orders)
    channels = property(lambda self: self._handle.channels)
    end_sites = property(lambda self: self._handle.end_sites)

    def __len__(self) -> int:
        return len(self._handle)

    def __repr__(self) -> str:
        return f"keyfit.Skeleton({len(self)} joints, root {self.names[0]!r})" if len(self) else \
            "keyfit.Skeleton(empty)"


class Samples:
    """Sampled motion: one value per channel per frame.

    times: (frames,) float64, seconds, increasing. values: (frames x channels) float64, NaN
    where a sample is missing (a marker out of sight). channels: one dict per channel with
    "name", "joint", "dof" ("Xrotation", "Yposition", ... or "") and "unit" ("deg" for angles,
    "units" for the file's length unit). skeleton: a Skeleton, or None. frame_time: seconds
    between frames, 0 when the times are not uniform. The arrays of a file read are read-only
    views of keyfit's own memory (no copy).

    Samples(times, values, names, skeleton=None, frame_time=None, name="<arrays>") makes samples
    from arrays, which fit as a CSV of those columns would: a name "Joint.Xrotation" is the
    joint's X rotation in degrees, any name ending in "rotation" is an angle, anything else is
    a length in the file's units. A skeleton (from keyfit.read of a BVH, or the
    ``skeleton="file.bvh"`` option of fit) gives joint and world errors; the channels are
    matched to its joints by name. The arrays are copied once, into keyfit.
    """

    def __init__(self, times: Any, values: Any, names: Sequence[str],
                 skeleton: Optional[Skeleton] = None, frame_time: Optional[float] = None,
                 name: str = "<arrays>"):
        if skeleton is not None and not isinstance(skeleton, Skeleton):
            raise UsageError(f"{name}: skeleton must be a keyfit.Skeleton (from keyfit.read), "
                             f"not {type(skeleton).__name__}")
        names = [str(n) for n in names]
        times = _as_float_array(times, "times", name)
        values = _as_float_array(values, "values", name)
        if frame_time is not None and not float(frame_time) > 0:
            raise UsageError(f"{name}: frame_time: {frame_time} is not greater than 0")
        self._source = _keyfit.from_arrays(times, values, names,
                                           None if skeleton is None else skeleton._handle,
                                           float(frame_time or 0), name)

    @classmethod
    def _wrap(cls, source: "_keyfit.Source") -> "Samples":
        s = cls.__new__(cls)
        s._source = source
        return s

    path = property(lambda self: self._source.path, doc="The file read, or the name given.")
    format = property(lambda self: self._source.format,
                      doc='"bvh", "csv", "amc", "c3d" or "gltf".')
    times = property(lambda self: self._source.times)
    values = property(lambda self: self._source.values)
    channels = property(lambda self: self._source.channels)
    frame_time = property(lambda self: self._source.frame_time)
    length_unit = property(lambda self: self._source.length_unit,
                           doc='The unit the file states ("mm" in a C3D), or "".')
    notes = property(lambda self: self._source.notes,
                     doc="What reading repaired or assumed.")

    @property
    def skeleton(self) -> Optional[Skeleton]:
        handle = self._source.skeleton
        return None if handle is None else Skeleton(handle)

    @property
    def names(self) -> List[str]:
        return [c["name"] for c in self.channels]

    def __repr__(self) -> str:
        f, c = self.values.shape
        return f"keyfit.Samples({self.path!r}: {f} frames x {c} channels)"


class Keys:
    """One fitted channel's keys, as arrays (one entry per key).

    times (s); values; in_slopes and out_slopes (value per second); in_values: the value
    arriving from the left where a key jumps (NaN where it does not); in_rules and out_rules:
    the tangent rules ("fixed" for fitted slopes, "linear", "step", ...); pre and post: the
    extrapolation before the first key and after the last ("constant", ...). name, joint, dof,
    unit as for Samples.channels.
    """

    def __init__(self, d: Mapping[str, Any]):
        self.__dict__.update(d)

    def __len__(self) -> int:
        return len(self.times)

    def __repr__(self) -> str:
        return f"keyfit.Keys({self.name!r}: {len(self)} keys)"


class Fit:
    """A fit: its report and, for a keyframe fit, its keys.

    report: the report of the fit as a dict (the ``--report`` JSON's file entry, docs/report.md:
    "totals", "channels", "joints", ...), measured on the keyframe file's text read back (or, for
    a fit written to glTF, on the file as written); reports: every file entry (a glTF refit has
    one per animation); within: whether every report is within its tolerances and bounds;
    keys: a Keys per channel (none for a fit written to glTF); source: the Samples fitted (as
    read; a skeleton's rotations before the Euler filter); notes: what writing had to decide;
    written: the files written.
    """

    def __init__(self, fitted: "_keyfit.Fitted"):
        self._fitted = fitted
        self.reports: List[Dict[str, Any]] = _json.loads(fitted.report)["files"]
        self.report: Dict[str, Any] = self.reports[0] if self.reports else {}
        self.notes: List[str] = list(fitted.notes)
        self.written: List[str] = list(fitted.written)
        self._keys: Optional[List[Keys]] = None

    @property
    def within(self) -> bool:
        return all(r["totals"]["within"] for r in self.reports)

    @property
    def keys(self) -> List[Keys]:
        if self._keys is None:
            self._keys = [Keys(d) for d in self._fitted.channels]
        return self._keys

    @property
    def names(self) -> List[str]:
        return [k.name for k in self.keys]

    @property
    def source(self) -> Optional[Samples]:
        s = self._fitted.source
        return None if s is None else Samples._wrap(s)

    def evaluate(self, times: Any) -> "_np.ndarray":
        """The fitted channels at `times` (seconds, any order): a (len(times) x channels) float64
        array, evaluated in C++ (no Python loop). Angles are in degrees as fitted (continuous,
        not wrapped into [-180, 180]); lengths in the file's units."""
        self._need_keys("evaluate")
        return self._fitted.evaluate(_as_float_array(times, "times", "evaluate"))

    def bake(self, fps: Optional[float] = None, frame_time: Optional[float] = None,
             start: Optional[float] = None,
             end: Optional[float] = None) -> Tuple["_np.ndarray", "_np.ndarray"]:
        """(times, values): the keys at the source's own times (no fps or frame_time given), or
        every `frame_time` seconds (or at `fps`) from `start` to `end` (default the source's first
        and last times), as ``keyfit bake`` bakes them."""
        self._need_keys("bake")
        step = _frame_time(fps, frame_time)
        times = self._fitted.bake_times(step, start, end)
        return times, self._fitted.evaluate(times)

    def write(self, path: Path, *, fps: Optional[float] = None,
              frame_time: Optional[float] = None, start: Optional[float] = None,
              end: Optional[float] = None) -> Dict[str, Any]:
        """Writes the fit to `path`, by its extension, as the command would, and returns the
        report (dict) of what was written:

        - ``.json`` (``X.keys.json``): the keyframe file, byte for byte what ``keyfit fit SOURCE
          -o path`` writes with the same options, checked as written before it replaces anything;
        - ``.glb``, ``.gltf``: the source fitted to glTF as ``keyfit fit SOURCE -o path`` fits it
          (glTF's curves are fitted in glTF's own curve space: its own keys and report);
        - ``.fbx``: likewise fitted to FBX (float32 curves: with their room, checked as written);
        - ``.html``: the report page, a plot per channel;
        - ``.bvh``, ``.csv``, ``.c3d``, ``.amc``: the keys baked (``keyfit bake``) at the source's
          frames, or at `fps` / `frame_time` from `start` to `end`.

        Raises WriteError when the file cannot be written (nothing is left half-written), and
        OutsideToleranceError when a glTF would miss a bound (nothing is written)."""
        self._need_keys("write")
        step = _frame_time(fps, frame_time)
        written = self._fitted.write(_os.fspath(path), step, start, end)
        self.written.extend(written.written)
        files = _json.loads(written.report)["files"]
        return files[0] if files else {}

    def _need_keys(self, what: str) -> None:
        if not self._fitted.has_keys:
            raise UsageError(f"{what}: a fit written to glTF holds no keys in memory; "
                             "fit without output= to evaluate, bake or write")

    def __repr__(self) -> str:
        t = self.report.get("totals", {})
        return (f"keyfit.Fit({self.report.get('input', '')!r}: {t.get('keys', '?')} keys, "
                f"{'within' if self.within else 'OUTSIDE'} tolerance)")


class Verification(NamedTuple):
    """keyfit.verify's answer: `within` (bool: every sample within tolerance), `report` (the
    first file entry of the report, a dict) and `reports` (every entry: one per glTF
    animation)."""
    within: bool
    report: Dict[str, Any]
    reports: List[Dict[str, Any]]


def read(path: Path, *, frame_time: Optional[float] = None, fps: Optional[float] = None,
         skeleton: Optional[Path] = None, animation: Optional[str] = None,
         take: Optional[str] = None) -> Samples:
    """Reads sampled motion: BVH, CSV, C3D, FBX (`take`: its name; default its only or active
    one), an AMC (give its ASF as `skeleton`), or a glTF's animation (`animation`: its name;
    default the first), which reads as keyfit measures it: glTF's curve space (quaternion
    rotations, positions in metres, scales, weights) at its keys, 3 points inside each span and
    every 1/120 s. An FBX keeps its curves between frames: a fit of it to glTF or FBX is measured
    against them there, as the command's is.

    frame_time (s) or fps: the sampling of a CSV without a time column, or of an AMC (default
    1/120 s). Raises UsageError for a take the FBX does not have (naming its takes), InputError
    for an unreadable or malformed file (naming the file and the place), UnsupportedError for a
    valid one keyfit cannot carry."""
    step = _frame_time(fps, frame_time)
    return Samples._wrap(_keyfit.read(_os.fspath(path), step,
                                      "" if skeleton is None else _os.fspath(skeleton),
                                      animation or "", take or ""))


def fit(source: Union[Path, Samples], output: Optional[Path] = None, *,
        rotation_tolerance: Optional[float] = None,
        position_tolerance: Optional[Length] = None,
        rotation_error: str = "channel",
        world_tolerance: Optional[Length] = None,
        units: Optional[str] = None,
        skeleton: Optional[Path] = None,
        take: Optional[str] = None,
        scale: Optional[float] = None,
        weight_tolerance: float = 0.001,
        tolerance: Union[None, Mapping[str, float], Iterable[str]] = None,
        keys: str = "per-channel",
        tangents: str = "broken",
        interpolation: str = "cubic",
        threads: int = 0,
        euler_filter: bool = True,
        up: str = "y",
        animation: Optional[str] = None,
        html: Optional[Path] = None,
        bound: bool = False,
        float32: bool = False,
        quantize: bool = False,
        compress: str = "none",
        embed: bool = False,
        polish: bool = True,
        frame_time: Optional[float] = None,
        fps: Optional[float] = None,
        **unknown: Any) -> Fit:
    """Fits keyframe channels to sampled motion within tolerance: ``keyfit fit``, with the same
    options under the same names (``-`` as ``_``), the same defaults and the same errors.

    source: a file (BVH, CSV, C3D, FBX, AMC with `skeleton` its ASF, or a glTF, which needs
    `output`), or Samples (read, or made from arrays). output: None holds the keys in memory
    (write them later with Fit.write, in any format); a path writes the file now, as ``keyfit
    fit SOURCE -o output`` does (a glTF input is refitted to a glTF output).

    rotation_tolerance: largest error on rotation channels, degrees (None: 0.5; with
        rotation_error="joint", on each joint's rotation).
    position_tolerance: largest error on other (position) channels: a length ("1mm", "0.5cm",
        "0.002m", "0.1in") or a number in the file's units; default 1 mm in the file's unit, or
        0.06% of the skeleton's (or motion's) extent when the unit is unknown.
    rotation_error: "channel" (each Euler channel) or "joint" (the angle of each joint's
        rotation against the source's).
    world_tolerance: largest distance between a fitted and a source joint or End Site in world
        space, at every frame: a length or file units.
    units: the file's length unit, "m", "cm", "mm" or "in" (default: inferred from a human
        skeleton's height).
    skeleton: the ASF of an AMC, or a BVH (or ASF) whose skeleton a CSV's channels drive.
    take: an FBX source's take (animation stack) by name (default: its only one, or the one the
        file marks active).
    scale: glTF output of a skeleton: metres per file unit, where the unit is unknown.
    weight_tolerance: a glTF refit's largest error on morph target weights (default 0.001).
    tolerance: per-channel tolerances by glob, {"*Hand*": 0.2} or ["*Hand*=0.2"], in the
        channel's unit; the last match wins.
    keys: "per-channel" (each channel its own key times) or "per-joint" (shared by a joint).
    tangents: "broken" (in and out slopes apart) or "smooth" (one slope per key).
    interpolation: "cubic" (Hermite; glTF CUBICSPLINE) or "linear" (straight lines; glTF LINEAR).
    threads: channels fitted in parallel; 0 (default) every core. The GIL is released while
        fitting, so Python threads can fit several clips at once.
    euler_filter: replace each joint's Euler triple by the equivalent nearest the previous
        frame's before fitting (needs a skeleton; default True).
    up: "y" or "z": a skeleton's up axis, for glTF output ("z" adds a node turning it Y-up).
    animation: a glTF input: refit only this animation (the others pass through).
    html: also write the report as an HTML page here (keyframe fits).
    bound: also compute each channel's lower bound of spans (keyframe fits; slower).
    float32: keys that will be held as float32 (a Blender action): each channel keeps room for
        float32's rounding where it needs it, and the report measures the keys rounded to float32
        (keyframe fits; glTF and FBX hold float32 already).
    quantize: glTF: rotations as normalized int16 (LINEAR ones, and CUBICSPLINE ones whose
        tangents int16 holds) and morph weights within -1 to 1, within the tolerance; int8 where
        that still holds (rotations under a world bound).
    compress: glTF: "meshopt" writes the animation with EXT_meshopt_compression (filters held
        within the tolerance; three.js reads it, Blender 3.4 does not); "none" (default).
    embed: a .gltf output holds its buffer as a data: URI.
    polish: the joint least-squares pass (default True; False is a little faster).
    frame_time (s) or fps: the sampling of a CSV without a time column or of an AMC.

    Raises UsageError for an unknown option or a value the command would refuse (naming it),
    InputError, UnsupportedError, WriteError, OutsideToleranceError (see the module's help).
    """
    if unknown:
        names = ", ".join(n.replace("-", "_") for n in _keyfit.fit_option_names())
        raise UsageError(f"unknown option {', '.join(sorted(unknown))} (the options: {names})")
    _frame_time(fps, frame_time)  # not both
    options = _options(
        rotation_tolerance=rotation_tolerance, position_tolerance=position_tolerance,
        rotation_error=rotation_error, world_tolerance=world_tolerance, units=units,
        skeleton=skeleton, take=take, scale=scale, weight_tolerance=weight_tolerance, tolerance=tolerance,
        keys=keys, tangents=tangents, interpolation=interpolation, threads=threads,
        euler_filter=euler_filter, up=up, animation=animation, html=html, bound=bound,
        float32=float32, quantize=quantize, compress=compress, embed=embed, polish=polish, frame_time=frame_time, fps=fps)
    out = "" if output is None else _os.fspath(output)
    if isinstance(source, Samples):
        return Fit(_keyfit.fit_source(source._source, out, options))
    if isinstance(source, (str, _os.PathLike)):
        return Fit(_keyfit.fit_path(_os.fspath(source), out, options))
    raise UsageError(f"source must be a path or keyfit.Samples, not {type(source).__name__}")


def verify(source: Path, keys: Path, *,
           rotation_tolerance: Optional[float] = None,
           position_tolerance: Optional[Length] = None,
           rotation_error: str = "channel",
           world_tolerance: Optional[Length] = None,
           units: Optional[str] = None,
           skeleton: Optional[Path] = None,
           take: Optional[str] = None,
           scale: Optional[float] = None,
           weight_tolerance: float = 0.001,
           tolerance: Union[None, Mapping[str, float], Iterable[str]] = None,
           animation: Optional[str] = None,
           html: Optional[Path] = None,
           bound: bool = False,
           frame_time: Optional[float] = None,
           fps: Optional[float] = None,
           **unknown: Any) -> Verification:
    """Measures keys against their source: ``keyfit verify SOURCE KEYS``, with its options and
    defaults (see fit). keys: a keyframe file, a glTF, or a sampled file (a bake) compared frame
    by frame. Returns Verification(within, report, reports); a keys file outside tolerance is an
    answer (within False), not an exception. Raises UsageError, InputError, UnsupportedError."""
    if unknown:
        names = ", ".join(n.replace("-", "_") for n in _keyfit.verify_option_names())
        raise UsageError(f"unknown option {', '.join(sorted(unknown))} (the options: {names})")
    _frame_time(fps, frame_time)  # not both
    options = _options(
        rotation_tolerance=rotation_tolerance, position_tolerance=position_tolerance,
        rotation_error=rotation_error, world_tolerance=world_tolerance, units=units,
        skeleton=skeleton, take=take, scale=scale, weight_tolerance=weight_tolerance, tolerance=tolerance,
        animation=animation, html=html, bound=bound, frame_time=frame_time, fps=fps)
    within, report = _keyfit.verify(_os.fspath(source), _os.fspath(keys), options)
    files = _json.loads(report)["files"]
    return Verification(within, files[0] if files else {}, files)


# --- helpers -----------------------------------------------------------------------------------

def _word(value: Any) -> str:
    """A Python value as the command's word for it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (_os.PathLike,)):
        return _os.fspath(value)
    if isinstance(value, (float, _np.floating)):
        return repr(float(value))
    if isinstance(value, (int, _np.integer)):
        return str(int(value))
    if isinstance(value, str):
        return value
    raise UsageError(f"{value!r}: not a number, a word or a path")


def _options(**given: Any) -> Dict[str, Any]:
    options: Dict[str, Any] = {}
    for name, value in given.items():
        if value is None:
            continue
        if name == "euler_filter":
            if not isinstance(value, bool):
                raise UsageError(f"euler_filter: {value!r} is not True or False")
            options[name] = "on" if value else "off"
        elif name == "tolerance":
            if isinstance(value, Mapping):
                options[name] = [f"{p}={_word(v)}" for p, v in value.items()]
            elif isinstance(value, str):
                options[name] = [value]
            else:
                options[name] = [_word(v) for v in value]
        elif name in ("bound", "float32", "quantize", "embed", "polish"):
            if not isinstance(value, bool):
                raise UsageError(f"{name}: {value!r} is not True or False")
            options[name] = _word(value)
        else:
            options[name] = _word(value)
    return options


def _frame_time(fps: Optional[float], frame_time: Optional[float]) -> float:
    if fps is not None and frame_time is not None:
        raise UsageError("give fps or frame_time, not both")
    if fps is not None:
        if not float(fps) > 0:
            raise UsageError(f"fps: {fps} is not greater than 0")
        return 1.0 / float(fps)
    if frame_time is not None:
        if not float(frame_time) > 0:
            raise UsageError(f"frame_time: {frame_time} is not greater than 0")
        return float(frame_time)
    return 0.0


def _as_float_array(a: Any, what: str, name: str) -> "_np.ndarray":
    try:
        return _np.ascontiguousarray(a, dtype=_np.float64)
    except (TypeError, ValueError) as e:
        raise UsageError(f"{name}: {what} is not an array of numbers ({e})") from None
