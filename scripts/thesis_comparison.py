#!/usr/bin/env python3
"""The CMZ rows of docs/thesis_comparison.md: the long CMZ quick runs (2e4 particles, N_t = 2,
Delta E_in = 1e47 erg, 1000-yr steps or individual steps with SourceTimestep 1000 yr, to their TimeMax) set against the thesis's numbers (§2.6, §2.9).

Reads the snapshots that exist of each run (RUN/output/snapshot_*.hdf5; runs still going are
read as far as they got; a run continued from one of its snapshots in a branch directory, RUNS,
is read up to the branch's TimeBegin and from the branch after) and measures, per snapshot, with
the analysis package:
  - the mass-weighted density PDF of x = ln(n/n0), n0 the volume-weighted mean, and its
    lognormal fit (mu, sigma) of thesis eq. 2.17 (analysis.pdf.measure);
  - n_ave, the mass-weighted mean number density sum(m n)/sum(m) (analysis.pdf's n_mean, the
    "average number density" of Figs. 2.11-2.15 and §2.9, where it is a mass-weighted
    statistic like the PDF and the median drawn with it), and the mass-weighted median;
  - M(<30 pc), the gas mass inside the cylinder R = 30 pc about the centre (analysis.profiles),
    and the cavity filling M(<30 pc)/M_gas: the thesis's ICs leave a cavity of radius 30 pc
    (§2.5) that "fills in slowly over time" in the turbulent run and "remains unchanged" without
    turbulence (§2.6); the thesis gives no number, so the measure is the mass fraction inside it;
  - l = sum over particles of j_z, the thesis's "total specific angular momentum" (Fig. 2.6,
    §2.6.2), in the inertial frame and in the bar's rotating frame (analysis.angular_momentum;
    docs/physics.md, "Frame of the angular momentum"), and its change since the first snapshot;
    l scaled to the thesis's 1e6 particles (100 clouds of 1e4, §2.5) for the level of Fig. 2.6.
From energy.txt it adds the energy the kicks injected (docs/formats.md, energy.txt) over the
injections' nominal total, which tells the amplitude modes apart (docs/parameters.md,
TurbAmplitudeMode), and from the turbulence log (turb.txt) the angular momentum the kicks
added, sum m x cross dv, over L_z(0) = sum m j_z (inertial): the part of the change of l that
the kicks made (the rest is the bar's torque and the pressure forces).

The table is taken at the latest time every run has reached (the latest common time), with
each run's own latest time stated; the seed spread is |exact seed 1 - exact seed 2|. A time
series (every snapshot of every run) follows the table. The markdown replaces the section
"## CMZ rows (scripts/thesis_comparison.py)" of --markdown; --json writes the numbers.

    /usr/bin/python3 scripts/thesis_comparison.py --runs /work/runs --markdown docs/thesis_comparison.md
"""
import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
sys.path.insert(0, str(ROOT))
from analysis import angular_momentum, common, pdf, profiles  # noqa: E402
from scene_runs import write_section  # noqa: E402

# label -> the run's directories under --runs (README.txt in each says how it was started): the
# run, then the branches that continue it from one of its snapshots (docs/thesis_comparison.md
# says why the long runs branch)
RUNS = (("exact s1", ("cmz_long_exact_seed1", "cmz_long_exact_seed1_from029")),
        ("thesis s1", ("cmz_long_thesis_seed1", "cmz_long_thesis_seed1_from028")),
        ("exact s2", ("cmz_long_exact_seed2", "cmz_long_exact_seed2_from025")))
SPREAD = ("exact s1", "exact s2")
SECTION = "CMZ rows (scripts/thesis_comparison.py)"
CAVITY_RADIUS_PC = 30.0        # thesis §2.5: the clouds' annulus starts at 30 pc
FAR_PC, CENTRE_PC = 1000.0, 10.0   # the far gas, and the centre it may have come from
THESIS_PARTICLES = 1e6         # thesis §2.5: 100 clouds of 1e4 particles
TURB_ENERGY_ERG = 1e47         # Delta E_in of the fiducial run
# energy.txt columns (docs/formats.md, 0-based): time, kinetic energy, injected by the kicks
E_TIME, E_KIN, E_TURB = 0, 3, 29
# turbulence log columns (turbulence/turbulence_log.cpp): time, the z component of sum m x cross dv
T_TIME, T_DLZ = 0, 12


