// Sets of restart files on disk (docs/formats.md, "Restart files"): their names, the commit
// that makes a new set the current one in a single step, and the scan that finds the newest
// complete set after a crash.
//
// Set N of RestartFile "restart" is restart-N.<rank> (one file per rank) and the manifest
// restart-N.set, which rank 0 writes last: only after every rank has synced its file and
// renamed it into place, and every rank has said so (a barrier). The manifest's rename is the
// one moment the set becomes current; a set without a manifest is an unfinished write. The
// previous set is removed only after that rename, so at every moment of a write at least one
// whole set with its manifest is on disk, whichever ranks die and when.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <mpi.h>

#include "io/restart_file.hpp"

namespace gcturb::io {

// OutputDir/RestartFile-<set>.<rank> and OutputDir/RestartFile-<set>.set.
std::string restart_set_file(const std::string& output_dir, const std::string& base, std::uint64_t set, int rank);
std::string restart_set_manifest(const std::string& output_dir, const std::string& base, std::uint64_t set);

// What a directory holds of the restart sets of `base`. Serial.
struct RestartSetListing {
  std::vector<std::uint64_t> committed;  // numbers of the sets with a manifest, newest first
  std::uint64_t highest = 0;             // the highest set number of any file (0: none)
  std::vector<std::string> unfinished;   // temporaries, and files of sets without a manifest
};
RestartSetListing list_restart_sets(const std::string& output_dir, const std::string& base);

// The records of a manifest (a restart container of its own, so it is checksummed too).
struct RestartManifest {
  std::uint64_t set = 0, set_id = 0;
  int ranks = 0;
  std::int64_t step = 0;
  double time = 0;
};
RestartManifest read_restart_manifest(const std::string& path);  // throws gcturb::Error naming it

// Collective, once every rank has finished() its writer of restart_set_file(output_dir, base,
// manifest.set, rank) (the caller checks that together, e.g. domain::throw_if_any_rank: a
// failed write leaves the current set current). Every rank syncs and renames its file in;
// after a barrier rank 0 commits the manifest; then rank 0 removes every other committed set
// but `keep` (0: none) and the files of unfinished writes older than this one. Throws on
// every rank if a step fails.
void commit_restart_set(RestartWriter& writer, const std::string& output_dir, const std::string& base,
                        const RestartManifest& manifest, std::uint64_t keep, MPI_Comm comm);

// Removes every file of set `set` (its manifest first) of `base` in `output_dir`. Serial.
void remove_restart_set(const std::string& output_dir, const std::string& base, std::uint64_t set);

// A hook for the crash tests only: with GCTURB_TEST_RESTART_KILL="W:P0,P1,..." in the
// environment, rank r kills itself (SIGKILL, nothing cleaned up) at point P_r of the W-th
// restart write of the process (1-based; P_r < 0: never). The points, in the order a write
// passes them, are enum KillPoint's. Without the variable it is one comparison per point.
enum KillPoint : int {
  kBeforeWrite = 0, kRecordsHalfWritten, kBeforeTrailer, kFileFinished, kFileRenamed, kAllFilesIn,
  kManifestWritten, kManifestRenamed, kOldManifestRemoved, kOldSetRemoved
};
void restart_write_kill_point(KillPoint point);

}  // namespace gcturb::io
