"""The scenes' ICs reproduce their specification (thesis chapters 2-4): gcturb-ics cmz, ring
and cnd at small --scale, checked for particle number and mass, total mass, radial and
vertical distributions, each cloud's virial ratio, and circular speeds against potentials
written here from the thesis's equations (not from the C++ modules).

Tolerances: masses and the virial ratio are set exactly by construction, so they hold to
round-off (1e-12 / 1e-9 relative). Circular speeds are compared with a central finite
difference of Phi written from thesis eqs. 2.7-2.9 / 4.1-4.3 (step 1e-5 R: truncation error
~1e-10, float round-off ~1e-10), so 1e-7 relative. Distributions: Kolmogorov-Smirnov tests
against the specified CDF; with the fixed seed the files are deterministic, and p > 1e-3
fails a correct generator for one seed in a thousand (a wrong radius law or scale height by
10% gives p < 1e-6 at these sample sizes).
"""
import math
import subprocess

import numpy as np
import pytest

from analysis import snapshot
from support import binary

# Code units of gcturb-ics: pc, Msun, km/s.
G = 6.67430e-8 * 1.98841e33 / (3.0856775814913673e18 * 1e10)  # pc (km/s)^2 / Msun
KMS_PER_KPC = 1e-3  # (km/s/kpc) -> (km/s)/pc
K_BOLTZMANN, M_PROTON = 1.380649e-16, 1.67262192369e-24


