// read_initial_conditions: the collective reading of a (multi-file) IC or snapshot set.
//   1. rank 0 finds the files and checks their headers together (file_set.cpp);
//   2. file k is read and checked by rank k % N_ranks;
//   3. IDs are checked for duplicates over the whole set (each ID goes to rank ID % N_ranks);
//   4. the particles are spread evenly: in the global order (type, file, index in file), gas
//      and non-gas particles are each cut into N_ranks contiguous, nearly equal pieces, so
//      every rank holds its gas first. The caller then decomposes the domain.
#include <algorithm>
#include <cstring>
#include <numeric>

#include "core/error.hpp"
#include "core/memory_budget.hpp"
#include "io/collective.hpp"
#include "io/file_set.hpp"
#include "io/gadget_binary.hpp"
#include "io/gadget_file.hpp"
#include "io/gadget_hdf5.hpp"
#include "io/snapshot.hpp"

namespace gcturb::io {

namespace {

// Where each particle of the set sits in the global order (type, file, index in file).
class GlobalOrder {
 public:
  explicit GlobalOrder(const FileSet& set) : set_(set) {
    const std::size_t n_files = set.headers.size();
    offset_.assign(kNumTypes, std::vector<std::uint64_t>(n_files + 1, 0));
    for (int t = 0; t < kNumTypes; ++t) {
      for (std::size_t f = 0; f < n_files; ++f) offset_[t][f + 1] = offset_[t][f] + set.headers[f].npart[t];
      type_base_[t + 1] = type_base_[t] + offset_[t][n_files];
    }
  }
  std::uint64_t position(int type, std::size_t file, std::uint64_t index_in_type) const {
    return type_base_[type] + offset_[type][file] + index_in_type;
  }
  std::uint64_t gas() const { return type_base_[1]; }
  std::uint64_t all() const { return type_base_[kNumTypes]; }
  // The particle at global position g, for messages.
  std::string describe(std::uint64_t g, std::uint64_t id) const {
    int t = 0;
    while (t + 1 < kNumTypes && type_base_[t + 1] <= g) ++t;
    const std::uint64_t in_type = g - type_base_[t];
    std::size_t f = 0;
    while (f + 1 < set_.files.size() && offset_[t][f + 1] <= in_type) ++f;
    return set_.files[f] + ": " + describe_particle(set_.headers[f], t, in_type - offset_[t][f], id);
  }

