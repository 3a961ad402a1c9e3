#!/usr/bin/env python3
"""Read and write Gadget snapshots and initial conditions: format 1, format 2 and HDF5.

A small numpy (+ h5py for HDF5) module for the IC generators (ics/*.py), the analysis scripts
and the tests. It reads what gcturb and Gadget-2 write and writes what they read; the layout
is described in docs/formats.md.

Particles are a dict {type: {field: array}} holding only the types present, with the HDF5
dataset names as field names:

    Coordinates (N, 3)   Velocities (N, 3)   ParticleIDs (N,)   Masses (N,)
    InternalEnergy (N,)  Density (N,)        SmoothingLength (N,)       (gas, type 0)
    Potential (N,)       Acceleration (N, 3)                            (when in the file)

The header is a dict with the HDF5 attribute names (NumPart_ThisFile, NumPart_Total,
MassTable, Time, Redshift, BoxSize, NumFilesPerSnapshot, Omega0, OmegaLambda, HubbleParam,
Flag_Sfr, Flag_Cooling, Flag_StellarAge, Flag_Metals, Flag_Feedback, Flag_Entropy_ICs).

    >>> from analysis import snapshot
    >>> header, parts = snapshot.read_snapshot("output/snapshot_010.hdf5")
    >>> gas = parts[0]; gas["Coordinates"].shape
    >>> snapshot.write_snapshot("ics/cloud", parts, {"Time": 0.0}, fmt=1)

Reading returns arrays in the precision of the file (float32 as Gadget-2 writes, float64 from
double-precision files); Masses is always there, filled from the MassTable (float64) for types
whose table entry is nonzero. Writing splits each type evenly over num_files files named as
Gadget-2 names them (base, base.K, base.hdf5, base.K.hdf5), writes each under a temporary
name and renames it when complete.

Command line: python3 analysis/snapshot.py FILE [FORMAT] prints a summary.
"""

import os
import struct
import sys

if not __package__:  # run as a script (python3 analysis/snapshot.py): the package names a missing numpy
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    import analysis  # noqa: F401

import numpy as np

NUM_TYPES = 6
TYPE_NAMES = ("gas", "halo", "disk", "bulge", "stars", "boundary")
# Blocks in Gadget-2's order: (format-2 label, HDF5 name, components, who has it)
BLOCKS = (
    ("POS ", "Coordinates", 3, "all"),
    ("VEL ", "Velocities", 3, "all"),
    ("ID  ", "ParticleIDs", 1, "all"),
    ("MASS", "Masses", 1, "mass"),
    ("U   ", "InternalEnergy", 1, "gas"),
    ("RHO ", "Density", 1, "gas"),
    ("HSML", "SmoothingLength", 1, "gas"),
    ("POT ", "Potential", 1, "all"),
    ("ACCE", "Acceleration", 3, "all"),
)
HEADER_DEFAULTS = {
    "Time": 0.0, "Redshift": 0.0, "BoxSize": 0.0, "Omega0": 0.0, "OmegaLambda": 0.0,
    "HubbleParam": 0.0, "Flag_Sfr": 0, "Flag_Cooling": 0, "Flag_StellarAge": 0,
    "Flag_Metals": 0, "Flag_Feedback": 0, "Flag_Entropy_ICs": 0,
}
# Gadget-2's struct io_header, 256 bytes (the last 60 are fill).
_HEADER_FIELDS = (
    ("NumPart_ThisFile", "6I"), ("MassTable", "6d"), ("Time", "d"), ("Redshift", "d"),
    ("Flag_Sfr", "i"), ("Flag_Feedback", "i"), ("NumPart_Total", "6I"), ("Flag_Cooling", "i"),
    ("NumFilesPerSnapshot", "i"), ("BoxSize", "d"), ("Omega0", "d"), ("OmegaLambda", "d"),
    ("HubbleParam", "d"), ("Flag_StellarAge", "i"), ("Flag_Metals", "i"),
    ("NumPart_Total_HighWord", "6I"), ("Flag_Entropy_ICs", "i"),
)


class SnapshotError(ValueError):
    """A file that is not a consistent Gadget file; the message names file and block."""


