"""Bad input never runs silently and never costs what is already written.

A valid small run (gas in format 1 and in HDF5, a parameter file that runs) is damaged in the
ways a user found (named cases) and in ways drawn from a fixed seed (flipped bytes in the
format-1 header and its record markers, truncated IC files, out-of-range values, wrong types,
duplicated and unknown keys). Each case runs on 1 and 2 ranks and must
  - end with an exit status != 0 within 60 s (they all fail before any work, in about the MPI
    start-up time),
  - say which file, and the line, block, field or particle (the case's `expect` strings),
  - leave OutputDir as it was: it exists beforehand with a file of an earlier run in it, and
    after the refused run holds exactly that file with the same bytes.
The valid run itself is run once (1 rank) so that a case fails because of its damage and not
because the base setup is broken."""
import random
import subprocess
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from analysis import snapshot
from support import MPIRUN, binary, run_gcturb, write_parameters

N_GAS = 32
SEED = 20261221
RANDOM_CASES = 6
EARLIER = b"an earlier run's file: a refused run must leave it alone\n"

VALID = {"InitCondFile": "ics.hdf5", "ICFormat": 3, "TimeMax": 0.02, "TimeBetSnapshot": 0.02,
         "TimeOfFirstSnapshot": 0.0, "SofteningGas": 0.05, "DesNumNgb": N_GAS}  # at most the gas count


def gas_parts(u=1.0):
    rng = np.random.default_rng(7)
    pos = rng.random((N_GAS, 3))
    return {0: dict(Coordinates=pos, Velocities=np.zeros_like(pos), Masses=np.full(N_GAS, 1.0 / N_GAS),
                    ParticleIDs=np.arange(1, N_GAS + 1, dtype=np.uint32), InternalEnergy=np.full(N_GAS, u))}


def write_gas(directory, fmt, parts=None, units=None):
    """Gas ICs `directory`/ics (format 1, 4-byte floats) or ics.hdf5; returns the file."""
    names = snapshot.write_snapshot(str(directory / "ics"), parts or gas_parts(), fmt=fmt,
                                    double_precision=fmt == 3, units=units)
    return Path(names[0])


def prepare(directory, fmt=3, overrides=None, drop=()):
    """The valid run in `directory` (ICs, run.param, OutputDir with an earlier file)."""
    directory.mkdir(parents=True, exist_ok=True)
    ics = write_gas(directory, fmt)
    values = dict(VALID, InitCondFile=ics.name, ICFormat=fmt)
    values.update(overrides or {})
    params = write_parameters(directory / "run.param", values, drop=drop)
    (directory / "out").mkdir(exist_ok=True)
    (directory / "out" / "earlier.txt").write_bytes(EARLIER)
    return params, ics


def line_of(params, key):
    return next(i for i, l in enumerate(params.read_text().splitlines(), 1) if l.split()[:1] == [key])


def flip(path, offset, xor):
    data = bytearray(path.read_bytes())
    data[offset] ^= xor
    path.write_bytes(bytes(data))


# --- the named cases: each makes its damage in a prepared directory, returns what the message
#     must contain ------------------------------------------------------------------------------

def seven_unknown_keys(d):
    params, _ = prepare(d)
    keys = [f"NoSuchKey{k}" for k in range(7)]
    params.write_text(params.read_text() + "".join(f"{k} 1\n" for k in keys))
    return params, [f"run.param:{line_of(params, k)}: {k}: unknown key" for k in keys] + ["7 problems"]


def des_num_ngb_huge(d):
    params, _ = prepare(d, overrides={"DesNumNgb": 1000000000})
    return params, [f"run.param:{line_of(params, 'DesNumNgb')}: DesNumNgb: must be <= 10000"]


def des_num_ngb_wraps(d):
    params, _ = prepare(d, overrides={"DesNumNgb": 2**32 + 64})
    return params, [f"run.param:{line_of(params, 'DesNumNgb')}: DesNumNgb: '{2**32 + 64}' does not fit"]


def des_num_ngb_above_gas_count(d):
    # In range (<= 10000), but more neighbours than the ICs hold gas particles.
    params, _ = prepare(d, overrides={"DesNumNgb": N_GAS + 1})
    return params, [f"run.param:{line_of(params, 'DesNumNgb')}: DesNumNgb {N_GAS + 1} is larger than the {N_GAS} "
                    "gas particles of ", "ics.hdf5"]


