#!/usr/bin/env python3
"""Analyse the fine map around the v3 grid's best point (issue 18, section 1).

Reads the journal of `sprawl doe data/studies/needle_neighbourhood.json` (DIR/runs.jsonl) and
reports, by the optimizer's own criterion (status ok and period1_residual <= 0.05, core/metrics.h;
not loosened here):
  * the feasible set, the points that "beat" the grid (feasible and at least as fast as its
    0.4581830744958576 m/s, the grid's best itself among them), the fastest feasible point;
  * the volume of the "beats the grid" set, estimated as lattice cells (each map point stands for
    the cell dK x dx x dz around it; the sheet is 1-2 cells across, so the estimate is good to
    about a factor 2 inside the mapped boxes, and unmapped parts add to it), as a fraction p of
    the optimize box (outdoor_robust.json / outdoor_fastest_stable.json: K 0.05-0.25 N*m/rad,
    x -0.06-0.14 m, z 0.04-0.24 m), and 1 - (1 - p)^N, the chance that N independent uniform
    points hit it;
  * its connected pieces on the lattice (26-neighbourhood: cells that share a face, edge or
    corner); a piece with a neighbour cell inside the optimize box that no map ran (outside the
    maps or in a gap between them) is reported "open", with the faces where it is open: it may go
    on there, so the pieces are lattice facts of the mapped cells, not of the set; runs outside the
    optimize box are left out (the search cannot go there);
  * with --open-cells CSV: those unmapped neighbour cells as a matrix CSV, the points of the next
    closing round (data/studies/needle_gaps*.json);
  * with --figure PNG: one x-z panel per stiffness level (status, period-1, speed), through gnuplot.

Usage: python3 bench/needle_map.py out/needle/runs.jsonl [--figure docs/figures/needle_neighbourhood.png]
       python3 bench/needle_map.py out/zoom/runs.jsonl out/low/runs.jsonl out/high/runs.jsonl   (one lattice)
       ... out/gaps1/runs.jsonl ... --open-cells data/studies/needle_gaps2.csv   (the next closing round)
Python standard library only.
"""
import argparse
import json
import math
import os
import subprocess
import sys

# m/s, the grid's best (docs/optimize.md "The grid's best", 0.4581830745 to 10 digits) as the coarse map
# reruns it bit for bit at K 0.075, (0.06, 0.20) m; a point "beats" it at >=, so the grid's best itself
# counts (against the 10-digit value, which rounds up, it would not)
GRID_BEST = 0.4581830744958576
PERIOD1_TOL = 0.05  # core/metrics.h period1_tol, the optimizer's constraint
BOX = {"hip.stiffness": (0.05, 0.25), "legs.intersection.x": (-0.06, 0.14), "legs.intersection.z": (0.04, 0.24)}
KEYS = ["hip.stiffness", "legs.intersection.x", "legs.intersection.z"]
SHORT = {"hip.stiffness": "K", "legs.intersection.x": "x", "legs.intersection.z": "z"}


def load(path):
    """The runs of a study journal (sprawl doe's runs.jsonl); a clear exit 2 on a missing or bad file."""
    runs = []
    try:
        with open(path) as f:
            for n, line in enumerate(f, 1):
                try:
                    r = json.loads(line)
                except ValueError as e:
                    fail("%s: line %d is not JSON (%s): give a sprawl doe journal (runs.jsonl)" % (path, n, e))
                if isinstance(r, dict) and "run_index" in r:
                    if not all(k in r.get("factors", {}) for k in KEYS) or "status" not in r:
                        fail("%s: line %d is a run without the factors %s or a status: not a needle map"
                             % (path, n, ", ".join(KEYS)))
                    runs.append(r)
    except OSError as e:
        fail("cannot read %s: %s" % (path, e.strerror or e))
    return runs


def fail(message):
    print("needle_map: " + message, file=sys.stderr)
    sys.exit(2)


def feasible(r):
    res = r["responses"].get("period1_residual")
    return r["status"] == "ok" and res is not None and res <= PERIOD1_TOL


def at_least_grid(r):
    """Feasible and at least as fast as the grid's best (the target's "at least as fast")."""
    return feasible(r) and r["responses"]["speed"] >= GRID_BEST


