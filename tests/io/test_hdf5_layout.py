"""The HDF5 snapshots gcturb writes, seen from outside: h5py finds Gadget-2's names, shapes,
dtypes and header attributes (docs/formats.md); the values are the particles' values rounded
to the precision written; yt opens them as plain Gadget HDF5 files (GadgetHDF5Dataset, not
SWIFT/Arepo/OWLS/Eagle/Gizmo); SPLASH reads the format-1 files.

The files come from the C++ side: test_io_roundtrip --gtest_filter=PythonInterop.WriteSamples
with GCTURB_IO_SAMPLE_DIR set (binary under $GCTURB_BUILD_ROOT, default build/, SETUP generic).
"""
import os
import shutil
import subprocess

import numpy as np
import pytest

h5py = pytest.importorskip("h5py")

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.join(REPO, os.environ.get("GCTURB_BUILD_ROOT", "build"))
BINARY = os.path.join(BUILD, "generic", "tests", "test_io_roundtrip")


def load_expected(directory):
    """expected.txt: every particle's values at full precision, by ID."""
    rows = np.loadtxt(os.path.join(directory, "expected.txt"))
    with open(os.path.join(directory, "expected.txt")) as f:
        time = float(f.readline().split()[2])
        table = np.array([float(x) for x in f.readline().split()[2:]])
    cols = "id type mass x y z vx vy vz u rho hsml pot ax ay az".split()
    return {c: rows[:, k] for k, c in enumerate(cols)}, time, table


