# bench/needle_map.py on synthetic journals: the "at least as fast" comparison is >= the grid's
# exact value, and a piece of the beating set is "open" exactly when a 26-neighbour did not run
# (off the maps or in a gap between them), with the open face named.
import importlib.util
import json
import subprocess
import sys


def load_map(source_dir):
    spec = importlib.util.spec_from_file_location("needle_map", source_dir / "bench" / "needle_map.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def journal(path, points, beating, speed):
    """A 4 x 4 x 4 lattice journal of `points`; the cells in `beating` run feasible at `speed`."""
    with open(path, "w") as f:
        f.write(json.dumps({"journal": "sprawl-doe", "version": 2, "study": "synthetic", "runs": len(points)}) + "\n")
        for i, p in enumerate(points):
            fast = p in beating
            f.write(json.dumps({"run_index": i, "factors": {
                "hip.stiffness": 0.07 + 0.001 * p[0], "legs.intersection.x": 0.06 + 0.001 * p[1],
                "legs.intersection.z": 0.2 + 0.01 * p[2]}, "status": "ok", "failure_reason": "",
                "responses": {"speed": speed if fast else 0.40, "period1_residual": 0.01 if fast else 0.5}}) + "\n")


def analyse(source_dir, *paths):
    p = subprocess.run([sys.executable, str(source_dir / "bench" / "needle_map.py"), *map(str, paths)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_at_least_as_fast_is_inclusive(source_dir):
    m = load_map(source_dir)
    run = {"status": "ok", "responses": {"speed": m.GRID_BEST, "period1_residual": 0.05}}
    assert m.at_least_grid(run)
    run["responses"]["speed"] = m.GRID_BEST - 1e-12
    assert not m.at_least_grid(run)


def test_enclosed_piece_closed_edge_piece_open(source_dir, tmp_path):
    full = [(i, j, k) for i in range(4) for j in range(4) for k in range(4)]
    journal(tmp_path / "a.jsonl", full, {(1, 1, 1), (1, 2, 1)}, 0.47)
    out = analyse(source_dir, tmp_path / "a.jsonl")
    assert "1 pieces on the mapped lattice, sizes [2], 0 open" in out
    assert "closed (every neighbour mapped)" in out
    journal(tmp_path / "b.jsonl", full, {(1, 1, 3)}, 0.47)  # on the lattice's top z face
    out = analyse(source_dir, tmp_path / "b.jsonl")
    assert "sizes [1], 1 open" in out
    assert "+z at z 0.23" in out and "-z" not in out


def test_gap_between_maps_opens_a_piece(source_dir, tmp_path):
    # two maps that leave the cell (2, 1, 1) out: the piece beside it is open towards +K
    full = [(i, j, k) for i in range(4) for j in range(4) for k in range(4)]
    first = [p for p in full if p[0] < 2]
    second = [p for p in full if p[0] >= 2 and p != (2, 1, 1)]
    journal(tmp_path / "a.jsonl", first, {(1, 1, 1)}, load_map(source_dir).GRID_BEST)  # exactly the grid's best: beats
    journal(tmp_path / "b.jsonl", second, set(), 0.47)
    out = analyse(source_dir, tmp_path / "a.jsonl", tmp_path / "b.jsonl")
    assert "1 lattice points not mapped" in out
    assert "sizes [1], 1 open" in out
    assert "+K at K 0.071" in out


def test_cells_beyond_the_optimize_box_are_not_open(source_dir, tmp_path):
    # a beating cell on the box's top face (z 0.24 m) is closed there: the search cannot go above
    m = load_map(source_dir)
    cube = [(i, j, k) for i in range(3) for j in range(3) for k in range(3)]
    with open(tmp_path / "top.jsonl", "w") as f:
        f.write(json.dumps({"journal": "sprawl-doe", "version": 2, "study": "synthetic", "runs": 27}) + "\n")
        for n, p in enumerate(cube + [(1, 1, 3)]):  # (1, 1, 3) lies above the box: left out
            fast = p in ((1, 1, 2), (1, 1, 3))
            f.write(json.dumps({"run_index": n, "factors": {
                "hip.stiffness": 0.07 + 0.001 * p[0], "legs.intersection.x": 0.06 + 0.001 * p[1],
                "legs.intersection.z": round(0.22 + 0.01 * p[2], 10)}, "status": "ok", "failure_reason": "",
                "responses": {"speed": 0.47 if fast else 0.40, "period1_residual": 0.01 if fast else 0.5}}) + "\n")
    out = analyse(source_dir, tmp_path / "top.jsonl", "--open-cells", tmp_path / "next.csv")
    assert "left out: 1 runs outside the optimize box" in out
    assert "sizes [1], 0 open" in out
    assert "open cells: 0" in out
    assert m.BOX["legs.intersection.z"][1] == 0.24


def test_needle_checks_specs_are_one_point_copies(source_dir, tmp_path):
    p = subprocess.run([sys.executable, str(source_dir / "bench" / "needle_checks.py"), "--out", str(tmp_path),
                        "--only", "needle"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    spec = json.loads((tmp_path / "needle" / "spec.json").read_text())
    assert not spec["base"]["design"].startswith("/")  # relative, so the spec moves with the tree
    assert (tmp_path / "needle" / spec["base"]["design"]).resolve() == \
        (source_dir / "data" / "designs" / "outdoor_sprawl.json").resolve()
    assert [v["start"] for v in spec["variables"]] == [0.075, 0.06, 0.20]
    assert spec["algorithm"] == "LN_COBYLA" and spec["max_evaluations"] == 1
    assert "validation_samples" not in spec["uncertainty"] and "screen" not in spec
    assert spec["uncertainty"]["fresh_samples"] == 50


def test_bad_input_is_a_clear_error(tmp_path, source_dir):
    """A missing journal, a line that is not JSON, a run without the map's factors and a one-level axis exit 2
    naming the problem."""
    bad = tmp_path / "bad.jsonl"
    bad.write_text("not json\n")
    flat = tmp_path / "flat.jsonl"
    journal(flat, [(0, x, z) for x in range(4) for z in range(4)], set(), 0.5)
    nofactors = tmp_path / "nofactors.jsonl"
    nofactors.write_text(json.dumps({"study": "s"}) + "\n" +
                         json.dumps({"run_index": 0, "factors": {"hip.stiffness": 0.07}, "status": "ok"}) + "\n")
    for path, words in ((tmp_path / "missing.jsonl", "cannot read"), (bad, "line 1 is not JSON"),
                        (flat, "hip.stiffness has 1 level"), (nofactors, "line 2 is a run without the factors")):
        p = subprocess.run([sys.executable, str(source_dir / "bench" / "needle_map.py"), str(path)],
                           capture_output=True, text=True, cwd=tmp_path)
        assert p.returncode == 2, (path, p.stdout, p.stderr)
        assert words in p.stderr and "Traceback" not in p.stderr, p.stderr
