#!/usr/bin/env python3
"""Turbulent viscosity nu_turb by both methods of the thesis (eq. 2.12, eqs. 3.1-3.2, Table
3.2), in cm^2/s, at cylindrical radii R about --center, over a time window of a snapshot series.

Method 2 (accretion rate, thesis eqs. 2.12 and 3.2):   nu = Mdot / (3 pi Sigma),
  Mdot: the straight-line fit of M(<R_mdot, t) over --window (analysis.profiles' fit; R_mdot
        is --mdot-radius, by default R: the thesis takes M(<600 pc) with Sigma at 500 pc),
  Sigma: the surface density in the annulus [R - dR/2, R + dR/2], averaged over the window.

Method 1 (alpha viscosity, thesis eq. 3.1):   nu = alpha c_s H, with H in three ways:
  H_cs     = c_s / Omega, Omega = |<v_phi / R>| (mass-weighted over the annulus) from the gas's
             rotation curve, plus the angular speed of the frame the velocities are in
             (FRAME=rotating: /Parameters/OmegaBar), or --omega;
  H_rms    = the mass-weighted RMS height sqrt(<(z - z_c)^2>) of the annulus's gas (the
             measured thickness; sigma for a Gaussian layer);
  H_half   = the half-mass height: half the annulus's mass lies at |z - z_c| < H_half.
  c_s: from the gas's U block, sqrt(<c_s^2>) mass-weighted over the annulus, or --cs. With
  EOS=isothermal (Gadget-2's ISOTHERM_EQS convention, docs/formats.md) U holds c_s^2 itself;
  with EOS=adiabatic U is the specific energy u and c_s^2 = gamma (gamma - 1) u. The EOS is
  read from the snapshot's /Code/BuildFlags; files without it (format 1/2) are taken as
  isothermal (the thesis's runs) unless --eos says otherwise.
The scales the thesis compares nu with: nu_min = R^2 / t_H (thesis §2.7: the viscous time
R^2/nu shorter than the Hubble time t_H = 14 Gyr, --t-hubble; 8e23 cm^2/s at R = 200 pc) at
every R, with nu/nu_min for each method, and Lynden-Bell & Pringle's galactic estimate
nu = c a / (3 f) (thesis eq. 3.3: c = 8 km/s, a = 10 pc, f = 0.1 give 8e25 cm^2/s; --lbp).
Every method-1 quantity is averaged over the snapshots in the window that have gas in the
annulus (c_s, Omega and H are undefined without; the table's snapshots_without_gas counts
those skipped, and it is an error if none has gas there); Sigma over all of them.

Writes STEM.png (M(<R_mdot) with the fit, Sigma and the heights against time), STEM.csv (one
row per radius: the quantities of Table 3.2 and the nu of each method), STEM_series.csv (per
snapshot and radius: M(<R_mdot), Sigma, c_s, Omega, H_rms, H_half) and STEM.json.

    python3 -m analysis.viscosity output/snapshot_*.hdf5 --radius 30 --window 150 250
    python3 -m analysis.viscosity output/snapshot_*.hdf5 --radius 500 --mdot-radius 600 --window 150 200
"""

import os
import sys

if not __package__:  # run as a script (python3 analysis/viscosity.py): find the package beside it
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import common, profiles

import numpy as np  # after the package: it names a missing numpy and the fix

KPC_PER_PC = 1e-3


