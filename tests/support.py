"""Helpers of the Python tests (`from support import ...`): where the binaries are, writing
ICs and parameter files, running gcturb under mpirun."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
BUILD_ROOT = Path(os.environ.get("GCTURB_BUILD_ROOT", ROOT / "build"))
if not BUILD_ROOT.is_absolute():
    BUILD_ROOT = ROOT / BUILD_ROOT
MPIRUN = ["mpirun", "--allow-run-as-root", "--oversubscribe"]

# The keys every test parameter file needs; a test overrides or adds what it is about.
BASE_PARAMETERS = {
    "InitCondFile": "ics",
    "OutputDir": "out",
    "ICFormat": 3,
    "SnapFormat": 3,
    "OutputInDoublePrecision": 1,
    "TimeBegin": 0.0,
    "TimeMax": 1.0,
    "TimeBetSnapshot": 1.0,
    "TimeOfFirstSnapshot": 0.0,
    "UnitLength_in_cm": 1.0,
    "UnitMass_in_g": 1.0,
    "UnitVelocity_in_cm_per_s": 1.0,
    "GravityConstantInternal": 1.0,
    "MaxSizeTimestep": 0.01,
    "MinSizeTimestep": 0.01,
}


def write_ics(base, pos, vel, mass, ptype=1, fmt=3, double_precision=True):
    """Writes one particle type as Gadget ICs (IDs 1..N) at `base` (+ .hdf5 for HDF5);
    returns the InitCondFile value to use (the file name)."""
    import numpy as np
    from analysis import snapshot

    parts = {ptype: dict(Coordinates=pos, Velocities=vel, Masses=mass,
                         ParticleIDs=np.arange(1, len(mass) + 1, dtype=np.uint32))}
    names = snapshot.write_snapshot(str(base), parts, fmt=fmt, double_precision=double_precision)
    return Path(names[0]).name


def binary(setup="generic", name="gcturb"):
    path = BUILD_ROOT / setup / name
    if not path.exists():
        pytest.fail(f"{path} is missing: build it with `make SETUP={setup}` (make test does)")
    return path


def write_parameters(path, overrides=None, drop=()):
    """Writes a Gadget-style parameter file from BASE_PARAMETERS + overrides; returns its path."""
    values = dict(BASE_PARAMETERS)
    values.update(overrides or {})
    lines = [f"{k:30s} {v}" for k, v in values.items() if k not in drop]
    Path(path).write_text("% written by a gcturb test\n" + "\n".join(lines) + "\n")
    return Path(path)


def run_gcturb(param_file, ranks=1, setup="generic", args=(), timeout=900, check=True, env=None):
    """Runs gcturb on `param_file` in its directory; `env` adds environment variables."""
    cmd = [str(binary(setup)), str(param_file), *map(str, args)]
    if ranks > 1:
        cmd = MPIRUN + ["-np", str(ranks)] + cmd
    proc = subprocess.run(cmd, cwd=Path(param_file).parent, capture_output=True, text=True, timeout=timeout,
                          env=None if env is None else {**os.environ, **env})
    if check and proc.returncode != 0:
        raise AssertionError(f"gcturb failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


def read_parameters(path):
    """The keys and values of a parameter file (e.g. a paramfiles/examples file, for a test to
    run it with a few keys changed), as strings, comments dropped."""
    values = {}
    for line in Path(path).read_text().splitlines():
        words = line.split("%", 1)[0].split()
        if words:
            values[words[0]] = " ".join(words[1:])
    return values
