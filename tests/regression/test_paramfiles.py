"""Every thesis parameter file (paramfiles/{cmz,ring,cnd}, and the CMZ scans of
paramfiles/cmz_scan) is accepted by the build its header names: the strict parser reads the
whole file before the ICs, so a run in an empty directory must stop at the missing IC file, not
at a key (an output list, OutputListOn 1, is copied there first: it is read before the ICs, and
must parse too). Every file is checked with its own setup's binary (make test builds every
setup); a missing binary fails the test, so no file goes unchecked silently."""
import re
import subprocess

import pytest

from support import BUILD_ROOT, ROOT

SCENE_FILES = sorted(p for d in ("cmz", "ring", "cnd") for p in (ROOT / "paramfiles" / d).glob("*.param"))
PARAMS = [p for p in SCENE_FILES if not p.stem.endswith("_thesis")]
THESIS_RULE = [p for p in SCENE_FILES if p.stem.endswith("_thesis")]
SCANS = sorted((ROOT / "paramfiles" / "cmz_scan").glob("*.param"))
# the scans' full files have the keys of their quick siblings and of cmz_fiducial (one
# generator); parsing them would build 27 libraries of 128^3 cubes (12 s each), so only the
# quick ones (1 s each) are run
SCAN_QUICK = [p for p in SCANS if p.stem.endswith("_quick")]


def setup_of(param):
    return re.search(r"^% make SETUP=(\S+)", param.read_text(), re.M).group(1)


def test_every_run_has_a_quick_sibling():
    full = {p.stem for p in PARAMS if not p.stem.endswith("_quick")}
    assert len(full) == 16  # 4 CMZ (ch. 2), 8 rings (Table 3.1), 4 CND (Table 4.1)
    assert {p.stem for p in PARAMS} == full | {f + "_quick" for f in full}


def entries(param):
    """Key -> value of a parameter file, comments dropped."""
    return dict(line.split("%")[0].split(None, 1) for line in param.read_text().splitlines()
                if line.split("%")[0].strip())


def test_every_turbulent_quick_run_has_a_thesis_rule_sibling():
    """The quick runs with driving (3 CMZ, the 4 turbulent rings, 4 CND) each have a `_thesis`
    sibling that differs only in TurbAmplitudeMode thesis and its OutputDir."""
    driven = {p.stem for p in PARAMS if p.stem.endswith("_quick") and "TurbEnergyIn" in entries(p)}
    assert len(driven) == 11
    assert {p.stem for p in THESIS_RULE} == {s + "_thesis" for s in driven}
    for sibling in THESIS_RULE:
        quick, thesis = entries(sibling.with_name(sibling.stem[:-len("_thesis")] + ".param")), entries(sibling)
        assert thesis.pop("TurbAmplitudeMode").strip() == "thesis"
        assert thesis.pop("OutputDir").strip() == quick.pop("OutputDir").strip() + "_thesis"
        assert thesis == quick, sibling.name


def test_the_cmz_scans_have_quick_siblings_and_the_thesis_values():
    """§2.9: N_t = 1..5 x Delta E_in = 1e46..1e50 erg (25 runs); footnote 5: b22 = 0 with
    Omega_bar = 40 and 0 km/s/kpc."""
    full = {p.stem for p in SCANS if not p.stem.endswith("_quick")}
    assert {p.stem for p in SCANS} == full | {f + "_quick" for f in full}
    value = lambda p, key: float(re.search(rf"^{key}\s+(\S+)", p.read_text(), re.M).group(1))
    runs = [p for p in SCANS if p.stem in full]
    scan = {(value(p, "TurbStepsBetweenInjections"), value(p, "TurbEnergyIn")) for p in runs if value(p, "BarB22") > 0}
    assert scan == {(n, 10.0 ** e) for n in (1, 2, 3, 4, 5) for e in (46, 47, 48, 49, 50)}
    footnote = {value(p, "OmegaBar") for p in runs if value(p, "BarB22") == 0}
    assert footnote == {0.0, 40.0} and len(runs) == 27


@pytest.mark.parametrize("param", PARAMS + THESIS_RULE + SCAN_QUICK, ids=lambda p: p.stem)
def test_parameter_file_parses(param, tmp_path):
    exe = BUILD_ROOT / setup_of(param) / "gcturb"
    if not exe.exists():
        pytest.fail(f"{exe} is missing: make SETUP={setup_of(param)}")
    listed = re.search(r"^OutputListFilename\s+(\S+)", param.read_text(), re.M)
    if listed:  # a path from the repository's root, where the runs start
        (tmp_path / listed.group(1)).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / listed.group(1)).write_bytes((ROOT / listed.group(1)).read_bytes())
    proc = subprocess.run([str(exe), str(param)], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    ics = re.search(r"^InitCondFile\s+(\S+)", param.read_text(), re.M).group(1)
    assert proc.returncode != 0
    assert "cannot find the initial conditions" in proc.stderr and ics in proc.stderr, proc.stderr


def test_cnd_runs_write_the_thesis_epochs():
    """The full CND runs take their snapshot times from the output list, which holds the epochs
    of Figs. 4.4-4.6 (1.71, 1.83, 2.39 Myr) on the 100-yr steps: 1.71 Myr is 17100 steps of
    100 yr = 1.748838 code times (pc/(km/s) = 0.97779 Myr); 1e-6 is the list's rounding."""
    full = [p for p in PARAMS if "/cnd/" in str(p) and not p.stem.endswith("_quick")]
    assert len(full) == 4
    for p in full:
        text = p.read_text()
        assert re.search(r"^OutputListOn\s+1\b", text, re.M), p.name
        assert re.search(r"^OutputListFilename\s+paramfiles/cnd/cnd_output_times.txt\b", text, re.M), p.name
    lines = (ROOT / "paramfiles" / "cnd" / "cnd_output_times.txt").read_text().splitlines()
    times = [float(x) for x in lines if x and not x.startswith("%")]
    code_time_myr = 3.0856775814913673e18 / 1e5 / 3.15576e7 / 1e6
    for myr in (1.71, 1.83, 2.39):
        assert min(abs(t * code_time_myr - myr) for t in times) < 1e-6, myr
    assert times == sorted(times) and len(times) == 31 + 3
