#!/usr/bin/env python3
"""Compares a snapshot with a reference snapshot field by field, particle by particle (matched
by ParticleID), and names the worst particle of each field.

    /usr/bin/python3 tests/regression/compare.py REFERENCE.hdf5 NEW.hdf5

Tolerances (TOLERANCES below), and why: a regression run is a few tens of steps of a few
thousand particles with direct-summation gravity, so on the machine and compiler that made the
reference it reproduces the reference to the last bit. Elsewhere (another -march, FMA
contraction, libm) round-off of 1e-16 grows along the chaotic SPH + gravity dynamics, by at
most ~1e4 over 30 steps in the cases here, to ~1e-12; the tolerances, 1e-6 of the field's scale,
leave six orders of magnitude for that and still catch any change to the physics: changing
ArtBulkViscConst from 0.75 to 0.5 moves velocities by ~1e-3 of their scale (tests/regression/
README.md gives the measured numbers).

- Coordinates: |dx| <= 1e-6 x (largest |x| of the reference), per particle
- Velocities: |dv| <= 1e-6 x (largest |v| of the reference)
- Density, SmoothingLength: |d| <= 1e-6 x the particle's reference value (relative)
- Masses, InternalEnergy: relative 1e-12 (set by the ICs; the isothermal U is constant)

Exit status 0 when every field is within tolerance, 1 otherwise (the message names the field,
the particle ID and both values), 2 when the files cannot be compared (IDs differ, a field is
in one file only).
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from analysis import snapshot  # noqa: E402

# field: (kind, tolerance); kind "scale": relative to the field's largest norm in the
# reference; "relative": relative to the particle's own reference value.
TOLERANCES = {
    "Coordinates": ("scale", 1e-6),
    "Velocities": ("scale", 1e-6),
    "Density": ("relative", 1e-6),
    "SmoothingLength": ("relative", 1e-6),
    "Masses": ("relative", 1e-12),
    "InternalEnergy": ("relative", 1e-12),
}


class Incomparable(Exception):
    pass


def load(path):
    header, parts = snapshot.read_snapshot(str(path))
    gas = parts.get(0)
    if gas is None:
        raise Incomparable(f"{path}: no gas particles")
    order = np.argsort(gas["ParticleIDs"])
    return header, {k: np.asarray(v)[order] for k, v in gas.items()}


def compare(reference, new, tolerances=TOLERANCES):
    """Returns (report lines, failure lines); raises Incomparable."""
    h_ref, ref = load(reference)
    h_new, cur = load(new)
    if not np.array_equal(ref["ParticleIDs"], cur["ParticleIDs"]):
        raise Incomparable(f"{new}: the particle IDs differ from {reference} "
                           f"({len(cur['ParticleIDs'])} against {len(ref['ParticleIDs'])} particles)")
    if abs(h_ref["Time"] - h_new["Time"]) > 1e-12 * max(1.0, abs(h_ref["Time"])):
        raise Incomparable(f"{new}: time {h_new['Time']} is not the reference's {h_ref['Time']}")
    ids = ref["ParticleIDs"]
    report, failures = [], []
    for field, (kind, tol) in tolerances.items():
        if field not in ref and field not in cur:
            continue
        if (field in ref) != (field in cur):
            raise Incomparable(f"{field} is in {'the reference' if field in ref else 'the new file'} only")
        a, b = ref[field].astype(float), cur[field].astype(float)
        if a.ndim == 1:
            a, b = a[:, None], b[:, None]
        diff = np.linalg.norm(b - a, axis=1)
        if kind == "scale":
            bound = np.full(len(a), tol * max(np.max(np.linalg.norm(a, axis=1)), 1e-300))
        else:
            bound = tol * np.maximum(np.linalg.norm(a, axis=1), 1e-300)
        ratio = diff / bound
        i = int(np.argmax(ratio))
        line = (f"{field:16s} worst particle ID {ids[i]}: |difference| {diff[i]:.3e}, tolerance {bound[i]:.3e} "
                f"({kind} {tol:g}); reference {np.array2string(a[i], precision=9)}, "
                f"new {np.array2string(b[i], precision=9)}")
        report.append(line)
        if ratio[i] > 1:
            failures.append(f"{field}: {int(np.sum(ratio > 1))} of {len(a)} particles outside tolerance; "
                            f"worst particle ID {ids[i]}: |difference| {diff[i]:.3e} > tolerance {bound[i]:.3e}; "
                            f"reference {np.array2string(a[i], precision=9)}, new {np.array2string(b[i], precision=9)}")
    return report, failures


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("reference")
    ap.add_argument("new")
    a = ap.parse_args()
    try:
        report, failures = compare(a.reference, a.new)
    except Incomparable as e:
        print(f"compare: {e}", file=sys.stderr)
        return 2
    print("\n".join(report))
    for f in failures:
        print(f"FAIL {f}")
    print("regression: " + ("FAILED" if failures else "identical within tolerance"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