def snapshot_paths(run_dir):
    return sorted(p for p in (Path(run_dir) / "output").glob("snapshot_*.hdf5") if ".tmp" not in p.name)


def measure_snapshot(path):
    """The numbers of one snapshot (see the docstring), from the analysis package's functions."""
    path = str(path)
    pdf_args = pdf.build_parser().parse_args([path])
    snap = common.load(path, pdf_args, (0,), need=("Density",))
    d = pdf.measure(snap, pdf_args)
    r_cyl, _ = profiles.radii(snap, (0.0, 0.0, 0.0), False)
    m_msun = snap.mass * snap.units.msun
    m30 = profiles.enclosed_mass(r_cyl, m_msun, CAVITY_RADIUS_PC)
    am_args = angular_momentum.build_parser().parse_args([path])
    omega_snap = common.frame_omega_of(snap, am_args)
    omega_rot = angular_momentum.rotating_frame_omega(snap, am_args)
    j_in = angular_momentum.specific_angular_momentum(snap, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), omega_snap)
    j_rot = angular_momentum.specific_angular_momentum(snap, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), omega_snap - omega_rot)
    return {"time_myr": d["time_myr"], "particles": len(snap.mass), "n_ave_cm3": d["n_mean_cm3"],
            "n_median_cm3": d["n_median_cm3"], "n0_cm3": d["n0_cm3"], "fit_mu": d["fit_mu"],
            "fit_sigma": d["fit_sigma"], "fit_converged": bool(d["fit_converged"]),
            "m30_msun": m30, "cavity_filling": m30 / float(m_msun.sum()),
            "l_inertial": float(j_in[:, 2].sum()), "l_rotating": float(j_rot[:, 2].sum()),
            "Lz_inertial_msun_km_s_pc": float(np.sum(m_msun * j_in[:, 2]))}


def segments(runs_root, names):
    """[(directory, from, to)] in Myr: the run's directories that hold snapshots, each counting
    for from < t <= to. A branch continues the run from the snapshot at its TimeBegin, so the
    directory before it counts up to there (that snapshot included) and the branch after."""
    names = (names,) if isinstance(names, str) else tuple(names)
    dirs = [Path(runs_root) / n for n in names if snapshot_paths(Path(runs_root) / n)]
    begins = [-np.inf] + [float(used_values(d)["TimeBegin"]) * run_units(d).myr for d in dirs[1:]]
    return list(zip(dirs, begins, begins[1:] + [np.inf]))


def injected_energy(segs, t_myr, myr_per_code_time, erg_per_code_energy):
    """(energy injected by the kicks up to t_myr in erg, the last time of energy.txt in Myr);
    (None, None) without energy.txt. Each branch's energy.txt counts from its own start, so
    the value is the sum over the segments, each read at the end of its share of [0, t_myr]."""
    total, last = 0.0, None
    for d, begin, end in segs:
        path = Path(d) / "output" / "energy.txt"
        if not path.exists():
            return None, None
        e = np.loadtxt(path, ndmin=2)
        if e.shape[1] <= E_TURB:
            return None, None
        last = float(e[-1, E_TIME]) * myr_per_code_time
        if t_myr > begin:
            k = np.searchsorted(e[:, E_TIME] * myr_per_code_time, min(t_myr, end) * (1 + 1e-9), side="right") - 1
            total += float(e[max(k, 0), E_TURB]) * erg_per_code_energy
    return total, last


def kick_angular_momentum(segs, t_myr, units):
    """The z angular momentum the kicks added up to t_myr (turbulence log, sum m x cross dv
    about the origin; each segment's injections in its share of the time), in Msun km/s pc;
    None without the log."""
    total = 0.0
    for d, begin, end in segs:
        path = Path(d) / "output" / "turb.txt"
        if not path.exists():
            return None
        t = np.loadtxt(path, ndmin=2)
        if t.size == 0:
            continue
        time = t[:, T_TIME] * units.myr
        sel = (time > begin * (1 + 1e-9)) & (time <= min(t_myr, end) * (1 + 1e-9))
        total += float(t[sel, T_DLZ].sum())
    return total * units.msun * units.pc * units.km_s