def build_parser():
    p = common.new_parser("viscosity", __doc__)
    p.add_argument("snapshots", nargs="+", help="snapshot files of the series (any order: sorted by time)")
    p.add_argument("--radius", type=float, nargs="+", required=True, metavar="PC",
                   help="radii R in pc at which Sigma, c_s, Omega and H are measured")
    p.add_argument("--mdot-radius", type=float, nargs="+", metavar="PC",
                   help="radius of M(<R) whose slope is Mdot: one value for all --radius, or one per "
                        "--radius (default: R itself)")
    p.add_argument("--annulus", type=float, metavar="DR_PC",
                   help="full radial width dR in pc of the annulus about each R (default: R/10)")
    p.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"),
                   help="time window in Myr of the Mdot fit and the averages (default: all snapshots)")
    p.add_argument("--alpha", type=float, default=1.0,
                   help="alpha of nu = alpha c_s H (default 1, as the thesis)")
    p.add_argument("--cs", type=float, metavar="KM_S",
                   help="sound speed in km/s (default: from the gas's U, see --eos)")
    p.add_argument("--eos", choices=("isothermal", "adiabatic"),
                   help="how U gives c_s: isothermal U = c_s^2, adiabatic c_s^2 = gamma (gamma-1) u "
                        "(default: EOS of /Code/BuildFlags, else isothermal)")
    p.add_argument("--gamma", type=float, default=5.0 / 3.0,
                   help="adiabatic index for --eos adiabatic (default 5/3)")
    p.add_argument("--omega", type=float, metavar="KM_S_KPC",
                   help="angular velocity Omega in km/s/kpc for H = c_s/Omega (default: measured "
                        "from the gas's rotation)")
    common.add_frame_omega_option(p)
    p.add_argument("--spherical", action="store_true",
                   help="Mdot from M(<r) within spheres (default: cylinders about the z axis, as "
                        "analysis.profiles)")
    p.add_argument("--t-hubble", type=float, default=14.0, metavar="GYR",
                   help="Hubble time of nu_min = R^2/t_H in Gyr (default 14, thesis section 2.7)")
    p.add_argument("--lbp", type=float, nargs=3, default=(8.0, 10.0, 0.1), metavar=("C_KM_S", "A_PC", "F"),
                   help="velocity dispersion, cloud size and filling fraction of eq. 3.3's nu = c a/(3 f) "
                        "(default 8 10 0.1, Lynden-Bell & Pringle's)")
    p.add_argument("--output", "-o", metavar="STEM", help="output stem (default: viscosity)")
    common.add_center_option(p)
    common.add_type_option(p)
    common.add_unit_options(p)
    return p


def nu_min_cm2_s(radius_pc, t_hubble_gyr=14.0):
    """The smallest viscosity that acts within a Hubble time on a disk of radius R:
    nu_min = R^2 / t_H (thesis §2.7, after Sormani et al. 2018), in cm^2/s."""
    return (radius_pc * common.PARSEC_CM) ** 2 / (t_hubble_gyr * 1e9 * common.YEAR_S)


def nu_lynden_bell_pringle_cm2_s(c_km_s, a_pc, filling_fraction):
    """nu = c a / (3 f) (thesis eq. 3.3, Lynden-Bell & Pringle 1974) in cm^2/s: velocity
    dispersion c, cloud size a, filling fraction f."""
    return c_km_s * common.KM_CM * a_pc * common.PARSEC_CM / (3.0 * filling_fraction)


def sound_speed_sq(snap, eos, gamma):
    """c_s^2 per particle in (km/s)^2 from the U block (see the module doc)."""
    u = snap.require("InternalEnergy") * snap.units.km_s ** 2
    return u if eos == "isothermal" else gamma * (gamma - 1.0) * u


def eos_of(snap, args, notes):
    if args.eos:
        return args.eos
    flag = common.build_flag(snap.header, "EOS")
    if flag in ("isothermal", "adiabatic"):
        return flag
    if "eos" not in notes:   # once per run, not once per snapshot
        notes.add("eos")
        print("note: %s does not say its EOS; taking U as c_s^2 (isothermal; --eos to change)" % snap.path,
              file=sys.stderr)
    return "isothermal"