def levels(runs, key):
    return sorted({r["factors"][key] for r in runs})


def neighbours(c):
    """The 26 lattice neighbours of a cell."""
    return [(c[0] + a, c[1] + b, c[2] + e) for a in (-1, 0, 1) for b in (-1, 0, 1) for e in (-1, 0, 1)
            if (a, b, e) != (0, 0, 0)]


def components(cells):
    """Connected pieces of a set of lattice index triples (26-neighbourhood)."""
    left, pieces = set(cells), []
    while left:
        stack, piece = [left.pop()], []
        while stack:
            c = stack.pop()
            piece.append(c)
            for d0 in (-1, 0, 1):
                for d1 in (-1, 0, 1):
                    for d2 in (-1, 0, 1):
                        n = (c[0] + d0, c[1] + d1, c[2] + d2)
                        if n in left:
                            left.remove(n)
                            stack.append(n)
        pieces.append(sorted(piece))
    return sorted(pieces, key=len, reverse=True)


def fmt(r):
    f = r["factors"]
    return "K %g, (%g, %g) m: %.4f m/s, residual %.3f" % (
        f[KEYS[0]], f[KEYS[1]], f[KEYS[2]], r["responses"]["speed"], r["responses"]["period1_residual"])


def category(r):
    """0 nose dive, 1 other failure, 2 ok not period-1, 3 feasible, 4 feasible and faster than the grid."""
    if r["status"] != "ok":
        return 0 if r["failure_reason"].startswith("nose_dive") else 1
    if not feasible(r):
        return 2
    return 4 if at_least_grid(r) else 3


def figure(runs, lv, png, study):
    base = os.path.splitext(png)[0]
    dat, gp = base + ".png.dat", base + ".png.gp"
    ks = lv[KEYS[0]]
    dx = lv[KEYS[1]][1] - lv[KEYS[1]][0]
    dz = lv[KEYS[2]][1] - lv[KEYS[2]][0]
    with open(dat, "w") as f:
        f.write("# needle neighbourhood, from bench/needle_map.py; one index per stiffness level\n")
        f.write("# x z category(0 nose dive,1 other failure,2 ok not period-1,3 feasible,4 feasible >= %.16g) speed residual\n"
                % GRID_BEST)
        for k in ks:
            f.write("# hip.stiffness %g\n" % k)
            for r in runs:
                if r["factors"][KEYS[0]] == k:
                    s = r["responses"].get("speed")
                    res = r["responses"].get("period1_residual")
                    f.write("%.5f %.5f %d %s %s\n" % (r["factors"][KEYS[1]], r["factors"][KEYS[2]], category(r),
                                                      "NaN" if s is None else "%.5f" % s,
                                                      "NaN" if res is None else "%.4f" % res))
            f.write("\n\n")
    cols = 3
    rows = int(math.ceil(len(ks) / cols))
    out = os.path.basename(png)
    lines = [
        "# needle neighbourhood figure, written by bench/needle_map.py; run `gnuplot %s` in its folder" % os.path.basename(gp),
        "set terminal pngcairo size %d,%d noenhanced font 'Sans,11' background rgb 'white'" % (cols * 520, rows * 430 + 60),
        "set output '%s'" % out,
        "set multiplot layout %d,%d title \"Fine map around the v3 grid's best (K 0.075, (0.06, 0.20) m, 0.4582 m/s): "
        "study %s, %d runs\\n"
        "grey x: nose dive, black +: other failure, open circle: ok but not period-1, filled square: feasible "
        "(status ok, residual <= 0.05), colour = speed; star: feasible and at least as fast as 0.4582 m/s\" font ',12'" % (rows, cols, study, len(runs)),
        "set xrange [%g:%g]" % (lv[KEYS[1]][0] - dx, lv[KEYS[1]][-1] + dx),
        "set yrange [%g:%g]" % (lv[KEYS[2]][0] - dz, lv[KEYS[2]][-1] + dz),
        "set cbrange [0.38:0.48]",
        "set palette defined (0 '#2c7bb6', 0.5 '#ffffbf', 1 '#d7191c')",
        "set xlabel 'intersection x [m]'",
        "set ylabel 'intersection z [m]'",
        "set xtics %g" % (0.005 if dx > 0.001 else 0.001),
        "set ytics %g" % (0.01 if dz > 0.004 else 0.005),
        "set grid lc rgb '#eeeeee'",
        "unset key",
    ]
    for i, k in enumerate(ks):
        lines.append("set colorbox" if i % cols == cols - 1 else "unset colorbox")
        lines.append("set title 'hip.stiffness = %.5g N*m/rad%s'" % (k, " (the needle: x marks (0.06, 0.20))" if abs(k - 0.075) < 1e-9 else ""))
        needle = ", '-' using 1:2 with points pt 6 ps 3.5 lw 2 lc rgb 'black'" if abs(k - 0.075) < 1e-9 else ""
        lines.append(
            "plot '%s' index %d using ($3==0?$1:NaN):2 with points pt 2 ps 1.2 lc rgb '#999999', \\\n"
            "     '' index %d using ($3==1?$1:NaN):2 with points pt 1 ps 1.2 lc rgb 'black', \\\n"
            "     '' index %d using ($3==2?$1:NaN):2:4 with points pt 6 ps 1.4 lw 1.5 lc palette, \\\n"
            "     '' index %d using ($3>=3?$1:NaN):2:4 with points pt 5 ps 1.8 lc palette, \\\n"
            "     '' index %d using ($3==4?$1:NaN):2 with points pt 3 ps 2.4 lw 2 lc rgb 'black'%s"
            % (os.path.basename(dat), i, i, i, i, i, needle))
        if needle:
            lines.append("0.06 0.2\ne")
    lines.append("unset multiplot")
    with open(gp, "w") as f:
        f.write("\n".join(lines) + "\n")
    subprocess.run(["gnuplot", os.path.basename(gp)], cwd=os.path.dirname(os.path.abspath(png)), check=True)


