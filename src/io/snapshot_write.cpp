// write_snapshot: the collective writing of a (multi-file) snapshot.
// Each type's particles, in rank order, are cut into num_files contiguous, nearly equal
// pieces; file k holds piece k of every type. Files are written in rounds of N_ranks: in a
// round, rank r gathers the particles of file (round start + r) from every rank and writes
// it alone (serial HDF5 is enough), under a temporary name renamed when complete. A file is
// gathered in pieces of at most SnapshotMeta::buffer_bytes of records, each written into its
// place in the file before the next is sent: the writer's memory does not grow with the file.
#include <algorithm>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <type_traits>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/collective.hpp"
#include "io/gadget_binary.hpp"
#include "io/gadget_file.hpp"
#include "io/gadget_hdf5.hpp"
#include "io/snapshot.hpp"

namespace gcturb::io {

namespace {

struct Plan {
  std::array<std::uint64_t, kNumTypes> total{};      // over all ranks
  std::array<std::uint64_t, kNumTypes> my_offset{};  // particles of each type on lower ranks
  std::array<double, kNumTypes> mass_table{};        // as written
  bool long_ids = false;
};

Plan make_plan(const ParticleStore& local, const SnapshotMeta& meta, MPI_Comm comm) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  std::array<unsigned long long, kNumTypes> mine{};
  for (auto t : local.type) ++mine[t];
  std::vector<unsigned long long> all(static_cast<std::size_t>(size) * kNumTypes);
  MPI_Allgather(mine.data(), kNumTypes, MPI_UNSIGNED_LONG_LONG, all.data(), kNumTypes, MPI_UNSIGNED_LONG_LONG, comm);
  Plan plan;
  for (int r = 0; r < size; ++r)
    for (int t = 0; t < kNumTypes; ++t) {
      plan.total[t] += all[static_cast<std::size_t>(r) * kNumTypes + t];
      if (r < rank) plan.my_offset[t] += all[static_cast<std::size_t>(r) * kNumTypes + t];
    }
  // A MassTable entry stays only if every particle of the type has exactly that mass.
  int table_holds[kNumTypes];
  for (int t = 0; t < kNumTypes; ++t) table_holds[t] = meta.mass_table[t] != 0;
  for (std::size_t i = 0; i < local.size(); ++i)
    if (local.mass[i] != meta.mass_table[local.type[i]]) table_holds[local.type[i]] = 0;
  MPI_Allreduce(MPI_IN_PLACE, table_holds, kNumTypes, MPI_INT, MPI_LAND, comm);
  for (int t = 0; t < kNumTypes; ++t) plan.mass_table[t] = table_holds[t] ? meta.mass_table[t] : 0.0;
  unsigned long long max_id = 0;
  for (auto id : local.id) max_id = std::max<unsigned long long>(max_id, id);
  MPI_Allreduce(MPI_IN_PLACE, &max_id, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, comm);
  plan.long_ids = meta.long_ids || max_id > std::numeric_limits<std::uint32_t>::max();
  return plan;
}

GadgetHeader file_header(const Plan& plan, const SnapshotMeta& meta, int num_files, int k) {
  GadgetHeader h;
  for (int t = 0; t < kNumTypes; ++t) {
    const auto files = static_cast<std::uint64_t>(num_files);
    const auto kk = static_cast<std::uint64_t>(k);
    const std::uint64_t n = even_piece_start(plan.total[t], kk + 1, files) - even_piece_start(plan.total[t], kk, files);
    if (n > std::numeric_limits<std::uint32_t>::max())
      throw Error("snapshot file " + std::to_string(k) + ": " + std::to_string(n) + " particles of type " +
                  std::to_string(t) + " do not fit one Gadget file; write more files (NumFilesPerSnapshot)");
    h.npart[t] = static_cast<std::uint32_t>(n);
  }
  h.mass = plan.mass_table;
  h.time = meta.time;
  h.redshift = meta.redshift;
  set_total_counts(h, plan.total);
  h.num_files = num_files;
  h.box_size = meta.box_size;
  h.omega0 = meta.omega0;
  h.omega_lambda = meta.omega_lambda;
  h.hubble_param = meta.hubble_param;
  return h;
}

// What a file holds of a particle, as it travels to the file's writer: its type and place in
// the file, then the values of every block a snapshot may have.
struct SnapshotRecord {
  std::uint8_t type;
  std::uint64_t index;  // in the file, type by type
  Vec3 position, velocity, acceleration;
  std::uint64_t id;
  double mass, internal_energy, density, smoothing_length, potential;
};
static_assert(std::is_trivially_copyable_v<SnapshotRecord>);

std::unique_ptr<GadgetFileWriter> open_file(const std::string& path, int format, const GadgetHeader& header,
                                            const BlockLayout& layout, const SnapshotMeta& meta) {
  if (format == 3) return open_gadget_hdf5(path, header, layout, meta);
  return open_gadget_binary(path, format, header, layout);
}

}  // namespace

