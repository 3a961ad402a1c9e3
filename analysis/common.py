"""What every analysis command shares: units from the snapshot, loading gas with the fields a
measurement needs, the observer's orientation, the command-line conventions.

Units: an HDF5 snapshot written by gcturb carries /Units (UnitLength_in_cm, UnitMass_in_g,
UnitVelocity_in_cm_per_s) and /Parameters/MeanMolecularWeight; those are used. A format-1/2
file carries none, so the command-line options --unit-length-cm, --unit-mass-g,
--unit-velocity-cm-per-s and --mu give them (they also override what the file says); without
them Gadget-2's defaults (1 kpc, 1e10 Msun, 1 km/s) are taken and a note is printed.

Errors: bad input raises AnalysisError; `run_command` turns it (and a SnapshotError from
analysis.snapshot, a missing file, ...) into one line on stderr and exit code 2.
"""

import argparse
import json
import os
import sys

import numpy as np

from analysis import snapshot

# cgs constants, the values of src/core/units.hpp
PROTON_MASS_G = 1.67262192369e-24
PARSEC_CM = 3.0856775814913673e18
SOLAR_MASS_G = 1.98841e33
KM_CM = 1e5
YEAR_S = 3.15576e7
MYR_S = 1e6 * YEAR_S

GADGET2_DEFAULT_UNITS = (3.085678e21, 1.989e43, 1e5)  # Gadget-2's defaults (kpc, 1e10 Msun, km/s)


class AnalysisError(Exception):
    """Bad input for a measurement; the message names the file and what is missing."""


class Units:
    """Code units of one snapshot and the conversions the measurements need."""

    def __init__(self, length_cm, mass_g, velocity_cm_per_s, mu):
        if min(length_cm, mass_g, velocity_cm_per_s, mu) <= 0:
            raise AnalysisError("units must be positive (length %g cm, mass %g g, velocity %g cm/s, mu %g)"
                                % (length_cm, mass_g, velocity_cm_per_s, mu))
        self.length_cm = float(length_cm)
        self.mass_g = float(mass_g)
        self.velocity_cm_per_s = float(velocity_cm_per_s)
        self.mu = float(mu)
        self.time_s = self.length_cm / self.velocity_cm_per_s

    @property
    def pc(self):
        """One code length in pc."""
        return self.length_cm / PARSEC_CM

    @property
    def msun(self):
        """One code mass in Msun."""
        return self.mass_g / SOLAR_MASS_G

    @property
    def km_s(self):
        """One code velocity in km/s."""
        return self.velocity_cm_per_s / KM_CM

    @property
    def myr(self):
        """One code time in Myr."""
        return self.time_s / MYR_S

    def number_density_cm3(self, rho):
        """n = rho / (mu m_p) in cm^-3 from a code density."""
        return np.asarray(rho, dtype=float) * (self.mass_g / self.length_cm ** 3) / (self.mu * PROTON_MASS_G)

    def column_density_cm3_pc(self, sigma):
        """N = Sigma / (mu m_p) in cm^-3 pc (the thesis's unit) from a code surface density."""
        return (np.asarray(sigma, dtype=float) * (self.mass_g / self.length_cm ** 2)
                / (self.mu * PROTON_MASS_G) / PARSEC_CM)

    def as_dict(self):
        return {"UnitLength_in_cm": self.length_cm, "UnitMass_in_g": self.mass_g,
                "UnitVelocity_in_cm_per_s": self.velocity_cm_per_s, "MeanMolecularWeight": self.mu}


def add_unit_options(parser):
    g = parser.add_argument_group("units (default: from the snapshot's /Units and /Parameters)")
    g.add_argument("--unit-length-cm", type=float, metavar="CM",
                   help="code length in cm (format-1/2 files carry no units; Gadget-2's default 3.085678e21)")
    g.add_argument("--unit-mass-g", type=float, metavar="G",
                   help="code mass in g (Gadget-2's default 1.989e43)")
    g.add_argument("--unit-velocity-cm-per-s", type=float, metavar="CM_S",
                   help="code velocity in cm/s (Gadget-2's default 1e5)")
    g.add_argument("--mu", type=float, metavar="MU",
                   help="mean molecular weight for number densities n = rho/(mu m_p) "
                        "(default: /Parameters/MeanMolecularWeight, else 2)")


