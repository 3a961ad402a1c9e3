#!/usr/bin/env python3
"""The CND rows of docs/thesis_comparison.md: the 3-Myr CND quick runs (3e4 particles, thesis
Table 4.1) set against the thesis's numbers (§4.4).

Reads the snapshots that exist of each run (RUN/output/snapshot_*.hdf5; a run still going is
read as far as it got) and measures, per snapshot, with the analysis package:
  - the streams (§4.4.4, Fig. 4.6): DBSCAN (analysis.streams) on the gas with n >= 1e5 cm^-3 at
    r > 2 pc, in the face-on projection and in the sky projection at i = 70, PA = 20 (the
    observed orientation of §4.4.3), with the thesis's eps 0.05 pc and min_samples 10 and with
    eps matched to the run's particle mass, eps x sqrt(m / m_thesis): DBSCAN's core condition is
    min_samples points within eps, a projected surface density of min_samples m / (pi eps^2), and
    the thesis's 1e6 particles are each 1/33 of a quick run's, so with the thesis's eps a quick
    run's streams fall apart into their densest knots;
  - the disk: the radii holding 5% and 95% of the gas mass in cylinders (inner and outer edge),
    the mass fraction more than 0.5 pc off the plane (the "atmosphere" the LTS kicks make,
    Figs. 4.2-4.3) and the particles farther than 20 pc from the centre (thrown out);
and at the snapshot of 1.83 Myr (Fig. 4.5) the apparent clumps of the inclined (i = 70, PA = 20),
beam-convolved (FWHM 0.15 pc) 11-pc map (analysis.maps, analysis.clumps): their number and
sizes: of the ten brightest (as a reader circling them would; analysis.clumps's contrast of 2
over the median pixel also takes faint spreads of several pc in the gas off the plane), among
those at R >= 2 pc in the disk's plane (the streams' cut; the thesis leaves out the inner edge's
clump, where the outflow piles gas up) and among all. From energy.txt it adds the kicks' energy over (injections x Delta E_in).

The table is at the thesis's epochs (the streams at 2.39 Myr, the clumps at 1.83 Myr, the disk at
3 Myr, each the last snapshot at or before it) for the runs that reached them; the seed spread is
|LTS-t5-50 exact s1 - exact s2|. A time series of the stream counts follows. The markdown
replaces the section "## CND rows (scripts/cnd_comparison.py)" of --markdown. --store keeps the
table's numbers of every run in a JSON file, so that a run whose snapshots are gone keeps its
column (the project's is docs/figures/thesis_comparison/cnd_rows.json):

    /usr/bin/python3 scripts/cnd_comparison.py --runs /work/runs \
        --store docs/figures/thesis_comparison/cnd_rows.json --markdown docs/thesis_comparison.md
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
sys.path.insert(0, str(ROOT))
from analysis import clumps, common, maps, streams  # noqa: E402
from scene_runs import write_section  # noqa: E402
from thesis_comparison import count, fmt, snapshot_paths, used_values  # noqa: E402

# label -> the run's directory under --runs (README.txt in each says how it was started)
RUNS = (("LTS-t5-50 exact s1", "cnd3_LTS-t5-50_exact_seed1"),
        ("LTS-t5-50 thesis s1", "cnd3_LTS-t5-50_thesis_seed1"),
        ("LTS-t5-50 exact s2", "cnd3_LTS-t5-50_exact_seed2"),
        ("LTS-t5-49 exact s1", "cnd3_LTS-t5-49_exact_seed1"),
        ("LTS-t5-49 thesis s1", "cnd3_LTS-t5-49_thesis_seed1"),
        ("STS-t100-47 exact s1", "cnd3_STS-t100-47_exact_seed1"),
        ("STS-t100-47 thesis s1", "cnd3_STS-t100-47_thesis_seed1"),
        ("STS-t500-47 exact s1", "cnd3_STS-t500-47_exact_seed1"),
        ("STS-t500-47 thesis s1", "cnd3_STS-t500-47_thesis_seed1"))
SPREAD = ("LTS-t5-50 exact s1", "LTS-t5-50 exact s2")
SECTION = "CND rows (scripts/cnd_comparison.py)"
THESIS_PARTICLE_MSUN = 4.5e4 / 1e6   # thesis §4.2: a disk of 4.5e4 Msun in 1e6 SPH particles (the quick ICs: in 3e4)
STREAMS_MYR, CLUMPS_MYR, END_MYR = 2.39, 1.83, 3.0     # Fig. 4.6, Fig. 4.5, the runs' length
NMIN_CM3, RMIN_PC, EPS_PC, MIN_SAMPLES = 1e5, 2.0, 0.05, 10   # §4.4.4
INCLINATION, PA, BEAM_PC, WIDTH_PC = 70.0, 20.0, 0.15, 11.0   # §4.4.3, Fig. 4.5
OFF_PLANE_PC, FAR_PC, BRIGHTEST = 0.5, 20.0, 10
# energy.txt column (docs/formats.md, 0-based; 0 is the time): the energy injected by the kicks
E_TURB = 29


def matched_eps(particle_mass_msun):
    """eps with the thesis's projected surface density of a core point (see the docstring)."""
    return EPS_PC * np.sqrt(particle_mass_msun / THESIS_PARTICLE_MSUN)


