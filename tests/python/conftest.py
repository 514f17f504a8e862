# Fixtures for the Python module's tests. ctest sets PYTHONPATH (the build's python dir),
# SPRAWL_CLI (the sprawl executable) and SPRAWL_SOURCE_DIR; run by hand:
#   PYTHONPATH=build/python SPRAWL_CLI=build/apps/sprawl /usr/bin/python3 -m pytest -q tests/python
import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("SPRAWL_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))


@pytest.fixture(scope="session")
def source_dir():
    return SOURCE_DIR


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("SPRAWL_CLI", str(SOURCE_DIR / "build" / "apps" / "sprawl"))
    if not os.path.exists(path):
        pytest.fail("the sprawl CLI is not at %s (set SPRAWL_CLI)" % path)

    def run(*args, check=True):
        p = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError("sprawl %s failed (%d): %s" % (" ".join(map(str, args)), p.returncode, p.stderr))
        return p

    return run


@pytest.fixture(scope="session")
def sprawlita(source_dir):
    return str(source_dir / "data" / "designs" / "sprawlita.json")