def units_of(header, args, path):
    """The snapshot's units, overridden by the command-line options."""
    u = header.get("Units", {}) or {}
    p = header.get("Parameters", {}) or {}
    given = [getattr(args, k, None) for k in ("unit_length_cm", "unit_mass_g", "unit_velocity_cm_per_s")]
    from_file = [u.get(k, p.get(k)) for k in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s")]
    values = []
    defaulted = False
    for g, f, d in zip(given, from_file, GADGET2_DEFAULT_UNITS):
        if g is not None:
            values.append(g)
        elif f is not None:
            values.append(float(f))
        else:
            values.append(d)
            defaulted = True
    if defaulted:
        print("note: %s carries no units; using Gadget-2's defaults for those not given "
              "(length %g cm, mass %g g, velocity %g cm/s)" % ((path,) + tuple(values)), file=sys.stderr)
    mu = getattr(args, "mu", None)
    if mu is None:
        mu = float(p.get("MeanMolecularWeight", 2.0))
    return Units(values[0], values[1], values[2], mu)


class Snapshot:
    """One snapshot's particles of the chosen types, as float64, with its time and units."""

    def __init__(self, path, header, pos, vel, mass, fields, units):
        self.path = path
        self.header = header
        self.pos = pos
        self.vel = vel
        self.mass = mass
        self.fields = fields   # Density, SmoothingLength, ... when every chosen type has them
        self.units = units
        self.time = float(header.get("Time", 0.0))

    def require(self, name):
        if name not in self.fields:
            raise AnalysisError("%s: no %s in the snapshot (gas particles written with %s are needed)"
                                % (self.path, name, name))
        return self.fields[name]


def require_file(path):
    """AnalysisError unless `path` is a file or the base of a set (base.hdf5, base.0, ...)."""
    if not os.path.exists(path) and not any(os.path.exists(path + s) for s in (".hdf5", ".0", ".0.hdf5")):
        raise AnalysisError("%s: no such file" % path)


def load(path, args, types=(0,), need=()):
    """Reads `path` and returns a Snapshot of the particle types `types`; every field in
    `need` (e.g. "Density", "SmoothingLength") must be there, or AnalysisError."""
    require_file(path)
    try:
        header, parts = snapshot.read_snapshot(path)
    except snapshot.SnapshotError as e:
        raise AnalysisError(str(e))
    except Exception as e:  # h5py, struct, numpy: a file that is not a readable snapshot
        raise AnalysisError("%s: cannot read as a snapshot: %s: %s" % (path, type(e).__name__, e))
    have = [t for t in types if t in parts and len(parts[t]["Coordinates"]) > 0]
    if not have:
        raise AnalysisError("%s: no particles of type %s" % (path, ", ".join(str(t) for t in types)))
    pos = np.concatenate([np.asarray(parts[t]["Coordinates"], dtype=float) for t in have])
    vel = np.concatenate([np.asarray(parts[t]["Velocities"], dtype=float) for t in have])
    mass = np.concatenate([np.asarray(parts[t]["Masses"], dtype=float) for t in have])
    fields = {}
    for name in ("Density", "SmoothingLength", "InternalEnergy", "ParticleIDs"):
        if all(name in parts[t] for t in have):
            fields[name] = np.concatenate([np.asarray(parts[t][name]) for t in have])
            if name != "ParticleIDs":
                fields[name] = fields[name].astype(float)
    s = Snapshot(path, header, pos, vel, mass, fields, units_of(header, args, path))
    for name in need:
        s.require(name)
    if "Density" in need and np.any(~(s.fields["Density"] > 0)):
        raise AnalysisError("%s: Density is not positive for %d particle(s) (densities not computed?)"
                            % (path, int(np.sum(~(s.fields["Density"] > 0)))))
    return s


def build_flag(header, name):
    """The value of a build flag (EOS, FRAME, ...) from a gcturb HDF5 snapshot's
    /Code/BuildFlags ("SETUP=cmz POTENTIAL=zhao_bar FRAME=rotating EOS=isothermal ..."), or
    None (format-1/2 files and other codes' files carry none)."""
    flags = (header.get("Code", {}) or {}).get("BuildFlags")
    if not isinstance(flags, str):
        return None
    for word in flags.split():
        key, _, value = word.partition("=")
        if key == name:
            return value
    return None


def add_frame_omega_option(parser):
    parser.add_argument("--frame-omega", type=float, metavar="KM_S_KPC",
                        help="angular speed of the snapshot's frame in km/s/kpc, added back to make velocities "
                        "inertial (default: /Parameters/OmegaBar when /Code/BuildFlags says FRAME=rotating, "
                        "else 0)")


def frame_omega_of(snap, args):
    """The frame's angular speed in km/s/kpc (0: an inertial frame)."""
    if getattr(args, "frame_omega", None) is not None:
        return args.frame_omega
    if build_flag(snap.header, "FRAME") == "rotating":
        value = (snap.header.get("Parameters", {}) or {}).get("OmegaBar")
        if value is None:
            raise AnalysisError("%s: FRAME=rotating but no /Parameters/OmegaBar; give --frame-omega" % snap.path)
        return float(value)
    return 0.0


def vertical_thickness(z, mass):
    """Two measures of a disk's thickness from heights z above its mid-plane: the
    mass-weighted RMS height sqrt(sum m z^2 / sum m) (the sigma of a Gaussian layer) and the
    half-mass height, the |z| below which half the mass lies (0.674 sigma for a Gaussian)."""
    z, mass = np.asarray(z, dtype=float), np.asarray(mass, dtype=float)
    if len(z) == 0 or not mass.sum() > 0:
        return float("nan"), float("nan")
    return float(np.sqrt(np.sum(mass * z ** 2) / mass.sum())), weighted_quantile(np.abs(z), mass, 0.5)


def add_type_option(parser, default="0"):
    parser.add_argument("--types", default=default, metavar="T[,T...]",
                        help="particle types to use (default %s: gas)" % default)


def parse_types(text):
    try:
        types = tuple(int(t) for t in text.split(","))
    except ValueError:
        raise AnalysisError("--types %s: expected comma-separated integers 0..5" % text)
    if any(t < 0 or t > 5 for t in types):
        raise AnalysisError("--types %s: types are 0..5" % text)
    return types


def add_center_option(parser):
    parser.add_argument("--center", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "Z"),
                        help="centre in pc (default 0 0 0)")


