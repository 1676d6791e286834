#!/usr/bin/env python3
"""The measurements of docs/dynamics.md, from `sim-host diagnose` outputs.

    python3 docs/dynamics/analyse.py DIR...   # each DIR holds dynamics.csv and dynamics.json

For each DIR (one master seed of one world) prints: absorbed lifetimes, the median
sigma-collapse trial, the share of early surprises that are positive, the relative
sigma change per unit surprise of the bias synapses (their unclamped updates), the
share of |dmu| on the bias synapses on reaching and on timed-out trials, the mean
share of the trace on the last two steps, and r-bar at the swap of the lifetimes
locked on the high light in the first half.
"""
import csv
import json
import statistics
import sys

SIGMA_INIT, SIGMA_MIN, SIGMA_MAX = 0.9, 0.05, 1.0
EARLY = 50


def analyse(folder):
    summary = json.load(open(f"{folder}/dynamics.json"))
    rows = list(csv.DictReader(open(f"{folder}/dynamics.csv")))
    early_pos = early_n = 0
    num = den = 0.0
    bias = {"reach": 0.0, "timeout": 0.0}
    total = {"reach": 0.0, "timeout": 0.0}
    prev = {}
    for r in rows:
        life, trial = int(r["lifetime"]), int(r["trial"])
        s = float(r["surprise"])
        if trial < EARLY:
            early_n += 1
            early_pos += s > 0
        before = prev.get(life, (SIGMA_INIT, SIGMA_INIT))
        after = (float(r["bias_sigma_0"]), float(r["bias_sigma_1"]))
        for b, a in zip(before, after):
            if s != 0 and SIGMA_MIN < a < SIGMA_MAX and SIGMA_MIN < b < SIGMA_MAX:
                # Least squares through the origin of (da / b) on s.
                num += (a - b) / b * s
                den += s * s
        prev[life] = after
        kind = "timeout" if r["light_colour"] == "none" else "reach"
        bias[kind] += float(r["dmu_bias"])
        total[kind] += float(r["dmu_bias"]) + float(r["dmu_light"])
    return {
        "absorbed": summary["absorbed"],
        "lifetimes": summary["lifetimes"],
        "median_collapse": summary["median_sigma_collapse"],
        "early_positive": early_pos / early_n,
        "dsigma_per_surprise": num / den if den else float("nan"),
        "bias_share_reach": bias["reach"] / total["reach"] if total["reach"] else float("nan"),
        "bias_share_timeout": bias["timeout"] / total["timeout"] if total["timeout"] else float("nan"),
        "last2": summary["mean_last2_share"],
        "rbar_swap_high": summary["expected_at_swap_high_locked"],
        "locked_high_first": summary["locked_on_high"][0],
    }


def main():
    results = [(d, analyse(d)) for d in sys.argv[1:]]
    keys = list(results[0][1].keys())
    print("| run | " + " | ".join(keys) + " |")
    print("|---|" + "---:|" * len(keys))
    for d, r in results:
        cells = [f"{r[k]:.3f}" if isinstance(r[k], float) else str(r[k]) for k in keys]
        print(f"| {d} | " + " | ".join(cells) + " |")
    for k in keys:
        xs = [r[k] for _, r in results if isinstance(r[k], (int, float)) and r[k] == r[k]]
        if len(xs) > 1:
            print(f"{k}: mean {statistics.mean(xs):.3f} sd {statistics.stdev(xs):.3f} (n = {len(xs)})")


if __name__ == "__main__":
    main()