def count_streams(rel_pc, n_cm3, space, eps_pc):
    sel = (n_cm3 >= NMIN_CM3) & (np.linalg.norm(rel_pc, axis=1) > RMIN_PC)
    rot = common.observer_rotation(INCLINATION, PA)
    labels = streams.find_streams(streams.clustering_positions(rel_pc[sel], space, rot), eps_pc, MIN_SAMPLES)
    return len(set(labels.tolist()) - {-1})


def load(path):
    path = str(path)
    args = streams.build_parser().parse_args([path])
    return common.load(path, args, (0,), need=("Density", "SmoothingLength"))


def measure_snapshot(path):
    """The numbers of one snapshot (the docstring), without the clumps."""
    snap = load(path)
    u = snap.units
    rel = snap.pos * u.pc
    n = u.number_density_cm3(snap.fields["Density"])
    m = snap.mass * u.msun
    eps_m = matched_eps(float(np.median(m)))
    r = np.linalg.norm(rel, axis=1)
    near = r <= FAR_PC
    R = np.hypot(rel[:, 0], rel[:, 1])
    row = {"time_myr": snap.time * u.myr, "particles": len(m), "eps_matched_pc": eps_m,
           "r_inner_pc": common.weighted_quantile(R[near], m[near], 0.05),
           "r_outer_pc": common.weighted_quantile(R[near], m[near], 0.95),
           "off_plane_fraction": float(m[np.abs(rel[:, 2]) > OFF_PLANE_PC].sum() / m.sum()),
           "far_particles": int(np.sum(~near))}
    for space in ("face-on", "sky"):
        row["streams_" + space] = count_streams(rel, n, space, EPS_PC)
        row["streams_%s_matched" % space] = count_streams(rel, n, space, eps_m)
    return row


def measure_clumps(path):
    """The apparent clumps of Fig. 4.5's view of the snapshot, brightest first: [(peak in
    cm^-3 pc, size in pc, R in pc)], R the radius in the disk's plane of the point seen at the
    peak (taken back to z = 0)."""
    snap = load(path)
    n_col, extent = maps.column_density_map(snap, (0.0, 0.0, 0.0), INCLINATION, PA, WIDTH_PC, 400, beam_pc=BEAM_PC)
    rot = common.observer_rotation(INCLINATION, PA)
    found = []
    for c in clumps.find_clumps(n_col, extent, 2.0, BEAM_PC):
        x, y = np.linalg.solve(rot[:2, :2], [c["x_pc"], c["y_pc"]])
        found.append((c["peak_cm3_pc"], c["size_pc"], float(np.hypot(x, y))))
    return sorted(found, reverse=True)


def at_time(rows, t):
    """The row of the last snapshot at or before t, if the run got within 1% of t."""
    best = None
    for r in rows:
        if r["time_myr"] <= t * (1 + 1e-9):
            best = r
    return best if best is not None and best["time_myr"] >= 0.99 * t else None