def neighbour_target_below_self_count(d):
    # DesNumNgb + MaxNumNgbDeviation = 10: a particle alone counts 10.67 (cubic spline), so no h
    # reaches it; sph/density.hpp said so only at the first density, after OutputDir was written.
    params, _ = prepare(d, overrides={"DesNumNgb": 8, "MaxNumNgbDeviation": 2})
    return params, [f"run.param:{line_of(params, 'MaxNumNgbDeviation')}: DesNumNgb + MaxNumNgbDeviation = 10 "
                    f"(DesNumNgb from {params}:{line_of(params, 'DesNumNgb')}) is not above the 10.67 neighbours"]


def num_files_wraps(d):
    params, _ = prepare(d, overrides={"NumFilesPerSnapshot": 4294967297})
    return params, [f"run.param:{line_of(params, 'NumFilesPerSnapshot')}: NumFilesPerSnapshot: '4294967297' does not fit"]


def softening_underflows(d):
    params, _ = prepare(d, overrides={"SofteningGas": "1e-400"})
    return params, [f"run.param:{line_of(params, 'SofteningGas')}: SofteningGas: '1e-400' is below the smallest normal"]


def softening_subnormal(d):
    params, _ = prepare(d, overrides={"SofteningGas": "1e-310"})
    return params, [f"run.param:{line_of(params, 'SofteningGas')}: SofteningGas: '1e-310' is below the smallest normal"]


def bom_and_unknown_key(d):
    params, _ = prepare(d)
    params.write_bytes(b"\xef\xbb\xbfTimeMaxx 1\n" + params.read_bytes())
    return params, ["run.param:1: TimeMaxx: unknown key (did you mean TimeMax?)"]


def parameter_file_is_a_directory(d):
    prepare(d)
    (d / "dir.param").mkdir()
    return d / "dir.param", ["dir.param: is a directory, not a parameter file"]


def ic_file_is_a_directory(d):
    params, _ = prepare(d, overrides={"InitCondFile": "icdir"})
    (d / "icdir").mkdir()
    return params, ["icdir: is a directory, not initial conditions"]


def snapshot_subdirectory_missing(d):
    params, _ = prepare(d, overrides={"SnapshotFileBase": "snaps/snapshot"})
    return params, [f"run.param:{line_of(params, 'SnapshotFileBase')}: SnapshotFileBase: the directory",
                    "out/snaps' does not exist"]


def format1_mass_table_flipped(d):
    # Byte 6 of MassTable[0] (file offset 4 + 24 + 6): 0 becomes 2^48 x 2^-1074 = 1.39e-309.
    params, ics = prepare(d, fmt=1)
    flip(ics, 4 + 24 + 6, 0x01)
    return params, ["ics: header: MassTable[0] (gas) is 1.39", "a positive normal double"]


def format1_mass_table_normal(d):
    # The same entry made the smallest normal double (bit 52: 2.2e-308): the MASS block would
    # be read as U and U as RHO; the missing HSML after that RHO gives it away.
    params, ics = prepare(d, fmt=1)
    flip(ics, 4 + 24 + 6, 0x10)
    return params, ["ics: RHO block without HSML after U, and MassTable[0] ="]


def format1_negative_count(d):
    params, ics = prepare(d, fmt=1)
    flip(ics, 4 + 3, 0x80)  # the top byte of npart[0]: negative as Gadget-2's int
    return params, ["ics: header: NumPart_ThisFile[0] is 2147483680"]


def negative_u(d):
    params, _ = prepare(d)
    parts = gas_parts()
    parts[0]["InternalEnergy"][5] = -1.0
    write_gas(d, 3, parts)
    return params, ["ics.hdf5: U block: particle type 0 (gas) #5", "ID 6: negative internal energy -1"]


def hdf5_huge_count(d):
    params, ics = prepare(d)
    with h5py.File(ics, "r+") as f:
        counts = f["Header"].attrs["NumPart_ThisFile"].copy()
        counts[0] = 2**31 - 1
        f["Header"].attrs["NumPart_ThisFile"] = counts
        total = f["Header"].attrs["NumPart_Total"].copy()
        total[0] = 2**31 - 1
        f["Header"].attrs["NumPart_Total"] = total
    return params, ["ics.hdf5", "2147483647"]


