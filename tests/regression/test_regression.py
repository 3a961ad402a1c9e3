"""Each scene's quick regression: the case of tests/regression/cases.py, run now and
compared field by field with its reference snapshot (tests/regression/compare.py states the
tolerances and why). The references are made by `make reference`.

Beside the comparison every case is checked against physics that no reference can change
(physical_checks.check_case): the energy budget of energy.txt closes, mass is conserved, no
field is NaN, the driving injected energy at its cadence, and in the outflow case the outflow
acted with the speed of thesis eq. 4.7. A bug committed with a remade reference still fails
these.
"""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import cases  # noqa: E402
import physical_checks  # noqa: E402
from compare import compare  # noqa: E402
from support import BUILD_ROOT  # noqa: E402


@pytest.mark.parametrize("name", sorted(cases.CASES))
def test_scene_regression(name, tmp_path):
    reference = cases.REFERENCE_DIR / f"{name}.hdf5"
    try:
        snap = cases.run_case(name, tmp_path, build_root=BUILD_ROOT)
    except FileNotFoundError as e:
        pytest.fail(str(e))
    # The physics first: it does not depend on the reference.
    problems = physical_checks.check_case(name, snap)
    assert not problems, f"{name}: physical checks:\n" + "\n".join(problems)
    if not reference.exists():
        pytest.fail(f"{reference} is missing: make reference")
    report, failures = compare(reference, snap)
    assert not failures, f"{name} regression against {reference.name}:\n" + "\n".join(failures)
