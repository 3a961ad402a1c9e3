"""Physical checks of a regression case's output that do not depend on its reference snapshot
(tests/regression/README.md gives the measured values and the planted bugs they catch):

- the energy budget of energy.txt closes (docs/physics.md, "Energy budget"): the Jacobi energy
  E_J = E_kin + E_pot + E_frame changes by E_turb + E_outflow - Q_SPH - W_ext, per step, to
  CLOSURE[case] of the energy that went through the budget;
- isothermal gas keeps its thermal column; the mass of every line is the snapshot's;
- no field of the final snapshot is NaN or infinite;
- the driving injected energy (> 0) exactly at its cadence;
- the outflow (OUTFLOW=1 builds): the last step's outflow energy equals the one recomputed here
  from the final snapshot with thesis eq. 4.7 (when that step had no injection, whose kicks
  would sit on the velocities too), and in the outflow case it acted.
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from analysis import snapshot  # noqa: E402

import cases  # noqa: E402

# energy.txt columns (docs/formats.md), 0-based
THERMAL, POTENTIAL, KINETIC = 1, 2, 3
MASSES = slice(22, 28)
TURBULENCE, OUTFLOW, FRAME, HEATING, EXTERNAL_WORK = 29, 30, 31, 32, 33

# Largest |closure residual| / (energy through the budget) over the run, from the end of the
# first step (that step changes the gas softening from the ICs' h to the first density's:
# ADAPTIVE_GRAVSOFT). Set 2.3-4x above the residuals measured with the correct code (README.md:
# cmz 1.27e-2, cmz_tree 1.29e-2, ring 2.4e-3, cnd 9.5e-6, cnd_outflow 1.5e-5): what limits the
# closure is the gas softening following h, which makes the softened self-gravity not
# conservative (the collapsing CMZ clouds), and the leapfrog's step error (the kicks integrate
# the rates of the forces at the predicted velocities; an injection changes v between two).
CLOSURE = {"cmz": 0.03, "cmz_tree": 0.03, "ring": 6e-3, "cnd": 4e-5, "cnd_outflow": 4e-5}
# Cases whose outflow must have acted (gas inside R_out).
OUTFLOW_ACTS = {"cnd_outflow"}

G_CGS, PROTON_MASS_G = 6.67430e-8, 1.67262192369e-24  # src/core/units.hpp


def read_energy(out):
    e = np.loadtxt(Path(out) / "energy.txt", ndmin=2)
    if e.shape[1] < 34:
        raise AssertionError(f"{out}/energy.txt has {e.shape[1]} columns, not the 34 of docs/formats.md")
    return e


def closure(e):
    """(largest residual / energy through the budget, that energy), from line 1 on."""
    jacobi = e[:, POTENTIAL] + e[:, KINETIC] + e[:, FRAME]
    budget = e[:, TURBULENCE] + e[:, OUTFLOW] - e[:, HEATING] - e[:, EXTERNAL_WORK]
    residual = (jacobi - jacobi[1]) - (budget - budget[1])
    through = np.abs(np.diff(e[1:, [TURBULENCE, OUTFLOW, HEATING, EXTERNAL_WORK]], axis=0)).sum()
    return float(np.max(np.abs(residual[1:])) / through), float(through)


def outflow_energy(gas, p):
    """sum m (v'.dv - |dv|^2/2) of eq. 4.7 on the final snapshot (v' = v + dv: after the push)."""
    length, mass, velocity = (float(p[k]) for k in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s"))
    G = G_CGS * mass * (length / velocity) ** 2 / length ** 3
    x, v, m = gas["Coordinates"], gas["Velocities"], gas["Masses"]
    n = gas["Density"] * mass / length ** 3 / (float(p["MeanMolecularWeight"]) * PROTON_MASS_G)
    r = np.linalg.norm(x, axis=1)
    eps, m_bh = float(p["BlackHoleSoftening"]), float(p["BlackHoleMass"])
    vc, rc = float(p["NscCircularSpeed"]), float(p["NscCoreRadius"])
    enclosed = m_bh * (r ** 2 / (r ** 2 + eps ** 2)) ** 1.5 + vc ** 2 * r ** 3 / (G * (rc ** 2 + r ** 2))
    n0 = float(p["OutflowThresholdDensity"])
    acts = (r > 0) & (r < float(p["OutflowRadius"])) & (n >= n0)
    speed = np.zeros_like(r)
    speed[acts] = float(p["OutflowFraction"]) * np.sqrt(n0 / n[acts]) * np.sqrt(2 * G * enclosed[acts] / r[acts])
    dv = x * (speed / np.where(r > 0, r, 1))[:, None]
    return float(np.sum(m * (np.einsum("ij,ij->i", v, dv) - 0.5 * np.einsum("ij,ij->i", dv, dv)))), int(acts.sum())


def check_case(name, snap):
    """The list of failed checks (empty: all passed) of the case run whose last snapshot is snap."""
    out = Path(snap).parent
    p = cases.read_parameters(out / "parameters-usedvalues")
    e = read_energy(out)
    header, parts = snapshot.read_snapshot(str(snap))
    problems = []
    if len(e) != cases.STEPS + 1:
        problems.append(f"energy.txt has {len(e)} lines, not one per step ({cases.STEPS + 1})")

    for t, fields in parts.items():
        for k, a in fields.items():
            if np.issubdtype(np.asarray(a).dtype, np.floating) and not np.all(np.isfinite(a)):
                problems.append(f"type {t} {k}: {np.sum(~np.isfinite(a))} values are not finite")

    total = e[:, MASSES].sum(axis=1)
    snap_mass = sum(float(np.sum(f["Masses"])) for f in parts.values())
    if np.max(np.abs(total - snap_mass)) > 1e-12 * snap_mass:
        problems.append(f"mass not conserved: energy.txt {total.min():.15g}..{total.max():.15g}, "
                        f"snapshot {snap_mass:.15g}")
    if np.ptp(e[:, THERMAL]) > 1e-12 * abs(e[0, THERMAL]):  # every case is isothermal
        problems.append(f"isothermal thermal energy changed by {np.ptp(e[:, THERMAL]):.3e}")

    residual, through = closure(e)
    if not residual <= CLOSURE[name]:
        problems.append(f"energy budget does not close: residual {residual:.3e} of the {through:.4e} that went "
                        f"through it (tolerance {CLOSURE[name]:g})")

    if "TurbStepsBetweenInjections" in p:
        steps = int(p["TurbStepsBetweenInjections"])
        every = steps if steps > 0 else round(float(p["TurbTimeBetweenInjections"]) / float(p["MaxSizeTimestep"]))
        expected = int(np.floor(cases.STEPS / every + 1e-9))
        kicks = np.flatnonzero(np.diff(e[:, TURBULENCE]) != 0) + 1  # steps with an injection
        if len(kicks) != expected or np.any(np.diff(e[:, TURBULENCE]) < 0):
            problems.append(f"injections at steps {kicks.tolist()}: expected {expected}, one every {every:g} steps, "
                            f"each adding energy")

    if "OutflowRadius" in p:
        added = e[-1, OUTFLOW] - e[-2, OUTFLOW]
        if name in OUTFLOW_ACTS and not e[-1, OUTFLOW] > 0:
            problems.append(f"the outflow did not act: cumulative outflow energy {e[-1, OUTFLOW]:g}")
        if e[-1, TURBULENCE] == e[-2, TURBULENCE]:
            expected, pushed = outflow_energy(parts[0], p)
            if name in OUTFLOW_ACTS and pushed == 0:
                problems.append("no gas inside R_out above n_0 at the end")
            if abs(added - expected) > 1e-6 * max(abs(expected), 1e-300) + 1e-9 * abs(e[-1, OUTFLOW]):
                problems.append(f"outflow energy of the last step {added:.9e} is not eq. 4.7's {expected:.9e} "
                                f"({pushed} particles pushed)")
    return problems