class Lattice:
    """The common lattice of one or several maps on one spacing; `mapped` holds the cells that ran."""

    def __init__(self, runs):
        self.lv = {k: levels(runs, k) for k in KEYS}
        self.index = {k: {v: i for i, v in enumerate(self.lv[k])} for k in KEYS}
        for k in KEYS:
            if len(self.lv[k]) < 2:
                fail("%s has %d level(s): a map needs at least 2 per variable" % (k, len(self.lv[k])))
        self.step = {k: (self.lv[k][-1] - self.lv[k][0]) / (len(self.lv[k]) - 1) for k in KEYS}
        for k in KEYS:  # a cell count is a volume only on a uniform lattice
            if any(abs(b - a - self.step[k]) > 1e-9 for a, b in zip(self.lv[k], self.lv[k][1:])):
                sys.exit("the levels of %s are not evenly spaced: %s" % (k, self.lv[k]))
        self.cell_volume = self.step[KEYS[0]] * self.step[KEYS[1]] * self.step[KEYS[2]]
        self.mapped = {self.cell(r) for r in runs}

    def cell(self, r):
        return tuple(self.index[k][r["factors"][k]] for k in KEYS)

    def value(self, axis, i):
        """Factor value of index i on an axis (also one step beyond the levels)."""
        return self.lv[KEYS[axis]][0] + i * self.step[KEYS[axis]]

    def in_box(self, c):
        """Whether a cell's point lies in the optimize box (cells outside it are not search space)."""
        return all(BOX[k][0] - 1e-12 <= self.value(j, c[j]) <= BOX[k][1] + 1e-12 for j, k in enumerate(KEYS))

    def open_faces(self, piece):
        """Where a piece touches unmapped cells: {(axis, sign): [cells of the piece there]}.

        A 26-neighbour that did not run is attributed to each axis along which the one-axis step
        from the cell leaves the mapped cells; a purely diagonal gap to axis None."""
        faces = {}
        for c in piece:
            for d in ((a, b, e) for a in (-1, 0, 1) for b in (-1, 0, 1) for e in (-1, 0, 1)):
                n = tuple(c[j] + d[j] for j in range(3))
                if d == (0, 0, 0) or n in self.mapped or not self.in_box(n):
                    continue
                axes = [j for j in range(3) if d[j] and self.in_box(step(c, j, d[j])) and step(c, j, d[j])
                        not in self.mapped]
                for j in axes or [None]:
                    key = (j, d[j] if j is not None else 0)
                    if c not in faces.setdefault(key, []):
                        faces[key].append(c)
        return faces

    def describe(self, piece):
        faces = self.open_faces(piece)
        if not faces:
            return "closed (every neighbour mapped)"
        parts = []
        for (j, sign), cs in sorted(faces.items(), key=lambda kv: (kv[0][0] is None, kv[0])):
            if j is None:
                parts.append("diagonally at %d cells" % len(cs))
                continue
            name = SHORT[KEYS[j]]
            where = sorted({c[j] for c in cs})
            others = [i for i in range(3) if i != j]
            span = ", ".join("%s %s" % (SHORT[KEYS[i]], rng([self.value(i, c[i]) for c in cs])) for i in others)
            parts.append("%s%s at %s %s (%d cells; %s)" % ("+" if sign > 0 else "-", name, name,
                                                          rng([self.value(j, w) for w in where]), len(cs), span))
        return "OPEN: " + "; ".join(parts)


