#!/usr/bin/env python3
"""Browser test of `sprawl view` (docs/viewer.md, "Browser test"): a short run, its page loaded in
headless Chromium. Asserts no JavaScript errors, the embedded frame count, that moving the
slider moves the drawn body, a real WebGL render, and a screenshot that is not blank.
Also loads a study page built from a small results.json. Standard library only.

Usage: view_browser_test.py SPRAWL_CLI CHROMIUM [WORK_DIR]   (exit 0 pass, 1 fail)
"""
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

FLAGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--hide-scrollbars", "--mute-audio", "--no-first-run",
         "--disable-extensions", "--disable-background-networking"]


def chromium(browser, profile, args, timeout=40):
    cmd = [browser] + FLAGS + ["--user-data-dir=" + profile] + args
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=timeout, text=True)


def report_of(dom):
    m = re.search(r'<pre id="report">(.*?)</pre>', dom, re.S)
    if not m or not m.group(1).strip():
        raise AssertionError("the page wrote no self-test report; DOM tail: " + dom[-400:])
    text = m.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
    return json.loads(text)


def png_pixels(path):
    """Decodes an 8-bit RGB/RGBA PNG (what Chromium writes): (width, height, channels, rows)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, w = 8, b"", 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype in (2, 6), "unexpected PNG format %d/%d" % (depth, ctype)
            ch = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * ch
    rows, prev, i = [], bytearray(stride), 0
    for _ in range(h):
        ft, line = raw[i], bytearray(raw[i + 1:i + 1 + stride])
        i += 1 + stride
        for x in range(stride):
            a = line[x - ch] if x >= ch else 0
            b = prev[x]
            c = prev[x - ch] if x >= ch else 0
            if ft == 1:
                line[x] = (line[x] + a) & 255
            elif ft == 2:
                line[x] = (line[x] + b) & 255
            elif ft == 3:
                line[x] = (line[x] + ((a + b) >> 1)) & 255
            elif ft == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, ch, rows


def colours(rows, ch, x0, x1, y0, y1, step=2):
    seen = set()
    for y in range(y0, y1, step):
        r = rows[y]
        for x in range(x0, x1, step):
            seen.add(r[x * ch:x * ch + 3])
    return seen


def main():
    cli, browser = sys.argv[1], sys.argv[2]
    work = sys.argv[3] if len(sys.argv) > 3 else tempfile.mkdtemp(prefix="sprawl_view_browser_")
    shutil.rmtree(work, ignore_errors=True)  # nothing left from an earlier run counts
    os.makedirs(work)
    profile = tempfile.mkdtemp(prefix="chromium_profile_")
    failures = []

    def check(ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            failures.append(what)

    start = time.time()
    try:
        csv, summary, page = (os.path.join(work, n) for n in ("run.csv", "run.json", "run.html"))
        subprocess.run([cli, "simulate", "--duration", "0.5", "--set", "simulation.transient=0", "--trajectory", csv, "--out", summary], check=True,
                       stderr=subprocess.DEVNULL)
        subprocess.run([cli, "view", csv, "--summary", summary, "--out", page], check=True)
        rows = sum(1 for _ in open(csv)) - 1
        size = os.path.getsize(page)
        print("trajectory rows %d, page %.0f KiB, setup %.1f s" % (rows, size / 1024, time.time() - start))

        # One browser run: the self-test's report from the DOM, then a screenshot of the page as the
        # self-test left it (slider in the middle).
        shot = os.path.join(work, "run.png")
        t = time.time()
        r = chromium(browser, profile, ["--window-size=1280,800", "--dump-dom", "--screenshot=" + shot,
                                        "file://" + os.path.abspath(page) + "?selftest=1"])
        rep = report_of(r.stdout)
        print("report (%.1f s): %s" % (time.time() - t, json.dumps({k: v for k, v in rep.items() if k != "banner"})))
        check(rep["errors"] == [], "no JavaScript errors: %s" % rep["errors"])
        check(rep["frames"] == rows, "embedded frames %d == trajectory rows %d" % (rep["frames"], rows))
        check(rep["webgl"] is True, "WebGL renderer in use")
        check(abs(rep["bodyX_at_slider_mid"] - rep["bodyX_at_0"]) > 1e-3,
              "the slider moves the drawn body: x %.4f -> %.4f m" % (rep["bodyX_at_0"], rep["bodyX_at_slider_mid"]))
        check(rep["feet_checked"] > 0 and rep["foot_contact_error_m"] < 1e-4,
              "drawn feet sit on their contact points: %d checked, worst %.2g m"
              % (rep["feet_checked"], rep["foot_contact_error_m"]))
        check(rep.get("center_colours", 0) > 3, "the 3-D view drew something (%s colours at its centre)"
              % rep.get("center_colours"))

        check(os.path.exists(shot), "screenshot written")
        if os.path.exists(shot):
            w, h, ch, px = png_pixels(shot)
            check((w, h) == (1280, 800), "screenshot is 1280x800 (%dx%d)" % (w, h))
            check(os.path.getsize(shot) > 20000, "screenshot size %d bytes" % os.path.getsize(shot))
            whole = colours(px, ch, 0, w, 0, h, 4)
            view = colours(px, ch, 20, int(w * 0.55), 60, int(h * 0.8))
            check(len(whole) > 50, "screenshot not blank: %d distinct colours" % len(whole))
            check(len(view) > 20, "3-D view area not a single colour: %d distinct colours" % len(view))

        # A failed run: the trajectory cut short, the summary saying so.
        short = os.path.join(work, "short.csv")
        with open(csv) as f, open(short, "w") as g:
            lines = f.readlines()
            g.writelines(lines[:len(lines) // 2])
        bad = json.load(open(summary))
        bad["status"], bad["failure_reason"] = "flip", "pitch beyond 60 deg (test)"
        json.dump(bad, open(os.path.join(work, "short.json"), "w"))
        fpage = os.path.join(work, "short.html")
        subprocess.run([cli, "view", short, "--summary", os.path.join(work, "short.json"), "--out", fpage], check=True)
        rep = report_of(chromium(browser, profile, ["--dump-dom", "file://" + fpage + "?selftest=1"]).stdout)
        check(rep["errors"] == [] and rep["failed"] and "flip" in rep["banner"] and rep["failed_at"] is not None,
              "failed run: banner %r, failed_at %s" % (rep["banner"], rep["failed_at"]))

        # A study: results.json, one run with a kept trajectory.
        study = os.path.join(work, "study")
        os.makedirs(os.path.join(study, "runs"), exist_ok=True)
        shutil.copy(csv, os.path.join(study, "runs", "1.csv"))
        results = {"schema_version": 1, "study": {"hash": "abc123"},
                   "columns": [{"name": "run_index", "unit": "-", "role": "meta"},
                               {"name": "gait.stride_period", "unit": "s", "role": "factor"},
                               {"name": "status", "unit": "", "role": "meta"},
                               {"name": "speed", "unit": "m/s", "role": "response"}],
                   "rows": [{"run_index": 0, "gait.stride_period": 0.1, "status": "stall", "speed": 0.01},
                            {"run_index": 1, "gait.stride_period": 0.13, "status": "ok", "speed": 0.5},
                            {"run_index": 2, "gait.stride_period": 0.16, "status": "ok", "speed": None}]}
        json.dump(results, open(os.path.join(study, "results.json"), "w"))
        spage = os.path.join(work, "study.html")
        subprocess.run([cli, "view", study, "--out", spage], check=True)
        rep = report_of(chromium(browser, profile, ["--dump-dom", "file://" + spage + "?selftest=1"]).stdout)
        check(rep["errors"] == [] and rep["rows"] == 3 and rep["links"] == 1 and rep["shown_ok"] == 2,
              "study page: %s" % json.dumps(rep))
        check(os.path.exists(os.path.join(study, "runs", "1.html")), "study: runs/1.html built from runs/1.csv")
    except (subprocess.SubprocessError, AssertionError, KeyError, ValueError) as e:
        failures.append(repr(e))
        print("FAIL " + repr(e))
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    print("browser test: %.1f s, work dir %s" % (time.time() - start, work))
    print("%d passed, %d failed" % (0 if failures else 1, 1 if failures else 0))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
