"""Reads a BVH, fits it so every joint stays within 1 mm of the source, prints the report's
summary and plots one channel's samples, fitted curve and keys to a PNG.

    python3 examples/python/fit_and_plot.py testdata/walk.bvh walk.png [CHANNEL]
"""
import sys

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import keyfit  # noqa: E402


def main(source, png, channel=None):
    fit = keyfit.fit(source, world_tolerance="1mm")
    t = fit.report["totals"]
    print(f"{source}: {t['channels']} channels, {t['frames']} frames, {t['keys']} keys "
          f"({100 * t['keys'] / t['samples']:.1f}% of samples), worst world distance "
          f"{t['max_world_distance_mm']:.3f} mm, "
          f"{'within' if fit.within else 'OUTSIDE'} tolerance")
    samples = fit.source
    names = fit.names
    name = channel or max(names, key=lambda n: len(fit.keys[names.index(n)]))
    keys = fit.keys[names.index(name)]
    column = samples.names.index(name)
    fine = np.linspace(samples.times[0], samples.times[-1], 4 * len(samples.times))
    fig, ax = plt.subplots(figsize=(10, 3.5))
    ax.plot(samples.times, samples.values[:, column], ".", ms=2, color="0.6", label="samples")
    ax.plot(fine, fit.evaluate(fine)[:, names.index(name)], "-", lw=1, color="C3", label="fit")
    ax.plot(keys.times, keys.values, "o", ms=4, color="C2", label=f"{len(keys)} keys")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{name} ({keys.unit})")
    ax.legend(loc="best")
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    print(f"{png}: {name}")


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(*sys.argv[1:4])
