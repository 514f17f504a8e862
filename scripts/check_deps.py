#!/usr/bin/env python3
"""Fails when the configure step found a file that no package of scripts/install_deps.sh provides.

Usage: scripts/check_deps.py BUILD_DIR [INSTALL_DEPS_SH]

Every FILEPATH/PATH entry of BUILD_DIR/CMakeCache.txt under /usr is looked up with `dpkg -S`;
the package that owns it must be one that install_deps.sh names, or a dependency of one
(`apt-cache depends --recurse`, without recommends or suggests). A library found only because
a machine happened to have an extra package (Bullet's libbullet-extras-dev, say) is then an
error here, on the machine that has it, and not a configure failure on a fresh one.
Exit 0: every file is accounted for; 1: some are not (listed); 2: bad arguments.
"""
import os
import re
import subprocess
import sys


def listed_packages(install_deps):
    text = open(install_deps, encoding="utf-8").read()
    m = re.search(r"packages=\((.*?)\n\)", text, re.S)
    if not m:
        sys.exit(f"check_deps: no packages=( ... ) list in {install_deps}")
    names = set()
    for line in m.group(1).splitlines():
        names.update(w for w in line.split("#")[0].split() if re.fullmatch(r"[a-z0-9][a-z0-9+.-]+", w))
    return names


def closure(names):
    out = subprocess.run(
        ["apt-cache", "depends", "--recurse", "--no-recommends", "--no-suggests", "--no-conflicts",
         "--no-breaks", "--no-replaces", "--no-enhances", "--installed", *sorted(names)],
        capture_output=True, text=True, check=False).stdout
    result = set(names)
    for line in out.splitlines():
        line = line.strip().lstrip("|").strip()
        if ":" in line and not line.startswith("<"):
            line = line.split(":", 1)[1].strip()
        if line and not line.startswith("<"):
            result.add(line.split(":")[0])
    return result


def owners(path):
    r = subprocess.run(["dpkg", "-S", path], capture_output=True, text=True, check=False)
    if r.returncode != 0:
        return None  # not from a package (e.g. built here): nothing to check
    return {p.split(":")[0].strip() for p in r.stdout.rsplit(": ", 1)[0].split(", ")}


def main():
    if len(sys.argv) not in (2, 3):
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    build = sys.argv[1]
    install_deps = sys.argv[2] if len(sys.argv) == 3 else os.path.join(os.path.dirname(__file__), "install_deps.sh")
    cache = os.path.join(build, "CMakeCache.txt")
    if not os.path.isfile(cache):
        print(f"check_deps: {cache} not found (configure first)", file=sys.stderr)
        return 2
    allowed = closure(listed_packages(install_deps))
    bad, checked = [], 0
    for line in open(cache, encoding="utf-8", errors="replace"):
        m = re.match(r"([^#/][^:=]*):(FILEPATH|PATH)=(/usr/.*)", line.strip())
        if not m or not os.path.exists(m.group(3)):
            continue
        real = os.path.realpath(m.group(3))
        pk = owners(real)
        if pk is None:
            continue
        checked += 1
        if not pk & allowed:
            bad.append(f"{m.group(1)} = {m.group(3)} (from {'/'.join(sorted(pk))})")
    if bad:
        print("check_deps: the configure step found files from packages scripts/install_deps.sh does not "
              "install; a fresh machine would fail:", file=sys.stderr)
        for b in bad:
            print("  " + b, file=sys.stderr)
        return 1
    print(f"check_deps: {checked} configure-cache paths, each from a package install_deps.sh installs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
