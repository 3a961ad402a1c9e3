"""gcturb's analysis tools (numpy, h5py, matplotlib, scikit-learn from Debian).

snapshot: read and write Gadget format-1/2 and HDF5 snapshots and ICs.

Measurements, one command each (python3 -m analysis.<command> --help); each writes a PNG and
machine-readable tables (.csv, .json) next to it, takes one snapshot or a time series, and
reads the units from the snapshot (/Units, /Parameters/MeanMolecularWeight):

%s

common: units, loading, orientation and output helpers; kernel: the projected cubic spline;
cli: the console scripts (gcturb-maps, ...) of `pip install .`; yt_load: snapshots into yt.
"""

import importlib.util
import sys

# the modules every command imports; a python3 without them (pyenv's, say, first on PATH)
# stops here with the fix instead of a traceback from deep inside a command
REQUIRED = ("numpy", "h5py", "matplotlib")
_missing = [m for m in REQUIRED if importlib.util.find_spec(m) is None]
if _missing:
    raise SystemExit("gcturb analysis: %s cannot import %s. Run the command with /usr/bin/python3 (Debian's "
                     "python3-%s: sh scripts/install-deps.sh test), or install the package into this python "
                     "(pip install . in the repository; README.md, Analysis)"
                     % (sys.executable, ", ".join(_missing), _missing[0]))

# name, one line: what `python3 -m analysis` lists (tests/analysis/test_commands.py checks
# that every module with a command line is here)
COMMANDS = (
    ("maps", "column-density maps (SPH kernel projection), any inclination/PA, beam"),
    ("pdf", "mass-weighted density PDF, lognormal fit (eq. 2.17), median/mean/RMS density"),
    ("angular_momentum", "total specific angular momentum over time, mass distribution in j"),
    ("profiles", "Sigma(r), M(<r), M(<R) over time with the Mdot line fit"),
    ("inflow", "mass flux through shells of radius R over time"),
    ("viscosity", "turbulent viscosity Mdot/(3 pi Sigma) (eq. 2.12) and alpha c_s H (Table 3.2)"),
    ("ring", "ring edges and radial thickness along +x, ring mass, over time (Fig. 3.3)"),
    ("streams", "DBSCAN streams of dense gas (face-on, sky or 3-D), v_los against position angle"),
    ("scale_height", "z against R with H = c_s/Omega(R) and the measured heights (Fig. 2.10)"),
    ("series", "runs any one-snapshot command over a snapshot sequence: a table and time plot"),
)

__doc__ = (__doc__ or "%s") % "\n".join("  %-17s %s" % c for c in COMMANDS)
