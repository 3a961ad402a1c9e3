"""make test's share of the stress suite (tests/stress/run.py; the table of every case and its
measured outcome is docs/stress.md): each fast case must run cleanly (exit 0, no NaN or Inf, the
energy budget of every step closed to WatchdogEnergyTolerance, 0.2 of the energy scale) or stop
with exit status 1 and a message naming the particle and the cause, as the case demands.
Run time: about 40 s for all fast cases (most of it the 5000 steps of corotation_ring and the
cold collapse's adaptive steps)."""
import pytest

from stress.run import CASES, run_case


@pytest.mark.parametrize("case", [c for c in CASES if c.fast], ids=lambda c: c.name)
def test_stress_case(case, tmp_path):
    passed, outcome, detail, seconds = run_case(case, tmp_path / case.name)
    print(f"\n{case.name}: {outcome} ({seconds:.1f} s): {detail}")
    assert passed, f"{case.name} ({case.what}): {outcome}, expected {case.expect}: {detail}"
