"""Each scene's quick regression (issue 7): the case of tests/regression/cases.py, run now and
compared field by field with its reference snapshot (tests/regression/compare.py states the
tolerances and why). The references are made by `make reference`."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import cases  # noqa: E402
from compare import compare  # noqa: E402
from support import BUILD_ROOT  # noqa: E402


@pytest.mark.parametrize("name", sorted(cases.CASES))
def test_scene_regression(name, tmp_path):
    reference = cases.REFERENCE_DIR / f"{name}.hdf5"
    if not reference.exists():
        pytest.fail(f"{reference} is missing: make reference")
    try:
        snap = cases.run_case(name, tmp_path, build_root=BUILD_ROOT)
    except FileNotFoundError as e:
        pytest.fail(str(e))
    report, failures = compare(reference, snap)
    assert not failures, f"{name} regression against {reference.name}:\n" + "\n".join(failures)
