#!/usr/bin/env python3
"""Runs a one-snapshot measurement over a snapshot sequence and tabulates its scalar results
against time.

    python3 -m analysis.series [series options] COMMAND SNAPSHOT... [COMMAND OPTIONS]

COMMAND is any measurement of `python3 -m analysis` (not series itself). The snapshots are
the arguments after COMMAND up to the first one starting with "-"; the rest are COMMAND's
options, given unchanged to every run (except --output, which series sets). The snapshots
are sorted by their header Time (in Myr from the snapshot's units, or the --unit-* options
among COMMAND's options), and COMMAND runs once per snapshot, writing its products to
STEM_runs/NNN_<snapshot name>.* (NNN: the position in time order; --discard-runs: to a
temporary directory, removed afterwards).

The scalar results are the numbers in each run's .json: nested keys joined with "."; a list
of one element counts as that element (so one snapshot's "rows" give plain names); longer
lists of records are indexed (e.g. fits.0.mdot_msun_per_yr); lists of numbers (centres, map
extents), strings, and the units are left out. A column a run lacks is empty (nan).

Writes STEM.csv (time_myr, then one column per scalar; one row per snapshot in time order),
STEM.json (the same with the snapshot names and the command line) and STEM.png (the scalars
that change over the series against time, or those of --columns).

    python3 -m analysis.series pdf output/snapshot_*.hdf5 --bin-width 0.2
    python3 -m analysis.series -o ring_t ring output/snapshot_*.hdf5 --range 50 1500
"""

import argparse
import contextlib
import importlib
import io
import json
import math
import os
import shutil
import sys
import tempfile

if not __package__:  # run as a script (python3 analysis/series.py): find the package beside it
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import analysis
from analysis import common, snapshot

import numpy as np  # after the package: it names a missing numpy and the fix

SKIP_KEYS = {"units", "snapshot", "snapshots", "time_myr", "time_code"}


def commands():
    return [name for name, _ in analysis.COMMANDS if name != "series"]


def build_parser():
    p = common.new_parser("series", __doc__)
    p.add_argument("--output", "-o", metavar="STEM", help="output stem (default: series_COMMAND)")
    p.add_argument("--columns", metavar="NAME[,NAME...]",
                   help="comma-separated scalars to plot against time (default: those that change, at most "
                        "--max-panels)")
    p.add_argument("--max-panels", type=int, default=12, help="most panels in the default plot (default 12)")
    p.add_argument("--discard-runs", action="store_true",
                   help="do not keep each run's products (default: kept in STEM_runs/)")
    p.add_argument("command", choices=commands(), help="the measurement to run on each snapshot")
    p.add_argument("arguments", nargs=argparse.REMAINDER, metavar="SNAPSHOT... [OPTIONS]",
                   help="the snapshots, then the command's options")
    return p


def split_arguments(arguments):
    k = next((i for i, a in enumerate(arguments) if a.startswith("-")), len(arguments))
    return arguments[:k], arguments[k:]


def flatten(value, prefix, out):
    """The numeric leaves of a run's JSON into out{name: float} (rules in the module doc)."""
    if isinstance(value, bool):
        out[prefix] = float(value)
    elif isinstance(value, (int, float)):
        out[prefix] = float(value)
    elif isinstance(value, dict):
        for k, v in value.items():
            if k not in SKIP_KEYS and not k.startswith("_"):
                flatten(v, prefix + "." + k if prefix else k, out)
    elif isinstance(value, list):
        if len(value) == 1:
            flatten(value[0], prefix, out)
        elif value and all(isinstance(v, dict) for v in value):
            for i, v in enumerate(value):
                flatten(v, "%s.%d" % (prefix, i), out)


def scalars(data):
    """flatten() of a run's JSON; a top-level one-record list ("rows": [{...}]) loses its key
    unless a name would then clash."""
    out = {}
    for k, v in data.items():
        if k in SKIP_KEYS or k.startswith("_"):
            continue
        if isinstance(v, list) and len(v) == 1 and isinstance(v[0], dict):
            part = {}
            flatten(v[0], "", part)
            for name, x in part.items():
                out[name if name not in out else k + "." + name] = x
        else:
            flatten(v, k, out)
    return out


def snapshot_time_myr(path, unit_args):
    common.require_file(path)
    try:
        header = snapshot.read_header(path)
    except snapshot.SnapshotError as e:
        raise common.AnalysisError(str(e))
    except Exception as e:  # h5py, struct: not a snapshot
        raise common.AnalysisError("%s: cannot read as a snapshot: %s: %s" % (path, type(e).__name__, e))
    with contextlib.redirect_stderr(io.StringIO()):   # the no-units note: the command's run prints it
        units = common.units_of(header, unit_args, path)
    return float(header.get("Time", 0.0)) * units.myr


