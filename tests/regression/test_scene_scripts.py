"""The helpers of scripts/run_quick_runs.py and scripts/time_full_runs.py (scripts/scene_runs.py):
every scene parameter file's header names a setup and an IC command, a run counts as completed
only if its last snapshot is at TimeMax and finite, and a markdown section is replaced, not
duplicated. No run of gcturb: these take well under a second."""
import sys

import numpy as np
import pytest

from support import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import run_quick_runs  # noqa: E402
import scene_runs  # noqa: E402
from analysis import snapshot  # noqa: E402


def test_every_scene_header_names_a_setup_and_its_ic_command():
    quick, full = scene_runs.scene_params(quick=True), scene_runs.scene_params(quick=False)
    assert len(quick) == len(full) == 16
    for param in quick + full:
        setup, ics = scene_runs.header_commands(param)
        assert (ROOT / "paramfiles/setups" / f"{setup}.mk").exists(), param
        assert ics.startswith(f"build/{setup}/gcturb-ics "), (param, ics)
        assert "(" not in ics, ics  # the particle-count note is not part of the command


def test_names_pick_the_runs_in_the_order_given():
    params = scene_runs.scene_params(quick=True, names=["SBHT_quick", "cmz_fiducial_quick"])
    assert [p.stem for p in params] == ["SBHT_quick", "cmz_fiducial_quick"]
    with pytest.raises(SystemExit, match="no_such_quick"):
        scene_runs.scene_params(quick=True, names=["no_such_quick"])


def test_cpu_totals_reads_the_cumulative_wall_seconds(tmp_path):
    (tmp_path / "cpu.txt").write_text("Step 1, Time: 0.1, CPUs: 2\n3.5 1 1 0 0 0 0 0 0\n"
                                      "Step 2, Time: 0.2, CPUs: 2\n4.25 1 1 0 0 0 0 0 0\n")
    assert scene_runs.cpu_totals(tmp_path / "cpu.txt") == {1: 3.5, 2: 4.25}


def test_a_section_is_replaced_and_the_others_kept(tmp_path):
    md = tmp_path / "runs.md"
    scene_runs.write_section(md, "Quick runs", "| run | x |\n|---|---|\n| a | 1 |")
    scene_runs.write_section(md, "Full runs", "| run | y |\n|---|---|\n| b | 2 |")
    scene_runs.write_section(md, "Quick runs", "| run | x |\n|---|---|\n| a | 3 |")
    text = md.read_text()
    assert text.count("## Quick runs") == 1 and "| a | 3 |" in text and "| a | 1 |" not in text
    assert "| b | 2 |" in text
    assert scene_runs.existing_rows(md, "Full runs") == {"b": "| b | 2 |"}


class Finished:
    returncode, stderr = 0, ""


def write_run(out, t_last, density):
    out.mkdir()
    (out / "energy.txt").write_text("0 " * 32 + "\n")
    n = len(density)
    gas = {"Coordinates": np.zeros((n, 3)), "Velocities": np.zeros((n, 3)), "ParticleIDs": np.arange(1, n + 1),
           "Masses": np.ones(n), "InternalEnergy": np.ones(n), "Density": np.asarray(density, float),
           "SmoothingLength": np.ones(n)}
    snapshot.write_snapshot(str(out / "snapshot_000"), {0: gas}, {"Time": 0.0}, fmt=3)
    snapshot.write_snapshot(str(out / "snapshot_001"), {0: gas}, {"Time": t_last}, fmt=3)


def test_completion_needs_the_last_snapshot_at_time_max_and_finite(tmp_path):
    write_run(tmp_path / "ok", 2.0, [1.0, 2.0])
    assert run_quick_runs.completion(Finished, tmp_path / "ok", 2.0) == (True, "")
    write_run(tmp_path / "short", 1.5, [1.0, 2.0])
    ok, why = run_quick_runs.completion(Finished, tmp_path / "short", 2.0)
    assert not ok and "snapshot_001.hdf5 at t = 1.5" in why
    write_run(tmp_path / "nan", 2.0, [1.0, np.nan])
    ok, why = run_quick_runs.completion(Finished, tmp_path / "nan", 2.0)
    assert not ok and "1 non-finite values in Density of type 0" in why
    (tmp_path / "ok" / "energy.txt").unlink()
    assert run_quick_runs.completion(Finished, tmp_path / "ok", 2.0) == (False, "no energy.txt")
    assert run_quick_runs.completion(None, tmp_path / "ok", 2.0) == (False, "timed out")