def hdf5_units_disagree(d):
    # The thesis fork's galaxy.param (pc, 1e5 Msun) with ICs written in Msun.
    params, _ = prepare(d, overrides={"UnitLength_in_cm": 3.0856775814913673e18, "UnitMass_in_g": 1.98841e38,
                                      "UnitVelocity_in_cm_per_s": 1e5, "GravityConstantInternal": 0})
    write_gas(d, 3, units={"UnitLength_in_cm": 3.0856775814913673e18, "UnitMass_in_g": 1.98841e33,
                           "UnitVelocity_in_cm_per_s": 1e5})
    return params, ["UnitMass_in_g 1.98841e+38 (", f"run.param:{line_of(params, 'UnitMass_in_g')}) but 1.98841e+33 in ics.hdf5/Units"]


def not_enough_memory(d):
    params, _ = prepare(d)
    return params, ["ics.hdf5 needs about", f"{N_GAS} particles as the header says", "available"], \
        {"GCTURB_MEMORY_AVAILABLE": "1000"}


def library_points_outside_range(d):
    params, _ = prepare(d, overrides={"TurbLibraryPoints": 4096})
    return params, [f"run.param:{line_of(params, 'TurbLibraryPoints')}: TurbLibraryPoints: must be <= 1024, not 4096"]


def library_larger_than_memory(d):
    # 10 cubes of 1024^3 points: 120 GiB, inside the range but not on this machine (nor,
    # with GCTURB_MEMORY_AVAILABLE, on any machine the test runs on).
    params, _ = prepare(d, overrides={"TurbLibraryPoints": 1024})
    return params, ["the cube library (TurbLibraryPoints, TurbLibraryCubes) needs about 120 GiB",
                    "10 cubes of 1024^3 points"], {"GCTURB_MEMORY_AVAILABLE": str(64 * 2**30)}


library_points_outside_range.setup = library_larger_than_memory.setup = "driven"

NAMED = [library_points_outside_range, library_larger_than_memory, seven_unknown_keys, des_num_ngb_huge, des_num_ngb_wraps,
         des_num_ngb_above_gas_count, neighbour_target_below_self_count, num_files_wraps, softening_underflows,
         softening_subnormal, bom_and_unknown_key, parameter_file_is_a_directory, ic_file_is_a_directory,
         snapshot_subdirectory_missing, format1_mass_table_flipped, format1_mass_table_normal,
         format1_negative_count, negative_u, hdf5_huge_count, hdf5_units_disagree, not_enough_memory]


# --- cases drawn at random from SEED --------------------------------------------------------

# Numeric keys with values that break their range (bounds from docs/parameters.md).
OUT_OF_RANGE = {"DesNumNgb": ["0", "10001", "-3"], "ErrTolIntAccuracy": ["0", "-1e-3"], "ICFormat": ["4", "0"],
                "NumFilesPerSnapshot": ["0", "65537", "2147483648"], "TypeOfOpeningCriterion": ["2"],
                "CourantFac": ["-0.1", "0"], "MaxSizeTimestep": ["0", "1e-320"], "UnitMass_in_g": ["0", "-1"],
                "TreeDomainUpdateFrequency": ["-1"], "OutputListOn": ["3"], "MinGasTemp": ["-5", "4.9e-324"]}
WRONG_TYPE = {"DesNumNgb": ["64.0", "sixty-four", "1e2"], "TimeMax": ["soon", "1.0.0", "inf", "nan"],
              "ICFormat": ["hdf5"], "BoxSize": ["1 2"], "SofteningGas": ["0.05pc"]}