# --- orientation ---------------------------------------------------------------------------

def observer_rotation(inclination_deg, position_angle_deg):
    """Rotation matrix R taking simulation coordinates (x, y, z) to observer coordinates
    (X right, Y up on the image, Z towards the observer).

    Inclination i tilts the disk about its x axis (the line of nodes): i = 0 is face-on seen
    from +z, i = 90 edge-on with +z up on the image. The position angle PA is the angle of the
    line of nodes (the projected major axis), counter-clockwise from the image's +Y axis
    (north up, east left, as astronomers measure it); PA = 270 keeps it along +X.
    """
    i = np.radians(inclination_deg)
    rot_i = np.array([[1.0, 0.0, 0.0],
                      [0.0, np.cos(i), np.sin(i)],
                      [0.0, -np.sin(i), np.cos(i)]])
    # the line of nodes starts along +X (PA 270); turn the image by PA - 270 counter-clockwise
    t = np.radians(position_angle_deg - 270.0)
    rot_pa = np.array([[np.cos(t), -np.sin(t), 0.0],
                       [np.sin(t), np.cos(t), 0.0],
                       [0.0, 0.0, 1.0]])
    return rot_pa @ rot_i


# --- output --------------------------------------------------------------------------------

def output_paths(out, default_stem):
    """(png, stem) for --output: a stem, or a .png name."""
    stem = out or default_stem
    if stem.endswith(".png"):
        stem = stem[:-4]
    d = os.path.dirname(stem)
    if d and not os.path.isdir(d):
        raise AnalysisError("%s: no such directory for the output" % d)
    return stem + ".png", stem


def write_json(path, data):
    def conv(o):
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, (np.floating, np.integer)):
            return o.item()
        raise TypeError(type(o))
    with open(path, "w") as f:
        json.dump(data, f, indent=1, default=conv)
        f.write("\n")


def pad_columns(columns):
    """Columns of different lengths padded with nan to the longest (one CSV for several
    snapshots' bins)."""
    longest = max(len(c) for c in columns)
    return [np.concatenate([np.asarray(c, dtype=float), np.full(longest - len(c), np.nan)]) for c in columns]


def write_csv(path, columns, names, comment="", fmt="%.8g"):
    """Columns (equal-length 1-D arrays) as a CSV with a header line (and # comment lines)."""
    a = np.column_stack([np.asarray(c, dtype=float) for c in columns]) if columns else np.zeros((0, 0))
    head = "".join("# %s\n" % line for line in comment.splitlines() if line) + ",".join(names)
    np.savetxt(path, a, delimiter=",", header=head, comments="", fmt=fmt)


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_figure(fig, png):
    """Lays out the figure, writes it as png and closes it (the commands make one per run)."""
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    pyplot().close(fig)


def in_window(times, window):
    """The mask of times inside window = (T0, T1), ends included; all of them when window is
    None (the commands' --window)."""
    times = np.asarray(times, dtype=float)
    return np.ones(len(times), bool) if not window else (times >= window[0]) & (times <= window[1])


def run_command(main, argv=None):
    """Runs main(argv); bad input ends with one line on stderr and exit code 2."""
    try:
        return main(argv)
    except (AnalysisError, snapshot.SnapshotError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    except (OSError, KeyError, ValueError) as e:
        print("error: %s: %s" % (type(e).__name__, e), file=sys.stderr)
        return 2


def weighted_quantile(values, weights, q):
    """The value below which a fraction q of the weight lies (q = 0.5: weighted median)."""
    order = np.argsort(values)
    v, w = np.asarray(values)[order], np.asarray(weights, dtype=float)[order]
    c = np.cumsum(w) - 0.5 * w
    return float(np.interp(q * w.sum(), c, v))


def new_parser(prog, description):
    return argparse.ArgumentParser(prog="python3 -m analysis." + prog, description=description,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