# --- names ---------------------------------------------------------------------------------

def file_name(base, fmt, num_files, index):
    """Gadget-2's name of file `index` of a `num_files`-file set: base[.K][.hdf5]."""
    name = base if num_files <= 1 else "%s.%d" % (base, index)
    return name + ".hdf5" if fmt == 3 else name


def detect_format(path):
    """1, 2 or 3 from a file's first bytes."""
    with open(path, "rb") as f:
        head = f.read(8)
    if head == b"\x89HDF\r\n\x1a\n":
        return 3
    if len(head) == 8 and head[4:8] == b"HEAD":
        return 2
    return 1


def find_files(path, fmt=None):
    """The files of the set `path` names, in order, and the format (as gcturb's reader finds
    them): path.hdf5 or path (one file), or path.0[.hdf5] and its siblings; path may also be
    one file of a set (base.K[.hdf5]). A path that names both a file and a set is refused."""
    single = None
    if fmt in (None, 3) and os.path.isfile(path + ".hdf5"):
        single = path + ".hdf5"
    elif os.path.isfile(path):
        single = path
    candidates = ([path + ".0"] if fmt in (None, 1, 2) else []) + ([path + ".0.hdf5"] if fmt in (None, 3) else [])
    firsts = [f for f in candidates if os.path.isfile(f)]
    if single is not None and firsts:
        raise SnapshotError("%s: ambiguous: both %s and %s exist" % (path, single, firsts[0]))
    if single is not None:
        fmt = fmt or detect_format(single)
        num_files = int(_read_header(single, fmt)["NumFilesPerSnapshot"])
        if num_files <= 1:
            return [single], fmt
        stem = single[:-5] if fmt == 3 and single.endswith(".hdf5") else single
        base, _, index = stem.rpartition(".")
        if not index.isdigit():
            raise SnapshotError("%s: NumFilesPerSnapshot = %d but the name is not base.K" % (single, num_files))
    else:
        if not firsts:
            raise SnapshotError("%s: cannot find the file (nor %s.0, %s.0.hdf5)" % (path, path, path))
        base, first = path, firsts[0]
        fmt = fmt or detect_format(first)
        num_files = max(1, int(_read_header(first, fmt)["NumFilesPerSnapshot"]))
        if num_files == 1:
            return [first], fmt
    files = [file_name(base, fmt, num_files, k) for k in range(num_files)]
    for k, f in enumerate(files):
        if not os.path.isfile(f):
            raise SnapshotError("%s: missing file %d of the %d-file set %s" % (f, k, num_files, base))
    return files, fmt


# --- format 1 / 2 --------------------------------------------------------------------------

class _Records:
    """A format-1/2 file as Fortran records, every marker checked."""

    def __init__(self, path, fmt):
        self.path = path
        with open(path, "rb") as f:
            self.data = f.read()
        if len(self.data) < 4:
            raise SnapshotError("%s: truncated file (%d bytes)" % (path, len(self.data)))
        first = struct.unpack("<I", self.data[:4])[0]
        want = 8 if fmt == 2 else 256
        if first == want:
            self.endian = "<"
        elif struct.unpack(">I", self.data[:4])[0] == want:
            self.endian = ">"
        else:
            raise SnapshotError("%s: first record marker says %d bytes; a format-%d file starts with %d"
                                % (path, first, fmt, want))
        self.pos = 0

    def at_end(self):
        return self.pos >= len(self.data)

    def peek(self):
        if len(self.data) - self.pos < 4:
            return None
        return struct.unpack(self.endian + "I", self.data[self.pos:self.pos + 4])[0]

    def record(self, block, allowed=None):
        if len(self.data) - self.pos < 4:
            raise SnapshotError("%s: truncated file: %s block missing" % (self.path, block))
        n = self.peek()
        if allowed is not None and n not in allowed:
            raise SnapshotError("%s: %s block: record says %d bytes, header implies %s"
                                % (self.path, block, n, " or ".join(str(a) for a in allowed)))
        start = self.pos + 4
        if start + n + 4 > len(self.data):
            raise SnapshotError("%s: truncated file: %s block: record says %d bytes" % (self.path, block, n))
        tail = struct.unpack(self.endian + "I", self.data[start + n:start + n + 4])[0]
        if tail != n:
            raise SnapshotError("%s: %s block: record marker after the data says %d, before %d"
                                % (self.path, block, tail, n))
        self.pos = start + n + 4
        return self.data[start:start + n]

    def label(self):
        payload = self.record("label", (8,))
        return payload[:4].decode("latin-1")


