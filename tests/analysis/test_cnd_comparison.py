"""scripts/cnd_comparison.py on two synthetic runs whose answers are known by construction.

Particles of 1.5 Msun (a quick run's), so the matched eps is 0.05 sqrt(1.5/0.045) = 0.289 pc.
- Streams at 2.39 Myr. Run s1: two full rings in the plane at R = 3 and 3.5 pc, points 0.008 pc
  apart (13 within 0.05 pc: core points for either eps), dense (n = 1e6 cm^-3); besides them a
  dense blob at r = 1 pc (inside the 2-pc cut) and a blob at n = 1e4 (below 1e5): neither may
  count. Face-on: 2 streams with either eps. On the sky (i = 70) the rings close to 0.5 cos 70
  = 0.17 pc on the minor axis: still apart with eps 0.05, merged with 0.289. Run s2: two arcs
  of 90 degrees at R = 3 and 5 pc, points 0.045 pc apart (3 within 0.05 pc, 13 within 0.289):
  no stream with the thesis's eps, 2 with the matched one.
- Clumps at 1.83 Myr (s1): three point masses (30 particles each at one position, h far below
  a pixel) at (+-3, 0, 0) and (0.2, 0, 0) pc: after the 0.15-pc beam each is a Gaussian of FWHM
  0.15 pc (to a pixel of 11/400 pc), the brightest first (the one at +3 pc has 40 particles, the
  others 30), each at its radius in the disk's plane; the one at R = 0.2 pc is inside the 2-pc
  cut, so 2 clumps count at R >= 2 pc.
- The disk at 3 Myr (s1): a uniform annulus 1-5 pc (exact quantiles, so R_q = sqrt(1 + 24 q)),
  a quarter of it at z = +-1 pc, and 70 particles at 30 pc: R_5% = sqrt(2.2), R_95% = sqrt(23.8)
  (the far ones left out), the off-plane fraction N/4 / (N + 70), 70 far particles. At t = 0 an
  annulus 1.5-4.5 pc. s2 stops at 2.39 Myr: its 3-Myr cells are "-".
- The kicks: energy.txt's column 29 over (turb.txt's injections up to energy.txt's last time x
  TurbEnergyIn): 1 (s1), 0.5 (s2); an injection logged after that time does not count.
"""
import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from helpers import write_gas

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
import cnd_comparison  # noqa: E402

M_PART = 1.5
MYR = 3.0856775814913673e13 / 3.15576e13   # code time unit (pc per km/s) in Myr
ERG = 1.98841e33 * 1e10                    # code energy unit (Msun km^2/s^2) in erg
PROTON_MASS_G, PC_CM = 1.67262192369e-24, 3.0856775814913673e18
N_DISK = 4000


def rho_of(n_cm3):
    return n_cm3 * 2.0 * PROTON_MASS_G * PC_CM ** 3 / 1.98841e33


def snapshot(path, t_myr, pos, n_cm3, h=0.05):
    pos = np.asarray(pos, float)
    return write_gas(path, pos, M_PART, rho=np.broadcast_to(rho_of(n_cm3), (len(pos),)).copy(), h=h,
                     time=t_myr / MYR)


def ring(radius, spacing, span=2 * np.pi, start=0.0):
    phi = start + np.arange(int(span * radius / spacing)) * spacing / radius
    return np.column_stack([radius * np.cos(phi), radius * np.sin(phi), np.zeros_like(phi)])


def blob(center, count=30):
    return np.tile(np.asarray(center, float), (count, 1))


def annulus(r_in, r_out, n):
    u = (np.arange(n) + 0.5) / n
    r = np.sqrt(r_in ** 2 + (r_out ** 2 - r_in ** 2) * u)
    phi = 2.399963229728653 * np.arange(n)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), np.zeros(n)])