def far_gas(segs, t_myr):
    """(gas particles farther than FAR_PC from the centre at the last snapshot at or before
    t_myr, how many of them were within CENTRE_PC of it at an earlier snapshot): the particles
    that carry the volume-weighted mean n0, and whether they were thrown out from the centre."""
    before, r = None, None     # before: each particle's least r over the snapshots before the last
    for d, begin, end in segs:
        for path in snapshot_paths(d):
            snap = common.load(str(path), pdf.build_parser().parse_args([str(path)]), (0,))
            t = snap.time * snap.units.myr
            if not (begin * (1 + 1e-9) < t <= min(end, t_myr) * (1 + 1e-9)):
                continue
            if r is not None:
                before = r if before is None else np.minimum(before, r)
            ids = snap.fields.get("ParticleIDs", np.arange(len(snap.mass)))
            r = np.linalg.norm(snap.pos * snap.units.pc, axis=1)[np.argsort(ids, kind="stable")]
    if r is None:
        return None, None
    far = r > FAR_PC
    from_centre = 0 if before is None else int(np.sum(far & (before < CENTRE_PC)))
    return int(far.sum()), from_centre


def run_series(segs):
    """Every snapshot's measurement (of each segment, in its share of the time), with the
    changes of l since the first snapshot."""
    rows = [r for d, begin, end in segs for r in map(measure_snapshot, snapshot_paths(d))
            if begin * (1 + 1e-9) < r["time_myr"] <= end * (1 + 1e-9)]
    if not rows:
        return rows
    for r in rows:
        r["dl_inertial"] = r["l_inertial"] / rows[0]["l_inertial"] - 1.0
        r["dl_rotating"] = r["l_rotating"] / rows[0]["l_rotating"] - 1.0
        r["l_thesis_scale"] = r["l_inertial"] * THESIS_PARTICLES / r["particles"]
    return rows


def run_units(run_dir):
    """The units of the run's first snapshot."""
    first = snapshot_paths(run_dir)[0]
    return common.load(str(first), pdf.build_parser().parse_args([str(first)]), (0,)).units


def used_values(run_dir):
    """The run's parameters-usedvalues as {key: value string}."""
    values = {}
    path = Path(run_dir) / "output" / "parameters-usedvalues"
    if path.exists():
        for line in path.read_text().splitlines():
            w = line.split()
            if len(w) >= 2:
                values[w[0]] = w[1]
    return values


def turb_steps(run_dir):
    """TurbStepsBetweenInjections and the step they count (code time): the fixed step, or with
    individual time steps SourceTimestep (docs/physics.md, "Sources with individual time steps")."""
    values = used_values(run_dir)
    step = values.get("SourceTimestep") if values.get("IndividualTimesteps", "0") == "1" else None
    return int(values.get("TurbStepsBetweenInjections", 2)), float(step or values.get("MaxSizeTimestep", 0.001022712))


def time_max_myr(runs):
    """The largest TimeMax of the runs, in Myr (collect reads each)."""
    return max(v["time_max_myr"] for v in runs.values())


def at_time(rows, t):
    """The row of the snapshot at time t (the last one at or before it)."""
    best = None
    for r in rows:
        if r["time_myr"] <= t * (1 + 1e-9) + 1e-12:
            best = r
    return best