def measure(snap, args, radii_pc, mdot_radii_pc, widths_pc, notes):
    """Per radius: M(<R_mdot), Sigma(R), c_s, Omega, H_rms, H_half of one snapshot."""
    u = snap.units
    r_cyl, r_enc = profiles.radii(snap, args.center, args.spherical)
    rel = snap.pos * u.pc - np.asarray(args.center)
    vel = snap.vel * u.km_s
    m = snap.mass * u.msun
    cs2 = None if args.cs is not None else sound_speed_sq(snap, eos_of(snap, args, notes), args.gamma)
    frame = common.frame_omega_of(snap, args)
    rows = []
    for R, R_mdot, dR in zip(radii_pc, mdot_radii_pc, widths_pc):
        k = np.abs(r_cyl - R) <= 0.5 * dR
        mk = m[k]
        area = 2.0 * np.pi * R * dR                                   # pi [(R + dR/2)^2 - (R - dR/2)^2]
        row = {"M_enc_msun": profiles.enclosed_mass(r_enc, m, R_mdot), "sigma_msun_pc2": float(mk.sum() / area),
               "particles_in_annulus": int(k.sum())}
        if not k.any():
            row.update(c_s_km_s=float("nan"), omega_km_s_kpc=float("nan"), H_rms_pc=float("nan"),
                       H_half_pc=float("nan"))
        else:
            v_phi = (rel[k, 0] * vel[k, 1] - rel[k, 1] * vel[k, 0]) / r_cyl[k]
            omega = np.sum(mk * v_phi / r_cyl[k]) / mk.sum() / KPC_PER_PC + frame   # km/s/kpc
            row["c_s_km_s"] = args.cs if cs2 is None else float(np.sqrt(np.sum(mk * cs2[k]) / mk.sum()))
            row["omega_km_s_kpc"] = float(omega)
            row["H_rms_pc"], row["H_half_pc"] = common.vertical_thickness(rel[k, 2], mk)
        rows.append(row)
    return rows


def nu_cm2_s(alpha, cs_km_s, h_pc):
    return alpha * cs_km_s * common.KM_CM * h_pc * common.PARSEC_CM     # thesis eq. 3.1


def nu_from_mdot(mdot_msun_yr, sigma_msun_pc2):
    mdot = mdot_msun_yr * common.SOLAR_MASS_G / common.YEAR_S                # g/s
    sigma = sigma_msun_pc2 * common.SOLAR_MASS_G / common.PARSEC_CM ** 2      # g/cm^2
    return mdot / (3.0 * np.pi * sigma) if sigma > 0 else float("nan")   # thesis eqs. 2.12, 3.2


def per_radius(values, radii, what):
    if values is None:
        return list(radii)
    if len(values) == 1:
        return list(values) * len(radii)
    if len(values) != len(radii):
        raise common.AnalysisError("%s: give one value or one per --radius (%d)" % (what, len(radii)))
    return list(values)