def write_run(out, snaps, ratio, injections=3):
    out.mkdir(parents=True)
    for k, (t, pos, n, h) in enumerate(snaps):
        snapshot(out / ("snapshot_%03d" % k), t, pos, n, h)
    (out / "parameters-usedvalues").write_text("TurbEnergyIn 1e+50\n")
    rows = np.zeros((2, 34))
    rows[:, 0] = [0.0, snaps[-1][0] / MYR]
    rows[-1, 29] = ratio * injections * 1e50 / ERG
    np.savetxt(out / "energy.txt", rows)
    # the injections, and one after energy.txt's last line, which must not count
    times = [0.1 * (k + 1) for k in range(injections)] + [rows[-1, 0] + 0.01]
    (out / "turb.txt").write_text("# time injection ...\n" + "".join("%r %d\n" % (t, k) for k, t in enumerate(times)))


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    start = (0.0, annulus(1.5, 4.5, N_DISK), 1e3, 0.05)
    dense_rings = np.vstack([ring(3.0, 0.008), ring(3.5, 0.008)])
    excluded = np.vstack([blob((1.0, 0.0, 0.0), 50), blob((0.0, -6.0, 0.0), 50)])
    streams_s1 = (2.39, np.vstack([dense_rings, excluded]),
                  np.concatenate([np.full(len(dense_rings) + 50, 1e6), np.full(50, 1e4)]), 0.05)
    points = (1.83, np.vstack([blob((3.0, 0.0, 0.0), 40), blob((-3.0, 0.0, 0.0)), blob((0.2, 0.0, 0.0))]), 1e3, 1e-4)
    disk = annulus(1.0, 5.0, N_DISK)
    disk[::4, 2] = np.where(np.arange(len(disk[::4])) % 2 == 0, 1.0, -1.0)
    end = (3.0, np.vstack([disk, blob((30.0, 0.0, 0.0), 70)]), 1e3, 0.05)
    write_run(root / "cnd3_LTS-t5-50_exact_seed1" / "output", [start, points, streams_s1, end], 1.0)
    arcs = np.vstack([ring(3.0, 0.045, np.pi / 2), ring(5.0, 0.045, np.pi / 2, start=np.pi)])
    write_run(root / "cnd3_LTS-t5-50_exact_seed2" / "output", [start, (2.39, arcs, 1e6, 0.05)], 0.5)
    md = root / "table.md"
    md.write_text("# Thesis comparison\n\n## Intro\n\nkept\n\n## %s\n\nold rows\n\n## Reading the table\n\nkept too\n"
                  % cnd_comparison.SECTION)
    js = root / "table.json"
    assert cnd_comparison.main(["--runs", str(root), "--markdown", str(md), "--json", str(js)]) == 0
    return json.loads(js.read_text()), md.read_text()


def row(data, label, t):
    return next(r for r in data[label]["rows"] if abs(r["time_myr"] - t) < 1e-6)


def test_matched_eps():
    assert cnd_comparison.matched_eps(1.5) == pytest.approx(0.05 * np.sqrt(1.5 / 0.045))


def test_streams_face_on_and_on_the_sky(result):
    data, _ = result
    s1 = row(data, "LTS-t5-50 exact s1", 2.39)
    assert (s1["streams_face-on"], s1["streams_face-on_matched"]) == (2, 2)
    assert (s1["streams_sky"], s1["streams_sky_matched"]) == (2, 1)
    s2 = row(data, "LTS-t5-50 exact s2", 2.39)
    assert (s2["streams_face-on"], s2["streams_face-on_matched"]) == (0, 2)


def test_clumps_of_the_beam_at_1_83_myr(result):
    data, md = result
    found = data["LTS-t5-50 exact s1"]["clumps_peak_size_R"]
    assert len(found) == 3
    assert [k[1] for k in found] == pytest.approx([0.15, 0.15, 0.15], abs=11.0 / 400)
    assert [k[2] for k in found[:2]] == pytest.approx([3.0, 3.0], abs=11.0 / 400 / np.cos(np.radians(70)))
    assert found[2][2] < 0.5
    assert found[0][0] == pytest.approx(found[1][0] * 40 / 30, rel=1e-6)   # brightest first
    assert data["LTS-t5-50 exact s2"]["clumps_peak_size_R"] is None    # it has no snapshot at 1.83 Myr
    lines = {line.split(" | ")[0].lstrip("| "): line.split(" | ") for line in md.splitlines() if line.startswith("| ")}
    assert lines["clumps at 1.83 Myr (i 70, PA 20, beam 0.15 pc) at R >= 2 pc: number"][2:4] == ["2", "-"]


