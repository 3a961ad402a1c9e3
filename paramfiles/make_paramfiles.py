#!/usr/bin/env python3
"""Writes the parameter files of the thesis runs (paramfiles/{cmz,ring,cnd}/*.param), the CMZ
parameter scans (paramfiles/cmz_scan/*.param: §2.9's 25 N_t x Delta E_in runs and footnote 5's
axisymmetric-bar runs), their `quick` siblings and, for the turbulent thesis runs, the quick
runs' `_thesis` siblings (the thesis code's kick rule) from one table, so that the runs share every
value they share and each value is written (with its thesis reference) once; also the CND's
output list (paramfiles/cnd/cnd_output_times.txt). Run it after editing this table:

    /usr/bin/python3 paramfiles/make_paramfiles.py

Code units everywhere: pc, Msun, km/s (time unit pc/(km/s) = 0.9778 Myr), the units of
gcturb-ics. Each file says how to make its ICs and how to run it.
"""
from pathlib import Path

HERE = Path(__file__).resolve().parent
PC_CM, MSUN_G, KMS_CMS, YR_S = 3.0856775814913673e18, 1.98841e33, 1e5, 3.15576e7
TIME_UNIT_YR = PC_CM / KMS_CMS / YR_S  # 9.7779e5 yr


def yr(t):
    """Years -> code time, written with 7 significant digits."""
    return float(f"{t / TIME_UNIT_YR:.7g}")


# --- values shared by all scenes -----------------------------------------------------------------
COMMON = [
    ("ICFormat", 3, "HDF5 ICs from gcturb-ics"),
    ("SnapFormat", 3, "HDF5 snapshots (Gadget-2 layout; yt reads them)"),
    ("TimeBegin", 0.0, ""),
    ("UnitLength_in_cm", PC_CM, "1 pc"),
    ("UnitMass_in_g", MSUN_G, "1 Msun"),
    ("UnitVelocity_in_cm_per_s", KMS_CMS, "1 km/s (time unit 0.9778 Myr)"),
    ("GravityConstantInternal", 0, "G from the units"),
    ("MeanMolecularWeight", 2.0, "molecular hydrogen (the ICs' --mean-molecular-weight)"),
    ("DesNumNgb", 64, "thesis §2.2.1: Gadget-2's default 64"),
    ("MaxNumNgbDeviation", 2, "thesis §2.2.1: +-2"),
    ("ArtBulkViscConst", 0.75, "thesis §2.2.1: alpha_MB = 0.75"),
    ("SofteningGas", 0.001, "pc; thesis §2.2/§2.5: softening = minimum smoothing length = 0.001 pc"),
    ("MinGasHsmlFractional", 0.3571429, "h_min = this x 2.8 SofteningGas = 0.001 pc (thesis §2.2)"),
    ("ErrTolForceAcc", 0.02, "from the time-against-error curve (docs/architecture.md): p99 force error 2e-3, a quarter of the thesis code's at its 0.005"),
    ("TypeOfOpeningCriterion", 1, "Gadget-2's relative criterion"),
]

BAR = [
    ("BarAlpha", 0.25, "thesis §2.2.3"),
    ("BarB20", 0.3, "thesis §2.2.3"),
    ("BarB22", 0.1, "thesis §2.2.3"),
    ("BarRho0", 40, "Msun/pc^3, thesis §2.2.3"),
    ("BarR0", 100, "pc, thesis §2.2.3"),
    ("BarCoreRadius", 0.05, "pc, the thesis code's"),
    ("BarBlackHoleMass", 4e6, "Msun, Sgr A* (thesis §4.2.1; in the thesis code's CMZ runs)"),
    ("BarBlackHoleSoftening", 0.05, "pc"),
]

NSC = [
    ("BlackHoleMass", 4e6, "Msun, thesis eq. 4.2"),
    ("BlackHoleSoftening", 0.01, "pc"),
    ("NscCircularSpeed", 98.6, "km/s, thesis eq. 4.3"),
    ("NscCoreRadius", 2, "pc, thesis eq. 4.3"),
]


def library(points):
    return [
        ("TurbLibraryFile", "generate", "build the cube library at start-up"),
        ("TurbLibraryCubes", 10, "thesis §2.3: a library of 10 cubes"),
        ("TurbLibraryPoints", points, "thesis §2.3: 128^3" if points == 128 else "quick run: 32^3 (thesis: 128^3)"),
        ("TurbSpectralIndex", -4, "thesis §2.3: P(k) ~ k^-4"),
        ("TurbKMin", 2, "thesis §2.3"),
        ("TurbKMax", 128, "thesis §2.3"),
    ]