def main(argv=None):
    args = build_parser().parse_args(argv)
    radii = args.radius
    if min(radii) <= 0:
        raise common.AnalysisError("--radius values must be positive")
    mdot_radii = per_radius(args.mdot_radius, radii, "--mdot-radius")
    if min(mdot_radii) <= 0:
        raise common.AnalysisError("--mdot-radius values must be positive")
    widths = [args.annulus if args.annulus else 0.1 * R for R in radii]
    if not min(widths) > 0 or any(w > 2 * R for w, R in zip(widths, radii)):
        raise common.AnalysisError("--annulus must be positive and at most 2 R")
    for name in ("cs", "omega", "alpha"):
        v = getattr(args, name)
        if v is not None and not v > 0:
            raise common.AnalysisError("--%s must be positive" % name)
    if not args.gamma > 1:
        raise common.AnalysisError("--gamma must exceed 1")
    if not args.t_hubble > 0 or not min(args.lbp) > 0:
        raise common.AnalysisError("--t-hubble and the --lbp values must be positive")
    nu_lbp = nu_lynden_bell_pringle_cm2_s(*args.lbp)
    types = common.parse_types(args.types)
    png, stem = common.output_paths(args.output, "viscosity")
    snaps, notes = [], set()
    for path in args.snapshots:
        s = common.load(path, args, types)
        snaps.append((s.time * s.units.myr, path, measure(s, args, radii, mdot_radii, widths, notes)))
    snaps.sort(key=lambda x: x[0])
    t = np.array([x[0] for x in snaps])
    meas = [x[2] for x in snaps]
    get = lambda key: np.array([[row[key] for row in rows] for rows in meas])   # [snapshot, radius]
    menc = get("M_enc_msun")
    sel, fits = profiles.mdot_fits(t, menc, mdot_radii, args.window)
    if not sel.any():
        raise common.AnalysisError("no snapshot in --window %g %g (times %g..%g Myr)"
                                   % (args.window[0], args.window[1], t.min(), t.max()))
    if sel.sum() < 2:
        print("note: one snapshot in the window: no Mdot fit, method 2 gives nan", file=sys.stderr)
    table = []
    has_gas = get("particles_in_annulus") > 0
    for j, R in enumerate(radii):
        # c_s, Omega and H are undefined in a snapshot without gas in the annulus: such
        # snapshots are left out of their averages (Sigma = 0 there is a measurement and stays).
        gas_sel = sel & has_gas[:, j]
        skipped = int(sel.sum() - gas_sel.sum())
        if not gas_sel.any():
            raise common.AnalysisError(
                "R = %g pc: none of the %d snapshot(s) in the window has gas in the annulus %g..%g pc: "
                "c_s, Omega and H are undefined (choose another --radius or a wider --annulus)"
                % (R, int(sel.sum()), R - 0.5 * widths[j], R + 0.5 * widths[j]))
        if skipped:
            print("note: R = %g pc: %d of %d snapshot(s) in the window have no gas in the annulus; c_s, Omega "
                  "and H are averaged over the other %d" % (R, skipped, int(sel.sum()), int(gas_sel.sum())),
                  file=sys.stderr)
        avg = {"sigma_msun_pc2": float(np.mean(get("sigma_msun_pc2")[sel, j]))}
        avg.update({key: float(np.mean(get(key)[gas_sel, j])) for key in
                    ("c_s_km_s", "omega_km_s_kpc", "H_rms_pc", "H_half_pc")})
        omega = args.omega if args.omega else abs(avg["omega_km_s_kpc"])
        h_cs = avg["c_s_km_s"] / (omega * KPC_PER_PC) if omega > 0 else float("inf")   # pc
        mdot = fits[j]["mdot_msun_per_yr"]
        table.append({
            "radius_pc": R, "mdot_radius_pc": mdot_radii[j], "annulus_pc": widths[j],
            "mdot_msun_per_yr": mdot, "mdot_error_msun_per_yr": fits[j]["mdot_error_msun_per_yr"],
            "sigma_msun_pc2": avg["sigma_msun_pc2"], "nu_mdot_cm2_s": nu_from_mdot(mdot, avg["sigma_msun_pc2"]),
            "c_s_km_s": avg["c_s_km_s"], "omega_km_s_kpc": omega, "H_cs_over_omega_pc": h_cs,
            "H_rms_pc": avg["H_rms_pc"], "H_half_pc": avg["H_half_pc"],
            "nu_cs_H_omega_cm2_s": nu_cm2_s(args.alpha, avg["c_s_km_s"], h_cs),
            "nu_cs_H_rms_cm2_s": nu_cm2_s(args.alpha, avg["c_s_km_s"], avg["H_rms_pc"]),
            "nu_cs_H_half_cm2_s": nu_cm2_s(args.alpha, avg["c_s_km_s"], avg["H_half_pc"]),
            "snapshots_in_window": int(sel.sum()), "snapshots_without_gas": skipped,
            "nu_min_cm2_s": nu_min_cm2_s(R, args.t_hubble)})
        row = table[-1]
        for key in ("nu_mdot", "nu_cs_H_omega", "nu_cs_H_rms", "nu_cs_H_half"):
            row[key + "_over_nu_min"] = row[key + "_cm2_s"] / row["nu_min_cm2_s"]
    keys = list(table[0].keys())
    window = "%g..%g Myr" % tuple(args.window) if args.window else "all snapshots"
    common.write_csv(stem + ".csv", [[row[k] for row in table] for k in keys], keys,
                     "turbulent viscosity (thesis Table 3.2): nu_mdot = Mdot/(3 pi Sigma) (eq. 2.12); "
                     "nu_cs_H_* = alpha c_s H (eq. 3.1, alpha %g) with H = c_s/Omega, RMS |z|, half-mass |z|\n"
                     "window %s; Mdot from M(<mdot_radius) in %s"
                     % (args.alpha, window, "spheres" if args.spherical else "cylinders"))
    cols, names = [t, sel.astype(float)], ["time_myr", "in_window"]
    for j, R in enumerate(radii):
        for key in ("M_enc_msun", "sigma_msun_pc2", "c_s_km_s", "omega_km_s_kpc", "H_rms_pc", "H_half_pc"):
            cols.append(get(key)[:, j])
            names.append("%s_R%g" % (key, R))
    common.write_csv(stem + "_series.csv", cols, names,
                     "per snapshot; M_enc is M(<mdot_radius); Sigma, c_s, Omega (measured, with the frame's), "
                     "H in the annulus about R")
    common.write_json(stem + ".json", {"table": table, "fits": fits, "window_myr": args.window, "alpha": args.alpha,
                                       "t_hubble_gyr": args.t_hubble, "nu_lbp_cm2_s": nu_lbp,
                                       "lbp_c_km_s_a_pc_f": list(args.lbp),
                                       "snapshots": [x[1] for x in snaps], "time_myr": t,
                                       "center_pc": list(args.center), "spherical": args.spherical})
    plot(t, sel, menc, get, fits, table, png)
    print("wrote %s, %s.csv, %s_series.csv, %s.json" % (png, stem, stem, stem))
    for row in table:
        print("R = %g pc: nu = Mdot/(3 pi Sigma) = %.3g; alpha c_s H = %.3g (c_s/Omega), %.3g (RMS z), "
              "%.3g (half-mass z) cm^2/s" % (row["radius_pc"], row["nu_mdot_cm2_s"], row["nu_cs_H_omega_cm2_s"],
                                             row["nu_cs_H_rms_cm2_s"], row["nu_cs_H_half_cm2_s"]))
        print("  nu_min = R^2/t_H = %.3g cm^2/s (t_H %g Gyr); nu/nu_min = %.3g (Mdot)"
              % (row["nu_min_cm2_s"], args.t_hubble, row["nu_mdot_over_nu_min"]))
    print("eq. 3.3: nu = c a/(3 f) = %.3g cm^2/s (c %g km/s, a %g pc, f %g)" % ((nu_lbp,) + tuple(args.lbp)))
    return 0