def _decode_header(payload, endian):
    values = struct.unpack(endian + "".join(f for _, f in _HEADER_FIELDS), payload[:196])
    header, k = {}, 0
    for name, f in _HEADER_FIELDS:
        n = int(f[:-1]) if len(f) > 1 else 1
        header[name] = np.array(values[k:k + n]) if n > 1 else values[k]
        k += n
    return header


def _encode_header(header):
    values = []
    for name, f in _HEADER_FIELDS:
        v = header.get(name, HEADER_DEFAULTS.get(name, 0))
        if len(f) > 1:
            values.extend(int(x) if f[-1] == "I" else float(x) for x in np.asarray(v).ravel()[:6])
        else:
            values.append(int(v) if f == "i" else float(v))
    raw = struct.pack("<" + "".join(f for _, f in _HEADER_FIELDS), *values)
    return raw + b"\0" * (256 - len(raw))


def _block_count(who, npart, mass_table):
    if who == "all":
        return int(sum(npart))
    if who == "gas":
        return int(npart[0])
    return int(sum(n for n, m in zip(npart, mass_table) if m == 0))


def _read_header(path, fmt):
    if fmt == 3:
        import h5py
        with h5py.File(path, "r") as f:
            return _hdf5_header(f, path)
    rec = _Records(path, fmt)
    if fmt == 2 and rec.label() != "HEAD":
        raise SnapshotError("%s: format-2 file does not start with a HEAD label" % path)
    return _decode_header(rec.record("header", (256,)), rec.endian)


def _read_binary(path, fmt):
    rec = _Records(path, fmt)
    if fmt == 2 and rec.label() != "HEAD":
        raise SnapshotError("%s: format-2 file does not start with a HEAD label" % path)
    header = _decode_header(rec.record("header", (256,)), rec.endian)
    npart, table = header["NumPart_ThisFile"], header["MassTable"]
    blocks = {}

    def read(label, name, comps, who):
        n = _block_count(who, npart, table)
        values = n * comps
        payload = rec.record(name, (4 * values, 8 * values))
        if name == "ParticleIDs":
            dtype = "u4" if len(payload) == 4 * values else "u8"
        else:
            dtype = "f4" if len(payload) == 4 * values else "f8"
        a = np.frombuffer(payload, dtype=np.dtype(dtype).newbyteorder(rec.endian)).astype(dtype)
        blocks[name] = a.reshape(n, comps) if comps == 3 else a

    n_all, n_gas = int(sum(npart)), int(npart[0])
    if fmt == 1:
        for label, name, comps, who in BLOCKS[:5]:
            if _block_count(who, npart, table) > 0:
                read(label, name, comps, who)
        for b in BLOCKS[5:7]:
            if n_gas > 0 and not rec.at_end():
                read(*b)
        for b in BLOCKS[7:]:
            if n_all > 0 and rec.peek() in (4 * n_all * b[2], 8 * n_all * b[2]):
                read(*b)
    else:
        by_label = {b[0]: b for b in BLOCKS}
        while not rec.at_end():
            label = rec.label()
            b = by_label.get(label)
            if b is None or _block_count(b[3], npart, table) == 0:
                rec.record(repr(label))
                continue
            read(*b)
    for label, name, comps, who in BLOCKS[:5]:
        if _block_count(who, npart, table) > 0 and name not in blocks:
            raise SnapshotError("%s: %s block missing" % (path, label.strip()))
    return header, _split_by_type(blocks, npart, table)