def driving(energy_erg, density_factor, cube_pc, tiles, steps=None, every_yr=None, active=0, points=128):
    d = [("TurbEnergyIn", energy_erg, "erg per injection, Delta E_in"),
         ("DensityDepenTurb", density_factor, {0: "F = 1", 1: "F = sqrt(G rho), thesis eq. 2.10",
                                               2: "F = rho^-1/4, thesis eq. 4.4"}[density_factor])]
    if steps is not None:
        d.append(("TurbStepsBetweenInjections", steps, "N_t"))
    else:
        d += [("TurbStepsBetweenInjections", 0, "inject by time instead:"),
              ("TurbTimeBetweenInjections", yr(every_yr), f"{every_yr:g} yr, Delta t of thesis Table 4.1")]
    d += [("TurbCubeSize", cube_pc, "pc, L_cube"),
          ("TurbCubesX", tiles[0], ""), ("TurbCubesY", tiles[1], ""), ("TurbCubesZ", tiles[2], "")]
    if active:
        d.append(("TurbActiveCubes", active, "one randomly chosen quadrant per injection (thesis §4.2.3)"))
    return d + library(points)


def write(path, title, how, entries):
    width = max(len(k) for k, _, _ in entries) + 2
    lines = [f"% {t}" for t in title] + ["%"] + [f"% {h}" for h in how] + [""]
    for k, v, c in entries:
        value = f"{v:.16g}" if isinstance(v, float) else str(v)
        lines.append((f"{k:{width}s}{value:16s}" + (f" % {c}" if c else "")).rstrip())
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


def write_with_thesis_sibling(path, title, how, entries):
    """A quick turbulent run and its `_thesis` sibling: the same run with the thesis code's kick
    rule (TurbAmplitudeMode thesis, turbulence/kick_amplitude.hpp), which injects a A^2 - b A on
    every other injection as the published runs did, instead of exactly Delta E_in."""
    write(path, title, how, entries)
    stem = path.stem + "_thesis"
    sibling = [(k, f"output/{stem}" if k == "OutputDir" else v, c) for k, v, c in entries]
    sibling.append(("TurbAmplitudeMode", "thesis",
                    "the thesis code's rule (§2.8): the root times -1 on every other injection"))
    write(path.with_name(f"{stem}.param"), ["THESIS KICK RULE: " + title[0]] + title[1:],
          [h.replace(f"{path.stem}.param", f"{stem}.param") for h in how], sibling)


def on_steps(t_yr, dt_yr):
    """A time in years as a whole number of fixed steps dt_yr, in code time (12 digits)."""
    return float(f"{round(t_yr / dt_yr) * yr(dt_yr):.12g}")


def run_entries(ics, out, t_max_yr, dt_yr, snap_yr, stats_yr, extra, output_list=None):
    """The run's times as whole numbers of the fixed step (written rounded to 7 digits), so
    that TimeMax, the snapshot and the statistics times fall exactly on step ends. With
    output_list (a path from the repository root) the snapshots are at its times instead
    (OutputListOn 1, as Gadget-2)."""
    dt = yr(dt_yr)

    def steps(t_yr):
        return on_steps(t_yr, dt_yr)

    listed = ([("OutputListOn", 1, "snapshots at the times of OutputListFilename, not every TimeBetSnapshot"),
               ("OutputListFilename", output_list, "relative to the directory the run starts in")]
              if output_list else [])
    return [("InitCondFile", ics, "made by gcturb-ics (see above)"),
            ("OutputDir", out, "")] + listed + [
            ("TimeMax", steps(t_max_yr), f"{t_max_yr / 1e6:g} Myr = {round(t_max_yr / dt_yr)} steps"),
            ("TimeBetSnapshot", steps(snap_yr), f"{snap_yr / 1e6:g} Myr"),
            ("TimeOfFirstSnapshot", 0.0, ""),
            ("TimeBetStatistics", steps(stats_yr), f"{stats_yr / 1e6:g} Myr"),
            ("MaxSizeTimestep", dt, f"{dt_yr:g} yr: a fixed step (Max = Min)"),
            ("MinSizeTimestep", dt, "")] + COMMON + extra