def generate(tmp_path_factory, scene, *args, fmt=3):
    out = tmp_path_factory.mktemp(scene) / scene
    proc = subprocess.run([str(binary("generic", "gcturb-ics")), scene, *map(str, args), "--format", str(fmt),
                           "-o", str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    header, parts = snapshot.read_snapshot(str(out) + (".hdf5" if fmt == 3 else ""))
    gas = parts[0]
    order = np.argsort(gas["ParticleIDs"])
    return {k: np.asarray(v)[order] for k, v in gas.items()}


def ks_pvalue(samples, cdf):
    """Two-sided Kolmogorov-Smirnov p-value (asymptotic series, adequate for n >= 50)."""
    x = np.sort(samples)
    n = len(x)
    f = cdf(x)
    d = max(np.max(np.arange(1, n + 1) / n - f), np.max(f - np.arange(n) / n))
    t = (math.sqrt(n) + 0.12 + 0.11 / math.sqrt(n)) * d
    return max(0.0, min(1.0, 2 * sum((-1) ** (k - 1) * math.exp(-2 * k * k * t * t) for k in range(1, 101))))


def area_cdf(r_min, r_max):
    return lambda R: (R**2 - r_min**2) / (r_max**2 - r_min**2)


def gauss_cdf(sigma):
    return lambda z: 0.5 * (1 + np.vectorize(math.erf)(z / (sigma * math.sqrt(2))))


def zhao_potential(x, y, z):
    """Thesis eqs. 2.7-2.9 (alpha 0.25, b20 0.3, b22 0.1, rho0 40 Msun/pc^3, r0 100 pc, §2.2.3),
    in spherical coordinates, with the module's documented core r -> s = sqrt(r^2 + 0.05^2) and
    central black hole 4e6 Msun softened by 0.05 pc (BarCoreRadius, BarBlackHole* defaults)."""
    alpha, b20, b22, rho0, r0, rc = 0.25, 0.3, 0.1, 40.0, 100.0, 0.05
    r = np.sqrt(x * x + y * y + z * z)
    s = np.sqrt(r * r + rc * rc)
    u = z / r
    phi = np.arctan2(y, x)
    Y = -b20 * (3 * u * u - 1) / 2 + b22 * 3 * (1 - u * u) * np.cos(2 * phi)  # eq. 2.9
    P = 1 / (alpha * (1 + alpha)) - (r / s) ** 2 * Y / ((2 - alpha) * (3 + alpha))  # eq. 2.8
    return 4 * math.pi * G * rho0 * r0**2 * (s / r0) ** alpha * P - G * 4e6 / np.sqrt(r * r + 0.05**2)  # eq. 2.7


def nsc_potential(x, y, z):
    """Thesis eqs. 4.1-4.3: M_bh 4e6 Msun (softened 0.01 pc, BlackHoleSoftening), v_c 98.6 km/s,
    R_c 2 pc."""
    r2 = x * x + y * y + z * z
    return -G * 4e6 / np.sqrt(r2 + 0.01**2) + 0.5 * 98.6**2 * np.log(2.0**2 + r2)


def circular_speed2(potential, pos):
    """R dPhi/dR at each position, by a central difference in R at fixed z and azimuth."""
    x, y, z = pos.T
    R = np.hypot(x, y)
    h = 1e-5 * R
    ex, ey = x / R, y / R
    dphi = potential(x + h * ex, y + h * ey, z) - potential(x - h * ex, y - h * ey, z)
    return R * dphi / (2 * h)


def inertial_velocity(pos, vel, omega_kms_kpc):
    w = omega_kms_kpc * KMS_PER_KPC
    return vel + w * np.stack([-pos[:, 1], pos[:, 0], np.zeros(len(pos))], axis=1)


def check_circular(pos, v, potential):
    R = np.hypot(pos[:, 0], pos[:, 1])
    e_R = np.stack([pos[:, 0] / R, pos[:, 1] / R], axis=1)
    v_R = np.sum(v[:, :2] * e_R, axis=1)
    v_phi = (pos[:, 0] * v[:, 1] - pos[:, 1] * v[:, 0]) / R
    vc2 = circular_speed2(potential, pos)
    assert np.max(np.abs(v_R)) < 1e-9 * np.max(v_phi)
    assert np.max(np.abs(v[:, 2])) == 0
    assert np.all(v_phi > 0), "orbits must be prograde (counter-clockwise about +z, the bar's sense)"
    worst = np.argmax(np.abs(v_phi**2 / vc2 - 1))
    assert abs(v_phi[worst] ** 2 / vc2[worst] - 1) < 1e-7, f"particle {worst}: v_phi^2 {v_phi[worst]**2} vs {vc2[worst]}"


# --- CMZ, thesis §2.4: 100 clouds, here of 500 particles (scale 0.05), 32^3 cubes ---------------
CMZ_SCALE, CMZ_N = 0.05, 500


@pytest.fixture(scope="module")
def cmz(tmp_path_factory):
    return generate(tmp_path_factory, "cmz", "--scale", CMZ_SCALE, "--cube-points", 32)


def clouds(gas):
    k = (gas["ParticleIDs"].astype(np.int64) - 1) // CMZ_N
    return [np.flatnonzero(k == c) for c in range(100)]


def test_cmz_counts_and_masses(cmz):
    m = cmz["Masses"]
    assert len(m) == 100 * CMZ_N
    np.testing.assert_allclose(m, 30 / CMZ_SCALE, rtol=1e-12)  # N_p m_p per cloud kept
    assert abs(m.sum() / 3e7 - 1) < 1e-12  # 100 x 1e4 x 30 Msun
    kT = K_BOLTZMANN * 100 / (2.0 * M_PROTON) / 1e10  # c_s^2 at 100 K, mu 2, (km/s)^2
    np.testing.assert_allclose(cmz["InternalEnergy"], kT, rtol=1e-6)


def test_cmz_clouds_geometry(cmz):
    com = []
    for idx in clouds(cmz):
        c = cmz["Coordinates"][idx].mean(axis=0)
        d = np.linalg.norm(cmz["Coordinates"][idx] - c, axis=1)
        # radius 4 pc; the centre of mass of 500 points sits ~0.14 pc from the sphere's centre
        assert 3.6 < d.max() < 4.4
        com.append(c)
    com = np.array(com)
    R = np.hypot(com[:, 0], com[:, 1])
    assert R.min() > 30 - 0.5 and R.max() < 200 + 0.5
    assert ks_pvalue(np.clip(R, 30, 200), area_cdf(30, 200)) > 1e-3
    assert ks_pvalue(com[:, 2], gauss_cdf(30)) > 1e-3
    gaps = np.linalg.norm(com[:, None, :] - com[None, :, :], axis=2) + 1e9 * np.eye(100)
    assert gaps.min() > 8 - 0.5, "clouds must start isolated (no overlap)"


def test_cmz_virial_ratio(cmz):
    pos = cmz["Coordinates"]
    v = inertial_velocity(pos, cmz["Velocities"], 40)
    for idx in clouds(cmz):
        x, u, m = pos[idx], v[idx], cmz["Masses"][idx]
        v_cm = np.average(u, axis=0, weights=m)
        e_turb = 0.5 * np.sum(m * np.sum((u - v_cm) ** 2, axis=1))
        d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
        iu = np.triu_indices(len(m), 1)
        e_pot = -G * np.sum((m[:, None] * m[None, :])[iu] / d[iu])
        assert abs(e_turb / abs(e_pot) - 0.5) < 1e-9


@pytest.fixture(scope="module")
def cmz_small_clouds(tmp_path_factory):
    """Clouds of radius 0.01 pc: their centre of mass is within ~4e-4 pc of the centre at which
    the generator evaluated the orbit, so the orbit can be checked to 1e-5."""
    return generate(tmp_path_factory, "cmz", "--scale", CMZ_SCALE, "--cube-points", 8, "--cloud-radius", 0.01)


def test_cmz_cloud_orbits(cmz_small_clouds):
    """Centre-of-mass motion: circular in the bar (§2.2.3), parallel to the plane, plus
    v_z = 0.5 v_phi toward the plane (§2.4). Tolerance 1e-5: the COM is an angle < 4e-4 / 30
    from the centre and v_c^2 changes by < 1e-5 over 4e-4 pc."""
    gas = cmz_small_clouds
    v = inertial_velocity(gas["Coordinates"], gas["Velocities"], 40)
    for idx in clouds(gas):
        c = gas["Coordinates"][idx].mean(axis=0)
        v_cm = v[idx].mean(axis=0)
        R = math.hypot(c[0], c[1])
        v_phi = (c[0] * v_cm[1] - c[1] * v_cm[0]) / R
        v_R = (c[0] * v_cm[0] + c[1] * v_cm[1]) / R
        assert abs(v_R) < 1e-5 * v_phi
        assert abs(v_cm[2] / v_phi + 0.5 * math.copysign(1, c[2])) < 1e-5
        vc2 = circular_speed2(zhao_potential, c[None, :])[0]
        assert abs(v_phi**2 / vc2 - 1) < 1e-5


# --- rings, thesis §3.3: 1e8 Msun in 130-Msun particles, here scale 0.01 -----------------------
@pytest.fixture(scope="module")
def ring(tmp_path_factory):
    return generate(tmp_path_factory, "ring", "--scale", 0.01)


def test_ring_spec(ring):
    n = round(1e8 / 130 * 0.01)
    m, pos = ring["Masses"], ring["Coordinates"]
    assert len(m) == n
    np.testing.assert_allclose(m, 1e8 / n, rtol=1e-12)
    assert abs(m.sum() / 1e8 - 1) < 1e-12
    R = np.hypot(pos[:, 0], pos[:, 1])
    assert R.min() >= 30 and R.max() <= 2000
    assert ks_pvalue(R, area_cdf(30, 2000)) > 1e-3
    assert ks_pvalue(pos[:, 2], gauss_cdf(50)) > 1e-3
    np.testing.assert_allclose(ring["InternalEnergy"], 0.6**2, rtol=1e-12)  # Table 3.1: c_s 0.6 km/s
    check_circular(pos, inertial_velocity(pos, ring["Velocities"], 40), zhao_potential)


def test_ring_fast_bar_frame(tmp_path_factory, ring):
    """--omega-bar 63 (fast bar, §3.2): the same orbits, seen from the faster frame."""
    fast = generate(tmp_path_factory, "ring", "--scale", 0.01, "--omega-bar", 63, "--sound-speed", 10)
    np.testing.assert_array_equal(fast["Coordinates"], ring["Coordinates"])
    np.testing.assert_allclose(inertial_velocity(fast["Coordinates"], fast["Velocities"], 63),
                               inertial_velocity(ring["Coordinates"], ring["Velocities"], 40), rtol=0, atol=1e-10)
    np.testing.assert_allclose(fast["InternalEnergy"], 100.0, rtol=1e-12)  # HSP: c_s 10 km/s


# --- CND, thesis §4.3: 1e6 particles, 4.5e4 Msun, here scale 0.01; written as format 1 ---------
@pytest.fixture(scope="module")
def cnd(tmp_path_factory):
    return generate(tmp_path_factory, "cnd", "--scale", 0.01, fmt=1)


def test_cnd_spec(cnd):
    m, pos = cnd["Masses"], cnd["Coordinates"]
    assert len(m) == 10000
    np.testing.assert_allclose(m, 4.5e4 / 1e4, rtol=1e-12)
    assert abs(m.sum() / 4.5e4 - 1) < 1e-12
    R = np.hypot(pos[:, 0], pos[:, 1])
    assert R.min() >= 1.5 and R.max() <= 4.5
    assert ks_pvalue(R, area_cdf(1.5, 4.5)) > 1e-3
    assert ks_pvalue(pos[:, 2], gauss_cdf(0.2)) > 1e-3
    kT = K_BOLTZMANN * 200 / (2.0 * M_PROTON) / 1e10  # T = 200 K (§4.3), mu 2
    np.testing.assert_allclose(cnd["InternalEnergy"], kT, rtol=1e-6)
    check_circular(pos, cnd["Velocities"], nsc_potential)


def test_ks_detects_a_wrong_law(ring):
    """The distribution checks can fail: the ring's radii against a uniform-in-R law and its
    heights against a 10% larger scale height are rejected."""
    pos = ring["Coordinates"]
    R = np.hypot(pos[:, 0], pos[:, 1])
    assert ks_pvalue(R, lambda r: (r - 30) / (2000 - 30)) < 1e-6
    assert ks_pvalue(pos[:, 2], gauss_cdf(55)) < 1e-3


def test_bad_option_names_it(tmp_path):
    proc = subprocess.run([str(binary("generic", "gcturb-ics")), "cmz", "--cloud-radios", "4", "-o",
                           str(tmp_path / "x")], capture_output=True, text=True)
    assert proc.returncode != 0 and "--cloud-radios" in proc.stderr
