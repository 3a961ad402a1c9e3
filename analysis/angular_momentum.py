#!/usr/bin/env python3
"""Total specific angular momentum over time and the mass distribution in specific angular
momentum (thesis Figs. 2.6-2.7), in km s^-1 pc.

Per particle j = (r - centre) x (v - v_centre), in the inertial frame by default (--frame):
velocities of a rotating frame (FRAME=rotating snapshots: Gadget's velocities are the bar
frame's) get Omega z x r added back, so j_z(inertial) = j_z(rotating) + Omega R^2 (docs/physics.md,
"Frame of the angular momentum", gives both on the CMZ ICs). --frame rotating measures in the
frame rotating at Omega (the snapshot's frame, or --frame-omega; for an inertial snapshot
/Parameters/OmegaBar, the bar's). The table gives both frames' l_sum and j_mean_z. For each
snapshot the table gives
  l_sum    = sum over particles of j_z (the thesis's "total specific angular momentum", which
             for ~1e6 particles is ~1e10 km/s pc),
  j_mean_z = sum(m j_z)/sum(m), the mass-weighted mean specific angular momentum, and
  j_mean   = |sum(m j)|/sum(m), the magnitude of the mean vector;
and the mass fraction of the particles per bin of j_z (or |j| with --component magnitude),
bins of --bin-width km pc/s (Fig. 2.7: 20).

Writes STEM.png (l against time, and the distributions), STEM.csv (one row per snapshot),
STEM_dist.csv (bin lower edges and the mass fraction per bin of every snapshot), STEM.json.

    python3 -m analysis.angular_momentum output/snapshot_*.hdf5 --quantity sum
"""

import os
import sys

if not __package__:  # run as a script (python3 analysis/angular_momentum.py): find the package beside it
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import common

import numpy as np  # after the package: it names a missing numpy and the fix


def build_parser():
    p = common.new_parser("angular_momentum", __doc__)
    p.add_argument("snapshots", nargs="+", help="snapshot file(s), in time order")
    p.add_argument("--bin-width", type=float, default=20.0, metavar="KM_PC_S",
                   help="bin width of the distribution in km/s pc (default 20, as Fig. 2.7)")
    p.add_argument("--component", choices=("z", "magnitude"), default="z",
                   help="distribution of j_z (default) or of |j|")
    p.add_argument("--quantity", choices=("sum", "mean"), default="sum",
                   help="what the time panel plots: l_sum (default, as Fig. 2.6) or j_mean_z")
    p.add_argument("--center-velocity", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("VX", "VY", "VZ"),
                   help="velocity of the centre in km/s (default 0 0 0)")
    p.add_argument("--frame", choices=("inertial", "rotating"), default="inertial",
                   help="frame of j for the plot, the distribution and the j_mean columns: inertial (default, "
                        "the thesis's) or rotating with the bar")
    p.add_argument("--output", "-o", metavar="STEM", help="output stem (default: angular_momentum)")
    common.add_center_option(p)
    common.add_frame_omega_option(p)
    common.add_type_option(p)
    common.add_unit_options(p)
    return p


def specific_angular_momentum(snap, center_pc, center_kms, frame_omega_km_s_kpc=0.0):
    """j per particle in km/s pc, (N, 3), in the inertial frame: a rotating frame's velocities
    (FRAME=rotating snapshots) get Omega z x r added back."""
    u = snap.units
    r = snap.pos * u.pc - np.asarray(center_pc)
    v = snap.vel * u.km_s - np.asarray(center_kms)
    omega = frame_omega_km_s_kpc / 1000.0  # km/s/pc
    v = v + omega * np.stack([-r[:, 1], r[:, 0], np.zeros(len(r))], axis=1)
    return np.cross(r, v)


def rotating_frame_omega(snap, args):
    """Omega (km/s/kpc) of the rotating frame of --frame rotating: the snapshot's own frame,
    else the bar's pattern speed /Parameters/OmegaBar, else 0."""
    omega = common.frame_omega_of(snap, args)
    if omega == 0.0 and getattr(args, "frame_omega", None) is None:
        omega = float((snap.header.get("Parameters", {}) or {}).get("OmegaBar", 0.0))
    return omega