def collect(runs_root, runs=RUNS):
    """{label: {"dir", "rows", "energy"}} for the runs that have a snapshot, and the latest
    common time (Myr)."""
    out = {}
    for label, names in runs:
        segs = segments(runs_root, names)
        rows = run_series(segs) if segs else []
        if rows:
            out[label] = {"dir": str(segs[0][0]), "segments": segs, "rows": rows}
    if not out:
        raise SystemExit("no snapshots under %s for any of %s" % (runs_root, ", ".join(str(n) for _, n in runs)))
    t_common = min(v["rows"][-1]["time_myr"] for v in out.values())
    for label, v in out.items():
        u = run_units(v["dir"])
        myr, erg = u.myr, u.mass_g * u.velocity_cm_per_s ** 2
        v["time_max_myr"] = float(used_values(v["dir"]).get("TimeMax", "nan")) * myr
        nt, dt = turb_steps(v["dir"])
        e_in, t_reached = injected_energy(v["segments"], t_common, myr, erg)
        lz0 = v["rows"][0]["Lz_inertial_msun_km_s_pc"]
        dlz = kick_angular_momentum(v["segments"], t_common, u)
        v["far_gas"] = far_gas(v["segments"], t_common)
        v["kicks_dLz_over_Lz0"] = None if dlz is None else dlz / lz0
        # the late rates: from the last snapshot at or before t_c/2 to t_c (the thesis's -3% is
        # from 50 to 250 Myr, after the settling; the early change is mostly the settling's)
        early = at_time(v["rows"], 0.5 * t_common)
        late = at_time(v["rows"], t_common)
        span = late["time_myr"] - early["time_myr"]
        v["late_window_myr"] = (early["time_myr"], late["time_myr"])
        v["late_dl_per_myr"] = (late["l_inertial"] - early["l_inertial"]) / v["rows"][0]["l_inertial"] / span \
            if span > 0 else None
        dlz_early = kick_angular_momentum(v["segments"], early["time_myr"], u)
        v["late_kicks_dLz_per_myr"] = (dlz - dlz_early) / lz0 / span if span > 0 and dlz is not None else None
        injections = int(round(t_common / (dt * myr) + 1e-6)) // nt
        v["energy"] = {"injected_erg": e_in, "injections": injections, "t_reached_myr": t_reached,
                       "ratio": e_in / (injections * TURB_ENERGY_ERG) if e_in is not None and injections else None}
    return out, t_common


def fmt(x, digits=3):
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    return "%.*g" % (digits, x)


def pct(x):
    return "-" if x is None else "%+.2f%%" % (100.0 * x)


def count(x):
    return "-" if x is None else "%d" % x


