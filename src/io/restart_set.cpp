// See restart_set.hpp.
#include "io/restart_set.hpp"

#include <algorithm>
#include <cctype>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "core/error.hpp"
#include "domain/collective_error.hpp"

namespace gcturb::io {

std::string restart_set_file(const std::string& output_dir, const std::string& base, std::uint64_t set, int rank) {
  return output_dir + "/" + base + "-" + std::to_string(set) + "." + std::to_string(rank);
}

std::string restart_set_manifest(const std::string& output_dir, const std::string& base, std::uint64_t set) {
  return output_dir + "/" + base + "-" + std::to_string(set) + ".set";
}

namespace {

// A file name of set N: base-N.<rank>, base-N.set, or either with a temporary's suffix.
struct SetFileName {
  std::uint64_t set = 0;
  bool manifest = false, temporary = false;
};

bool parse_set_file_name(const std::string& name, const std::string& base, SetFileName& out) {
  if (name.size() <= base.size() + 1 || name.compare(0, base.size(), base) != 0 || name[base.size()] != '-')
    return false;
  std::size_t i = base.size() + 1, j = i;
  while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j]))) ++j;
  if (j == i || j - i > 18 || j == name.size() || name[j] != '.') return false;
  std::string rest = name.substr(j + 1);
  out.temporary = false;
  if (const auto tmp = rest.find(".tmp-"); tmp != std::string::npos) {
    out.temporary = true;
    rest.resize(tmp);
  }
  out.manifest = rest == "set";
  if (!out.manifest && (rest.empty() || rest.find_first_not_of("0123456789") != std::string::npos)) return false;
  out.set = std::stoull(name.substr(i, j - i));
  return true;
}

void remove_file(const std::filesystem::path& p) {
  std::error_code ec;
  std::filesystem::remove(p, ec);
  if (ec) throw Error(p.string() + ": cannot remove this file of an old restart set: " + ec.message());
}

}  // namespace

RestartSetListing list_restart_sets(const std::string& output_dir, const std::string& base) {
  RestartSetListing listing;
  std::vector<std::pair<std::uint64_t, std::string>> data;  // committed or not: decided below
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(output_dir, ec)) {
    SetFileName f;
    const std::string name = e.path().filename().string();
    if (!parse_set_file_name(name, base, f)) continue;
    listing.highest = std::max(listing.highest, f.set);
    if (f.temporary) listing.unfinished.push_back(e.path().string());
    else if (f.manifest) listing.committed.push_back(f.set);
    else data.emplace_back(f.set, e.path().string());
  }
  std::sort(listing.committed.rbegin(), listing.committed.rend());
  for (const auto& [set, path] : data)
    if (std::find(listing.committed.begin(), listing.committed.end(), set) == listing.committed.end())
      listing.unfinished.push_back(path);
  std::sort(listing.unfinished.begin(), listing.unfinished.end());
  return listing;
}

RestartManifest read_restart_manifest(const std::string& path) {
  RestartReader r(path);
  RestartManifest m;
  r.value("set", m.set);
  r.value("set_id", m.set_id);
  r.value("ranks", m.ranks);
  r.value("step", m.step);
  r.value("time", m.time);
  if (m.ranks < 1) r.fail("names a set of " + std::to_string(m.ranks) + " files");
  return m;
}

void remove_restart_set(const std::string& output_dir, const std::string& base, std::uint64_t set) {
  // The manifest first: a set whose removal is cut short is then an unfinished write, which
  // the next run removes, never a committed set with files missing.
  remove_file(restart_set_manifest(output_dir, base, set));
  restart_write_kill_point(kOldManifestRemoved);
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(output_dir, ec)) {
    SetFileName f;
    if (parse_set_file_name(e.path().filename().string(), base, f) && f.set == set) remove_file(e.path());
  }
}

void commit_restart_set(RestartWriter& writer, const std::string& output_dir, const std::string& base,
                        const RestartManifest& manifest, std::uint64_t keep, MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::string problem;
  restart_write_kill_point(kFileFinished);
  try {
    writer.file().commit();  // fsync, rename to restart-N.<rank>, fsync the directory
  } catch (const Error& e) {
    problem = e.what();
  }
  restart_write_kill_point(kFileRenamed);
  domain::throw_if_any_rank(problem, comm);  // every file of the set is synced and in place
  restart_write_kill_point(kAllFilesIn);

  if (rank == 0) {
    try {
      RestartWriter m(restart_set_manifest(output_dir, base, manifest.set));
      m.value("set", manifest.set);
      m.value("set_id", manifest.set_id);
      m.value("ranks", manifest.ranks);
      m.value("step", manifest.step);
      m.value("time", manifest.time);
      m.finish();
      restart_write_kill_point(kManifestWritten);
      m.file().commit();  // the set is current from here on
      restart_write_kill_point(kManifestRenamed);
      const RestartSetListing listing = list_restart_sets(output_dir, base);
      for (std::uint64_t old : listing.committed)
        if (old != manifest.set && old != keep) remove_restart_set(output_dir, base, old);
      for (const std::string& path : listing.unfinished)  // of earlier writes that did not finish
        if (SetFileName f; parse_set_file_name(std::filesystem::path(path).filename().string(), base, f) &&
                           f.set < manifest.set)
          remove_file(path);
      restart_write_kill_point(kOldSetRemoved);
    } catch (const Error& e) {
      problem = e.what();
    }
  }
  domain::throw_if_any_rank(problem, comm);
}

void restart_write_kill_point(KillPoint point) {
  // Parsed once; "W:P0,P1,..." (restart_set.hpp).
  static const std::vector<long> plan = [] {
    std::vector<long> v;
    const char* text = std::getenv("GCTURB_TEST_RESTART_KILL");
    if (text == nullptr) return v;
    std::string s(text);
    for (char& c : s)
      if (c == ':' || c == ',') c = ' ';
    std::istringstream in(s);
    for (long x; in >> x;) v.push_back(x);
    return v;
  }();
  static long writes = 0;
  if (plan.empty()) return;
  if (point == kBeforeWrite) ++writes;
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (writes == plan[0] && static_cast<std::size_t>(rank) + 1 < plan.size() && plan[rank + 1] == point)
    std::raise(SIGKILL);
}

}  // namespace gcturb::io