def _split_by_type(blocks, npart, table):
    """Per-type dicts from whole-file blocks (Masses filled from the table)."""
    parts, start, mass_start, gas = {}, 0, 0, int(npart[0])
    for t in range(NUM_TYPES):
        n = int(npart[t])
        if n == 0:
            continue
        d = {}
        for label, name, comps, who in BLOCKS:
            if name not in blocks:
                continue
            if who == "all":
                d[name] = blocks[name][start:start + n]
            elif who == "gas" and t == 0:
                d[name] = blocks[name][:gas]
        if table[t] != 0:
            d["Masses"] = np.full(n, float(table[t]))
        else:
            d["Masses"] = blocks["Masses"][mass_start:mass_start + n]
            mass_start += n
        parts[t] = d
        start += n
    return parts


def _write_binary(path, fmt, header, parts, double_precision, long_ids):
    ftype = "<f8" if double_precision else "<f4"
    itype = "<u8" if long_ids else "<u4"
    npart, table = header["NumPart_ThisFile"], header["MassTable"]
    out = []

    def record(label, payload):
        if fmt == 2:
            out.append(struct.pack("<i4si", 8, label.encode(), len(payload) + 8) + struct.pack("<i", 8))
        out.append(struct.pack("<I", len(payload)) + payload + struct.pack("<I", len(payload)))

    record("HEAD", _encode_header(header))
    if fmt == 1 and npart[0] > 0 and any(k in parts[t] for t in parts for k in ("Potential", "Acceleration")) \
            and not all(k in parts[0] for k in ("Density", "SmoothingLength")):
        # format 1 tells blocks apart by order: POT/ACCE after U would be taken for RHO/HSML
        raise SnapshotError("%s: format 1 with Potential/Acceleration needs gas Density and SmoothingLength" % path)
    for label, name, comps, who in BLOCKS:
        types = [t for t in range(NUM_TYPES) if npart[t] > 0 and
                 (who == "all" or (who == "gas" and t == 0) or (who == "mass" and table[t] == 0))]
        if not types or any(name not in parts[t] for t in types):
            if name in ("Density", "SmoothingLength", "Potential", "Acceleration"):
                continue  # optional
            if types:
                raise SnapshotError("%s: %s needed for type(s) %s" % (path, name, types))
            continue
        dtype = itype if name == "ParticleIDs" else ftype
        payload = b"".join(np.ascontiguousarray(parts[t][name], dtype=dtype).tobytes() for t in types)
        record(label, payload)
    with open(path, "wb") as f:
        f.write(b"".join(out))


# --- HDF5 ----------------------------------------------------------------------------------

def _hdf5_header(f, path):
    if "Header" not in f:
        raise SnapshotError("%s: no /Header group" % path)
    a = f["Header"].attrs
    header = dict(HEADER_DEFAULTS)
    for key, value in a.items():
        header[key] = value
    for key in ("NumPart_ThisFile", "NumPart_Total", "MassTable", "Time", "NumFilesPerSnapshot"):
        if key not in a:
            raise SnapshotError("%s: /Header attribute %s missing" % (path, key))
    high = a.get("NumPart_Total_HighWord", a.get("NumPart_Total_HW", np.zeros(6)))
    header["NumPart_Total_HighWord"] = np.asarray(high)
    ent = np.atleast_1d(header["Flag_Entropy_ICs"])
    header["Flag_Entropy_ICs"] = int(ent[0])
    return header


def _read_hdf5(path):
    import h5py
    with h5py.File(path, "r") as f:
        header = _hdf5_header(f, path)
        parts = {}
        npart, table = header["NumPart_ThisFile"], header["MassTable"]
        for t in range(NUM_TYPES):
            n = int(npart[t])
            if n == 0:
                continue
            g = f["PartType%d" % t]
            d = {}
            for label, name, comps, who in BLOCKS:
                if name in g and (who != "gas" or t == 0):
                    d[name] = g[name][()]
                    want = (n, 3) if comps == 3 else (n,)
                    if d[name].shape != want:
                        raise SnapshotError("%s: /PartType%d/%s has shape %s, header implies %s"
                                            % (path, t, name, d[name].shape, want))
            if table[t] != 0:
                d["Masses"] = np.full(n, float(table[t]))
            elif "Masses" not in d:
                raise SnapshotError("%s: /PartType%d/Masses missing (MassTable entry is 0)" % (path, t))
            parts[t] = d
        _read_groups(f, header)
    return header, parts


