"""examples/python/fit_and_plot.py runs and draws its plot."""
import subprocess
import sys

from conftest import ROOT


def test_the_example_draws_a_png(walk, tmp_path):
    png = tmp_path / "walk.png"
    ran = subprocess.run([sys.executable, str(ROOT / "examples/python/fit_and_plot.py"),
                          str(walk), str(png), "LeftArm.Yrotation"],
                         capture_output=True, text=True)
    assert ran.returncode == 0, ran.stderr
    assert "within tolerance" in ran.stdout and "keys" in ran.stdout
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000