def kick_energy_ratio(run_dir, units):
    """Energy the kicks injected by energy.txt's last line over (the injections of the
    turbulence log up to that time x TurbEnergyIn; the log has a line per injection, energy.txt
    one per TimeBetStatistics); None without them."""
    e_path, t_path = Path(run_dir) / "output" / "energy.txt", Path(run_dir) / "output" / "turb.txt"
    energy_erg = float(used_values(run_dir).get("TurbEnergyIn", "nan"))
    if not e_path.exists() or not t_path.exists():
        return None
    e = np.loadtxt(e_path, ndmin=2)
    times = np.loadtxt(t_path, ndmin=2)[:, 0] if t_path.stat().st_size else np.zeros(0)
    injections = int(np.sum(times <= e[-1, 0] * (1 + 1e-9)))
    if e.shape[1] <= E_TURB or injections == 0:
        return None
    return float(e[-1, E_TURB]) * units.mass_g * units.velocity_cm_per_s ** 2 / (injections * energy_erg)


def collect(runs_root, runs=RUNS):
    out = {}
    for label, name in runs:
        paths = snapshot_paths(Path(runs_root) / name)
        if not paths:
            continue
        rows = [measure_snapshot(p) for p in paths]
        v = {"dir": str(Path(runs_root) / name), "rows": rows, "clumps": None}
        at_clumps = at_time(rows, CLUMPS_MYR)
        if at_clumps is not None:
            v["clumps"] = measure_clumps(paths[rows.index(at_clumps)])
        v["kick_energy_ratio"] = kick_energy_ratio(v["dir"], load(paths[0]).units)
        out[label] = v
    return out


def summarize(v):
    """The numbers the table shows of one run (what --store keeps), from its snapshots' rows."""
    rows = v["rows"]

    def at(t, key):
        r = at_time(rows, t)
        return None if r is None else r[key]

    s = {"dir": v["dir"], "last_myr": rows[-1]["time_myr"], "eps_matched_pc": rows[0]["eps_matched_pc"],
         "kick_energy_ratio": v["kick_energy_ratio"],
         "series": [[r["time_myr"], r["streams_face-on"], r["streams_face-on_matched"]] for r in rows]}
    for space in ("face-on", "sky"):
        for key in ("streams_" + space, "streams_%s_matched" % space):
            s[key] = at(STREAMS_MYR, key)
    late = [r["streams_face-on_matched"] for r in rows if r["time_myr"] >= 1.0 - 1e-9]
    s["late_streams"] = [min(late), max(late)] if late else None
    c = v["clumps"]
    outside = None if c is None else [k for k in c if k[2] >= RMIN_PC]
    s["clumps_outside"] = None if outside is None else len(outside)
    for name, found in (("outside", outside), ("all", c)):
        sizes = [k[1] for k in found[:BRIGHTEST]] if found else None
        s["clump_median_" + name] = float(np.median(sizes)) if sizes else None
        s["clump_range_" + name] = [min(sizes), max(sizes)] if sizes else None
    for key in ("r_inner_pc", "r_outer_pc"):
        s[key + "_0"], s[key + "_end"] = rows[0][key], at(END_MYR, key)
    s["off_plane_fraction_end"] = at(END_MYR, "off_plane_fraction")
    s["far_particles_end"] = at(END_MYR, "far_particles")
    return s