def test_disk_edges_off_plane_and_far_gas(result):
    data, _ = result
    r0, r3 = row(data, "LTS-t5-50 exact s1", 0.0), row(data, "LTS-t5-50 exact s1", 3.0)
    assert r0["r_inner_pc"] == pytest.approx(np.sqrt(1.5 ** 2 + 0.05 * (4.5 ** 2 - 1.5 ** 2)), rel=1e-3)
    assert r3["r_inner_pc"] == pytest.approx(np.sqrt(1 + 24 * 0.05), rel=1e-3)
    assert r3["r_outer_pc"] == pytest.approx(np.sqrt(1 + 24 * 0.95), rel=1e-3)
    assert r3["off_plane_fraction"] == pytest.approx((N_DISK / 4) / (N_DISK + 70), rel=1e-9)
    assert r3["far_particles"] == 70


def test_kick_energy_ratio(result):
    data, _ = result
    assert data["LTS-t5-50 exact s1"]["kick_energy_ratio"] == pytest.approx(1.0, rel=1e-9)
    assert data["LTS-t5-50 exact s2"]["kick_energy_ratio"] == pytest.approx(0.5, rel=1e-9)


def test_markdown_rows(result):
    _, md = result
    assert "kept\n" in md and "kept too" in md and "old rows" not in md
    lines = {line.split(" | ")[0].lstrip("| "): line for line in md.splitlines() if line.startswith("| ")}
    assert lines["streams at 2.39 Myr, face-on, eps matched to the particle mass (0.29 pc)"].split(" | ")[2:5] \
        == ["2", "2", "0"]
    sky = lines["streams at 2.39 Myr, sky, i 70 PA 20, eps matched to the particle mass (0.29 pc)"]
    assert sky.split(" | ")[2] == "1" and "LTS-t5-50 exact s1 fewer" in sky
    end = lines["particles beyond 20 pc at 3 Myr"].split(" | ")
    assert end[2:5] == ["70", "-", "-"]       # s2 did not reach 3 Myr: no value, no spread
    assert "LTS-t5-50 exact s1 yes; LTS-t5-50 exact s2 no" in lines["kick energy injected / (injections x Delta E_in)"]


def test_store_keeps_the_columns_of_runs_whose_snapshots_are_gone(result, tmp_path):
    """A write with --store, then one where only s1's snapshots remain: s2's column and the
    seed spread are the same in both tables, and the store still holds both runs."""
    first_root = Path(result[0]["LTS-t5-50 exact s1"]["dir"]).parent
    store, md1, md2 = tmp_path / "store.json", tmp_path / "one.md", tmp_path / "two.md"
    for md in (md1, md2):
        md.write_text("## %s\n\nold\n" % cnd_comparison.SECTION)
    assert cnd_comparison.main(["--runs", str(first_root), "--store", str(store), "--markdown", str(md1)]) == 0
    only_s1 = tmp_path / "runs"
    shutil.copytree(first_root / "cnd3_LTS-t5-50_exact_seed1", only_s1 / "cnd3_LTS-t5-50_exact_seed1")
    assert cnd_comparison.main(["--runs", str(only_s1), "--store", str(store), "--markdown", str(md2)]) == 0
    rows = lambda md: [line for line in md.read_text().splitlines() if line.startswith("| ")]   # noqa: E731
    assert rows(md2) == rows(md1)
    assert "as --store kept them: LTS-t5-50 exact s2: runs in %s." % first_root in md2.read_text()
    assert sorted(json.loads(store.read_text())) == ["LTS-t5-50 exact s1", "LTS-t5-50 exact s2"]
