#!/usr/bin/env python3
"""Paper Fig. 4 from Python: steady speed of the tethered Sprawlita against stride period, 80-200 ms.

    PYTHONPATH=build/python /usr/bin/python3 examples/fig4_stride_period.py [--out fig4.png]

Each stride period runs three replicates of 6 s, analysed after 4 s, whose initial forward
velocity is perturbed by N(0, 1 mm/s) (as data/studies/stride_period.json does, on the default
design data/designs/sprawlita.json; the replicates' seeds are 1, 2, 3, not the study's); the simulations run on a thread pool,
in parallel because sprawl.simulate releases the GIL. Writes a PNG (matplotlib, Agg backend).
"""
import argparse
import concurrent.futures
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import sprawl


def run(period_s, replicate):
    s = sprawl.simulate(None, duration=6.0, set={
        "gait.stride_period": period_s,
        "simulation.transient": 4.0,
        "simulation.perturbation": 0.001,
        "simulation.seed": 1 + replicate,
    })
    return period_s, replicate, s


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="fig4_stride_period.png", help="PNG to write")
    ap.add_argument("--count", type=int, default=13, help="stride periods between 80 and 200 ms")
    ap.add_argument("--replicates", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()

    periods = np.linspace(0.08, 0.20, args.count)
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        results = list(pool.map(lambda a: run(*a), [(float(T), r) for T in periods for r in range(args.replicates)]))

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, T in enumerate(periods):
        runs = [s for p, _, s in results if p == float(T)]
        speeds = [s["speed"] for s in runs if s["status"] == "ok"]
        for s in runs:
            if s["status"] == "ok":  # stride-to-stride range of each replicate
                ax.plot([T * 1e3] * 2, [s["speed_min"], s["speed_max"]], color="0.75", lw=4, solid_capstyle="butt")
        ax.plot([T * 1e3] * len(speeds), speeds, "o", color="tab:blue", ms=4, label="replicate" if i == 0 else None)
        print("T = %5.1f ms: speed %s m/s" % (T * 1e3, ", ".join("%.3f" % v for v in speeds) or "-"))
    mean = [np.mean([s["speed"] for p, _, s in results if p == float(T) and s["status"] == "ok"] or [np.nan])
            for T in periods]
    ax.plot(periods * 1e3, mean, "-", color="tab:blue", label="mean of replicates")
    best = int(np.nanargmax(mean))
    ax.annotate("fastest: %.0f ms" % (periods[best] * 1e3), (periods[best] * 1e3, mean[best]),
                xytext=(0, 12), textcoords="offset points", ha="center")
    ax.set_xlabel("stride period [ms]")
    ax.set_ylabel("steady speed [m/s]")
    ax.set_title("Sprawlita: speed against stride period (paper Fig. 4)\ngrey: stride-to-stride range of each replicate", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
