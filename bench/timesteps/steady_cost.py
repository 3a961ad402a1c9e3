#!/usr/bin/env python3
"""The steady cost of a short individual-step run, for extrapolating a long one.

A short run pays twice for what a long run does not: the force computation over every
particle at its start (a continuing run has those forces from its step before) and the
synchronisation at TimeMax when TimeMax is not on the MaxSizeTimestep grid. This takes the
run's whole MaxSizeTimestep spans from TimeBegin to the last synchronisation on the grid, less
the first force computation (step 1's cumulative time less step 3's cost, a step like step 1
without it), from cpu.txt's cumulative seconds in the steps, and scales them to --per (code
units of time; default: the run's TimeMax - TimeBegin).

    python3 bench/timesteps/steady_cost.py OUTPUTDIR [--per T]

OUTPUTDIR holds cpu.txt and parameters-usedvalues (TimeBegin, TimeMax, MaxSizeTimestep).
"""
import argparse
import math
import os
import sys


def used_values(path):
    values = {}
    with open(path) as f:
        for line in f:
            words = line.split()
            if len(words) >= 2:
                values[words[0]] = words[1]
    return values


def cumulative_seconds(path):
    """(time, cumulative seconds in the steps) of each step of cpu.txt."""
    rows, time = [], None
    with open(path) as f:
        for line in f:
            words = line.replace(",", " ").split()
            if words and words[0] == "Step":
                time = float(words[words.index("Time:") + 1])
            elif words and time is not None:
                rows.append((time, float(words[0])))
                time = None
    return rows


def steady_cost(rows, t_begin, t_max, span, per=None):
    spans = math.floor((t_max - t_begin) / span * (1 + 1e-12))
    if spans < 1 or len(rows) < 3:
        raise ValueError("the run holds no whole MaxSizeTimestep span after its first steps")
    t_sync = t_begin + spans * span
    k = min(range(len(rows)), key=lambda i: abs(rows[i][0] - t_sync))
    if abs(rows[k][0] - t_sync) > 1e-9 * max(1.0, abs(t_sync)):
        raise ValueError(f"no step ends at the synchronisation t = {t_sync}")
    first = rows[0][1] - (rows[2][1] - rows[1][1])
    per = t_max - t_begin if per is None else per
    return {"spans": spans, "t_sync": t_sync, "first_force_computation": first,
            "seconds_in_spans": rows[k][1] - first, "steady": (rows[k][1] - first) / (spans * span) * per,
            "total": rows[-1][1]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("output_dir")
    ap.add_argument("--per", type=float, help="the time to scale to (code units)")
    a = ap.parse_args(argv)
    try:
        v = used_values(os.path.join(a.output_dir, "parameters-usedvalues"))
        rows = cumulative_seconds(os.path.join(a.output_dir, "cpu.txt"))
        r = steady_cost(rows, float(v["TimeBegin"]), float(v["TimeMax"]), float(v["MaxSizeTimestep"]), a.per)
    except (OSError, KeyError, ValueError) as e:
        sys.exit(f"steady_cost.py: {a.output_dir}: {e}")
    print(f"{a.output_dir}: {r['spans']} spans to t = {r['t_sync']:.9g}: {r['seconds_in_spans']:.2f} s "
          f"without the first force computation ({r['first_force_computation']:.2f} s); "
          f"steady {r['steady']:.2f} s per {a.per if a.per else 'the run'}; whole run {r['total']:.2f} s")


if __name__ == "__main__":
    main()
