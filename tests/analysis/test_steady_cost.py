"""bench/timesteps/steady_cost.py: a run's cpu.txt written with known step costs (a first force
computation of 5 s in step 1, steps of 1 and 2 s, full synchronisations of 4 s) gives back the cost of
its whole MaxSizeTimestep spans without the first force computation, scaled to the run."""
import subprocess
import sys

import pytest

from pathlib import Path

from helpers import ROOT_DIR

SCRIPT = Path(ROOT_DIR) / "bench" / "timesteps" / "steady_cost.py"

sys.path.insert(0, str(SCRIPT.parent))
import steady_cost  # noqa: E402

SPAN, BEGIN = 0.5, 10.0


def write_run(path, steps_per_span=4, spans=2, extra_steps=1):
    """Steps of SPAN / steps_per_span; the last of each span a synchronisation (4 s), the
    others 1 s (odd) and 2 s (even, as the steps where the next bin is active too); step 1 also carries the first force computation (5 s); then extra_steps
    more and a forced synchronisation at TimeMax (4 s)."""
    dt = SPAN / steps_per_span
    t, cum, lines = BEGIN, 0.0, []
    n = steps_per_span * spans + extra_steps + 1
    for k in range(1, n + 1):
        t = BEGIN + k * dt
        cost = 4.0 if k % steps_per_span == 0 or k == n else (1.0 if k % 2 else 2.0)
        cum += cost + (5.0 if k == 1 else 0.0)
        lines += [f"Step {k}, Time: {t:.12g}, CPUs: 1", f"  {cum:.4f}  0 0 0"]
    (path / "cpu.txt").write_text("\n".join(lines) + "\n")
    (path / "parameters-usedvalues").write_text(
        f"TimeBegin {BEGIN}\nTimeMax {t:.12g}\nMaxSizeTimestep {SPAN}\n")
    return t


def test_whole_spans_without_the_first_force_computation(tmp_path):
    t_max = write_run(tmp_path)
    rows = steady_cost.cumulative_seconds(tmp_path / "cpu.txt")
    r = steady_cost.steady_cost(rows, BEGIN, t_max, SPAN)
    assert r["spans"] == 2
    assert r["first_force_computation"] == pytest.approx(5.0)
    assert r["seconds_in_spans"] == pytest.approx(2 * (1.0 + 2.0 + 1.0 + 4.0))   # each span
    assert r["steady"] == pytest.approx(16.0 / (2 * SPAN) * (t_max - BEGIN))
    assert r["total"] == pytest.approx(5.0 + 16.0 + 1.0 + 4.0)
    out = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path)],
                         capture_output=True, text=True, check=True).stdout
    assert "2 spans" in out and "steady 20.00 s" in out  # 16 s per 2 spans of 0.5, scaled to the 1.25 of the run


def test_a_run_shorter_than_a_span_is_refused(tmp_path):
    write_run(tmp_path, spans=0, extra_steps=2)
    r = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "no whole MaxSizeTimestep span" in r.stderr