 private:
  const FileSet& set_;
  std::array<std::uint64_t, kNumTypes + 1> type_base_{};
  std::vector<std::vector<std::uint64_t>> offset_;
};

// Broadcasts the file set from rank 0.
void broadcast(FileSet& set, MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  long long n_files = static_cast<long long>(set.files.size());
  MPI_Bcast(&n_files, 1, MPI_LONG_LONG, 0, comm);
  std::string names;
  if (rank == 0)
    for (const auto& f : set.files) names += f + '\n';
  long long length = static_cast<long long>(names.size());
  MPI_Bcast(&length, 1, MPI_LONG_LONG, 0, comm);
  names.resize(static_cast<std::size_t>(length));
  MPI_Bcast(names.data(), static_cast<int>(length), MPI_CHAR, 0, comm);
  set.headers.resize(static_cast<std::size_t>(n_files));
  MPI_Bcast(set.headers.data(), static_cast<int>(n_files * sizeof(GadgetHeader)), MPI_BYTE, 0, comm);
  set.files.clear();
  for (std::size_t a = 0, b; (b = names.find('\n', a)) != std::string::npos; a = b + 1)
    set.files.push_back(names.substr(a, b - a));
}

struct ReadFiles {
  ParticleStore particles;             // the files this rank read, one after the other
  std::vector<std::uint64_t> position;  // global position of each
  bool density = true, smoothing_length = true, potential = true, acceleration = true;
  bool double_precision = false, long_ids = false;
};

ReadFiles read_my_files(const FileSet& set, const GlobalOrder& order, int format, int rank, int size) {
  ReadFiles r;
  for (std::size_t k = static_cast<std::size_t>(rank); k < set.files.size(); k += static_cast<std::size_t>(size)) {
    GadgetFile f = format == 3 ? read_gadget_hdf5(set.files[k]) : read_gadget_binary(set.files[k], format);
    // The file must hold what the header the set was checked with says.
    if (f.header.npart != set.headers[k].npart)
      throw Error(set.files[k] + ": header changed while the set was being read");
    std::array<std::uint64_t, kNumTypes> in_type{};
    for (std::size_t i = 0; i < f.particles.size(); ++i) {
      const int t = f.particles.type[i];
      r.position.push_back(order.position(t, k, in_type[t]++));
    }
    std::vector<char> buf;
    if (r.particles.size() == 0) r.particles = std::move(f.particles);
    for (std::size_t i = 0; i < f.particles.size(); ++i) {
      buf.clear();
      f.particles.pack(i, buf);
      r.particles.unpack_append(buf.data());
    }
    if (f.header.npart[kGasType] > 0) {
      r.density = r.density && f.layout.density;
      r.smoothing_length = r.smoothing_length && f.layout.smoothing_length;
    }
    if (particles_in_file(f.header) > 0) {
      r.potential = r.potential && f.layout.potential;
      r.acceleration = r.acceleration && f.layout.acceleration;
    }
    r.double_precision = r.double_precision || f.layout.double_precision;
    r.long_ids = r.long_ids || f.layout.long_ids;
  }
  return r;
}

// Every ID appears once in the set. IDs travel to rank ID % N_ranks with their global
// position; each rank sorts what it received and reports the first repeat.
void check_unique_ids(const ReadFiles& r, const GlobalOrder& order, MPI_Comm comm) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  const auto ranks = static_cast<std::uint64_t>(size);
  OutgoingRecords out(2 * sizeof(std::uint64_t), size);
  for (auto id : r.particles.id) out.count(id % ranks);
  out.allocate();
  for (std::size_t i = 0; i < r.particles.size(); ++i) {
    const std::uint64_t rec[2] = {r.particles.id[i], r.position[i]};
    std::memcpy(out.next(rec[0] % ranks), rec, sizeof rec);
  }
  const std::vector<char> in = exchange_records(out, comm);
  std::vector<std::array<std::uint64_t, 2>> recs(in.size() / (2 * sizeof(std::uint64_t)));
  if (!in.empty()) std::memcpy(recs.data(), in.data(), in.size());
  std::sort(recs.begin(), recs.end());
  std::string message;
  for (std::size_t i = 1; i < recs.size() && message.empty(); ++i)
    if (recs[i][0] == recs[i - 1][0])
      message = "duplicate particle ID " + std::to_string(recs[i][0]) + ": " + order.describe(recs[i - 1][1], recs[i][0]) +
                "; and " + order.describe(recs[i][1], recs[i][0]);
  raise_if_any_failed(comm, !message.empty(), message);
}

// Moves every particle to its rank in the even split, and orders each rank's share.
void spread_evenly(ReadFiles& r, const GlobalOrder& order, ParticleStore& local, MPI_Comm comm) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  const auto pieces = static_cast<std::uint64_t>(size);
  const std::uint64_t n_gas = order.gas(), n_other = order.all() - order.gas();
  auto dest_of = [&](std::uint64_t g) {
    return g < n_gas ? even_piece_of(g, n_gas, pieces) : even_piece_of(g - n_gas, n_other, pieces);
  };
  OutgoingRecords out(sizeof(std::uint64_t) + r.particles.bytes_per_particle(), size);
  for (auto g : r.position) out.count(dest_of(g));
  out.allocate();
  for (std::size_t i = 0; i < r.particles.size(); ++i) {
    char* p = out.next(dest_of(r.position[i]));
    std::memcpy(p, &r.position[i], sizeof(std::uint64_t));
    pack_particle(r.particles, i, p + sizeof(std::uint64_t));
  }
  const std::size_t record = out.record_bytes();
  r.particles = ParticleStore{};
  r.position = {};
  const std::vector<char> in = exchange_records(out, comm);
  const std::size_t n = in.size() / record;
  local = ParticleStore{};
  local.for_each_field([n](auto& v) { v.reserve(n); });
  std::vector<std::uint64_t> position(n);
  const char* p = in.data();
  for (std::size_t i = 0; i < n; ++i) {
    std::memcpy(&position[i], p, sizeof(std::uint64_t));
    p = local.unpack_append(p + sizeof(std::uint64_t));
  }
  // Received in source-rank order; within a source, in global order.
  if (std::is_sorted(position.begin(), position.end())) return;
  std::vector<std::size_t> perm(n);
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  std::sort(perm.begin(), perm.end(), [&](std::size_t a, std::size_t b) { return position[a] < position[b]; });
  local.permute(perm);
}

}  // namespace