def step(c, j, d):
    return tuple(c[i] + (d if i == j else 0) for i in range(3))


def in_optimize_box(r):
    return all(BOX[k][0] - 1e-12 <= r["factors"][k] <= BOX[k][1] + 1e-12 for k in KEYS)


def rng(values):
    lo, hi = min(values), max(values)
    return "%g" % lo if abs(hi - lo) < 1e-12 else "%g-%g" % (lo, hi)


def load_maps(paths):
    """Runs of several map journals as one list, refusing journals that share points."""
    runs, names = [], []
    for path in paths:
        runs += load(path)
        with open(path) as f:
            first = json.loads(f.readline() or "{}")
        names.append(first.get("study", "?") if isinstance(first, dict) else "?")
    if not runs:
        sys.exit("no runs in " + ", ".join(paths))
    outside = [r for r in runs if not in_optimize_box(r)]
    if outside:  # the search cannot go there: not part of any set it could hit
        print("left out: %d runs outside the optimize box" % len(outside))
        runs = [r for r in runs if in_optimize_box(r)]
    keys = [tuple(r["factors"][k] for k in KEYS) for r in runs]
    if len(set(keys)) != len(keys):
        sys.exit("the journals share points: give maps that do not overlap")
    return runs, names


def box_volume():
    box = 1.0
    for k in KEYS:
        box *= BOX[k][1] - BOX[k][0]
    return box


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("journal", nargs="+",
                    help="DIR/runs.jsonl of sprawl doe data/studies/needle_*.json; several journals on one common "
                         "spacing (needle_zoom.json and needle_sheet_*.json) are analysed as one lattice")
    ap.add_argument("--figure", help="write this PNG (and .png.gp, .png.dat beside it) through gnuplot")
    ap.add_argument("--open-cells", metavar="CSV",
                    help="write the unmapped 26-neighbours of the beating cells as a matrix CSV (the points of a map "
                         "that closes the open faces: data/studies/needle_gaps*.json)")
    a = ap.parse_args()
    runs, names = load_maps(a.journal)
    study = " + ".join(names)
    lat = Lattice(runs)
    lv = lat.lv
    box = box_volume()
    n = len(runs)
    expected = 1
    for k in KEYS:
        expected *= len(lv[k])
    print("runs: %d of a %s lattice of %d (%s); %d lattice points not mapped" % (
        n, " x ".join(str(len(lv[k])) for k in KEYS), expected, study, expected - len(lat.mapped)))
    ok = [r for r in runs if r["status"] == "ok"]
    feas = [r for r in runs if feasible(r)]
    beat = [r for r in feas if at_least_grid(r)]
    fails = {}
    for r in runs:
        if r["status"] != "ok":
            reason = r["failure_reason"].split(":")[0] or r["status"]
            fails[reason] = fails.get(reason, 0) + 1
    print("ok: %d, feasible (ok and residual <= %g): %d, at least as fast as the grid's %.16g m/s: %d" % (
        len(ok), PERIOD1_TOL, len(feas), GRID_BEST, len(beat)))
    print("not ok by reason: " + ", ".join("%s %d" % kv for kv in sorted(fails.items())))
    okfast = [r for r in ok if r["responses"]["speed"] >= GRID_BEST and not feasible(r)]
    if okfast:
        res = [r["responses"]["period1_residual"] for r in okfast]
        print("ok, at least as fast as the grid, not period-1: %d (residual %.3f-%.3f)" % (len(okfast), min(res), max(res)))
    else:
        print("ok, at least as fast as the grid, not period-1: 0")
    if feas:
        best = max(feas, key=lambda r: r["responses"]["speed"])
        print("fastest feasible: " + fmt(best))
        print("  exact: %s" % json.dumps(best["factors"]))
    for r in sorted(beat, key=lambda r: -r["responses"]["speed"]):
        print("  beats: " + fmt(r))
    p = len(beat) * lat.cell_volume / box
    pf = len(feas) * lat.cell_volume / box
    print("cell %.3g (dK %g N*m/rad x dx %g m x dz %g m), box %.4g" % (
        lat.cell_volume, lat.step[KEYS[0]], lat.step[KEYS[1]], lat.step[KEYS[2]], box))
    print("beats-the-grid volume (an estimate, mapped cells only): %d cells = %.3g of the box (feasible set in the map: %.3g)"
          % (len(beat), p, pf))
    for N in (30, 150, 300):
        print("  P(at least one of %d uniform points in it) = %.2g" % (N, 1 - (1 - p) ** N))
    if p > 0:
        print("  uniform points for a 50 %% / 95 %% chance: %.0f / %.0f" % (math.log(0.5) / math.log(1 - p), math.log(0.05) / math.log(1 - p)))
    pieces = components([lat.cell(r) for r in beat])
    print("beats-the-grid set: %d pieces on the mapped lattice, sizes %s, %d open" % (
        len(pieces), [len(q) for q in pieces], sum(bool(lat.open_faces(q)) for q in pieces)))
    for i, piece in enumerate(pieces):
        print("  piece %d: %d cells: %s" % (i + 1, len(piece), "; ".join(
            "(%g, %g, %g)" % tuple(lv[k][c[j]] for j, k in enumerate(KEYS)) for c in piece)))
        print("    " + lat.describe(piece))
    if a.open_cells:
        cells = sorted({n for q in pieces for faces in lat.open_faces(q).values() for c in faces
                        for n in neighbours(c) if n not in lat.mapped and lat.in_box(n)})
        with open(a.open_cells, "w") as f:
            f.write(",".join(KEYS) + "\n")
            for c in cells:
                f.write(",".join(repr(round(lat.value(j, c[j]), 10)) for j in range(3)) + "\n")
        print("open cells: %d written to %s" % (len(cells), a.open_cells))
    pieces = components([lat.cell(r) for r in feas])
    print("feasible set: %d pieces on the mapped lattice, sizes %s, %d open" % (
        len(pieces), [len(q) for q in pieces], sum(bool(lat.open_faces(q)) for q in pieces)))
    at = {lat.cell(r): r for r in feas}
    for i, piece in enumerate(pieces):
        rs = [at[c] for c in piece]
        top = max(rs, key=lambda r: r["responses"]["speed"])
        print("  piece %d: %d points, %s; fastest %s" % (i + 1, len(piece), ", ".join(
            "%s %s" % (SHORT[k], rng([r["factors"][k] for r in rs])) for k in KEYS), fmt(top)))
        print("    " + lat.describe(piece))
    # per stiffness level
    for k in lv[KEYS[0]]:
        at = [r for r in runs if r["factors"][KEYS[0]] == k]
        fk = [r for r in at if feasible(r)]
        bk = [r for r in fk if at_least_grid(r)]
        top = max((r["responses"]["speed"] for r in fk), default=float("nan"))
        print("K %g: %d runs, %d ok, %d feasible, %d beat, fastest feasible %.4f" % (
            k, len(at), sum(r["status"] == "ok" for r in at), len(fk), len(bk), top))
    if a.figure:
        figure(runs, lv, a.figure, study)
        print("figure: " + a.figure)


if __name__ == "__main__":
    main()