# --- CMZ, thesis ch. 2 ---------------------------------------------------------------------------
def cmz():
    runs = {  # name: (title, setup, P_ext, driven, Myr)
        "cmz_fiducial": ("the fiducial CMZ run: N_t = 2, Delta E_in = 1e47 erg, P_ext = 1e-10 (thesis §2.5-2.6, Fig. 2.3)",
                         "cmz", 1e-10, True, 250),
        "cmz_pext0": ("Fig. 2.5, left: vacuum boundaries, P_ext = 0 (thesis §2.6.1.1), shown at 100 Myr",
                      "cmz", 0.0, True, 100),
        "cmz_pext1e-9": ("Fig. 2.5, right: P_ext = 1e-9 erg/cm^3 (thesis §2.6.1.1), shown at 100 Myr",
                         "cmz", 1e-9, True, 100),
        "cmz_noturb": ("the comparison run without turbulence and without self-gravity (thesis §2.6, Figs. 2.3-2.4)",
                       "cmz_noturb", 1e-10, False, 250),
    }
    for name, (title, setup, pext, driven, myr) in runs.items():
        for quick in (False, True):
            ics = "cmz_quick_ics.hdf5" if quick else "cmz_ics.hdf5"
            gen = (f"build/{setup}/gcturb-ics cmz --scale 0.02 --cube-points 32 -o cmz_quick_ics   (2e4 particles)"
                   if quick else f"build/{setup}/gcturb-ics cmz -o cmz_ics   (thesis §2.4: 1e6 particles)")
            t_max = 5e6 if quick else myr * 1e6
            extra = [("ExternalPressure", pext, "erg/cm^3, thesis §2.2.2 / §2.6.1.1")]
            extra += [("OmegaBar", 40, "km/s/kpc, thesis §2.2.3")] + BAR
            if driven:
                extra += driving(1e47, 1, 8, (64, 64, 64), steps=2, points=32 if quick else 128)
            stem = name + ("_quick" if quick else "")
            (write_with_thesis_sibling if quick and driven else write)(HERE / "cmz" / f"{stem}.param",
                  [("QUICK (2e4 particles, 5 Myr, minutes on 2 cores): " if quick else "") + title],
                  [f"make SETUP={setup}", gen, f"mpirun -np 2 build/{setup}/gcturb paramfiles/cmz/{stem}.param",
                   "Fixed 1000-yr steps (thesis §2.3); 64^3 tiles of 8 pc (§2.3)."],
                  run_entries(ics, f"output/{stem}", t_max, 1000, 0.5e6 if quick else 5e6, 1e5 if quick else 1e6, extra))


# --- CMZ parameter scans: thesis §2.9 (25 runs, Figs. 2.11-2.15) and footnote 5 (§2.6) -------------
def cmz_scan():
    runs = {}  # name: (title, Myr, N_t, Delta E_in erg, b22, Omega_bar)
    for n_t in (1, 2, 3, 4, 5):
        for e in (46, 47, 48, 49, 50):
            runs[f"scan_Nt{n_t}_E{e}"] = (f"§2.9 scan (Figs. 2.11-2.15): N_t = {n_t}, Delta E_in = 1e{e} erg, "
                                          "100 Myr (the thesis stopped the N_t = 5 runs at 50 Myr)",
                                          100, n_t, float(f"1e{e}"), 0.1, 40)
    runs["fn5_axisymmetric_rotating"] = ("thesis footnote 5: axisymmetric bar (b22 = 0) rotating at Omega_bar = 40 "
                                         "km/s/kpc, otherwise the fiducial run (N_t = 2, 1e47 erg)", 250, 2, 1e47, 0.0, 40)
    runs["fn5_axisymmetric_static"] = ("thesis footnote 5: axisymmetric bar (b22 = 0), not rotating (Omega_bar = 0), "
                                       "otherwise the fiducial run (N_t = 2, 1e47 erg)", 250, 2, 1e47, 0.0, 0)
    for name, (title, myr, n_t, e_in, b22, omega) in runs.items():
        for quick in (False, True):
            ics = "cmz_quick_ics.hdf5" if quick else "cmz_ics.hdf5"
            gen = ("build/cmz/gcturb-ics cmz --scale 0.02 --cube-points 32 -o cmz_quick_ics   (2e4 particles)"
                   if quick else "build/cmz/gcturb-ics cmz -o cmz_ics   (thesis §2.4: 1e6 particles)")
            bar = [(k, b22, "footnote 5: b22 = 0, an axisymmetric bar") if k == "BarB22" and b22 != 0.1 else (k, v, c)
                   for k, v, c in BAR]
            extra = [("ExternalPressure", 1e-10, "erg/cm^3, thesis §2.2.2"),
                     ("OmegaBar", omega, "km/s/kpc" + (", thesis §2.2.3" if omega else ", footnote 5: not rotating"))]
            extra += bar + driving(e_in, 1, 8, (64, 64, 64), steps=n_t, points=32 if quick else 128)
            stem = name + ("_quick" if quick else "")
            write(HERE / "cmz_scan" / f"{stem}.param",
                  [("QUICK (2e4 particles, 5 Myr, minutes on 2 cores): " if quick else "") + title],
                  ["make SETUP=cmz", gen, f"mpirun -np 2 build/cmz/gcturb paramfiles/cmz_scan/{stem}.param",
                   "Fixed 1000-yr steps (thesis §2.3); 64^3 tiles of 8 pc (§2.3); as cmz_fiducial otherwise."],
                  run_entries(ics, f"output/{stem}", 5e6 if quick else myr * 1e6, 1000, 0.5e6 if quick else 5e6,
                              1e5 if quick else 1e6, extra))


