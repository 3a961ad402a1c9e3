"""The analysis package as users install it (pyproject.toml): pip installs it into a virtual
environment over Debian's modules, and a console script it made (gcturb-pdf) measures a
synthetic snapshot from outside the repository; and the command scripts, started through their
`#!/usr/bin/env python3` by a python3 without numpy (pyenv's, first on PATH), stop with one
line naming the missing module and the fix, not a traceback."""
import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import analysis
from analysis import common
from helpers import ROOT_DIR, write_gas

ROOT = Path(ROOT_DIR)
DEBIAN_PYTHON = "/usr/bin/python3"


def test_every_command_has_a_console_script():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    for name, _ in analysis.COMMANDS:
        assert scripts["gcturb-" + name.replace("_", "-")] == "analysis.cli:" + name


@pytest.mark.skipif(not os.path.exists(DEBIAN_PYTHON), reason="needs Debian's /usr/bin/python3")
def test_pip_install_and_console_script(tmp_path):
    """Installs a copy of the package (so the worktree gets no build/ or egg-info) with
    --no-index (no package index is reachable) and runs gcturb-pdf in an empty directory: the
    mass-weighted median density of gas with n spread log-uniformly over 1e3-1e5 cm^-3 is the
    weighted median the test computes (common.weighted_quantile), to rounding."""
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "analysis", src / "analysis", ignore=shutil.ignore_patterns("__pycache__"))
    venv = tmp_path / "venv"
    subprocess.run([DEBIAN_PYTHON, "-m", "venv", "--system-site-packages", str(venv)], check=True, timeout=120)
    pip = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "-q", "--no-build-isolation",
                          "--no-deps", "--no-index", str(src)], capture_output=True, text=True, timeout=300)
    assert pip.returncode == 0, pip.stdout + pip.stderr
    rng = np.random.default_rng(1)
    n = 10 ** rng.uniform(3, 5, 2000)
    rho = n * 2.0 * common.PROTON_MASS_G * common.PARSEC_CM ** 3 / common.SOLAR_MASS_G  # Msun/pc^3
    snap = write_gas(tmp_path / "spread", rng.uniform(-1, 1, (2000, 3)), 1.0, rho=rho, h=0.2)
    work = tmp_path / "work"
    work.mkdir()
    r = subprocess.run([str(venv / "bin" / "gcturb-pdf"), snap, "-o", "pdf"], cwd=work, capture_output=True,
                       text=True, timeout=120, env=dict(os.environ, PYTHONPATH=""))
    assert r.returncode == 0, r.stderr
    out = json.load(open(work / "pdf.json"))
    assert out["rows"][0]["n_median_cm3"] == pytest.approx(common.weighted_quantile(n, np.ones(2000), 0.5), rel=1e-6)
    where = subprocess.run([str(venv / "bin" / "python"), "-c", "import analysis; print(analysis.__file__)"],
                           cwd=work, capture_output=True, text=True, timeout=60)
    assert str(venv) in where.stdout  # the installed copy, not the repository's


@pytest.mark.parametrize("script", ["maps.py", "snapshot.py"])
def test_script_without_numpy_names_the_fix(tmp_path, script):
    bare = tmp_path / "bare"  # a python3 with no third-party modules, first on PATH
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(bare)], check=True, timeout=120)
    path = str(ROOT / "analysis" / script)
    assert os.access(path, os.X_OK) and open(path).readline().strip() == "#!/usr/bin/env python3"
    r = subprocess.run([path, "--help"], capture_output=True, text=True, timeout=60,
                       env=dict(os.environ, PATH=str(bare / "bin") + os.pathsep + os.environ["PATH"],
                                PYTHONPATH=""))
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    assert "numpy" in r.stderr and "/usr/bin/python3" in r.stderr and "pip install" in r.stderr, r.stderr