IcInfo read_initial_conditions(const std::string& path, int format, ParticleStore& local, MPI_Comm comm) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  FileSet set;
  run_collectively(comm, [&] {
    if (rank == 0) {
      set = find_file_set(path, format);
      check_file_set(set);
      // While the files are read, a particle exists up to three times over all ranks (as read,
      // packed for the exchange, and unpacked on its rank): refused now, naming the files,
      // if the machine cannot hold that.
      std::uint64_t n = 0;
      for (const auto& h : set.headers) n += particles_in_file(h);
      require_memory(3.0 * static_cast<double>(n) * static_cast<double>(ParticleStore{}.bytes_per_particle()),
                     set.files.front() + (set.files.size() > 1 ? " (and the other files of the set)" : ""),
                     std::to_string(n) + " particles as the header" + (set.files.size() > 1 ? "s say" : " says"));
    }
  });
  broadcast(set, comm);
  const GlobalOrder order(set);

  ReadFiles mine;
  run_collectively(comm, [&] { mine = read_my_files(set, order, format, rank, size); });
  check_unique_ids(mine, order, comm);

  int flags[4] = {mine.density, mine.smoothing_length, mine.potential, mine.acceleration};
  MPI_Allreduce(MPI_IN_PLACE, flags, 4, MPI_INT, MPI_LAND, comm);
  int widths[2] = {mine.double_precision, mine.long_ids};
  MPI_Allreduce(MPI_IN_PLACE, widths, 2, MPI_INT, MPI_LOR, comm);

  spread_evenly(mine, order, local, comm);

  const GadgetHeader& h = set.headers.front();
  IcInfo info;
  info.time = h.time;
  info.box_size = h.box_size;
  info.total = total_counts(h);
  info.num_files = static_cast<int>(set.files.size());
  info.format = format;
  info.has_density = order.gas() > 0 && flags[0];
  info.has_smoothing_length = order.gas() > 0 && flags[1];
  info.has_potential = order.all() > 0 && flags[2];
  info.has_acceleration = order.all() > 0 && flags[3];
  info.mass_table = h.mass;
  info.redshift = h.redshift;
  info.omega0 = h.omega0;
  info.omega_lambda = h.omega_lambda;
  info.hubble_param = h.hubble_param;
  info.double_precision = widths[0] != 0;
  info.long_ids = widths[1] != 0;
  info.first_file = set.files.front();
  if (format == 3) {
    double u[3] = {0, 0, 0};
    int has = 0;
    run_collectively(comm, [&] {
      if (rank == 0) has = read_gadget_hdf5_units(info.first_file, u[0], u[1], u[2]);
    });
    MPI_Bcast(&has, 1, MPI_INT, 0, comm);
    MPI_Bcast(u, 3, MPI_DOUBLE, 0, comm);
    info.has_units = has != 0;
    info.unit_length_cm = u[0], info.unit_mass_g = u[1], info.unit_velocity_cm_per_s = u[2];
  }
  return info;
}

}  // namespace gcturb::io