# --- nuclear rings, thesis ch. 3, Table 3.1 -----------------------------------------------------
def ring():
    table = {  # name: (turbulence N_t or None, c_s km/s, self-gravity, Omega_bar)
        "SBLSP": (None, 0.6, False, 40), "SBHSP": (None, 10, True, 40),
        "SBLT": (100, 0.6, True, 40), "SBHT": (2, 0.6, True, 40),
        "FBLSP": (None, 0.6, False, 63), "FBHSP": (None, 10, True, 63),
        "FBLT": (100, 0.6, True, 63), "FBHT": (2, 0.6, True, 63),
    }
    for name, (n_t, cs, sg, omega) in table.items():
        setup = "ring" if n_t else ("ring_noturb" if sg else "ring_nosg")
        bar = "sb" if omega == 40 else "fb"
        for quick in (False, True):
            ics = f"ring_{bar}_cs{cs:g}" + ("_quick" if quick else "")
            gen = (f"build/{setup}/gcturb-ics ring --omega-bar {omega} --sound-speed {cs:g}"
                   + (" --scale 0.04" if quick else "") + f" -o {ics}"
                   + ("   (30769 particles)" if quick else "   (thesis §3.3: 1e8 Msun / 130 Msun = 769231)"))
            turb = {None: "no turbulence", 100: "low turbulence, N_t = 100", 2: "high turbulence, N_t = 2"}[n_t]
            title = (f"{name} (thesis Table 3.1): {turb}, c_s = {cs:g} km/s, self-gravity {'on' if sg else 'off'}, "
                     f"Omega_bar = {omega} km/s/kpc")
            extra = [("OmegaBar", omega, "km/s/kpc, Table 3.1 / §3.2")] + BAR
            if n_t:
                extra += driving(1e47, 1, 64, (64, 64, 64), steps=n_t, points=32 if quick else 128)
            stem = name + ("_quick" if quick else "")
            (write_with_thesis_sibling if quick and n_t else write)(HERE / "ring" / f"{stem}.param",
                  [("QUICK (3e4 particles, 5 Myr, minutes on 2 cores): " if quick else "") + title],
                  [f"make SETUP={setup}", gen, f"mpirun -np 2 build/{setup}/gcturb paramfiles/ring/{stem}.param",
                   "Fixed 1000-yr steps (§3.2); 200 Myr (§3.4); 64^3 tiles of 64 pc (§3.2); no P_ext (§3.2)."],
                  run_entries(ics + ".hdf5", f"output/{stem}", 5e6 if quick else 200e6, 1000,
                              0.5e6 if quick else 10e6, 1e5 if quick else 1e6, extra))


# --- CND, thesis ch. 4, Table 4.1 ----------------------------------------------------------------
CND_EPOCHS_MYR = (1.71, 1.83, 2.39)   # Figs. 4.4 (1.71 Myr), 4.5 (1.83 Myr), 4.6 (2.39 Myr)
CND_OUTPUT_LIST = "paramfiles/cnd/cnd_output_times.txt"


