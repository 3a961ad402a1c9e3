// File names and multi-file sets.
#include "io/file_set.hpp"

#include <filesystem>

#include "core/error.hpp"
#include "io/gadget_binary.hpp"
#include "io/gadget_file.hpp"
#include "io/gadget_hdf5.hpp"

namespace gcturb::io {

std::string snapshot_file_name(const std::string& base, int format, int num_files, int file_index) {
  std::string name = base;
  if (num_files > 1) {
    name += '.';
    name += std::to_string(file_index);
  }
  if (format == 3) name += ".hdf5";
  return name;
}

GadgetHeader read_header(const std::string& path, int format) {
  return format == 3 ? read_gadget_hdf5_header(path) : read_gadget_binary_header(path, format);
}

namespace {

bool is_file(const std::string& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec);
}

FileSet multi_file_set(const std::string& base, int format, int num_files, const std::string& named_by) {
  FileSet set;
  for (int k = 0; k < num_files; ++k) {
    const std::string name = snapshot_file_name(base, format, num_files, k);
    if (!is_file(name))
      throw Error(name + ": missing file " + std::to_string(k) + " of the " + std::to_string(num_files) +
                  "-file set " + base + " (" + named_by + " says NumFilesPerSnapshot = " +
                  std::to_string(num_files) + ")");
    set.files.push_back(name);
    set.headers.push_back(read_header(name, format));
  }
  return set;
}

}  // namespace

FileSet find_file_set(const std::string& path, int format) {
  if (format < 1 || format > 3)
    throw Error(path + ": ICFormat/SnapFormat " + std::to_string(format) + " is not 1, 2 or 3");
  // Gadget-2's candidates (read_ic.c find_files): the single file path (path.hdf5 for HDF5,
  // or path itself when it is the full name) and the first file of a set, path.0[.hdf5].
  std::string single;
  if (format == 3 && is_file(path + ".hdf5")) single = path + ".hdf5";
  else if (is_file(path)) single = path;
  const std::string first = snapshot_file_name(path, format, 2, 0);
  if (!single.empty() && is_file(first))
    throw Error(path + ": ambiguous: both " + single + " (one file) and " + first +
                " (a multi-file set) exist; name the file, or remove the one that is not meant");
  if (!single.empty()) {
    const GadgetHeader h = read_header(single, format);
    if (h.num_files <= 1) return FileSet{{single}, {h}};
    // One file of a set, named as base.K or base.K.hdf5.
    std::string stem = single;
    if (format == 3 && stem.ends_with(".hdf5")) stem.resize(stem.size() - 5);
    const std::size_t dot = stem.find_last_of('.');
    const bool numbered = dot != std::string::npos && dot + 1 < stem.size() &&
                          stem.find_first_not_of("0123456789", dot + 1) == std::string::npos;
    if (!numbered)
      throw Error(single + ": header says NumFilesPerSnapshot = " + std::to_string(h.num_files) +
                  ", but the name is not base.K" + std::string(format == 3 ? ".hdf5" : "") +
                  "; give the base name of the set");
    return multi_file_set(stem.substr(0, dot), format, h.num_files, single);
  }
  if (is_file(first)) {
    const GadgetHeader h = read_header(first, format);
    if (h.num_files <= 1) return FileSet{{first}, {h}};
    return multi_file_set(path, format, h.num_files, first);
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error(path + ": is a directory, not initial conditions (InitCondFile names the IC file, or for a "
                       "multi-file set the base name without .0, .1, ...)");
  throw Error(path + ": cannot find the initial conditions: neither " +
              (format == 3 ? path + ".hdf5 nor " + path : path) + " nor " + first + " exists");
}

void check_file_set(FileSet& set) {
  const std::size_t n_files = set.files.size();
  GadgetHeader& first = set.headers.front();
  if (n_files == 1) {
    bool all_zero = true;
    for (auto n : total_counts(first)) all_zero = all_zero && n == 0;
    if (all_zero) {
      std::array<std::uint64_t, 6> t{};
      for (int k = 0; k < kNumTypes; ++k) t[k] = first.npart[k];
      set_total_counts(first, t);
    }
  }
  const auto totals = total_counts(first);
  std::array<std::uint64_t, 6> sum{};
  for (std::size_t f = 0; f < n_files; ++f) {
    const GadgetHeader& h = set.headers[f];
    const std::string& name = set.files[f];
    if (n_files > 1 && h.num_files != static_cast<int>(n_files))
      throw Error(name + ": header says NumFilesPerSnapshot = " + std::to_string(h.num_files) + ", but " +
                  set.files.front() + " says " + std::to_string(n_files));
    for (int t = 0; t < kNumTypes; ++t) {
      if (h.mass[t] != first.mass[t])
        throw Error(name + ": MassTable[" + std::to_string(t) + "] differs from " + set.files.front() +
                    "'s; every file of a set must have the same MassTable");
      if (total_counts(h)[t] != totals[t])
        throw Error(name + ": NumPart_Total[" + std::to_string(t) + "] = " + std::to_string(total_counts(h)[t]) +
                    " differs from " + set.files.front() + "'s " + std::to_string(totals[t]));
      sum[t] += h.npart[t];
    }
    if (h.flag_entropy_instead_u != 0)
      throw Error(name + ": header says Flag_Entropy_ICs = " + std::to_string(h.flag_entropy_instead_u) +
                  " (U holds entropy); gcturb reads U as specific internal energy (or c_s^2 when "
                  "isothermal): write u in the IC instead");
  }
  for (int t = 0; t < kNumTypes; ++t)
    if (sum[t] != totals[t])
      throw Error(set.files.front() + ": NumPart_ThisFile[" + std::to_string(t) + "] (" + kTypeNames[t] +
                  ") summed over the " + std::to_string(n_files) + " file(s) is " + std::to_string(sum[t]) +
                  ", but NumPart_Total says " + std::to_string(totals[t]));
}

}  // namespace gcturb::io
