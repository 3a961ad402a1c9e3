"""Every thesis parameter file (paramfiles/{cmz,ring,cnd}) is accepted by the build its header
names: the strict parser reads the whole file before the ICs, so a run in an empty directory
must stop at the missing IC file, not at a key. Every file is checked with its own setup's
binary (make test builds every setup); a missing binary fails the test, so no file goes
unchecked silently."""
import re
import subprocess
from pathlib import Path

import pytest

from support import BUILD_ROOT, ROOT

PARAMS = sorted(p for d in ("cmz", "ring", "cnd") for p in (ROOT / "paramfiles" / d).glob("*.param"))


def setup_of(param):
    return re.search(r"^% make SETUP=(\S+)", param.read_text(), re.M).group(1)


def test_every_run_has_a_quick_sibling():
    full = {p.stem for p in PARAMS if not p.stem.endswith("_quick")}
    assert len(full) == 16  # 4 CMZ (ch. 2), 8 rings (Table 3.1), 4 CND (Table 4.1)
    assert {p.stem for p in PARAMS} == full | {f + "_quick" for f in full}


@pytest.mark.parametrize("param", PARAMS, ids=lambda p: p.stem)
def test_parameter_file_parses(param, tmp_path):
    exe = BUILD_ROOT / setup_of(param) / "gcturb"
    if not exe.exists():
        pytest.fail(f"{exe} is missing: make SETUP={setup_of(param)}")
    proc = subprocess.run([str(exe), str(param)], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    ics = re.search(r"^InitCondFile\s+(\S+)", param.read_text(), re.M).group(1)
    assert proc.returncode != 0
    assert "cannot find the initial conditions" in proc.stderr and ics in proc.stderr, proc.stderr