def random_case(index):
    rng = random.Random(SEED + index)
    kind = rng.choice(["flip", "marker", "truncate1", "truncate3", "range", "type", "duplicate", "unknown"])

    def make(d):
        if kind in ("flip", "marker", "truncate1"):
            params, ics = prepare(d, fmt=1)
        else:
            params, ics = prepare(d)
        size = ics.stat().st_size
        if kind == "flip":  # a byte of a particle count: the POS record no longer fits it
            flip(ics, 4 + rng.randrange(0, 24), rng.randrange(1, 256))
            return params, ["ics: "]
        if kind == "marker":  # a record marker of the header or of the POS block
            flip(ics, rng.choice([0, 1, 2, 3, 260, 261, 262, 263, 264, 265]), rng.randrange(1, 256))
            return params, ["ics: "]
        if kind in ("truncate1", "truncate3"):
            data = ics.read_bytes()
            ics.write_bytes(data[: rng.randrange(0, size)])
            return params, [ics.name + ": "]
        lines = params.read_text().splitlines(keepends=True)
        if kind == "range":
            key = rng.choice(sorted(OUT_OF_RANGE))
            value = rng.choice(OUT_OF_RANGE[key])
        elif kind == "type":
            key = rng.choice(sorted(WRONG_TYPE))
            value = rng.choice(WRONG_TYPE[key])
        if kind in ("range", "type"):
            lines = [l for l in lines if l.split()[:1] != [key]]
            at = rng.randrange(1, len(lines) + 1)
            lines.insert(at, f"{key} {value}\n")
            params.write_text("".join(lines))
            return params, [f"run.param:{at + 1}: {key}: "]
        if kind == "duplicate":
            at = rng.randrange(1, len(lines))
            lines.append(lines[at])
            params.write_text("".join(lines))
            key = lines[at].split()[0]
            return params, [f"run.param:{len(lines)}: {key}: given twice (first on line {at + 1})"]
        key = "".join(rng.choice("abcdefghijklmnopqrstuvwxyzXYZ_") for _ in range(rng.randrange(3, 12)))
        lines.insert(rng.randrange(1, len(lines) + 1), f"{key} {rng.randrange(100)}\n")
        params.write_text("".join(lines))
        return params, [f"run.param:{line_of(params, key)}: {key}: unknown key"]

    make.__name__ = f"random{index:02d}_{kind}"
    return make


CASES = NAMED + [random_case(k) for k in range(RANDOM_CASES)]


def run_case(param_file, ranks, env_extra=None, setup="generic"):
    import os

    cmd = [str(binary(setup)), str(param_file)]
    if ranks > 1:
        cmd = MPIRUN + ["-np", str(ranks)] + cmd
    env = dict(os.environ, **(env_extra or {}))
    start = time.monotonic()
    proc = subprocess.run(cmd, cwd=Path(param_file).parent, capture_output=True, text=True, timeout=60, env=env)
    return proc, time.monotonic() - start


def test_the_valid_base_run_runs(tmp_path):
    """The undamaged inputs run (format 1 and HDF5), so every refusal below is the damage's."""
    for fmt in (1, 3):
        params, _ = prepare(tmp_path / f"f{fmt}", fmt=fmt)
        run_gcturb(params, timeout=60)  # fails unless gcturb exits 0
        info = (tmp_path / f"f{fmt}" / "out" / "info.txt").read_text()
        assert "carry no units" in info and "UnitMass_in_g 1" in info, info


@pytest.mark.parametrize("ranks", [1, 2])
@pytest.mark.parametrize("case", CASES, ids=lambda c: c.__name__)
def test_bad_input_is_refused_naming_where_and_writes_nothing(tmp_path, case, ranks):
    """Exit != 0, a message naming the file and the line / block / field / particle, within
    60 s, and OutputDir exactly as it was (one earlier file, unchanged)."""
    made = case(tmp_path)
    param_file, expect = made[0], made[1]
    env = made[2] if len(made) > 2 else None
    proc, seconds = run_case(param_file, ranks, env, getattr(case, "setup", "generic"))
    message = proc.stdout + proc.stderr
    assert proc.returncode != 0, f"{case.__name__} ran (exit 0):\n{message[-2000:]}"
    assert "gcturb: error" in proc.stderr, message[-2000:]
    for text in expect:
        assert text in proc.stderr, f"{case.__name__}: '{text}' not in:\n{proc.stderr[-3000:]}"
    out = tmp_path / "out"
    assert sorted(p.name for p in out.iterdir()) == ["earlier.txt"], sorted(p.name for p in out.iterdir())
    assert (out / "earlier.txt").read_bytes() == EARLIER
    print(f"{case.__name__} on {ranks} rank(s): refused in {seconds:.2f} s")