def cnd_output_list(t_max_yr, every_yr, dt_yr):
    """The full CND runs' snapshot times: every 0.1 Myr (Figs. 4.1-4.3) and the epochs of
    Figs. 4.4-4.6, on step ends, in code time."""
    times = sorted({on_steps(k * every_yr, dt_yr) for k in range(round(t_max_yr / every_yr) + 1)}
                   | {on_steps(t * 1e6, dt_yr) for t in CND_EPOCHS_MYR})
    lines = ["% snapshot times (code time, pc/(km/s) = 0.9778 Myr) of the full CND runs (OutputListOn 1):",
             "% every 0.1 Myr to 3 Myr and the epochs 1.71, 1.83, 2.39 Myr of thesis Figs. 4.4-4.6;",
             "% written by paramfiles/make_paramfiles.py"] + [f"{t:.12g}" for t in times]
    (HERE / "cnd" / Path(CND_OUTPUT_LIST).name).write_text("\n".join(lines) + "\n")


def cnd():
    cnd_output_list(3e6, 0.1e6, 100)
    table = {  # name: (STS?, Delta E_in erg, Delta t yr)
        "STS-t100-47": (True, 1e47, 100), "STS-t500-47": (True, 1e47, 500),
        "LTS-t5-49": (False, 1e49, 1e5), "LTS-t5-50": (False, 1e50, 1e5),
    }
    for name, (sts, e_in, every) in table.items():
        setup = "cnd" if sts else "cnd_lts"
        for quick in (False, True):
            ics = "cnd_quick_ics" if quick else "cnd_ics"
            gen = (f"build/{setup}/gcturb-ics cnd" + (" --scale 0.03" if quick else "") + f" -o {ics}"
                   + ("   (3e4 particles)" if quick else "   (thesis §4.3: 1e6 particles)"))
            if sts:  # §4.2.3 Model 1: L_cube 0.1 pc, 100^3 tiles over 10 pc, F = 1
                turb = driving(e_in, 0, 0.1, (100, 100, 100), every_yr=every, points=32 if quick else 128)
                model = "small turbulence scales: L_cube 0.1 pc, 100^3 tiles, F = 1 (§4.2.3 Model 1)"
            else:  # §4.2.3 Model 2: L_cube 4 pc, 2x2x1 quadrants, one active, F = rho^-1/4, outflow
                turb = driving(e_in, 2, 4, (2, 2, 1), every_yr=every, active=1, points=32 if quick else 128)
                turb += [("OutflowRadius", 1.5, "pc, thesis eq. 4.7"), ("OutflowThresholdDensity", 10, "cm^-3, n_0"),
                         ("OutflowFraction", 0.15, "f, thesis §4.6")]
                model = "large turbulence scales: L_cube 4 pc, 2x2x1 quadrants, one active, F = rho^-1/4, outflow (§4.2.3 Model 2)"
            extra = [("ExternalPressure", 1e-10, "erg/cm^3: 'identical to Section 2.2.2' (thesis §4.2)")] + NSC + turb
            stem = name + ("_quick" if quick else "")
            title = f"{name} (thesis Table 4.1): Delta E_in = {e_in:g} erg every {every:g} yr, {model}"
            epochs = [] if quick else ["Snapshots every 0.1 Myr and at 1.71, 1.83, 2.39 Myr (Figs. 4.4-4.6), from",
                                       f"{CND_OUTPUT_LIST}: start the run in the repository's root."]
            (write_with_thesis_sibling if quick else write)(HERE / "cnd" / f"{stem}.param",
                  [("QUICK (3e4 particles, 0.2 Myr, minutes on 2 cores): " if quick else "") + title],
                  [f"make SETUP={setup}", gen, f"mpirun -np 2 build/{setup}/gcturb paramfiles/cnd/{stem}.param",
                   "3 Myr (Figs. 4.1-4.3). Fixed 100-yr steps: the thesis gives Delta t = N_t Delta t_s but not",
                   "Delta t_s for the CND; 100 yr is the shortest injection interval (ours)."] + epochs,
                  run_entries(ics + ".hdf5", f"output/{stem}", 0.2e6 if quick else 3e6, 100,
                              0.02e6 if quick else 0.1e6, 1e4, extra, output_list=None if quick else CND_OUTPUT_LIST))


if __name__ == "__main__":
    cmz()
    cmz_scan()
    ring()
    cnd()