def main(argv=None):
    args = build_parser().parse_args(argv)
    if not args.bin_width > 0:
        raise common.AnalysisError("--bin-width must be positive")
    types = common.parse_types(args.types)
    png, stem = common.output_paths(args.output, "angular_momentum")
    rows, dists = [], []
    for path in args.snapshots:
        snap = common.load(path, args, types)
        j_in = specific_angular_momentum(snap, args.center, args.center_velocity, common.frame_omega_of(snap, args))
        omega_rot = rotating_frame_omega(snap, args)
        # the rotating frame's j: v - Omega z x r, so j_z less Omega R^2 (km/s/kpc -> km/s/pc)
        j_rot = specific_angular_momentum(snap, args.center, args.center_velocity,
                                          common.frame_omega_of(snap, args) - omega_rot)
        j = j_in if args.frame == "inertial" else j_rot
        m = snap.mass
        rows.append({"snapshot": path, "time_myr": snap.time * snap.units.myr, "particles": len(m),
                     "frame": args.frame,
                     "l_sum_km_s_pc": float(j[:, 2].sum()),
                     "j_mean_z_km_s_pc": float(np.sum(m * j[:, 2]) / m.sum()),
                     "j_mean_km_s_pc": float(np.linalg.norm((m[:, None] * j).sum(axis=0)) / m.sum()),
                     "l_sum_inertial_km_s_pc": float(j_in[:, 2].sum()),
                     "j_mean_z_inertial_km_s_pc": float(np.sum(m * j_in[:, 2]) / m.sum()),
                     "l_sum_rotating_km_s_pc": float(j_rot[:, 2].sum()),
                     "j_mean_z_rotating_km_s_pc": float(np.sum(m * j_rot[:, 2]) / m.sum()),
                     "rotating_frame_omega_km_s_kpc": omega_rot,
                     "units": snap.units.as_dict()})
        dists.append((j[:, 2] if args.component == "z" else np.linalg.norm(j, axis=1), m))
    lo = min(np.floor(x.min() / args.bin_width) for x, _ in dists) * args.bin_width
    hi = max(np.floor(x.max() / args.bin_width) + 1 for x, _ in dists) * args.bin_width
    nbins = int(round((hi - lo) / args.bin_width))
    if nbins > 10_000_000:
        raise common.AnalysisError("--bin-width %g gives %d bins; choose a larger one" % (args.bin_width, nbins))
    edges = lo + args.bin_width * np.arange(nbins + 1)
    fractions = [np.histogram(x, bins=edges, weights=m)[0] / m.sum() for x, m in dists]
    keys = ["time_myr", "particles", "l_sum_km_s_pc", "j_mean_z_km_s_pc", "j_mean_km_s_pc",
            "l_sum_inertial_km_s_pc", "j_mean_z_inertial_km_s_pc", "l_sum_rotating_km_s_pc",
            "j_mean_z_rotating_km_s_pc", "rotating_frame_omega_km_s_kpc"]
    common.write_csv(stem + ".csv", [[r[k] for r in rows] for k in keys], keys,
                     "specific angular momentum in km/s pc about the centre %s pc (first three columns: "
                     "%s frame)\nsnapshots: %s" % (list(args.center), args.frame, " ".join(args.snapshots)))
    common.write_csv(stem + "_dist.csv", [edges[:-1]] + fractions,
                     ["j_%s_lower_km_s_pc" % args.component] + ["mass_fraction_%d" % k for k in range(len(rows))],
                     "mass fraction per bin of %g km/s pc; column k+1 is snapshot k of the .csv" % args.bin_width)
    common.write_json(stem + ".json", {"rows": rows, "bin_width_km_s_pc": args.bin_width,
                                       "component": args.component, "frame": args.frame,
                                       "center_pc": list(args.center),
                                       "center_velocity_km_s": list(args.center_velocity)})
    plot(rows, edges, fractions, args, png)
    print("wrote %s, %s.csv, %s_dist.csv, %s.json" % (png, stem, stem, stem))
    return 0


def plot(rows, edges, fractions, args, png):
    plt = common.pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
    key = "l_sum_km_s_pc" if args.quantity == "sum" else "j_mean_z_km_s_pc"
    a1.plot([r["time_myr"] for r in rows], [r[key] for r in rows], "o-")
    a1.set_xlabel("t [Myr]")
    a1.set_ylabel(r"$l$ [km s$^{-1}$ pc]" if args.quantity == "sum" else r"$\langle j_z\rangle$ [km s$^{-1}$ pc]")
    centres = 0.5 * (edges[1:] + edges[:-1])
    for r, f in zip(rows, fractions):
        a2.plot(centres, f, drawstyle="steps-mid", label="t = %.3g Myr" % r["time_myr"])
    a2.set_xlabel(r"$j_%s$ [km s$^{-1}$ pc]" % ("z" if args.component == "z" else "{|j|}"))
    a2.set_ylabel("mass fraction per %g km s$^{-1}$ pc" % args.bin_width)
    a2.legend(fontsize=7)
    common.save_figure(fig, png)


if __name__ == "__main__":
    sys.exit(common.run_command(main))
