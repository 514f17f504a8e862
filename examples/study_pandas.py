#!/usr/bin/env python3
"""A study's result table in pandas, and an interaction plot.

    PYTHONPATH=build/python /usr/bin/python3 examples/study_pandas.py [STUDY.json | RESULTS_DIR]
        [--out DIR] [--full] [--a FACTOR] [--b FACTOR] [--response speed]

Default: a reduced data/studies/stiffness_x_angle.json (paper Fig. 8: hip stiffness x the leg
intersection point on the outdoor Sprawl), 3 stiffness levels x 5 intersection heights
(intersection.x at the design's value), 15 runs of 6 s (the study's own duration); --full runs the study file as it is.
A directory holding a results.json (e.g. written by `sprawl doe`) is only loaded. The study
resumes from DIR/runs.jsonl, so a second call reruns nothing. Writes DIR/interaction.png.
"""
import argparse
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import sprawl


def reduced(study_file):
    with open(study_file) as f:
        study = json.load(f)
    folder = os.path.dirname(os.path.abspath(study_file))
    study["base"]["design"] = os.path.normpath(os.path.join(folder, study["base"]["design"]))
    study["name"] += "_reduced"
    kept = []
    for factor in study["factors"]:
        if factor["path"] == "hip.stiffness":
            factor["levels"] = [0.05, 0.094, 0.25]
        elif factor["path"] == "legs.intersection.z":
            factor["count"] = 5
        else:
            continue  # dropped: stays at the base design's value
        kept.append(factor)
    study["factors"] = kept
    return study


def main():
    default_study = os.path.join(sprawl.data_dir(), "studies", "stiffness_x_angle.json")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", nargs="?", default=default_study, help="study file, or a folder with results.json")
    ap.add_argument("--out", default="study_pandas_out", help="output folder")
    ap.add_argument("--full", action="store_true", help="run the study file unreduced")
    ap.add_argument("--a", default=None, help="factor on the x axis (default: the study's last factor)")
    ap.add_argument("--b", default=None, help="factor for the lines (default: the study's first factor)")
    ap.add_argument("--response", default="speed")
    ap.add_argument("--jobs", type=int, default=0)
    args = ap.parse_args()

    if os.path.isdir(args.study):
        out = args.study
    else:
        out = args.out
        study = args.study if (args.full or args.study != default_study) else reduced(args.study)
        sprawl.run_study(study, out, jobs=args.jobs, quiet=False)

    df = sprawl.study_table(out)
    factors = [c for c, role in df.attrs["roles"].items() if role == "factor"]
    a = args.a or factors[-1]
    b = args.b or factors[0]
    print("study %s: %d runs, factors %s" % (df.attrs["study"], len(df), ", ".join(factors)))
    print(df[factors + [args.response, "status"]].to_string(index=False))
    ok = df[df["status"] == "ok"]
    table = ok.pivot_table(index=a, columns=b, values=args.response, aggfunc="mean")
    print("\nmean %s by %s (rows) x %s (columns):\n%s" % (args.response, a, b, table.round(4).to_string()))

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for level in table.columns:
        ax.plot(table.index, table[level], "o-", label="%s = %g %s" % (b, level, df.attrs["units"].get(b, "")))
    ax.set_xlabel("%s [%s]" % (a, df.attrs["units"].get(a, "")))
    ax.set_ylabel("%s [%s]" % (args.response, "m/s" if args.response.startswith("speed") else "-"))
    ax.set_title("%s: interaction of %s and %s" % (df.attrs["study"], b, a))
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    png = os.path.join(out, "interaction.png")
    fig.savefig(png, dpi=120)
    print("wrote", png)


if __name__ == "__main__":
    main()
