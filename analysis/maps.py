#!/usr/bin/env python3
"""Column-density maps (thesis Figs. 2.2-2.5, 3.1-3.2, 4.1-4.3, 4.5).

The gas is projected with its SPH kernel (Gadget-2's cubic spline with support h, integrated
along the line of sight: analysis.kernel), not binned; the column density is the number
column N = Sigma / (mu m_p) in cm^-3 pc, the thesis's unit. Each inclination given makes one
panel; the position angle turns the image (see --pa). An optional Gaussian beam (FWHM in pc)
smooths the map as in Fig. 4.5. With --clumps the apparent clumps of each panel (Fig. 4.5,
thesis §4.4.3: local maxima and their half-maximum regions, analysis.clumps) are found, circled
and listed with their sizes in STEM_iINC_clumps.csv and STEM.json.

Writes STEM.png, one STEM_iINC.csv per panel (the map, rows from bottom to top, columns from
left to right, in cm^-3 pc) and STEM.json (extent in pc, pixel size, units, per-panel
minimum, maximum and the projected mass in Msun).

    python3 -m analysis.maps output/snapshot_010.hdf5 --width 40 --inclination 0 90
    python3 -m analysis.maps snap.hdf5 --inclination 70 --pa 20 --beam 0.15 --width 10
    gcturb-maps output/LTS-t5-50/snapshot_020.hdf5 --inclination 70 --pa 20 --beam 0.15 --width 11 --scale linear --clumps
"""

import os
import sys

if not __package__:  # run as a script (python3 analysis/maps.py): find the package beside it
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import clumps, common, kernel

import numpy as np  # after the package: it names a missing numpy and the fix


def build_parser():
    p = common.new_parser("maps", __doc__)
    p.add_argument("snapshots", nargs="+", help="snapshot file(s) (HDF5 or format 1/2; a multi-file set by its base)")
    p.add_argument("--inclination", type=float, nargs="+", default=[0.0, 90.0], metavar="DEG",
                   help="inclination(s) in degrees, one panel each: 0 face-on (seen from +z), "
                        "90 edge-on (+z up); default 0 90")
    p.add_argument("--pa", type=float, default=270.0, metavar="DEG",
                   help="position angle of the line of nodes (the disk's x axis, the projected major "
                        "axis) counter-clockwise from the image's +y axis (north up, east left); "
                        "default 270 keeps the disk's x axis pointing right (CND: 20)")
    p.add_argument("--width", type=float, metavar="PC",
                   help="side of the (square) map in pc (default: twice the radius holding 99%% of the mass)")
    p.add_argument("--npix", type=int, default=400, help="pixels per side (default 400)")
    p.add_argument("--depth", type=float, metavar="PC",
                   help="keep only particles within DEPTH/2 of the centre along the line of sight (default: all)")
    p.add_argument("--scale", choices=("log", "linear"), default="log", help="colour scale (default log)")
    p.add_argument("--vmin", type=float, metavar="N", help="lower end of the colour scale in cm^-3 pc")
    p.add_argument("--vmax", type=float, metavar="N", help="upper end of the colour scale in cm^-3 pc")
    p.add_argument("--beam", type=float, metavar="FWHM_PC",
                   help="convolve with a Gaussian beam of this FWHM in pc (Fig. 4.5: 0.15)")
    p.add_argument("--clumps", action="store_true",
                   help="find the clumps of each panel (Fig. 4.5; analysis.clumps) and list their sizes")
    p.add_argument("--clump-contrast", type=float, default=2.0, metavar="X",
                   help="a clump's peak is at least X times the median non-empty pixel (default 2)")
    p.add_argument("--clump-rmin", type=float, default=0.0, metavar="PC",
                   help="leave out clumps peaking within this distance of the centre on the sky (default 0)")
    p.add_argument("--cmap", default="inferno", help="matplotlib colour map (default inferno)")
    p.add_argument("--output", "-o", metavar="STEM",
                   help="output stem (default: the snapshot's name + _map, in the current directory)")
    common.add_center_option(p)
    common.add_type_option(p)
    common.add_unit_options(p)
    return p


def column_density_map(snap, center_pc, inclination, pa, width_pc, npix, depth_pc=None, beam_pc=None):
    """(N map in cm^-3 pc, extent in pc) of one view."""
    u = snap.units
    h = snap.require("SmoothingLength")
    rot = common.observer_rotation(inclination, pa)
    rel = snap.pos - np.asarray(center_pc) / u.pc
    obs = rel @ rot.T
    half = 0.5 * width_pc / u.pc
    sel = slice(None)
    if depth_pc is not None:
        sel = np.abs(obs[:, 2]) <= 0.5 * depth_pc / u.pc
    sigma = kernel.project(obs[sel, 0], obs[sel, 1], h[sel], snap.mass[sel], (-half, half, -half, half), (npix, npix))
    n_col = u.column_density_cm3_pc(sigma)
    if beam_pc:
        from scipy.ndimage import gaussian_filter
        pix_pc = width_pc / npix
        n_col = gaussian_filter(n_col, beam_pc / (2.0 * np.sqrt(2.0 * np.log(2.0))) / pix_pc, mode="constant")
    return n_col, (-0.5 * width_pc, 0.5 * width_pc, -0.5 * width_pc, 0.5 * width_pc)