def test_a_second_run_into_the_same_output_dir_is_refused_while_the_first_runs(tmp_path):
    """OutputDir/.gcturb.lock is held (flock) for a run's lifetime: a second run into the same
    OutputDir stops before writing anything; once the first has ended, even by SIGKILL, the
    next run goes ahead (the kernel released the lock)."""
    params, _ = prepare(tmp_path, overrides={"TimeMax": 1000.0, "TimeBetSnapshot": 1000.0})
    first = subprocess.Popen([str(binary()), str(params)], cwd=tmp_path, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 30
        while not (tmp_path / "out" / "info.txt").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert (tmp_path / "out" / "info.txt").exists(), "the first run did not start"
        before = {p.name: p.read_bytes() for p in (tmp_path / "out").iterdir() if p.name != "info.txt"}
        # A short run, so that without the lock it would end at once with exit 0.
        short = write_parameters(tmp_path / "second.param", dict(VALID))
        second = run_gcturb(short, check=False, timeout=60)
        assert second.returncode != 0
        assert "OutputDir is in use by another gcturb run" in second.stderr, second.stderr
        assert f"(process {first.pid})" in second.stderr, second.stderr
        assert (tmp_path / "out" / "parameters-usedvalues").read_bytes() == before["parameters-usedvalues"]
        assert (tmp_path / "out" / "earlier.txt").read_bytes() == EARLIER
    finally:
        first.kill()
        first.wait()
    # Killed: the lock went with the process.
    write_parameters(params, dict(VALID))
    run_gcturb(params, timeout=60)
    assert (tmp_path / "out" / "earlier.txt").read_bytes() == EARLIER


def test_gcturb_ics_writes_the_units_of_a_parameter_file(tmp_path):
    """The thesis fork's galaxy.param (pc, 1e5 Msun, km/s) with gcturb-ics ICs: in its default
    units (Msun) the run is refused naming both mass units and the file; with --units-from
    galaxy.param the ICs carry the parameter file's units, positions and masses are converted
    (masses 1e5 times smaller, to the 1e-12 of a double's rounding), and the run starts."""
    galaxy = {"UnitLength_in_cm": "3.085678e18", "UnitMass_in_g": "1.989e38", "UnitVelocity_in_cm_per_s": "1e5",
              "GravityConstantInternal": 0, "TimeMax": 0.0, "SofteningGas": 0.05, "MaxSizeTimestep": 0.001,
              "MinSizeTimestep": 0.001}
    ics_tool = binary(name="gcturb-ics")
    for name, extra in (("msun", []), ("galaxy", ["--units-from", "galaxy.param"])):
        params = write_parameters(tmp_path / "galaxy.param", dict(galaxy, InitCondFile=f"{name}.hdf5"))
        subprocess.run([str(ics_tool), "cnd", "--particles", "100", *extra, "-o", name], cwd=tmp_path, check=True,
                       capture_output=True, timeout=60)
    with h5py.File(tmp_path / "msun.hdf5") as a, h5py.File(tmp_path / "galaxy.hdf5") as b:
        assert b["Units"].attrs["UnitMass_in_g"] == 1.989e38 and b["Units"].attrs["UnitLength_in_cm"] == 3.085678e18
        ratio = a["PartType0/Masses"][:] / b["PartType0/Masses"][:]
        assert np.allclose(ratio, 1.989e38 / 1.98841e33, rtol=1e-12)
        assert np.allclose(a["PartType0/Coordinates"][:], b["PartType0/Coordinates"][:] * (3.085678e18 / 3.0856775814913673e18),
                           rtol=1e-12)
    params = write_parameters(tmp_path / "galaxy.param", dict(galaxy, InitCondFile="msun.hdf5"))
    proc = run_gcturb(params, check=False, timeout=60)
    assert proc.returncode != 0
    assert "msun.hdf5: the ICs were written in other units" in proc.stderr, proc.stderr
    assert "UnitMass_in_g 1.989e+38 (" in proc.stderr and "but 1.98841e+33 in msun.hdf5/Units" in proc.stderr
    assert not (tmp_path / "out").exists()
    params = write_parameters(tmp_path / "galaxy.param", dict(galaxy, InitCondFile="galaxy.hdf5"))
    run_gcturb(params, timeout=60)
    with h5py.File(tmp_path / "out" / "snapshot_000.hdf5") as s:
        assert s["Units"].attrs["UnitMass_in_g"] == 1.989e38
