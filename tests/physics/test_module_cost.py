"""A build without the galactic-centre modules contains none of their
code, so it runs the test problems exactly as before (bench/modules/run.py times it)."""
import subprocess

from support import binary

MODULE_SYMBOLS = ("ZhaoBar", "SmbhNsc", "Rotating", "NscOutflow")


def symbols(path):
    return subprocess.run(["nm", "-C", str(path)], capture_output=True, text=True, check=True).stdout


def test_generic_build_contains_no_module_code():
    table = symbols(binary("generic"))
    present = [s for s in MODULE_SYMBOLS if f"potentials::{s}" in table or f"turbulence::{s}" in table]
    assert present == [], f"the generic build links module code: {present}"


def test_module_builds_do_contain_it():
    assert "potentials::ZhaoBar" in symbols(binary("bar_orbits"))
    assert "turbulence::NscOutflow" in symbols(binary("nsc_orbits"))