def table(runs):
    """The rows of the comparison; runs: label -> summarize()'s dict."""
    labels = [label for label, _ in RUNS if label in runs]

    def line(name, thesis, key, show, verdict=lambda label, x: "-"):
        values = {label: runs[label][key] for label in labels}
        a, b = (values.get(s) for s in SPREAD)
        spread = abs(a - b) if a is not None and b is not None else None
        judged = "; ".join("%s %s" % (label, verdict(label, values[label])) for label in labels
                           if values[label] is not None and verdict(label, values[label]) != "-")
        return "| %s | %s | %s | %s | %s |" % (name, thesis, " | ".join(show(values[label]) for label in labels),
                                              show(spread) if spread is not None else "-", judged or "-")

    span = lambda x: "-" if x is None else "%s-%s" % (fmt(x[0], 2), fmt(x[1], 2))   # noqa: E731
    rows = ["| last snapshot (Myr of 3) | - | %s | - | - |" % " | ".join(fmt(runs[label]["last_myr"], 3) for label in labels)]
    lts50 = lambda label: label.startswith("LTS-t5-50")   # noqa: E731
    for space, where in (("face-on", "face-on"), ("sky", "sky, i 70 PA 20")):
        thesis = ("7 in LTS-t5-50 (Fig. 4.6)" if space == "face-on"
                  else "fewer: 'less effective' in the tilted view (§4.4.4)")
        rows.append(line("streams at 2.39 Myr, %s, eps 0.05 pc, min_samples 10" % where, thesis, "streams_" + space, count))
        judge = ((lambda label, x: ("within 2x" if 3.5 <= x <= 14 else "no") if lts50(label) else "-")
                 if space == "face-on" else
                 (lambda label, x: "-" if runs[label]["streams_face-on_matched"] is None else
                  ("fewer" if x < runs[label]["streams_face-on_matched"] else "not fewer")))
        rows.append(line("streams at 2.39 Myr, %s, eps matched to the particle mass (%s pc)"
                         % (where, fmt(runs[labels[0]]["eps_matched_pc"], 2)), thesis, "streams_%s_matched" % space,
                         count, judge))
    late = {label: runs[label]["late_streams"] for label in labels}
    rows.append("| streams, face-on, matched eps, every snapshot from 1 Myr: fewest-most | streams always present "
                "(LTS-t5-50, §4.4.4) | %s | - | %s |"
                % (" | ".join("-" if late[label] is None else "%d-%d" % tuple(late[label]) for label in labels),
                   "; ".join("%s %s" % (label, "yes" if late[label][0] > 0 else "no") for label in labels
                             if late[label] is not None and lts50(label)) or "-"))
    rows.append(line("clumps at 1.83 Myr (i 70, PA 20, beam 0.15 pc) at R >= 2 pc: number", "circled in Fig. 4.5 "
                     "(LTS-t5-50)", "clumps_outside", count))
    for key, name in (("outside", "at R >= 2 pc"), ("all", "at any R (the inner edge's too)")):
        rows.append(line("clump sizes at 1.83 Myr, the %d brightest %s: median (pc)" % (BRIGHTEST, name),
                         "~0.3-0.5 pc (§4.4.3)", "clump_median_" + key, fmt,
                         lambda label, x: ("yes" if 0.3 <= x <= 0.5 else "no") if lts50(label) else "-"))
        rows.append("| the same: smallest-largest (pc) | - | %s | - | - |"
                    % " | ".join(span(runs[label]["clump_range_" + key]) for label in labels))
    for key, name, thesis in (("r_inner_pc", "inner edge R_5% (pc)", "STS: decreases slightly (§4.4.1)"),
                              ("r_outer_pc", "outer edge R_95% (pc)", "STS: increases (§4.4.1)")):
        rows.append(line("%s at t = 0" % name, "-", key + "_0", lambda x: fmt(x, 3)))
        sign = -1 if key == "r_inner_pc" else 1
        rows.append(line("%s at 3 Myr" % name, thesis, key + "_end", lambda x: fmt(x, 3),
                         lambda label, x, key=key, sign=sign: ("yes" if sign * (x - runs[label][key + "_0"]) > 0 else "no")
                         if label.startswith("STS") else "-"))
    rows.append(line("mass fraction more than 0.5 pc off the plane at 3 Myr", "LTS-t5-50 more than LTS-t5-49 (Figs. 4.2-4.3)",
                     "off_plane_fraction_end", lambda x: fmt(x, 3)))
    rows.append(line("particles beyond 20 pc at 3 Myr", "- (docs/thesis_comparison.md, the CND's reading)",
                     "far_particles_end", count))
    rows.append(line("kick energy injected / (injections x Delta E_in)", "1 by eq. 2.16 (§2.8)", "kick_energy_ratio", fmt,
                     lambda label, x: "yes" if abs(x - 1) < 1e-3 else "no"))
    head = ("| quantity | thesis (source) | %s | seed spread | reproduces? |\n|---|---|%s---:|---|"
            % (" | ".join(labels), "---:|" * len(labels)))
    return head + "\n" + "\n".join(rows)


