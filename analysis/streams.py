#!/usr/bin/env python3
"""Stream and clump finding with DBSCAN (scikit-learn) on the dense gas outside an inner radius
(thesis section 4.4.4: n >= 1e5 cm^-3, eps 0.05 pc, min_samples 10, r > 2 pc), and the
line-of-sight velocity of the streams against position angle in the observed orientation
(Fig. 4.6).

Particles with n = rho/(mu m_p) >= --nmin and 3-D distance from --center > --rmin are
clustered (DBSCAN, eps in pc, min_samples; particles in no cluster are noise, label -1) in the
positions of --space:
  face-on  (default) the projection on the x-y plane, as the thesis found the streams of
           Fig. 4.6 ("first identified in the face-on view");
  sky      the projection on the sky at --inclination/--pa (X, Y), the "orientation-adjusted
           view" where DBSCAN is "less effective": the tilt brings streams together;
  3d       the 3-D positions (streams apart in z stay apart).
In the observer's frame (--inclination, --pa as in analysis.maps: X right, Y up,
Z towards the observer) the position angle of a particle is measured from +Y (north)
counter-clockwise (towards east, on the left), and its line-of-sight velocity is
v_los = -v_Z (positive: receding), in km/s.

Writes STEM.png (the clusters projected on the sky, and v_los against position angle),
STEM.csv (one row per cluster: label, particles, mass in Msun, centroid in pc, mean
cylindrical radius, mean v_los and mean radial velocity (r-hat . v) in km/s), STEM_members.csv
(ParticleID and label of every selected particle) and STEM.json.

    gcturb-streams output/snapshot_200.hdf5 --inclination 70 --pa 20 --space sky
"""

import os
import sys

if not __package__:  # run as a script (python3 analysis/streams.py): find the package beside it
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import common

import numpy as np  # after the package: it names a missing numpy and the fix


def build_parser():
    p = common.new_parser("streams", __doc__)
    p.add_argument("snapshot", help="snapshot file (gas with Density)")
    p.add_argument("--nmin", type=float, default=1e5, metavar="CM3",
                   help="number density threshold in cm^-3 (default 1e5)")
    p.add_argument("--rmin", type=float, default=2.0, metavar="PC",
                   help="keep only particles farther than this from the centre, in pc (default 2)")
    p.add_argument("--eps", type=float, default=0.05, metavar="PC",
                   help="DBSCAN neighbourhood radius in pc (default 0.05)")
    p.add_argument("--min-samples", type=int, default=10,
                   help="DBSCAN: particles within eps for a core point, itself included (default 10)")
    p.add_argument("--space", choices=SPACES, default="face-on",
                   help="positions DBSCAN clusters: face-on projection (default, as the thesis), "
                        "sky projection at --inclination/--pa, or 3d")
    p.add_argument("--inclination", type=float, default=70.0, metavar="DEG",
                   help="inclination of the observed orientation (default 70, the CND: thesis section 4.4.3)")
    p.add_argument("--pa", type=float, default=20.0, metavar="DEG",
                   help="position angle of the observed orientation, as in analysis.maps (default 20, the CND)")
    p.add_argument("--output", "-o", metavar="STEM", help="output stem (default: streams)")
    common.add_center_option(p)
    common.add_type_option(p)
    common.add_unit_options(p)
    return p


SPACES = ("face-on", "sky", "3d")


def clustering_positions(rel_pc, space, rotation):
    """The coordinates DBSCAN sees: (x, y) face-on, the sky's (X, Y) through `rotation`
    (common.observer_rotation), or (x, y, z)."""
    if space == "face-on":
        return rel_pc[:, :2]
    if space == "sky":
        return (rel_pc @ rotation.T)[:, :2]
    return rel_pc


def find_streams(pos_pc, eps_pc, min_samples):
    """DBSCAN labels (-1: noise) of points in pc."""
    from sklearn.cluster import DBSCAN
    if len(pos_pc) == 0:
        return np.zeros(0, dtype=int)
    return DBSCAN(eps=eps_pc, min_samples=min_samples).fit_predict(pos_pc)


