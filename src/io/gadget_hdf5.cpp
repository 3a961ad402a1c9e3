// Gadget HDF5 files (Gadget-2 io.c write_file / write_header_attributes_in_hdf5,
// read_ic.c read_header_attributes_in_hdf5), with the HDF5 C API.
#include "io/gadget_hdf5.hpp"

#include <hdf5.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <vector>

#include "core/error.hpp"

namespace gcturb::io {

namespace {

// One HDF5 identifier, closed when it goes out of scope.
class Handle {
 public:
  Handle(hid_t id, herr_t (*closer)(hid_t)) : id_(id), close_(closer) {}
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle& operator=(Handle&&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Closes now, for the caller to check (HDF5 finishes writing a file when it is closed).
  herr_t close() {
    const herr_t status = id_ >= 0 ? close_(id_) : 0;
    id_ = -1;
    return status;
  }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// Silences HDF5's own error printing while gcturb reports the problem itself.
class QuietHdf5 {
 public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietHdf5(const QuietHdf5&) = delete;
  QuietHdf5& operator=(const QuietHdf5&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

void check(herr_t status, const std::string& what) {
  if (status < 0) throw Error(what + ": HDF5 call failed");
}

// --- writing -----------------------------------------------------------------------------

Handle scalar_space() { return Handle(H5Screate(H5S_SCALAR), H5Sclose); }
Handle simple_space(std::initializer_list<hsize_t> dims) {
  std::vector<hsize_t> d(dims);
  return Handle(H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr), H5Sclose);
}

void write_attribute(hid_t loc, const char* name, hid_t file_type, hid_t mem_type, hid_t space,
                     const void* data, const std::string& path) {
  Handle a(H5Acreate2(loc, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) throw Error(path + ": cannot create attribute " + name);
  check(H5Awrite(a.get(), mem_type, data), path + ": attribute " + name);
}

template <std::size_t N>
void write_array_attribute(hid_t loc, const char* name, hid_t file_type, hid_t mem_type,
                           const void* data, const std::string& path) {
  Handle space = simple_space({N});
  write_attribute(loc, name, file_type, mem_type, space.get(), data, path);
}

void write_scalar_attribute(hid_t loc, const char* name, hid_t file_type, hid_t mem_type,
                            const void* data, const std::string& path) {
  Handle space = scalar_space();
  write_attribute(loc, name, file_type, mem_type, space.get(), data, path);
}

void write_double(hid_t loc, const char* name, double v, const std::string& path) {
  write_scalar_attribute(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v, path);
}
void write_int(hid_t loc, const char* name, std::int32_t v, const std::string& path) {
  write_scalar_attribute(loc, name, H5T_STD_I32LE, H5T_NATIVE_INT32, &v, path);
}
void write_int64(hid_t loc, const char* name, std::int64_t v, const std::string& path) {
  write_scalar_attribute(loc, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v, path);
}
// A fixed-length, null-terminated ASCII string (h5py reads it as bytes).
void write_string(hid_t loc, const char* name, const std::string& v, const std::string& path) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  check(H5Tset_size(type.get(), v.size() + 1), path + ": string attribute " + name);
  check(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), path + ": string attribute " + name);
  write_scalar_attribute(loc, name, type.get(), type.get(), v.c_str(), path);
}

// The /Header attributes, with Gadget-2's names and on-disk types. Gadget-2 writes the high
// words as "NumPart_Total_HW" but reads "NumPart_Total_HighWord" (as GADGET-3/4, Arepo and
// most readers do), so both are written.
void write_header(hid_t file, const GadgetHeader& h, const std::string& path) {
  Handle g(H5Gcreate2(file, "/Header", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g.valid()) throw Error(path + ": cannot create /Header");
  write_array_attribute<6>(g.get(), "NumPart_ThisFile", H5T_STD_I32LE, H5T_NATIVE_UINT32, h.npart.data(), path);
  write_array_attribute<6>(g.get(), "NumPart_Total", H5T_STD_U32LE, H5T_NATIVE_UINT32, h.npart_total.data(), path);
  write_array_attribute<6>(g.get(), "NumPart_Total_HighWord", H5T_STD_U32LE, H5T_NATIVE_UINT32,
                           h.npart_total_high_word.data(), path);
  write_array_attribute<6>(g.get(), "NumPart_Total_HW", H5T_STD_U32LE, H5T_NATIVE_UINT32,
                           h.npart_total_high_word.data(), path);
  write_array_attribute<6>(g.get(), "MassTable", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, h.mass.data(), path);
  write_double(g.get(), "Time", h.time, path);
  write_double(g.get(), "Redshift", h.redshift, path);
  write_double(g.get(), "BoxSize", h.box_size, path);
  write_int(g.get(), "NumFilesPerSnapshot", h.num_files, path);
  write_double(g.get(), "Omega0", h.omega0, path);
  write_double(g.get(), "OmegaLambda", h.omega_lambda, path);
  write_double(g.get(), "HubbleParam", h.hubble_param, path);
  write_int(g.get(), "Flag_Sfr", h.flag_sfr, path);
  write_int(g.get(), "Flag_Cooling", h.flag_cooling, path);
  write_int(g.get(), "Flag_StellarAge", h.flag_stellarage, path);
  write_int(g.get(), "Flag_Metals", h.flag_metals, path);
  write_int(g.get(), "Flag_Feedback", h.flag_feedback, path);
  // Gadget-2 writes this one as an array of 6 unsigned ints (the flag, then zeros).
  const std::array<std::uint32_t, 6> entropy{static_cast<std::uint32_t>(h.flag_entropy_instead_u)};
  write_array_attribute<6>(g.get(), "Flag_Entropy_ICs", H5T_STD_U32LE, H5T_NATIVE_UINT32, entropy.data(), path);
}

// A parameter value as HDF5 wants it: an integer, a real, or (otherwise) a string, so that
// readers (yt copies /Parameters into its parameters) see numbers as numbers.
void write_parameter(hid_t loc, const std::string& key, const std::string& value, const std::string& path) {
  const char* b = value.data();
  const char* e = b + value.size();
  std::int64_t i = 0;
  if (auto r = std::from_chars(b, e, i); r.ec == std::errc() && r.ptr == e && !value.empty()) {
    write_int64(loc, key.c_str(), i, path);
    return;
  }
  double d = 0;
  if (auto r = std::from_chars(b, e, d); r.ec == std::errc() && r.ptr == e && !value.empty()) {
    write_double(loc, key.c_str(), d, path);
    return;
  }
  write_string(loc, key.c_str(), value, path);
}

void write_extra_groups(hid_t file, const SnapshotMeta& meta, const std::string& path) {
  {
    Handle g(H5Gcreate2(file, "/Parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    if (!g.valid()) throw Error(path + ": cannot create /Parameters");
    for (const auto& [key, value] : meta.parameters) write_parameter(g.get(), key, value, path);
  }
  {
    Handle g(H5Gcreate2(file, "/Units", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    if (!g.valid()) throw Error(path + ": cannot create /Units");
    const double time_s = meta.unit_length_cm / meta.unit_velocity_cm_per_s;
    // Gadget's names (Arepo, OWLS and the Gadget parameter file use them) ...
    write_double(g.get(), "UnitLength_in_cm", meta.unit_length_cm, path);
    write_double(g.get(), "UnitMass_in_g", meta.unit_mass_g, path);
    write_double(g.get(), "UnitVelocity_in_cm_per_s", meta.unit_velocity_cm_per_s, path);
    write_double(g.get(), "UnitTime_in_s", time_s, path);
    write_double(g.get(), "UnitEnergy_in_cgs",
                 meta.unit_mass_g * meta.unit_velocity_cm_per_s * meta.unit_velocity_cm_per_s, path);
    // ... and SWIFT's five base units.
    write_double(g.get(), "Unit length in cgs (U_L)", meta.unit_length_cm, path);
    write_double(g.get(), "Unit mass in cgs (U_M)", meta.unit_mass_g, path);
    write_double(g.get(), "Unit time in cgs (U_t)", time_s, path);
    write_double(g.get(), "Unit current in cgs (U_I)", 1.0, path);
    write_double(g.get(), "Unit temperature in cgs (U_T)", 1.0, path);
  }
  {
    Handle g(H5Gcreate2(file, "/Code", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    if (!g.valid()) throw Error(path + ": cannot create /Code");
    unsigned major = 0, minor = 0, release = 0;
    H5get_libversion(&major, &minor, &release);
    write_string(g.get(), "Code", "gcturb", path);
    write_string(g.get(), "Version", meta.code_version, path);
    write_string(g.get(), "BuildFlags", meta.build_flags, path);
    write_string(g.get(), "HDF5Version",
                 std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release), path);
  }
}

// --- reading -----------------------------------------------------------------------------

bool has_attribute(hid_t loc, const char* name) { return H5Aexists(loc, name) > 0; }

// Reads attribute `name` (converted to mem_type) into out[0..count); the attribute must hold
// exactly `count` values (or at least one when exact is false: the rest is ignored).
void read_attribute(hid_t loc, const char* name, hid_t mem_type, void* out, std::size_t element_size,
                    std::size_t count, bool exact, const std::string& path) {
  if (!has_attribute(loc, name)) throw Error(path + ": /Header: attribute " + name + " missing");
  Handle a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
  Handle space(H5Aget_space(a.get()), H5Sclose);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get()));
  if ((exact && n != count) || n < 1)
    throw Error(path + ": /Header: attribute " + name + " has " + std::to_string(n) + " values, expected " +
                std::to_string(count));
  std::vector<char> buf(n * element_size);
  check(H5Aread(a.get(), mem_type, buf.data()), path + ": /Header: attribute " + name);
  std::memcpy(out, buf.data(), std::min(n, count) * element_size);
}

template <class T>
void read_optional(hid_t loc, const char* name, hid_t mem_type, T& out, const std::string& path) {
  if (has_attribute(loc, name)) read_attribute(loc, name, mem_type, &out, sizeof(T), 1, false, path);
}

GadgetHeader read_header(hid_t file, const std::string& path) {
  if (H5Lexists(file, "Header", H5P_DEFAULT) <= 0) throw Error(path + ": no /Header group (not a Gadget HDF5 file)");
  Handle g(H5Gopen2(file, "Header", H5P_DEFAULT), H5Gclose);
  GadgetHeader h;
  std::array<std::uint64_t, 6> this_file{}, total{}, high{};
  read_attribute(g.get(), "NumPart_ThisFile", H5T_NATIVE_UINT64, this_file.data(), 8, 6, true, path);
  read_attribute(g.get(), "NumPart_Total", H5T_NATIVE_UINT64, total.data(), 8, 6, true, path);
  if (has_attribute(g.get(), "NumPart_Total_HighWord"))
    read_attribute(g.get(), "NumPart_Total_HighWord", H5T_NATIVE_UINT64, high.data(), 8, 6, true, path);
  else if (has_attribute(g.get(), "NumPart_Total_HW"))
    read_attribute(g.get(), "NumPart_Total_HW", H5T_NATIVE_UINT64, high.data(), 8, 6, true, path);
  for (int t = 0; t < kNumTypes; ++t) {
    if (this_file[t] > 0xffffffffu)
      throw Error(path + ": /Header: NumPart_ThisFile[" + std::to_string(t) + "] = " + std::to_string(this_file[t]) +
                  " is more than a Gadget file holds (2^32 - 1)");
    h.npart[t] = static_cast<std::uint32_t>(this_file[t]);
    // GADGET-4 stores 64-bit totals without high words; Gadget-2 splits them.
    total[t] += high[t] << 32;
  }
  set_total_counts(h, total);
  read_attribute(g.get(), "MassTable", H5T_NATIVE_DOUBLE, h.mass.data(), 8, 6, true, path);
  read_attribute(g.get(), "Time", H5T_NATIVE_DOUBLE, &h.time, 8, 1, true, path);
  read_attribute(g.get(), "NumFilesPerSnapshot", H5T_NATIVE_INT32, &h.num_files, 4, 1, true, path);
  read_optional(g.get(), "Redshift", H5T_NATIVE_DOUBLE, h.redshift, path);
  read_optional(g.get(), "BoxSize", H5T_NATIVE_DOUBLE, h.box_size, path);
  read_optional(g.get(), "Omega0", H5T_NATIVE_DOUBLE, h.omega0, path);
  read_optional(g.get(), "OmegaLambda", H5T_NATIVE_DOUBLE, h.omega_lambda, path);
  read_optional(g.get(), "HubbleParam", H5T_NATIVE_DOUBLE, h.hubble_param, path);
  read_optional(g.get(), "Flag_Sfr", H5T_NATIVE_INT32, h.flag_sfr, path);
  read_optional(g.get(), "Flag_Cooling", H5T_NATIVE_INT32, h.flag_cooling, path);
  read_optional(g.get(), "Flag_StellarAge", H5T_NATIVE_INT32, h.flag_stellarage, path);
  read_optional(g.get(), "Flag_Metals", H5T_NATIVE_INT32, h.flag_metals, path);
  read_optional(g.get(), "Flag_Feedback", H5T_NATIVE_INT32, h.flag_feedback, path);
  read_optional(g.get(), "Flag_Entropy_ICs", H5T_NATIVE_INT32, h.flag_entropy_instead_u, path);
  check_header_values(h, path);
  return h;
}

Handle open_file(const std::string& path) {
  if (H5Fis_hdf5(path.c_str()) <= 0) throw Error(path + ": not an HDF5 file (or cannot be opened)");
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.valid()) throw Error(path + ": cannot open HDF5 file");
  return f;
}

enum class Kind { Float, Id };

// Reads dataset `name` of group `group_name` into `out` (n x components values), after
// checking its shape and type. Returns the element size on disk.
std::size_t read_dataset(hid_t group, const std::string& group_name, const char* name, std::uint64_t n,
                         int components, Kind kind, void* out, const std::string& path) {
  const std::string where = path + ": " + group_name + "/" + name;
  Handle d(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose);
  if (!d.valid()) throw Error(where + ": cannot open dataset");
  Handle space(H5Dget_space(d.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[2] = {0, 0};
  if (rank >= 1 && rank <= 2) H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  const bool shape_ok = components == 1 ? (rank == 1 && dims[0] == n)
                                        : (rank == 2 && dims[0] == n && dims[1] == static_cast<hsize_t>(components));
  if (!shape_ok) {
    std::string shape = "(";
    for (int k = 0; k < rank && k < 2; ++k) {
      if (k > 0) shape += ", ";
      shape += std::to_string(dims[k]);
    }
    shape += rank == 1 ? ",)" : rank > 2 ? ", ...)" : ")";
    std::string want = "(";
    want += std::to_string(n);
    want += components == 1 ? std::string(",)") : ", " + std::to_string(components) + ")";
    throw Error(where + ": wrong shape " + shape + ", header implies " + want);
  }
  Handle type(H5Dget_type(d.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  const std::size_t size = H5Tget_size(type.get());
  hid_t mem = H5T_NATIVE_DOUBLE;
  if (kind == Kind::Float) {
    if (cls != H5T_FLOAT) throw Error(where + ": expected floating-point values");
  } else {
    if (cls != H5T_INTEGER) throw Error(where + ": expected integer IDs");
    mem = H5T_NATIVE_UINT64;
    if (H5Tget_sign(type.get()) == H5T_SGN_2) {
      // Signed IDs: read as signed and refuse negative ones rather than let them wrap.
      std::vector<std::int64_t> v(n);
      if (n > 0) check(H5Dread(d.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), where);
      auto* ids = static_cast<std::uint64_t*>(out);
      for (std::uint64_t i = 0; i < n; ++i) {
        if (v[i] < 0) throw Error(where + ": negative particle ID " + std::to_string(v[i]) + " at index " + std::to_string(i));
        ids[i] = static_cast<std::uint64_t>(v[i]);
      }
      return size;
    }
  }
  if (n > 0) check(H5Dread(d.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, out), where);
  return size;
}

// Every type's Coordinates must hold as many rows as NumPart_ThisFile says before memory is
// allocated for them: a damaged count (2^31 - 1) is then an error naming the file, not
// std::bad_alloc.
void check_dataset_lengths(hid_t file, const GadgetHeader& h, const std::string& path) {
  for (int t = 0; t < kNumTypes; ++t) {
    if (h.npart[t] == 0) continue;
    const std::string group_name = "/PartType" + std::to_string(t);
    const std::string dataset = group_name + "/Coordinates";
    if (H5Lexists(file, group_name.c_str(), H5P_DEFAULT) <= 0 || H5Lexists(file, dataset.c_str(), H5P_DEFAULT) <= 0)
      continue;  // reported as missing, with its count, when the type is read
    Handle d(H5Dopen2(file, dataset.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.valid()) continue;
    Handle space(H5Dget_space(d.get()), H5Sclose);
    hsize_t dims[2] = {0, 0};
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank >= 1 && rank <= 2) H5Sget_simple_extent_dims(space.get(), dims, nullptr);
    if (dims[0] != h.npart[t])
      throw Error(path + ": /Header: NumPart_ThisFile[" + std::to_string(t) + "] = " + std::to_string(h.npart[t]) +
                  " but " + dataset + " holds " + std::to_string(dims[0]) + " rows (a damaged header)");
  }
}

}  // namespace

GadgetHeader read_gadget_hdf5_header(const std::string& path) {
  QuietHdf5 quiet;
  Handle f = open_file(path);
  return read_header(f.get(), path);
}

bool read_gadget_hdf5_units(const std::string& path, double& length_cm, double& mass_g, double& velocity_cm_per_s) {
  QuietHdf5 quiet;
  Handle file = open_file(path);
  if (H5Lexists(file.get(), "Units", H5P_DEFAULT) <= 0) return false;
  Handle g(H5Gopen2(file.get(), "Units", H5P_DEFAULT), H5Gclose);
  for (auto [name, out] : {std::pair{"UnitLength_in_cm", &length_cm}, std::pair{"UnitMass_in_g", &mass_g},
                           std::pair{"UnitVelocity_in_cm_per_s", &velocity_cm_per_s}}) {
    if (!has_attribute(g.get(), name)) throw Error(path + ": /Units: attribute " + name + " missing");
    Handle a(H5Aopen(g.get(), name, H5P_DEFAULT), H5Aclose);
    check(H5Aread(a.get(), H5T_NATIVE_DOUBLE, out), path + ": /Units: attribute " + name);
    if (!(*out > 0) || !std::isfinite(*out))
      throw Error(path + ": /Units: " + name + " is " + std::to_string(*out) + ", not a finite value > 0");
  }
  return true;
}

GadgetFile read_gadget_hdf5(const std::string& path) {
  QuietHdf5 quiet;
  Handle file = open_file(path);
  GadgetFile f;
  f.header = read_header(file.get(), path);
  check_dataset_lengths(file.get(), f.header, path);
  f.particles.resize(particles_in_file(f.header));
  assign_types_and_table_masses(f);
  ParticleStore& p = f.particles;
  bool first = true;
  bool all_density = true, all_hsml = true, all_pot = true, all_acc = true;
  std::size_t offset = 0;
  for (int t = 0; t < kNumTypes; ++t) {
    const std::uint64_t n = f.header.npart[t];
    if (n == 0) continue;
    const std::string group_name = "/PartType" + std::to_string(t);
    if (H5Lexists(file.get(), group_name.c_str(), H5P_DEFAULT) <= 0)
      throw Error(path + ": " + group_name + " missing (NumPart_ThisFile[" + std::to_string(t) + "] = " +
                  std::to_string(n) + ")");
    Handle g(H5Gopen2(file.get(), group_name.c_str(), H5P_DEFAULT), H5Gclose);
    auto exists = [&](const char* name) { return H5Lexists(g.get(), name, H5P_DEFAULT) > 0; };
    auto require = [&](const char* name, const std::string& why) {
      if (!exists(name)) throw Error(path + ": " + group_name + "/" + name + " missing" + why);
    };
    std::vector<double> buf(3 * n);
    auto read_vec = [&](const char* name, std::vector<Vec3>& field) {
      const std::size_t size = read_dataset(g.get(), group_name, name, n, 3, Kind::Float, buf.data(), path);
      for (std::uint64_t i = 0; i < n; ++i) field[offset + i] = {buf[3 * i], buf[3 * i + 1], buf[3 * i + 2]};
      return size;
    };
    auto read_scalar = [&](const char* name, std::vector<double>& field) {
      read_dataset(g.get(), group_name, name, n, 1, Kind::Float, field.data() + offset, path);
    };
    require("Coordinates", "");
    require("Velocities", "");
    require("ParticleIDs", "");
    const std::size_t pos_size = read_vec("Coordinates", p.position);
    if (first) f.layout.double_precision = pos_size == 8;
    read_vec("Velocities", p.velocity);
    const std::size_t id_size =
        read_dataset(g.get(), group_name, "ParticleIDs", n, 1, Kind::Id, p.id.data() + offset, path);
    if (first) f.layout.long_ids = id_size == 8;
    first = false;
    if (f.header.mass[t] == 0) {
      require("Masses", ": mass <= 0: MassTable entry " + std::to_string(t) +
                            " is 0, so every particle of this type needs its mass here");
      read_scalar("Masses", p.mass);
    }
    if (t == kGasType) {
      require("InternalEnergy", " (gas needs its internal energy)");
      read_scalar("InternalEnergy", p.internal_energy);
      all_density = exists("Density");
      if (all_density) read_scalar("Density", p.density);
      all_hsml = exists("SmoothingLength");
      if (all_hsml) read_scalar("SmoothingLength", p.smoothing_length);
    }
    if (exists("Potential")) read_scalar("Potential", p.potential);
    else all_pot = false;
    if (exists("Acceleration")) read_vec("Acceleration", p.gravity_acceleration);
    else all_acc = false;
    offset += n;
  }
  const bool any_gas = f.header.npart[kGasType] > 0;
  f.layout.density = any_gas && all_density;
  f.layout.smoothing_length = any_gas && all_hsml;
  f.layout.potential = p.size() > 0 && all_pot;
  f.layout.acceleration = p.size() > 0 && all_acc;
  check_particle_values(f, path);
  return f;
}

namespace {

// Gadget HDF5 from pieces: /PartTypeN's datasets are created at their full sizes when the file
// is opened; a piece writes each dataset's part of it as a hyperslab.
class Hdf5FileWriter final : public GadgetFileWriter {
 public:
  Hdf5FileWriter(const std::string& path, const GadgetHeader& header, const BlockLayout& layout, const SnapshotMeta& meta)
      : path_(path), header_(header), layout_(layout), meta_(meta),
        file_(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose) {
    if (!file_.valid()) throw Error(path + ": cannot create HDF5 file");
    write_header(file_.get(), header, path);
    const hid_t float_file = layout.double_precision ? H5T_IEEE_F64LE : H5T_IEEE_F32LE;
    for (int t = 0; t < kNumTypes; ++t) {
      const hsize_t n = header.npart[t];
      if (n == 0) continue;  // Gadget-2 makes a group only for types present in the file
      const std::string group_name = "/PartType" + std::to_string(t);
      Handle g(H5Gcreate2(file_.get(), group_name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      if (!g.valid()) throw Error(path + ": cannot create " + group_name);
      auto create = [&](Field field, const char* name, int components, hid_t file_type) {
        Handle space = components == 1 ? simple_space({n}) : simple_space({n, static_cast<hsize_t>(components)});
        Handle d(H5Dcreate2(g.get(), name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
        if (!d.valid()) throw Error(path + ": cannot create dataset " + name);
        datasets_.push_back({t, field, name, components, std::move(d)});
      };
      create(Field::position, "Coordinates", 3, float_file);
      create(Field::velocity, "Velocities", 3, float_file);
      create(Field::id, "ParticleIDs", 1, layout.long_ids ? H5T_STD_U64LE : H5T_STD_U32LE);
      if (header.mass[t] == 0) create(Field::mass, "Masses", 1, float_file);
      if (t == kGasType) {
        create(Field::internal_energy, "InternalEnergy", 1, float_file);
        if (layout.density) create(Field::density, "Density", 1, float_file);
        if (layout.smoothing_length) create(Field::smoothing_length, "SmoothingLength", 1, float_file);
      }
      if (layout.potential) create(Field::potential, "Potential", 1, float_file);
      if (layout.acceleration) create(Field::acceleration, "Acceleration", 3, float_file);
    }
  }

  void write(std::uint64_t first, const ParticleStore& p) override {
    // The piece's particles of each type: [lo, hi) of the piece, from index lo - type_begin
    // in the type's datasets.
    std::uint64_t type_begin = 0;
    for (int t = 0; t < kNumTypes; type_begin += header_.npart[t], ++t) {
      const std::uint64_t type_end = type_begin + header_.npart[t], last = first + p.size();
      const std::uint64_t a = std::max(first, type_begin), b = std::min(last, type_end);
      if (a >= b) continue;
      for (Dataset& d : datasets_)
        if (d.type == t) write_part(d, p, a - first, b - a, a - type_begin);
    }
  }

  void close() override {
    datasets_.clear();
    write_extra_groups(file_.get(), meta_, path_);
    check(file_.close(), path_ + ": closing the file");
  }

 private:
  enum class Field { position, velocity, id, mass, internal_energy, density, smoothing_length, potential, acceleration };
  struct Dataset {
    int type;
    Field field;
    const char* name;
    int components;
    Handle handle;
  };

  // Values are converted to the precision written here, so HDF5 copies them unchanged.
  void write_part(const Dataset& d, const ParticleStore& p, std::size_t begin, std::size_t count, hsize_t at) {
    const bool wide = layout_.double_precision;
    values_.clear();
    const auto vec = [&](const std::vector<Vec3>& v) {
      for (std::size_t i = begin; i < begin + count; ++i)
        for (int k = 0; k < 3; ++k) values_.push_back(v[i][k]);
    };
    const auto scalar = [&](const std::vector<double>& v) { values_.insert(values_.end(), v.begin() + begin, v.begin() + begin + count); };
    switch (d.field) {
      case Field::position: vec(p.position); break;
      case Field::velocity: vec(p.velocity); break;
      case Field::acceleration: vec(p.gravity_acceleration); break;
      case Field::mass: scalar(p.mass); break;
      case Field::internal_energy: scalar(p.internal_energy); break;
      case Field::density: scalar(p.density); break;
      case Field::smoothing_length: scalar(p.smoothing_length); break;
      case Field::potential: scalar(p.potential); break;
      case Field::id: break;
    }
    const hsize_t rows = count, columns = static_cast<hsize_t>(d.components);
    Handle file_space(H5Dget_space(d.handle.get()), H5Sclose);
    const hsize_t start[2] = {at, 0}, extent[2] = {rows, columns};
    check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, extent, nullptr),
          path_ + ": dataset " + d.name);
    Handle memory_space = d.components == 1 ? simple_space({rows}) : simple_space({rows, columns});
    const void* data = nullptr;
    hid_t memory_type = H5T_NATIVE_DOUBLE;
    std::vector<std::uint32_t> short_ids;
    std::vector<float> narrow;
    if (d.field == Field::id) {
      if (layout_.long_ids) {
        data = p.id.data() + begin;
        memory_type = H5T_NATIVE_UINT64;
      } else {
        short_ids.assign(p.id.begin() + begin, p.id.begin() + begin + count);
        data = short_ids.data();
        memory_type = H5T_NATIVE_UINT32;
      }
    } else if (wide) {
      data = values_.data();
    } else {
      narrow.assign(values_.begin(), values_.end());
      data = narrow.data();
      memory_type = H5T_NATIVE_FLOAT;
    }
    check(H5Dwrite(d.handle.get(), memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, data),
          path_ + ": dataset " + d.name);
  }

  std::string path_;
  GadgetHeader header_;
  BlockLayout layout_;
  SnapshotMeta meta_;
  Handle file_;
  std::vector<Dataset> datasets_;
  std::vector<double> values_;  // a piece's floats of one dataset, before their conversion
};

}  // namespace

std::unique_ptr<GadgetFileWriter> open_gadget_hdf5(const std::string& path, const GadgetHeader& header,
                                                   const BlockLayout& layout, const SnapshotMeta& meta) {
  return std::make_unique<Hdf5FileWriter>(path, header, layout, meta);
}

void write_gadget_hdf5(const std::string& path, const GadgetFile& f, const SnapshotMeta& meta) {
  auto out = open_gadget_hdf5(path, f.header, f.layout, meta);
  out->write(0, f.particles);
  out->close();
}

}  // namespace gcturb::io