def default_width(snap, center_pc):
    r = np.linalg.norm(snap.pos * snap.units.pc - np.asarray(center_pc), axis=1)
    r99 = common.weighted_quantile(r, snap.mass, 0.99)
    return 2.0 * r99 if r99 > 0 else 1.0


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.npix < 2 or args.npix > 8192:
        raise common.AnalysisError("--npix %d: between 2 and 8192" % args.npix)
    if args.width is not None and not args.width > 0:
        raise common.AnalysisError("--width must be positive")
    if args.beam is not None and not args.beam > 0:
        raise common.AnalysisError("--beam must be positive")
    types = common.parse_types(args.types)
    for path in args.snapshots:
        snap = common.load(path, args, types, need=("SmoothingLength",))
        base = os.path.basename(path).replace(".hdf5", "")
        stem_default = base + "_map"
        if args.output and len(args.snapshots) > 1:
            png, stem = common.output_paths(args.output + "_" + base, stem_default)
        else:
            png, stem = common.output_paths(args.output, stem_default)
        width = args.width or default_width(snap, args.center)
        panels, meta = [], []
        for inc in args.inclination:
            n_col, extent = column_density_map(snap, args.center, inc, args.pa, width, args.npix, args.depth, args.beam)
            table = "%s_i%g.csv" % (stem, inc)
            np.savetxt(table, n_col, delimiter=",", fmt="%.6g",
                       header="column density N in cm^-3 pc; inclination %g deg, PA %g deg; extent %s pc; "
                              "row 0 is the bottom" % (inc, args.pa, list(extent)))
            pix_area_pc2 = (width / args.npix) ** 2
            mass_msun = float(n_col.sum() * pix_area_pc2 * common.PARSEC_CM ** 3 * snap.units.mu
                              * common.PROTON_MASS_G / common.SOLAR_MASS_G)
            found = clumps.find_clumps(n_col, extent, args.clump_contrast, args.beam, args.clump_rmin) \
                if args.clumps else []
            panels.append((inc, n_col, extent, found))
            meta.append({"inclination_deg": inc, "table": os.path.basename(table),
                         "min_cm3_pc": float(n_col.min()), "max_cm3_pc": float(n_col.max()),
                         "mass_in_map_msun": mass_msun})
            if args.clumps:
                keys = ["x_pc", "y_pc", "peak_cm3_pc", "size_pc", "area_pc2", "pixels"]
                common.write_csv("%s_i%g_clumps.csv" % (stem, inc), [[c[k] for c in found] for k in keys], keys,
                                 "clumps (analysis.clumps): peaks >= %g x the median pixel, size = diameter of the "
                                 "half-maximum region's area; inclination %g, PA %g, beam %s pc"
                                 % (args.clump_contrast, inc, args.pa, args.beam))
                meta[-1]["clumps"] = found
        plot(panels, args, snap, png)
        common.write_json(stem + ".json", {
            "snapshot": path, "time_code": snap.time, "time_myr": snap.time * snap.units.myr,
            "position_angle_deg": args.pa, "width_pc": width, "npix": args.npix,
            "pixel_pc": width / args.npix, "beam_fwhm_pc": args.beam, "depth_pc": args.depth,
            "center_pc": list(args.center), "units": snap.units.as_dict(), "unit": "cm^-3 pc",
            "panels": meta})
        print("%s: wrote %s, %s.json and %d table(s)" % (path, png, stem, len(panels)))
    return 0


def plot(panels, args, snap, png):
    plt = common.pyplot()
    from matplotlib.colors import LogNorm, Normalize
    fig, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 4.2), squeeze=False)
    positive = np.concatenate([p[1][p[1] > 0] for p in panels]) if panels else np.array([1.0])
    from matplotlib.patches import Circle
    vmax = args.vmax or (positive.max() if positive.size else 1.0)
    if args.scale == "log":
        vmin = args.vmin or max(vmax * 1e-4, positive.min() if positive.size else vmax * 1e-4)
        norm = LogNorm(vmin=vmin, vmax=vmax)
    else:
        norm = Normalize(vmin=args.vmin or 0.0, vmax=vmax)
    # Empty pixels and those below the scale take the scale's lowest colour (not white).
    cmap = plt.get_cmap(args.cmap).copy()
    cmap.set_under(cmap(0.0))
    cmap.set_bad(cmap(0.0))
    for ax, (inc, n_col, extent, found) in zip(axes[0], panels):
        shown = np.where(n_col > 0, n_col, np.nan) if args.scale == "log" else n_col
        im = ax.imshow(shown, origin="lower", extent=extent, norm=norm, cmap=cmap, interpolation="nearest")
        ax.set_xlabel("X [pc]")
        ax.set_ylabel("Y [pc]" if inc == 0 else "Z [pc]" if inc == 90 else "y on the sky [pc]")
        ax.set_title("i = %g°, PA = %g°, t = %.3g Myr" % (inc, args.pa, snap.time * snap.units.myr), fontsize=9)
        fig.colorbar(im, ax=ax, label=r"$N$ [cm$^{-3}$ pc]")
        for c in found:   # Fig. 4.5's yellow circles
            ax.add_patch(Circle((c["x_pc"], c["y_pc"]), 0.5 * c["size_pc"], fill=False, color="yellow", lw=1))
    common.save_figure(fig, png)


if __name__ == "__main__":
    sys.exit(common.run_command(main))