def series_table(runs):
    """Every snapshot time of any run: the face-on stream counts (thesis eps / matched eps)."""
    labels = [label for label, _ in RUNS if label in runs]
    times = sorted({round(t, 4) for label in labels for t, _, _ in runs[label]["series"]})
    out = ["| t (Myr) | %s |\n|%s" % (" | ".join(labels), "---:|" * (1 + len(labels)))]
    for t in times:
        cells = []
        for label in labels:
            r = next((q for q in runs[label]["series"] if abs(q[0] - t) < 1e-4), None)
            cells.append("%d / %d" % (r[1], r[2]) if r else "")
        out.append("| %s | %s |" % (fmt(t, 3), " | ".join(cells)))
    return "\n".join(out)


def body(runs, stamp):
    kept = {}
    for label, _ in RUNS:
        if label in runs and "kept" in runs[label]:
            kept.setdefault(runs[label]["kept"], []).append(label)
    note = "".join(" Not measured in this write (their snapshots are not under --runs), as --store kept them: %s: %s."
                   % (", ".join(labels), source) for source, labels in kept.items())
    return ("Written by `scripts/cnd_comparison.py` (%s). Each value is at the thesis's epoch (the snapshot at "
            "or before it; \"-\" where the run has not reached it). Seed spread = |LTS-t5-50 exact s1 - exact s2|; "
            "s1, s2: TurbSeed 1, 2; exact, thesis: TurbAmplitudeMode. \"reproduces?\" applies the thesis's number, "
            "range or sign where it gives one; \"within 2x\" for the seven streams: 3.5-14.%s\n\n%s\n\n"
            "Streams found face-on at every snapshot (eps 0.05 pc / matched eps):\n\n%s\n"
            % (stamp, note, table(runs), series_table(runs)))


def merge_store(path, measured, stamp):
    """The runs measured now, and those of the store at `path` (written by an earlier --store) that
    were not: a run's snapshots may be gone (another machine, a cleaned disk) while its numbers
    stand. The store is rewritten with the result."""
    path = Path(path)
    stored = json.loads(path.read_text()) if path.exists() else {}
    out = {label: dict(s, measured=stamp) for label, s in measured.items()}
    for label, s in stored.items():
        if label not in out:
            out[label] = dict(s, kept=s.get("measured", "an earlier write"))
    path.write_text(json.dumps({label: {k: v for k, v in s.items() if k != "kept"} for label, s in out.items()},
                               indent=1, sort_keys=True) + "\n")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", default="/work/runs", help="directory holding the run directories (default /work/runs)")
    ap.add_argument("--markdown", help="markdown file whose section '## %s' is replaced" % SECTION)
    ap.add_argument("--json", help="write the measurements of every snapshot here")
    ap.add_argument("--store", help="JSON file of the table's numbers per run: runs measured now replace their "
                    "entries, runs whose snapshots are not under --runs keep theirs (created if absent)")
    ap.add_argument("--stamp", default="", help="note for the header line (commit, date)")
    args = ap.parse_args(argv)
    runs = collect(args.runs)
    stamp = args.stamp or "runs in %s" % args.runs
    summaries = {label: summarize(v) for label, v in runs.items()}
    if args.store:
        summaries = merge_store(args.store, summaries, stamp)
    if not summaries:
        raise SystemExit("no snapshots under %s for any of %s" % (args.runs, ", ".join(n for _, n in RUNS)))
    text = body(summaries, stamp)
    if args.markdown:
        write_section(args.markdown, SECTION, text)
    else:
        print(text)
    if args.json:
        common.write_json(args.json, {k: {"dir": v["dir"], "rows": v["rows"], "clumps_peak_size_R": v["clumps"],
                                          "kick_energy_ratio": v["kick_energy_ratio"]} for k, v in runs.items()})
    return 0


if __name__ == "__main__":
    sys.exit(main())