def table(runs, t_common):
    """The CMZ rows: (quantity, thesis value and source, value per run, seed spread, verdict)."""
    labels = [label for label, _ in RUNS if label in runs]
    at = {label: at_time(runs[label]["rows"], t_common) for label in labels}
    half = {label: [r for r in runs[label]["rows"] if 0.5 * t_common - 1e-9 <= r["time_myr"] <= t_common + 1e-9]
            for label in labels}

    def spread(values):
        a, b = (values.get(s) for s in SPREAD)
        return None if a is None or b is None else abs(a - b)

    def line(name, thesis, values, show, verdict):
        cells = [show(values.get(label)) for label in labels]
        sp = spread(values)
        return "| %s | %s | %s | %s | %s |" % (name, thesis, " | ".join(cells), show(sp) if sp is not None else "-",
                                              verdict(values))

    def verdict(judge):
        """One word per run: judge(label) -> str."""
        return lambda vals: "; ".join("%s %s" % (label, judge(label, vals[label])) for label in labels)

    def in_range(lo, hi):
        return verdict(lambda label, x: "yes" if lo <= x <= hi else "no")

    rows = []
    t_max = time_max_myr(runs)
    rows.append("| last snapshot (Myr of %.3g) | - | %s | - | - |"
                % (t_max, " | ".join(fmt(runs[label]["rows"][-1]["time_myr"], 4) for label in labels)))
    rows.append("| simulated time reached, energy.txt (Myr of %.3g) | - | %s | - | - |"
                % (t_max, " | ".join(fmt(runs[label]["energy"]["t_reached_myr"], 4) for label in labels)))
    v = {label: at[label]["n_ave_cm3"] for label in labels}
    rows.append(line("n_ave = mass-weighted mean n (cm^-3) at t_c", "~1e3-1e4 (§2.9, Fig. 2.12, N_t = 2)", v, fmt,
                     in_range(1e3, 1e4)))
    v = {label: float(np.mean([r["n_ave_cm3"] for r in half[label]])) for label in labels}
    rows.append(line("n_ave mean over [t_c/2, t_c] (cm^-3)", "~1e3-1e4 (§2.9, Figs. 2.11-2.15)", v, fmt,
                     in_range(1e3, 1e4)))
    v = {label: float(np.sqrt(np.mean([(r["n_ave_cm3"] - np.mean([q["n_ave_cm3"] for q in half[label]])) ** 2
                                       for r in half[label]]))) for label in labels}
    rows.append(line("n_ave RMS about its mean over [t_c/2, t_c] (cm^-3)", "n_RMS over 50-100 Myr (Fig. 2.12; "
                     "no number in the text)", v, fmt, lambda _: "no thesis number"))
    v = {label: at[label]["n_median_cm3"] for label in labels}
    rows.append(line("mass-weighted median n (cm^-3) at t_c", "the vertical bars of Fig. 2.12 (no number in the "
                     "text)", v, fmt, lambda _: "no thesis number"))
    v = {label: at[label]["fit_mu"] for label in labels}
    rows.append(line("lognormal fit mu (eq. 2.17; n0 = volume-weighted mean)", "PDF lognormal (Fig. 2.12; no "
                     "mu printed)", v, lambda x: fmt(x, 3), lambda _: "no thesis number"))
    v = {label: at[label]["fit_sigma"] for label in labels}
    rows.append(line("lognormal fit sigma (eq. 2.17)", "PDF lognormal (Fig. 2.12; no sigma printed)", v,
                     lambda x: fmt(x, 3), lambda _: "no thesis number"))
    v = {label: at[label]["n0_cm3"] for label in labels}
    rows.append(line("n0 = volume-weighted mean n (cm^-3) at t_c", "-", v, fmt, lambda _: "-"))
    v = {label: runs[label]["far_gas"][0] for label in labels}
    rows.append(line("gas particles beyond %g pc at t_c" % FAR_PC, "-", v, count, lambda _: "-"))
    v = {label: runs[label]["far_gas"][1] for label in labels}
    rows.append(line("of which within %g pc of the centre at an earlier snapshot" % CENTRE_PC, "-", v, count,
                     lambda _: "-"))
    v = {label: runs[label]["rows"][0]["m30_msun"] for label in labels}
    rows.append(line("M(<30 pc) (Msun) at t = 0", "0: cavity of radius 30 pc in the ICs (§2.5)", v, fmt,
                     lambda _: "-"))
    v = {label: at[label]["m30_msun"] for label in labels}
    rows.append(line("M(<30 pc) (Msun) at t_c", "-", v, fmt, lambda _: "-"))
    v = {label: at[label]["cavity_filling"] for label in labels}
    rows.append(line("cavity filling M(<30 pc)/M_gas at t_c", "fills in slowly (§2.6, Fig. 2.3; no number)", v,
                     lambda x: fmt(x, 3),
                     verdict(lambda label, x: "fills" if x > runs[label]["rows"][0]["cavity_filling"]
                             else "does not fill")))
    v = {label: at[label]["dl_inertial"] for label in labels}
    rows.append(line("change of l = sum j_z, inertial frame, t = 0 to t_c", "-3% from 50 to 250 Myr (Fig. 2.6, "
                     "§2.6.2)", v, pct,
                     verdict(lambda label, x: "decreases" if x < 0 else "does not decrease")))
    v = {label: runs[label]["kicks_dLz_over_Lz0"] for label in labels}
    rows.append(line("of which the kicks (turbulence log, sum m x cross dv, over L_z(0))", "~0 by the sign "
                     "alternation (§2.8)", v, pct, lambda _: "-"))
    window = runs[labels[0]]["late_window_myr"]
    v = {label: runs[label]["late_dl_per_myr"] for label in labels}
    rows.append(line("rate of change of l (inertial) from t = %s to %s Myr, per Myr, over l(0)"
                     % (fmt(window[0], 3), fmt(window[1], 3)), "-0.017%/Myr (1.45e10 to 1.4e10 from 50 to 250 "
                     "Myr, Fig. 2.6)", v, pct, verdict(lambda label, x: "-" if x is None else
                                                       ("within 2x" if -0.034e-2 <= x <= -0.0085e-2 else "no"))))
    v = {label: runs[label]["late_kicks_dLz_per_myr"] for label in labels}
    rows.append(line("of which the kicks, per Myr", "-", v, pct, lambda _: "-"))
    v = {label: at[label]["dl_rotating"] for label in labels}
    rows.append(line("change of l, rotating (bar) frame, t = 0 to t_c", "- (the thesis's frame: inertial, "
                     "docs/physics.md)", v, pct, lambda _: "-"))
    v = {label: at[label]["l_thesis_scale"] for label in labels}
    rows.append(line("l (inertial) x 1e6/N at t_c (km/s pc)", "1.45e10 at 50 Myr (Fig. 2.6)", v, fmt,
                     lambda _: "-"))
    v = {label: runs[label]["energy"]["ratio"] for label in labels}
    rows.append(line("kick energy injected / (injections x 1e47 erg) to t_c", "1 by eq. 2.16 (§2.8)", v, fmt,
                     verdict(lambda label, x: "-" if x is None else ("yes" if abs(x - 1) < 1e-3 else "no"))))
    head = ("| quantity | thesis (source) | %s | seed spread | reproduces? |\n|---|---|%s---:|---|"
            % (" | ".join(labels), "---:|" * len(labels)))
    return head + "\n" + "\n".join(rows)


