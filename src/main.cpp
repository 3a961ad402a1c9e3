// gcturb: mpirun -np N gcturb file.param [0|1|2 [snapshot-number]], as Gadget-2 is run.
#include <mpi.h>

#include <cstdio>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>
#include <fstream>
#include <sstream>
#include <string>

#include "config.hpp"
#include "core/build_info.hpp"
#include "core/error.hpp"
#include "core/heap.hpp"
#include "core/params.hpp"
#include "core/threads.hpp"
#include "run/simulation.hpp"

namespace {

constexpr const char* kUsage =
    "usage: mpirun -np N gcturb <file.param> [flag [snapshot-number]]\n"
    "  flag 0 or absent: start from the ICs named by InitCondFile\n"
    "  flag 1: continue from the newest complete restart set OutputDir/RestartFile-N.set\n"
    "  flag 2: start from snapshot OutputDir/SnapshotFileBase_NNN at its time (NNN: snapshot-number,\n"
    "          or the last one written); the outputs go on from NNN + 1\n"
    "other forms:\n"
    "  gcturb --help | --version | --parameters-markdown\n";

// The parameter file is read on rank 0 and its text sent to every rank, so that every rank
// parses the same bytes and fails, if it fails, with the same message.
std::string read_text_on_root(const std::string& path, MPI_Comm comm, int rank) {
  std::string text;
  long long size = -1;
  bool directory = false;
  if (rank == 0) {
    std::error_code ec;
    directory = std::filesystem::is_directory(path, ec);
    std::ifstream in(path, std::ios::binary);
    if (in && !directory) {
      std::ostringstream s;
      s << in.rdbuf();
      text = s.str();
      size = static_cast<long long>(text.size());
    }
  }
  MPI_Bcast(&size, 1, MPI_LONG_LONG, 0, comm);
  MPI_Bcast(&directory, 1, MPI_CXX_BOOL, 0, comm);
  if (directory) throw gcturb::Error(path + ": is a directory, not a parameter file");
  if (size < 0) throw gcturb::Error(path + ": cannot read the parameter file: " + std::strerror(ENOENT));
  text.resize(static_cast<std::size_t>(size));
  MPI_Bcast(text.data(), static_cast<int>(size), MPI_CHAR, 0, comm);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  gcturb::keep_freed_memory_in_the_heap();
  MPI_Init(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const std::string first = argc > 1 ? argv[1] : "";
  if (first == "--help" || first == "-h" || argc < 2) {
    if (rank == 0) std::fputs(kUsage, argc < 2 ? stderr : stdout);
    MPI_Finalize();
    return argc < 2 ? 2 : 0;
  }
  if (first == "--version") {
    if (rank == 0) std::printf("gcturb %s\n%s\n", gcturb::config::version, gcturb::config::build_flags);
    MPI_Finalize();
    return 0;
  }
  if (first == "--parameters-markdown") {
    if (rank == 0) std::fputs(gcturb::params::parameters_markdown().c_str(), stdout);
    MPI_Finalize();
    return 0;
  }

  // Setup: every rank does the same work on the same input, so an error here is the same on
  // every rank; rank 0 reports it and all ranks stop cleanly.
  std::unique_ptr<gcturb::Simulation> sim;
  try {
    const std::string flag = argc > 2 ? argv[2] : "0";
    if (flag != "0" && flag != "1" && flag != "2") throw gcturb::Error("unknown start flag '" + flag + "'\n" + kUsage);
    if (argc > (flag == "2" ? 4 : 3)) throw gcturb::Error(std::string("too many arguments\n") + kUsage);
    int snapshot_number = -1;  // flag 2 without a number: the last snapshot written
    if (argc > 3) {
      const std::string n = argv[3];
      if (n.empty() || n.size() > 9 || n.find_first_not_of("0123456789") != std::string::npos)
        throw gcturb::Error("snapshot number '" + n + "' is not a number\n" + kUsage);
      snapshot_number = std::stoi(n);
    }
    gcturb::set_threads_per_rank();
    const std::string text = read_text_on_root(first, MPI_COMM_WORLD, rank);
    auto params = gcturb::params::parse_parameter_text(text, first, gcturb::current_build());
    if (flag == "1") sim = gcturb::Simulation::from_restart(std::move(params), MPI_COMM_WORLD);
    else if (flag == "2") sim = gcturb::Simulation::from_snapshot(std::move(params), MPI_COMM_WORLD, snapshot_number);
    else sim = std::make_unique<gcturb::Simulation>(std::move(params), MPI_COMM_WORLD);
  } catch (const gcturb::Error& e) {
    if (rank == 0) std::fprintf(stderr, "gcturb: error: %s\n", e.what());
    MPI_Finalize();
    return 1;
  }

  // The run: an error may be seen by one rank only, so that rank reports it and ends all.
  // Exit status: 0 at TimeMax, kExitTimeLimit at the TimeLimitCPU stop (restart files written:
  // continue with flag 1), 1 for an error (README, "Running").
  constexpr int kExitTimeLimit = 3;
  auto end = gcturb::Simulation::End::ReachedTimeMax;
  try {
    end = sim->run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gcturb: error (rank %d): %s\n", rank, e.what());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  sim.reset();
  MPI_Finalize();
  return end == gcturb::Simulation::End::StoppedAtTimeLimit ? kExitTimeLimit : 0;
}
