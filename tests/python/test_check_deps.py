# scripts/check_deps.py: a configure-cache path from a package install_deps.sh does not name
# (nor any of its dependencies) fails; the same path passes once its package is listed.
import os
import subprocess
import sys

import pytest


def owner(path):
    p = subprocess.run(["dpkg", "-S", os.path.realpath(path)], capture_output=True, text=True)
    return p.stdout.rsplit(": ", 1)[0].split(",")[0].split(":")[0].strip() if p.returncode == 0 else None


def run(source_dir, build, install_deps):
    return subprocess.run([sys.executable, str(source_dir / "scripts" / "check_deps.py"), str(build), str(install_deps)],
                          capture_output=True, text=True)


def test_unlisted_package_fails_and_listed_passes(source_dir, tmp_path):
    path = os.path.realpath(sys.executable)  # the interpreter: a file some Debian package owns
    pkg = owner(path)
    if pkg is None:
        pytest.skip("the interpreter %s is not from a Debian package" % path)
    build = tmp_path / "build"
    build.mkdir()
    (build / "CMakeCache.txt").write_text("SOME_TOOL:FILEPATH=%s\n" % path)
    # A package list that cannot pull in the interpreter's package: one without dependencies of it.
    narrow = tmp_path / "narrow.sh"
    narrow.write_text("packages=(\n  libeigen3-dev\n)\n")
    p = run(source_dir, build, narrow)
    assert p.returncode == 1, p.stdout + p.stderr
    assert path in p.stderr and pkg in p.stderr
    listed = tmp_path / "listed.sh"
    listed.write_text("packages=(\n  libeigen3-dev\n  %s  # the interpreter\n)\n" % pkg)
    p = run(source_dir, build, listed)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "1 configure-cache paths" in p.stdout


def test_missing_cache_is_a_usage_error(source_dir, tmp_path):
    p = run(source_dir, tmp_path, source_dir / "scripts" / "install_deps.sh")
    assert p.returncode == 2 and "CMakeCache.txt" in p.stderr