def run_name(path):
    base = os.path.basename(path.rstrip("/"))
    for ext in (".hdf5", ".0"):
        if base.endswith(ext):
            base = base[:-len(ext)]
    return base


def main(argv=None):
    args = build_parser().parse_args(argv)
    paths, options = split_arguments(args.arguments)
    module = importlib.import_module("analysis." + args.command)
    if not paths and any(o in ("-h", "--help") for o in options):
        module.build_parser().print_help()
        return 0
    if not paths:
        raise common.AnalysisError("series %s: no snapshots given (they come right after the command)" % args.command)
    if any(o in ("--output", "-o") or o.startswith("--output=") for o in options):
        raise common.AnalysisError("series sets each run's --output; give --output to series, before the command")
    if args.max_panels < 1:
        raise common.AnalysisError("--max-panels must be at least 1")
    unit_parser = argparse.ArgumentParser(add_help=False)
    common.add_unit_options(unit_parser)
    unit_args, _ = unit_parser.parse_known_args(options)
    png, stem = common.output_paths(args.output, "series_" + args.command)
    order = sorted(((snapshot_time_myr(p, unit_args), p) for p in paths), key=lambda x: x[0])
    try:  # the command's own check of its options, once, before any run
        module.build_parser().parse_args([order[0][1]] + options)
    except SystemExit as e:
        return int(e.code or 0)
    run_dir = tempfile.mkdtemp(prefix="series_") if args.discard_runs else stem + "_runs"
    os.makedirs(run_dir, exist_ok=True)
    rows = []
    try:
        for k, (t, path) in enumerate(order):
            run_stem = os.path.join(run_dir, "%03d_%s" % (k, run_name(path)))
            with contextlib.redirect_stdout(io.StringIO()):
                try:
                    status = module.main([path] + options + ["--output", run_stem])
                except common.AnalysisError as e:
                    raise common.AnalysisError("series %s: %s" % (args.command, e))
            if status:
                raise common.AnalysisError("series %s %s: exit status %s" % (args.command, path, status))
            with open(run_stem + ".json") as f:
                rows.append((t, path, scalars(json.load(f))))
    finally:
        if args.discard_runs:
            shutil.rmtree(run_dir, ignore_errors=True)
    names = []
    for _, _, values in rows:
        names += [n for n in values if n not in names]
    table = np.array([[values.get(n, math.nan) for n in names] for _, _, values in rows]).reshape(len(rows), len(names))
    t = np.array([r[0] for r in rows])
    common.write_csv(stem + ".csv", [t] + [table[:, j] for j in range(len(names))], ["time_myr"] + names,
                     "python3 -m analysis.%s, one row per snapshot in time order\nsnapshots: %s"
                     % (" ".join([args.command, "SNAPSHOT"] + options), " ".join(r[1] for r in rows)))
    if args.columns:
        wanted = [c for c in args.columns.split(",") if c]
        unknown = [c for c in wanted if c not in names]
        if unknown:
            raise common.AnalysisError("--columns: no %s among the results (%s)"
                                       % (", ".join(unknown), ", ".join(names)))
        shown = wanted
    else:
        changes = lambda col: len(set(col[np.isfinite(col)].tolist())) > 1
        shown = [n for j, n in enumerate(names) if changes(table[:, j])][:args.max_panels]
    common.write_json(stem + ".json", {
        "command": args.command, "options": options, "runs": None if args.discard_runs else run_dir,
        "rows": [{"snapshot": p, "time_myr": tt, "values": v} for tt, p, v in rows], "columns": names,
        "plotted": shown})
    plot(t, table, names, shown, args.command, png)
    print("wrote %s, %s.csv, %s.json (%d snapshots, %d scalars)%s"
          % (png, stem, stem, len(rows), len(names), "" if args.discard_runs else "; runs in %s" % run_dir))
    return 0


def plot(t, table, names, shown, command, png):
    plt = common.pyplot()
    n = max(1, len(shown))
    ncol = min(n, 3)
    nrow = (n + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 3.2 * nrow), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, shown):
        ax.plot(t, table[:, names.index(name)], "o-")
        ax.set_xlabel("t [Myr]")
        ax.set_ylabel(name, fontsize=8)
    if not shown:
        axes[0][0].text(0.5, 0.5, "no scalar of %s changes over the series" % command, ha="center",
                        transform=axes[0][0].transAxes)
    fig.suptitle("analysis.%s over time" % command, fontsize=10)
    common.save_figure(fig, png)


if __name__ == "__main__":
    sys.exit(common.run_command(main))