def series_table(runs):
    """Every snapshot time of any run: n_ave, cavity filling and the change of l per run."""
    labels = [label for label, _ in RUNS if label in runs]
    times = sorted({round(r["time_myr"], 6) for label in labels for r in runs[label]["rows"]})
    head = ("| t (Myr) | " + " | ".join("n_ave %s" % label for label in labels) + " | "
            + " | ".join("M(<30)/M %s" % label for label in labels) + " | "
            + " | ".join("dl/l %s" % label for label in labels) + " |\n|" + "---:|" * (1 + 3 * len(labels)))
    out = [head]
    for t in times:
        cells = []
        for key, show in (("n_ave_cm3", fmt), ("cavity_filling", lambda x: fmt(x, 3)), ("dl_inertial", pct)):
            for label in labels:
                r = next((q for q in runs[label]["rows"] if abs(q["time_myr"] - t) < 1e-6), None)
                cells.append(show(r[key]) if r else "")
        out.append("| %s | %s |" % (fmt(t, 4), " | ".join(cells)))
    return "\n".join(out)


def body(runs, t_common, stamp):
    reached = ", ".join("%s %s Myr" % (label, fmt(runs[label]["rows"][-1]["time_myr"], 4))
                        for label, _ in RUNS if label in runs)
    t_max = time_max_myr(runs)
    partial = any(runs[label]["rows"][-1]["time_myr"] < t_max * (1 - 1e-6) for label in runs)
    return ("Written by `scripts/thesis_comparison.py` (%s). Values at the latest common time t_c = %s Myr of %.3g"
            "%s (reached: %s). Seed spread = |exact s1 - exact s2|; s1, s2: TurbSeed 1, 2; exact, thesis: TurbAmplitudeMode. \"reproduces?\" applies the "
            "thesis's range or sign where the thesis gives one; the section \"Reading the table\" says which "
            "departure explains a miss.\n\n%s\n\nTime series (every snapshot; dl/l = change of l, inertial frame, "
            "since t = 0):\n\n%s\n"
            % (stamp, fmt(t_common, 4), t_max, " (partial runs: still running)" if partial else "", reached,
               table(runs, t_common), series_table(runs)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", default="/work/runs", help="directory holding the run directories (default /work/runs)")
    ap.add_argument("--markdown", help="markdown file whose section '## %s' is replaced" % SECTION)
    ap.add_argument("--json", help="write the measurements of every snapshot here")
    ap.add_argument("--stamp", default="", help="note for the header line (commit, date)")
    args = ap.parse_args(argv)
    runs, t_common = collect(args.runs)
    text = body(runs, t_common, args.stamp or "runs in %s" % args.runs)
    if args.markdown:
        write_section(args.markdown, SECTION, text)
    else:
        print(text)
    if args.json:
        common.write_json(args.json, {"t_common_myr": t_common,
                                      "runs": {k: {"dir": v["dir"], "dirs": [str(d) for d, _, _ in v["segments"]], "rows": v["rows"],
                                                   "energy": v["energy"],
                                                   "kicks_dLz_over_Lz0": v["kicks_dLz_over_Lz0"],
                                                   "late_window_myr": v["late_window_myr"],
                                                   "late_dl_per_myr": v["late_dl_per_myr"],
                                                   "late_kicks_dLz_per_myr": v["late_kicks_dLz_per_myr"],
                                                   "far_gas": v["far_gas"]}
                                               for k, v in runs.items()}})
    return 0


if __name__ == "__main__":
    sys.exit(main())