def _read_groups(f, header):
    """gcturb's /Parameters, /Units and /Code attributes into header[group]."""
    for group in ("Parameters", "Units", "Code"):
        if group in f:
            header[group] = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f[group].attrs.items()}


def _write_hdf5(path, header, parts, double_precision, long_ids, extras):
    import h5py
    ftype = "<f8" if double_precision else "<f4"
    itype = "<u8" if long_ids else "<u4"
    npart, table = header["NumPart_ThisFile"], header["MassTable"]
    with h5py.File(path, "w") as f:
        h = f.create_group("Header").attrs
        # The on-disk types Gadget-2's io.c uses.
        h.create("NumPart_ThisFile", np.asarray(npart), dtype="<i4")
        h.create("NumPart_Total", np.asarray(header["NumPart_Total"]), dtype="<u4")
        h.create("NumPart_Total_HighWord", np.asarray(header["NumPart_Total_HighWord"]), dtype="<u4")
        h.create("NumPart_Total_HW", np.asarray(header["NumPart_Total_HighWord"]), dtype="<u4")
        h.create("MassTable", np.asarray(table, dtype=float), dtype="<f8")
        for key in ("Time", "Redshift", "BoxSize"):
            h.create(key, float(header.get(key, 0.0)), dtype="<f8")
        h.create("NumFilesPerSnapshot", int(header["NumFilesPerSnapshot"]), dtype="<i4")
        for key in ("Omega0", "OmegaLambda", "HubbleParam"):
            h.create(key, float(header.get(key, 0.0)), dtype="<f8")
        for key in ("Flag_Sfr", "Flag_Cooling", "Flag_StellarAge", "Flag_Metals", "Flag_Feedback"):
            h.create(key, int(header.get(key, 0)), dtype="<i4")
        h.create("Flag_Entropy_ICs", np.array([int(header.get("Flag_Entropy_ICs", 0))] + [0] * 5), dtype="<u4")
        for t in range(NUM_TYPES):
            if npart[t] == 0:
                continue
            g = f.create_group("PartType%d" % t)
            for label, name, comps, who in BLOCKS:
                if name not in parts[t] or (who == "gas" and t != 0) or (name == "Masses" and table[t] != 0):
                    continue
                g.create_dataset(name, data=np.asarray(parts[t][name]),
                                 dtype=itype if name == "ParticleIDs" else ftype)
        for group, attrs in extras.items():
            if attrs is None:
                continue
            a = f.create_group(group).attrs
            for k, v in attrs.items():
                a[k] = np.bytes_(v) if isinstance(v, str) else v


# --- the public functions ------------------------------------------------------------------

def read_snapshot(path, fmt=None):
    """Reads a snapshot or IC (one file or a multi-file set) -> (header, parts).

    `path` is a file, or the base of a set (base.0, base.0.hdf5, ...); fmt 1, 2 or 3 (None:
    from the first bytes). The header is the first file's, with NumPart_ThisFile summed over
    the set, NumPart_Total as 64-bit totals, and 'files' listing the files read.
    """
    files, fmt = find_files(path, fmt)
    header, pieces = None, []
    for name in files:
        h, p = _read_hdf5(name) if fmt == 3 else _read_binary(name, fmt)
        header = header or h
        pieces.append(p)
    header = dict(header)
    header["NumPart_PerFile"] = np.array([[p[t]["Coordinates"].shape[0] if t in p else 0 for t in range(NUM_TYPES)]
                                          for p in pieces])
    header["NumPart_ThisFile"] = header["NumPart_PerFile"].sum(axis=0)
    header["NumPart_Total"] = (np.asarray(header["NumPart_Total"], dtype=np.uint64)
                               + (np.asarray(header["NumPart_Total_HighWord"], dtype=np.uint64) << np.uint64(32)))
    header["files"] = files
    header["format"] = fmt
    parts = {}
    for t in range(NUM_TYPES):
        have = [p[t] for p in pieces if t in p]
        if have:
            parts[t] = {k: np.concatenate([h[k] for h in have]) for k in have[0] if all(k in h for h in have)}
    return header, parts