@pytest.fixture(scope="module")
def samples(tmp_path_factory):
    if not os.path.exists(BINARY):
        pytest.fail("%s is missing: build it with `make unit-tests`" % BINARY)
    d = str(tmp_path_factory.mktemp("samples"))
    env = dict(os.environ, GCTURB_IO_SAMPLE_DIR=d)
    r = subprocess.run([BINARY, "--gtest_filter=PythonInterop.WriteSamples"], env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    return d


HEADER_DTYPES = {
    # name: (dtype, shape) as Gadget-2's io.c writes them
    "NumPart_ThisFile": ("<i4", (6,)), "NumPart_Total": ("<u4", (6,)),
    "NumPart_Total_HighWord": ("<u4", (6,)), "NumPart_Total_HW": ("<u4", (6,)),
    "MassTable": ("<f8", (6,)), "Time": ("<f8", ()), "Redshift": ("<f8", ()), "BoxSize": ("<f8", ()),
    "NumFilesPerSnapshot": ("<i4", ()), "Omega0": ("<f8", ()), "OmegaLambda": ("<f8", ()),
    "HubbleParam": ("<f8", ()), "Flag_Sfr": ("<i4", ()), "Flag_Cooling": ("<i4", ()),
    "Flag_StellarAge": ("<i4", ()), "Flag_Metals": ("<i4", ()), "Flag_Feedback": ("<i4", ()),
    "Flag_Entropy_ICs": ("<u4", (6,)),
}
COUNTS = [11, 7, 0, 5, 3, 1]


def test_header_attributes(samples):
    expected, time, table = load_expected(samples)
    with h5py.File(os.path.join(samples, "sample_f3.hdf5"), "r") as f:
        attrs = f["Header"].attrs
        assert set(attrs.keys()) == set(HEADER_DTYPES)
        for name, (dtype, shape) in HEADER_DTYPES.items():
            a = attrs.get_id(name)
            assert a.dtype == np.dtype(dtype), name
            assert a.shape == shape, name
        assert list(attrs["NumPart_ThisFile"]) == COUNTS
        assert list(attrs["NumPart_Total"]) == COUNTS
        assert list(attrs["NumPart_Total_HighWord"]) == [0] * 6
        assert list(attrs["MassTable"]) == list(table)
        assert attrs["Time"] == time
        assert attrs["NumFilesPerSnapshot"] == 1
        assert list(attrs["Flag_Entropy_ICs"]) == [0] * 6


@pytest.mark.parametrize("name,float_dtype,extras", [("sample_f3.hdf5", "<f4", True),
                                                      ("sample_f3_double.hdf5", "<f8", False)])
def test_datasets_names_shapes_dtypes(samples, name, float_dtype, extras):
    with h5py.File(os.path.join(samples, name), "r") as f:
        groups = {k for k in f.keys() if k.startswith("PartType")}
        assert groups == {"PartType%d" % t for t, n in enumerate(COUNTS) if n > 0}, "a group per type present"
        for t, n in enumerate(COUNTS):
            if n == 0:
                continue
            g = f["PartType%d" % t]
            want = {"Coordinates": (n, 3), "Velocities": (n, 3), "ParticleIDs": (n,)}
            if t != 1:  # type 1 takes its mass from the MassTable
                want["Masses"] = (n,)
            if t == 0:
                want.update(InternalEnergy=(n,), Density=(n,), SmoothingLength=(n,))
            if extras:
                want.update(Potential=(n,), Acceleration=(n, 3))
            assert set(g.keys()) == set(want), "PartType%d" % t
            for ds, shape in want.items():
                assert g[ds].shape == shape, (t, ds)
                assert g[ds].dtype == np.dtype("<u4" if ds == "ParticleIDs" else float_dtype), (t, ds)


def test_values_are_the_particles_at_the_precision_written(samples):
    e, _, table = load_expected(samples)
    for name, dtype in (("sample_f3.hdf5", np.float32), ("sample_f3_double.hdf5", np.float64)):
        with h5py.File(os.path.join(samples, name), "r") as f:
            for t, n in enumerate(COUNTS):
                if n == 0:
                    continue
                g = f["PartType%d" % t]
                ids = g["ParticleIDs"][()]
                rows = np.searchsorted(e["id"], ids)
                assert np.array_equal(e["id"][rows], ids)
                assert np.all(e["type"][rows] == t)
                pos = np.stack([e["x"], e["y"], e["z"]], axis=1)[rows].astype(dtype)
                assert np.array_equal(g["Coordinates"][()], pos), name
                vel = np.stack([e["vx"], e["vy"], e["vz"]], axis=1)[rows].astype(dtype)
                assert np.array_equal(g["Velocities"][()], vel), name
                if "Masses" in g:
                    assert np.array_equal(g["Masses"][()], e["mass"][rows].astype(dtype))
                else:
                    assert np.all(e["mass"][rows] == table[t])
                if t == 0:
                    for ds, col in (("InternalEnergy", "u"), ("Density", "rho"), ("SmoothingLength", "hsml")):
                        assert np.array_equal(g[ds][()], e[col][rows].astype(dtype)), ds
                if "Potential" in g:
                    assert np.array_equal(g["Potential"][()], e["pot"][rows].astype(dtype))
                    acc = np.stack([e["ax"], e["ay"], e["az"]], axis=1)[rows].astype(dtype)
                    assert np.array_equal(g["Acceleration"][()], acc)


def test_extra_groups(samples):
    with h5py.File(os.path.join(samples, "sample_f3.hdf5"), "r") as f:
        p = f["Parameters"].attrs
        assert p["TimeMax"] == 100 and p["TimeMax"].dtype == np.int64
        assert p["ErrTolForceAcc"] == 0.005 and p["ErrTolForceAcc"].dtype == np.float64
        assert p["OutputDir"] == b"out/"
        assert p["InitCondFile"] == b"ics/test"
        u = f["Units"].attrs
        assert u["UnitLength_in_cm"] == 3.0856775814913673e18
        assert u["UnitMass_in_g"] == 1.98841e33
        assert u["UnitVelocity_in_cm_per_s"] == 1e5
        assert u["UnitTime_in_s"] == pytest.approx(3.0856775814913673e13, rel=1e-15)
        assert u["Unit length in cgs (U_L)"] == 3.0856775814913673e18
        assert u["Unit time in cgs (U_t)"] == u["UnitTime_in_s"]
        c = f["Code"].attrs
        assert c["Code"] == b"gcturb"
        assert c["Version"] == b"test-version"
        assert c["BuildFlags"] == b"SETUP=test"
        # what would make yt take it for another code
        for other in ("Config", "Constants", "HashTable", "RuntimePars", "FOF", "Group", "Subhalo"):
            assert other not in f
        assert "Code" not in f["Header"].attrs


def test_multi_file_set(samples):
    names = [os.path.join(samples, "sample_f3_multi.%d.hdf5" % k) for k in range(3)]
    total = np.zeros(6, dtype=int)
    for name in names:
        with h5py.File(name, "r") as f:
            a = f["Header"].attrs
            assert a["NumFilesPerSnapshot"] == 3
            assert list(a["NumPart_Total"]) == COUNTS
            total += a["NumPart_ThisFile"]
            for t in range(6):
                n = a["NumPart_ThisFile"][t]
                assert ("PartType%d" % t in f) == (n > 0)
                if n:
                    assert f["PartType%d/Coordinates" % t].shape == (n, 3)
    assert list(total) == COUNTS
    assert not os.path.exists(os.path.join(samples, "sample_f3_multi.hdf5"))
    assert not [n for n in os.listdir(samples) if ".tmp-" in n], "no temporary file left"


def test_yt_loads_them_as_gadget(samples):
    yt = pytest.importorskip("yt", reason="yt (python3-yt) is not installed")
    e, time, _ = load_expected(samples)
    for name in ("sample_f3.hdf5", "sample_f3_multi.0.hdf5"):
        ds = yt.load(os.path.join(samples, name))
        assert type(ds).__name__ == "GadgetHDF5Dataset", name
        ad = ds.all_data()
        assert ad[("all", "particle_mass")].shape == (sum(COUNTS),)
        ids = np.sort(ad[("PartType0", "ParticleIDs")].d.astype(np.int64))
        assert np.array_equal(ids, e["id"][e["type"] == 0].astype(np.int64))
        assert float(ds.current_time.d) == time
    ds = yt.load(os.path.join(samples, "sample_f1"))
    assert type(ds).__name__ == "GadgetDataset"
    assert ds.all_data()[("all", "particle_mass")].shape == (sum(COUNTS),)


def test_splash_reads_format1(samples, tmp_path):
    splash = shutil.which("splash")
    if splash is None:
        pytest.skip("splash is not installed")
    shutil.copy(os.path.join(samples, "sample_f1"), tmp_path)
    r = subprocess.run([splash, "to", "ascii", "-f", "gadget", "sample_f1"], cwd=tmp_path, stdin=subprocess.DEVNULL,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    # splash prints 16 digits: enough to give back each 4-byte float exactly
    rows = np.loadtxt(tmp_path / "sample_f1.ascii").astype(np.float32)
    e, _, table = load_expected(samples)
    assert rows.shape == (sum(COUNTS), 10)
    # splash lists particles in file order: type by type, within a type by ID here
    order = np.lexsort((e["id"], e["type"]))
    mass = np.where(table[e["type"].astype(int)] != 0, table[e["type"].astype(int)], e["mass"])
    for k, col in enumerate(["x", "y", "z", "vx", "vy", "vz"]):
        assert np.array_equal(rows[:, k], e[col][order].astype(np.float32)), col
    assert np.array_equal(rows[:, 6], mass[order].astype(np.float32))
    gas = order[: COUNTS[0]]
    assert np.array_equal(rows[: COUNTS[0], 7], e["u"][gas].astype(np.float32))
    assert np.array_equal(rows[: COUNTS[0], 8], e["rho"][gas].astype(np.float32))
    # splash halves Gadget's smoothing length (Gadget's h is the kernel's support radius)
    assert np.allclose(rows[: COUNTS[0], 9], 0.5 * e["hsml"][gas].astype(np.float32), rtol=1e-6)
