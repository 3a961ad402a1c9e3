// Gadget HDF5 (SnapFormat / ICFormat 3), one file, in Gadget-2's layout: /Header attributes,
// /PartTypeN groups (only for types present in the file) with Coordinates, Velocities,
// ParticleIDs, Masses (types with MassTable 0), InternalEnergy, Density, SmoothingLength
// (gas), Potential, Acceleration (when asked). gcturb adds /Parameters, /Units and /Code,
// named so that yt still sees a plain Gadget HDF5 file (docs/formats.md).
#pragma once

#include <memory>
#include <string>

#include "io/gadget_file.hpp"
#include "io/snapshot.hpp"

namespace gcturb::io {

GadgetHeader read_gadget_hdf5_header(const std::string& path);

// The file's /Units (UnitLength_in_cm, UnitMass_in_g, UnitVelocity_in_cm_per_s, as gcturb
// writes them), or false when it has no /Units group; a /Units group without all three, or
// with a value that is not finite and > 0, is an error naming the file.
bool read_gadget_hdf5_units(const std::string& path, double& length_cm, double& mass_g, double& velocity_cm_per_s);

// Reads and checks one whole file; datasets may be 4- or 8-byte floats and 4- or 8-byte IDs.
GadgetFile read_gadget_hdf5(const std::string& path);

// Opens `path` for a file of `header` and `layout` written in pieces (the caller handles the
// temporary name): the header and every dataset at their full sizes now, each piece's values
// as hyperslabs, the extra groups from `meta` (parameters, units, code version) at close().
std::unique_ptr<GadgetFileWriter> open_gadget_hdf5(const std::string& path, const GadgetHeader& header,
                                                   const BlockLayout& layout, const SnapshotMeta& meta);
// Writes `f` to `path` in one piece.
void write_gadget_hdf5(const std::string& path, const GadgetFile& f, const SnapshotMeta& meta);

}  // namespace gcturb::io