def read_header(path, fmt=None):
    """The header of a snapshot or IC (its first file) without the particles; for HDF5 also
    the /Parameters, /Units and /Code groups (what units and build flags need)."""
    files, fmt = find_files(path, fmt)
    if fmt != 3:
        return dict(_read_header(files[0], fmt), format=fmt, files=files)
    import h5py
    with h5py.File(files[0], "r") as f:
        header = _hdf5_header(f, files[0])
        _read_groups(f, header)
    return dict(header, format=fmt, files=files)


def write_snapshot(base, parts, header=None, fmt=1, num_files=1, double_precision=False, long_ids=None,
                   parameters=None, units=None, code=None):
    """Writes `parts` ({type: {field: array}}) as a Gadget file set named from `base`.

    header: Time, Redshift, BoxSize, Omega0, OmegaLambda, HubbleParam, MassTable (a nonzero
    entry: every particle of that type has that mass, and Masses may be omitted for it);
    missing keys are 0. long_ids None: 64-bit IDs only if an ID needs them. parameters,
    units, code: dicts written as the /Parameters, /Units, /Code groups (HDF5 only).
    Returns the list of file names.
    """
    header = dict(HEADER_DEFAULTS, **(header or {}))
    table = np.asarray(header.get("MassTable", np.zeros(NUM_TYPES)), dtype=float)
    counts = np.zeros(NUM_TYPES, dtype=np.uint64)
    parts = {int(t): {k: np.asarray(v) for k, v in d.items()} for t, d in parts.items()}
    max_id = 0
    for t, d in parts.items():
        n = len(d["Coordinates"])
        counts[t] = n
        for name, comps in (("Coordinates", 3), ("Velocities", 3), ("ParticleIDs", 1)):
            if name not in d:
                raise SnapshotError("type %d: %s missing" % (t, name))
        for name, a in d.items():
            if len(a) != n:
                raise SnapshotError("type %d: %s has %d entries, Coordinates %d" % (t, name, len(a), n))
        if n and table[t] != 0 and "Masses" in d and np.any(d["Masses"] != table[t]):
            raise SnapshotError("type %d: Masses differ from MassTable entry %g" % (t, table[t]))
        if n and table[t] == 0 and "Masses" not in d:
            raise SnapshotError("type %d: Masses missing and MassTable entry is 0" % t)
        if n:
            max_id = max(max_id, int(np.max(d["ParticleIDs"])))
    if long_ids is None:
        long_ids = max_id > 0xFFFFFFFF
    total = counts
    names = []
    for k in range(num_files):
        lo = (total * k) // num_files
        hi = (total * (k + 1)) // num_files
        npart = (hi - lo).astype(np.uint32)
        piece = {t: {name: a[int(lo[t]):int(hi[t])] for name, a in parts[t].items()}
                 for t in parts if npart[t] > 0}
        h = dict(header)
        h.update(NumPart_ThisFile=npart, MassTable=table, NumFilesPerSnapshot=num_files,
                 NumPart_Total=(total & np.uint64(0xFFFFFFFF)).astype(np.uint32),
                 NumPart_Total_HighWord=(total >> np.uint64(32)).astype(np.uint32))
        name = file_name(base, fmt, num_files, k)
        tmp = "%s.tmp-%d" % (name, os.getpid())
        try:
            if fmt == 3:
                _write_hdf5(tmp, h, piece, double_precision, long_ids,
                            {"Parameters": parameters, "Units": units, "Code": code})
            else:
                _write_binary(tmp, fmt, h, piece, double_precision, long_ids)
            os.replace(tmp, name)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        names.append(name)
    return names


def main(argv):
    if len(argv) < 2:
        print(__doc__)
        return 2
    header, parts = read_snapshot(argv[1], int(argv[2]) if len(argv) > 2 else None)
    print("%s: format %d, %d file(s), Time %g" % (argv[1], header["format"], len(header["files"]), header["Time"]))
    for t, d in sorted(parts.items()):
        print("  type %d (%s): %d particles, MassTable %g, fields %s"
              % (t, TYPE_NAMES[t], len(d["Coordinates"]), header["MassTable"][t], ", ".join(sorted(d))))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