def main(argv=None):
    args = build_parser().parse_args(argv)
    if not args.eps > 0 or args.min_samples < 1:
        raise common.AnalysisError("--eps must be positive and --min-samples at least 1")
    types = common.parse_types(args.types)
    png, stem = common.output_paths(args.output, "streams")
    snap = common.load(args.snapshot, args, types, need=("Density",))
    u = snap.units
    n = u.number_density_cm3(snap.fields["Density"])
    rel = snap.pos * u.pc - np.asarray(args.center)
    r = np.linalg.norm(rel, axis=1)
    sel = (n >= args.nmin) & (r > args.rmin)
    rot = common.observer_rotation(args.inclination, args.pa)
    labels = find_streams(clustering_positions(rel[sel], args.space, rot), args.eps, args.min_samples)
    obs = rel[sel] @ rot.T
    vel = snap.vel[sel] * u.km_s
    vobs = vel @ rot.T
    v_los = -vobs[:, 2]
    pa_sky = np.degrees(np.arctan2(-obs[:, 0], obs[:, 1])) % 360.0
    v_rad = np.sum(rel[sel] * vel, axis=1) / np.maximum(r[sel], 1e-300)
    m = snap.mass[sel] * u.msun
    rows = []
    for lab in sorted(set(labels.tolist()) - {-1}):
        k = labels == lab
        c = np.average(rel[sel][k], axis=0, weights=m[k])
        rows.append({"label": lab, "particles": int(k.sum()), "mass_msun": float(m[k].sum()),
                     "x_pc": c[0], "y_pc": c[1], "z_pc": c[2],
                     "mean_R_pc": float(np.average(np.hypot(rel[sel][k, 0], rel[sel][k, 1]), weights=m[k])),
                     "mean_v_los_km_s": float(np.average(v_los[k], weights=m[k])),
                     "mean_v_rad_km_s": float(np.average(v_rad[k], weights=m[k]))})
    keys = ["label", "particles", "mass_msun", "x_pc", "y_pc", "z_pc", "mean_R_pc", "mean_v_los_km_s", "mean_v_rad_km_s"]
    common.write_csv(stem + ".csv", [[row[k] for row in rows] for k in keys], keys,
                     "DBSCAN clusters (%s positions) of gas with n >= %g cm^-3 at r > %g pc (eps %g pc, min_samples %d)"
                     % (args.space, args.nmin, args.rmin, args.eps, args.min_samples))
    ids = snap.fields.get("ParticleIDs", np.arange(len(snap.mass)))[sel]
    common.write_csv(stem + "_members.csv", [ids, labels, pa_sky, v_los], ["ParticleID", "label", "pa_deg", "v_los_km_s"],
                     "every selected particle: its cluster (-1: noise), sky position angle and v_los",
                     fmt=["%d", "%d", "%.6g", "%.6g"])
    common.write_json(stem + ".json", {"snapshot": args.snapshot, "time_myr": snap.time * u.myr,
                                       "selected": int(sel.sum()), "clusters": len(rows),
                                       "noise": int(np.sum(labels == -1)), "rows": rows,
                                       "options": {"space": args.space, "nmin_cm3": args.nmin, "rmin_pc": args.rmin, "eps_pc": args.eps,
                                                   "min_samples": args.min_samples, "inclination_deg": args.inclination,
                                                   "pa_deg": args.pa, "center_pc": list(args.center)},
                                       "units": u.as_dict()})
    plot(rel[sel], obs, labels, pa_sky, v_los, args, png)
    print("%s: %d particles selected, %d cluster(s); wrote %s, %s.csv, %s_members.csv, %s.json"
          % (args.snapshot, int(sel.sum()), len(rows), png, stem, stem, stem))
    return 0


def plot(rel, obs, labels, pa_sky, v_los, args, png):
    """Fig. 4.6: the clusters face-on, in the observed orientation, and v_los against
    position angle."""
    plt = common.pyplot()
    fig, (a0, a1, a2) = plt.subplots(1, 3, figsize=(14, 4.4))
    noise = labels == -1
    a0.scatter(rel[noise, 0], rel[noise, 1], s=1, c="0.7", label="noise")
    a1.scatter(obs[noise, 0], obs[noise, 1], s=1, c="0.7")
    a2.scatter(pa_sky[noise], v_los[noise], s=1, c="0.7")
    for lab in sorted(set(labels.tolist()) - {-1}):
        k = labels == lab
        a0.scatter(rel[k, 0], rel[k, 1], s=2, label="stream %d" % lab)
        a1.scatter(obs[k, 0], obs[k, 1], s=2)
        a2.scatter(pa_sky[k], v_los[k], s=2)
    a0.set_xlabel("x [pc]")
    a0.set_ylabel("y [pc]")
    a0.set_title("face-on (clustered in %s positions)" % args.space, fontsize=9)
    a1.set_xlabel("X [pc]")
    a1.set_ylabel("Y [pc]")
    a1.set_title("i = %g°, PA = %g°" % (args.inclination, args.pa), fontsize=9)
    for a in (a0, a1):
        a.set_aspect("equal", adjustable="datalim")
    if len(labels) and len(set(labels.tolist())) < 12:
        a0.legend(fontsize=7, markerscale=4)
    a2.set_xlabel("position angle [deg]")
    a2.set_ylabel(r"$v_{\rm los}$ [km s$^{-1}$]")
    a2.set_xlim(0, 360)
    common.save_figure(fig, png)


if __name__ == "__main__":
    sys.exit(common.run_command(main))
