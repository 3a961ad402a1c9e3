#!/usr/bin/env python3
"""The disk's vertical structure against the isothermal scale height (thesis Fig. 2.10): z
against cylindrical R of every particle, with H(R) = c_s / Omega(R) drawn at +-H.

Omega(R) in bins of R about --center: from the gas's rotation (mass-weighted <v_phi/R>, plus the
angular speed of the frame the velocities are in: FRAME=rotating snapshots' /Parameters/OmegaBar,
or --frame-omega), or from the potential's rotation curve --rotation-curve (a CSV of R in pc and
v_c in km/s, Omega = v_c/R interpolated), or a constant --omega. c_s: sqrt(<c_s^2>) from the U
block per bin (isothermal builds: U = c_s^2, as analysis.viscosity), or --cs. The measured
thickness per bin is the mass-weighted RMS height and the half-mass height of |z - z_c|
(common.vertical_thickness): the thesis finds it ~10 H ("owing to turbulence").

Writes STEM.png, STEM.csv (per bin: R, particles, Omega, c_s, H = c_s/Omega, RMS and half-mass
heights and their ratio to H) and STEM.json.

    gcturb-scale-height output/cmz_fiducial/snapshot_040.hdf5 --rmax 250
"""

import os
import sys

if not __package__:  # run as a script (python3 analysis/scale_height.py): find the package beside it
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import common, viscosity

import numpy as np  # after the package: it names a missing numpy and the fix


def build_parser():
    p = common.new_parser("scale_height", __doc__)
    p.add_argument("snapshot", help="snapshot file (gas)")
    p.add_argument("--rmin", type=float, default=0.0, metavar="PC", help="inner edge of the bins in pc (default 0)")
    p.add_argument("--rmax", type=float, metavar="PC", help="outer edge of the bins in pc (default: the largest R)")
    p.add_argument("--bins", type=int, default=20, help="number of radial bins (default 20)")
    p.add_argument("--rotation-curve", metavar="CSV",
                   help="the potential's rotation curve: CSV columns R in pc, v_c in km/s (default: the gas's)")
    p.add_argument("--omega", type=float, metavar="KM_S_KPC", help="a constant Omega in km/s/kpc instead")
    p.add_argument("--cs", type=float, metavar="KM_S", help="sound speed in km/s (default: from the gas's U)")
    p.add_argument("--eos", choices=("isothermal", "adiabatic"),
                   help="how U gives c_s, as analysis.viscosity (default: /Code/BuildFlags, else isothermal)")
    p.add_argument("--gamma", type=float, default=5.0 / 3.0, help="adiabatic index for --eos adiabatic (default 5/3)")
    common.add_frame_omega_option(p)
    p.add_argument("--output", "-o", metavar="STEM", help="output stem (default: scale_height)")
    common.add_center_option(p)
    common.add_type_option(p)
    common.add_unit_options(p)
    return p


def omega_of_gas(R, v_phi, m, edges, frame_omega):
    """Mass-weighted <v_phi / R> per bin plus the frame's angular speed, km/s/kpc."""
    out = np.full(len(edges) - 1, np.nan)
    k = np.digitize(R, edges) - 1
    for b in range(len(out)):
        s = (k == b) & (R > 0)
        if s.any():
            out[b] = 1e3 * np.sum(m[s] * v_phi[s] / R[s]) / m[s].sum() + frame_omega
    return out


def omega_of_curve(path, centres):
    """Omega = v_c / R (km/s/kpc) at the bin centres from a rotation-curve CSV (R pc, v_c km/s)."""
    table = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
    if table.shape[1] < 2 or len(table) < 2:
        raise common.AnalysisError("%s: expected two columns (R in pc, v_c in km/s) and two rows or more" % path)
    order = np.argsort(table[:, 0])
    return 1e3 * np.interp(centres, table[order, 0], table[order, 1]) / centres


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.bins < 1:
        raise common.AnalysisError("--bins must be at least 1")
    for name in ("cs", "omega"):
        if getattr(args, name) is not None and not getattr(args, name) > 0:
            raise common.AnalysisError("--%s must be positive" % name)
    types = common.parse_types(args.types)
    png, stem = common.output_paths(args.output, "scale_height")
    snap = common.load(args.snapshot, args, types)
    u = snap.units
    rel = snap.pos * u.pc - np.asarray(args.center)
    vel = snap.vel * u.km_s
    m = snap.mass * u.msun
    R = np.hypot(rel[:, 0], rel[:, 1])
    v_phi = (rel[:, 0] * vel[:, 1] - rel[:, 1] * vel[:, 0]) / np.maximum(R, 1e-300)
    z_c = float(np.sum(m * rel[:, 2]) / m.sum())
    z = rel[:, 2] - z_c
    rmax = args.rmax if args.rmax else float(R.max()) * (1 + 1e-9)
    if not rmax > args.rmin >= 0:
        raise common.AnalysisError("--rmax must exceed --rmin >= 0")
    edges = np.linspace(args.rmin, rmax, args.bins + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    if args.omega:
        omega = np.full(args.bins, args.omega)
    elif args.rotation_curve:
        omega = omega_of_curve(args.rotation_curve, centres)
    else:
        omega = omega_of_gas(R, v_phi, m, edges, common.frame_omega_of(snap, args))
    cs2 = None if args.cs else viscosity.sound_speed_sq(snap, viscosity.eos_of(snap, args, set()), args.gamma)
    rows = []
    k = np.digitize(R, edges) - 1
    for b in range(args.bins):
        s = k == b
        cs = args.cs if cs2 is None else (float(np.sqrt(np.sum(m[s] * cs2[s]) / m[s].sum())) if s.any() else np.nan)
        H = cs / (abs(omega[b]) * 1e-3) if abs(omega[b]) > 0 else np.inf     # pc: c_s / Omega
        rms, half = common.vertical_thickness(z[s], m[s])
        rows.append({"R_pc": centres[b], "particles": int(s.sum()), "omega_km_s_kpc": float(omega[b]),
                     "c_s_km_s": cs, "H_pc": H, "z_rms_pc": rms, "z_half_pc": half,
                     "z_rms_over_H": rms / H, "z_half_over_H": half / H})
    keys = list(rows[0].keys())
    common.write_csv(stem + ".csv", [[r[key] for r in rows] for key in keys], keys,
                     "H = c_s/Omega (thesis Fig. 2.10) and the measured heights of |z - z_c| (z_c = %.6g pc) per "
                     "bin of R; Omega from %s" % (z_c, "--omega" if args.omega else args.rotation_curve or "the gas"))
    common.write_json(stem + ".json", {"snapshot": args.snapshot, "time_myr": snap.time * u.myr, "z_center_pc": z_c,
                                       "rows": rows, "units": u.as_dict()})
    plot(R, z, rows, edges, snap.time * u.myr, png)
    print("wrote %s, %s.csv, %s.json" % (png, stem, stem))
    return 0


def plot(R, z, rows, edges, t_myr, png):
    plt = common.pyplot()
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.scatter(R, z, s=0.2, c="k", alpha=0.4, rasterized=True)
    H = np.array([r["H_pc"] for r in rows])
    ax.stairs(H, edges, color="r", label=r"$\pm H = c_s/\Omega$")
    ax.stairs(-H, edges, color="r")
    ax.set_xlabel("R [pc]")
    ax.set_ylabel("z [pc]")
    ax.set_title("t = %.4g Myr" % t_myr, fontsize=9)
    ax.legend(fontsize=8)
    common.save_figure(fig, png)


if __name__ == "__main__":
    sys.exit(common.run_command(main))
