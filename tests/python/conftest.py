"""Fixtures of the Python package's tests (run by ctest: tests/CMakeLists.txt sets KEYFIT_CLI,
the command built beside the package, and PYTHONPATH to the package)."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
TESTDATA = ROOT / "testdata"
MOCAP = ROOT.parent / "shared" / "mocap"


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("KEYFIT_CLI")
    if not path:
        pytest.fail("KEYFIT_CLI is not set (run through ctest)")
    return path


@pytest.fixture(scope="session")
def mocap():
    if not MOCAP.is_dir():
        if os.environ.get("KEYFIT_REQUIRE_MOCAP"):
            pytest.fail(f"{MOCAP} is absent and KEYFIT_REQUIRE_MOCAP is set")
        pytest.skip(f"{MOCAP} is absent")
    return MOCAP


@pytest.fixture(scope="session")
def walk():
    return TESTDATA / "walk.bvh"