def plot(t, sel, menc, get, fits, table, png):
    plt = common.pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    for j, (f, row) in enumerate(zip(fits, table)):
        line, = axes[0].plot(t, menc[:, j], "o", label="R = %g pc: %.3g M$_\\odot$/yr"
                             % (f["radius_pc"], f["mdot_msun_per_yr"]))
        if np.isfinite(f["mdot_msun_per_yr"]):
            axes[0].plot(t[sel], f["mdot_msun_per_yr"] * 1e6 * t[sel] + f["intercept_msun"], "-",
                         color=line.get_color())
        axes[1].plot(t, get("sigma_msun_pc2")[:, j], "o-", label="R = %g pc" % row["radius_pc"])
        l2, = axes[2].plot(t, get("H_rms_pc")[:, j], "o-", label="RMS |z|, R = %g pc" % row["radius_pc"])
        axes[2].plot(t, get("H_half_pc")[:, j], "s--", color=l2.get_color(), label="half-mass |z|")
        axes[2].axhline(row["H_cs_over_omega_pc"], color=l2.get_color(), lw=0.8, ls=":", label=r"$c_s/\Omega$")
    if not sel.all():
        for ax in axes:
            ax.axvspan(t[sel].min(), t[sel].max(), color="0.9", zorder=0)
    axes[0].set_ylabel(r"$M(<R)$ [M$_\odot$]")
    axes[1].set_ylabel(r"$\Sigma(R)$ [M$_\odot$ pc$^{-2}$]")
    axes[2].set_ylabel("H [pc]")
    for ax in axes:
        ax.set_xlabel("t [Myr]")
        ax.legend(fontsize=7)
    common.save_figure(fig, png)


if __name__ == "__main__":
    sys.exit(common.run_command(main))
