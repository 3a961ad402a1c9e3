// Reading initial conditions and writing snapshots in Gadget-2's formats:
// format 1 (256-byte header, Fortran record markers, blocks POS VEL ID MASS U RHO HSML [POT ACCE]),
// format 2 (format 1 with 8-byte block labels) and HDF5 (format 3, Gadget-2's layout).
// docs/formats.md is the user's description of these files.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <mpi.h>

#include "core/particles.hpp"

namespace gcturb::io {

// Gadget-2's io_header, field for field (256 bytes on disk; the last 60 are zero fill).
struct GadgetHeader {
  std::array<std::uint32_t, 6> npart{};               // in this file
  std::array<double, 6> mass{};                        // MassTable: nonzero = all of that type
  double time = 0, redshift = 0;
  std::int32_t flag_sfr = 0, flag_feedback = 0;
  std::array<std::uint32_t, 6> npart_total{};         // low 32 bits of the totals
  std::int32_t flag_cooling = 0, num_files = 1;
  double box_size = 0, omega0 = 0, omega_lambda = 0, hubble_param = 0;
  std::int32_t flag_stellarage = 0, flag_metals = 0;
  std::array<std::uint32_t, 6> npart_total_high_word{};
  std::int32_t flag_entropy_instead_u = 0;
};

// What a snapshot says about the run besides the particles.
struct SnapshotMeta {
  double time = 0;
  double box_size = 0;
  bool write_acceleration = false;  // Gadget-2's OUTPUTACCELERATION
  bool write_potential = false;     // Gadget-2's OUTPUTPOTENTIAL
  // HDF5 only: /Parameters (values as used), /Units, /Code attributes.
  std::vector<std::pair<std::string, std::string>> parameters;
  double unit_length_cm = 1, unit_mass_g = 1, unit_velocity_cm_per_s = 1;
  std::string code_version;
  std::string build_flags;
  // Gadget's MassTable: a nonzero entry means every particle of that type has that mass and the
  // MASS block omits the type (pass IcInfo::mass_table on, as Gadget-2 keeps All.MassTable).
  // If some particle of the type has another mass, the entry is written as 0 and the masses
  // go to the MASS block, so no mass is ever lost.
  std::array<double, 6> mass_table{};
  double redshift = 0, omega0 = 0, omega_lambda = 0, hubble_param = 0;
  // Gadget-2 writes 4-byte floats. double_precision writes 8-byte floats instead, as
  // GADGET-3/4 do with OUTPUT_IN_DOUBLEPRECISION (readers tell them apart by record length or
  // HDF5 dtype).
  bool double_precision = false;
  // 8-byte IDs (Gadget's LONGIDS); also used, whatever this says, when an ID needs >32 bits.
  bool long_ids = false;
  // The most bytes of particle records a file's writer gathers at once (Gadget-2's BufferSize):
  // a file goes to it in pieces of this size, each written before the next is sent. 0: the
  // whole file at once.
  std::size_t buffer_bytes = 0;
};

// What a snapshot shows of local particle i where it is not the store's value: the velocity
// and the specific internal energy (individual time steps: predicted to the output time).
using PredictedValues = std::function<void(std::size_t i, Vec3& velocity, double& internal_energy)>;

struct IcInfo {
  double time = 0;
  double box_size = 0;
  std::array<std::uint64_t, 6> total{};  // particles of each type over all files
  int num_files = 1;
  int format = 1;
  bool has_density = false, has_smoothing_length = false;  // every file with gas had RHO / HSML
  bool has_potential = false, has_acceleration = false;    // every file had POT / ACCE
  std::array<double, 6> mass_table{};                      // the header's MassTable
  double redshift = 0, omega0 = 0, omega_lambda = 0, hubble_param = 0;
  bool double_precision = false;  // 8-byte floats in the files
  bool long_ids = false;          // 8-byte IDs in the files
  // The /Units an HDF5 file carries (gcturb, Arepo and OWLS write them; format 1 and 2 carry
  // none): the run compares them with the parameter file's units.
  bool has_units = false;
  double unit_length_cm = 0, unit_mass_g = 0, unit_velocity_cm_per_s = 0;
  std::string first_file;  // the set's first file, for messages
};

// File names as Gadget-2 makes them: base, base.hdf5, base.K, base.K.hdf5.
std::string snapshot_file_name(const std::string& base, int format, int num_files, int file_index);

// Reads ICs (or a snapshot) `path` written in `format` (1, 2 or 3); `path` may name the file
// itself, or the base of a multi-file set (path.0, path.1, ... or path.K.hdf5). Collective:
// every rank returns with a share of the particles (gas first); the caller decomposes.
// Throws gcturb::Error naming the file, block or particle on any inconsistency: a record
// marker that disagrees with the header, a NumPart mismatch, a non-finite position or
// velocity, a non-positive mass, a duplicate ID.
IcInfo read_initial_conditions(const std::string& path, int format, ParticleStore& local, MPI_Comm comm);

// Writes snapshot `base` (without the .K / .hdf5 endings) in `num_files` files, collectively.
// Each file is written under a temporary name and renamed when complete, so a crash never
// leaves a truncated file under the real name. Particles appear type by type, and within a
// type in rank order. `predicted`, when given, replaces each particle's velocity and u as
// written; the store is not changed.
void write_snapshot(const std::string& base, int format, int num_files, const ParticleStore& local,
                    const SnapshotMeta& meta, MPI_Comm comm, const PredictedValues& predicted = {});

}  // namespace gcturb::io