void write_snapshot(const std::string& base, int format, int num_files, const ParticleStore& local,
                    const SnapshotMeta& meta, MPI_Comm comm, const PredictedValues& predicted) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  run_collectively(comm, [&] {
    if (format < 1 || format > 3)
      throw Error(base + ": SnapFormat " + std::to_string(format) + " is not 1, 2 or 3");
    if (num_files < 1)
      throw Error(base + ": NumFilesPerSnapshot " + std::to_string(num_files) + " is not >= 1");
    for (std::size_t i = 0; i < local.size(); ++i)
      if (local.type[i] >= kNumTypes)
        throw Error(base + ": particle ID " + std::to_string(local.id[i]) + " has type " +
                    std::to_string(local.type[i]) + " (Gadget has types 0-5)");
  });
  const Plan plan = make_plan(local, meta, comm);

  // Each file's header, and where each type begins in it.
  std::vector<GadgetHeader> headers;
  std::vector<std::array<std::uint64_t, kNumTypes>> type_begin(static_cast<std::size_t>(num_files));
  for (int k = 0; k < num_files; ++k) {
    headers.push_back(file_header(plan, meta, num_files, k));
    for (int t = 1; t < kNumTypes; ++t)
      type_begin[static_cast<std::size_t>(k)][t] = type_begin[static_cast<std::size_t>(k)][t - 1] + headers.back().npart[t - 1];
  }
  // Which file each local particle goes to, and its place there.
  std::vector<std::uint32_t> file_of(local.size());
  std::vector<std::uint64_t> index_of(local.size());
  std::array<std::uint64_t, kNumTypes> seen{};
  const auto files = static_cast<std::uint64_t>(num_files);
  for (std::size_t i = 0; i < local.size(); ++i) {
    const int t = local.type[i];
    const std::uint64_t position = plan.my_offset[t] + seen[t]++;
    const std::uint64_t k = even_piece_of(position, plan.total[t], files);
    file_of[i] = static_cast<std::uint32_t>(k);
    index_of[i] = type_begin[k][t] + position - even_piece_start(plan.total[t], k, files);
  }

  // A file reaches its writer in pieces of at most buffer_bytes of records (Gadget-2's
  // BufferSize), so that no rank ever holds more of it than one piece.
  constexpr std::size_t record = sizeof(SnapshotRecord);
  std::uint64_t largest = 1;
  for (const auto& h : headers) largest = std::max(largest, particles_in_file(h));
  const std::uint64_t per_piece =
      meta.buffer_bytes > 0 ? std::clamp<std::uint64_t>(meta.buffer_bytes / record, 1, largest) : largest;
  const BlockLayout layout{meta.double_precision, plan.long_ids, true, true, meta.write_potential, meta.write_acceleration};
  for (int first = 0; first < num_files; first += size) {
    // This round's files are first .. first + size - 1; file first + r goes to rank r.
    const int k = first + rank;
    const bool writer = k < num_files;
    std::optional<AtomicOutputFile> out;
    std::unique_ptr<GadgetFileWriter> file;
    const std::uint64_t n_file = writer ? particles_in_file(headers[static_cast<std::size_t>(k)]) : 0;
    run_collectively(comm, [&] {
      if (!writer) return;
      out.emplace(snapshot_file_name(base, format, num_files, k));
      file = open_file(out->temp_path(), format, headers[static_cast<std::size_t>(k)], layout, meta);
    });
    std::uint64_t pieces = 0;
    for (int r = first; r < std::min(num_files, first + size); ++r)
      pieces = std::max(pieces, (particles_in_file(headers[static_cast<std::size_t>(r)]) + per_piece - 1) / per_piece);
    ParticleStore piece;
    for (std::uint64_t q = 0; q < pieces; ++q) {
      auto in_piece = [&](std::size_t i) {
        return file_of[i] >= static_cast<std::uint32_t>(first) && file_of[i] < static_cast<std::uint32_t>(first + size) &&
               index_of[i] / per_piece == q;
      };
      OutgoingRecords outgoing(record, size);
      for (std::size_t i = 0; i < local.size(); ++i)
        if (in_piece(i)) outgoing.count(file_of[i] - static_cast<std::uint32_t>(first));
      outgoing.allocate();
      for (std::size_t i = 0; i < local.size(); ++i) {
        if (!in_piece(i)) continue;
        SnapshotRecord rec{local.type[i], index_of[i], local.position[i], local.velocity[i],
                           local.gravity_acceleration[i], local.id[i], local.mass[i], local.internal_energy[i],
                           local.density[i], local.smoothing_length[i], local.potential[i]};
        if (predicted) predicted(i, rec.velocity, rec.internal_energy);
        std::memcpy(outgoing.next(file_of[i] - static_cast<std::uint32_t>(first)), &rec, record);
      }
      const std::vector<char> in = exchange_records(outgoing, comm);
      run_collectively(comm, [&] {
        if (!writer) return;
        // The records in their places in the piece, which they fill exactly once each.
        const std::uint64_t piece_first = q * per_piece;
        const std::size_t n = piece_first < n_file ? static_cast<std::size_t>(std::min(per_piece, n_file - piece_first)) : 0;
        const std::string name = snapshot_file_name(base, format, num_files, k);
        if (in.size() != n * record)
          throw Error(name + ": internal error: gathered " + std::to_string(in.size() / record) +
                      " particles for a piece of " + std::to_string(n));
        if (n == 0) return;
        piece.resize(n);
        std::fill(piece.type.begin(), piece.type.end(), std::uint8_t{kNumTypes});  // none yet
        for (std::size_t m = 0; m < n; ++m) {
          SnapshotRecord rec;
          std::memcpy(&rec, in.data() + m * record, record);
          const std::uint64_t slot = rec.index - piece_first;
          if (rec.index < piece_first || slot >= n || piece.type[slot] != kNumTypes)
            throw Error(name + ": internal error: particle ID " + std::to_string(rec.id) + " at place " +
                        std::to_string(rec.index) + " of the file, not in piece [" + std::to_string(piece_first) +
                        ", " + std::to_string(piece_first + n) + ") or there twice");
          piece.type[slot] = rec.type;
          piece.position[slot] = rec.position;
          piece.velocity[slot] = rec.velocity;
          piece.gravity_acceleration[slot] = rec.acceleration;
          piece.id[slot] = rec.id;
          piece.mass[slot] = rec.mass;
          piece.internal_energy[slot] = rec.internal_energy;
          piece.density[slot] = rec.density;
          piece.smoothing_length[slot] = rec.smoothing_length;
          piece.potential[slot] = rec.potential;
        }
        file->write(piece_first, piece);
      });
    }
    run_collectively(comm, [&] {
      if (!writer) return;
      file->close();
      out->commit();
    });
  }
}

}  // namespace gcturb::io
