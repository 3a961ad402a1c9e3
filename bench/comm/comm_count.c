/* Bytes and messages each MPI rank sends and receives, per phase of a step: a profiling
 * library in the MPI standard's sense (the PMPI interface), loaded into an unchanged gcturb
 * with LD_PRELOAD. gcturb names its phases with MPI_Pcontrol (src/core/comm_phase.hpp);
 * after every step's end this appends one line of running totals per phase to
 * COMM_COUNT_PREFIX.<rank>.txt (default comm.<rank>.txt), so that a step range's counts are
 * differences of two lines, as cpu.txt's times are.
 *
 * The counts are the logical traffic of each call, independent of the MPI library's
 * algorithm: an all-to-all sends each other rank its part and receives its part from each;
 * an all-gather receives every other rank's piece; a reduction of n bytes moves n bytes in
 * and out of each rank, a broadcast n bytes from the root to each other rank, both in
 * ceil(log2 P) messages. Summed over the ranks, sent equals received. Parts for the calling rank
 * itself are not counted. Seconds are the wall time spent inside the calls: transfer plus
 * waiting for the last rank to arrive, which is the load imbalance of the phase before it.
 *
 * Build: mpicc -O2 -shared -fPIC -o libcomm_count.so comm_count.c (bench/comm/run.py does).
 */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>

enum { kPhases = 7, kPhaseLevel = 1000, kStepEnd = 999 };
static const char* const kPhaseNames[kPhases] = {"other", "domain", "halo", "tree", "pm", "sources", "output"};

typedef struct {
  double sent, received, messages, calls, seconds;
} Count;

static Count counts[kPhases];
static int phase = 0;
static long steps = 0;
static FILE* out = NULL;

static int ceil_log2(int p) {
  int k = 0;
  while ((1 << k) < p) ++k;
  return k;
}
static double type_bytes(MPI_Datatype t) {
  int size = 0;
  PMPI_Type_size(t, &size);
  return (double)size;
}
static void rank_size(MPI_Comm comm, int* rank, int* size) {
  PMPI_Comm_rank(comm, rank);
  PMPI_Comm_size(comm, size);
}
static void add(double sent, double received, double messages, double seconds) {
  Count* c = &counts[phase];
  c->sent += sent;
  c->received += received;
  c->messages += messages;
  c->calls += 1;
  c->seconds += seconds;
}

static void open_output(void) {
  int rank = 0;
  PMPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const char* prefix = getenv("COMM_COUNT_PREFIX");
  char path[4096];
  snprintf(path, sizeof path, "%s.%d.txt", prefix && *prefix ? prefix : "comm", rank);
  out = fopen(path, "w");
  if (!out) {
    fprintf(stderr, "comm_count: cannot write %s\n", path);
    return;
  }
  fprintf(out, "# comm_count: running totals after each step's end; per phase: sent received (bytes) "
               "messages calls seconds\n# step wall");
  for (int p = 0; p < kPhases; ++p) fprintf(out, " %s", kPhaseNames[p]);
  fprintf(out, "\n");
}

int MPI_Pcontrol(const int level, ...) {
  if (level >= kPhaseLevel && level < kPhaseLevel + kPhases) {
    phase = level - kPhaseLevel;
  } else if (level == kStepEnd) {
    if (!out) open_output();
    if (out) {
      fprintf(out, "%ld %.9f", ++steps, PMPI_Wtime());
      for (int p = 0; p < kPhases; ++p)
        fprintf(out, " %.0f %.0f %.0f %.0f %.9f", counts[p].sent, counts[p].received, counts[p].messages,
                counts[p].calls, counts[p].seconds);
      fprintf(out, "\n");
    }
  }
  return MPI_SUCCESS;
}

int MPI_Finalize(void) {
  if (out) fclose(out);
  out = NULL;
  return PMPI_Finalize();
}

int MPI_Alltoallv(const void* sendbuf, const int sendcounts[], const int sdispls[], MPI_Datatype sendtype,
                  void* recvbuf, const int recvcounts[], const int rdispls[], MPI_Datatype recvtype, MPI_Comm comm) {
  int rank, size;
  rank_size(comm, &rank, &size);
  const double t0 = PMPI_Wtime();
  const int rc = PMPI_Alltoallv(sendbuf, sendcounts, sdispls, sendtype, recvbuf, recvcounts, rdispls, recvtype, comm);
  const double dt = PMPI_Wtime() - t0;
  const int in_place = sendbuf == MPI_IN_PLACE;
  const double sb = in_place ? type_bytes(recvtype) : type_bytes(sendtype), rb = type_bytes(recvtype);
  double sent = 0, received = 0, messages = 0;
  for (int r = 0; r < size; ++r) {
    if (r == rank) continue;
    const int s = in_place ? recvcounts[r] : sendcounts[r];
    sent += s * sb;
    received += recvcounts[r] * rb;
    messages += s > 0;
  }
  add(sent, received, messages, dt);
  return rc;
}

int MPI_Alltoall(const void* sendbuf, int sendcount, MPI_Datatype sendtype, void* recvbuf, int recvcount,
                 MPI_Datatype recvtype, MPI_Comm comm) {
  int rank, size;
  rank_size(comm, &rank, &size);
  const double t0 = PMPI_Wtime();
  const int rc = PMPI_Alltoall(sendbuf, sendcount, sendtype, recvbuf, recvcount, recvtype, comm);
  const double dt = PMPI_Wtime() - t0;
  const double part = recvcount * type_bytes(recvtype);
  add(part * (size - 1), part * (size - 1), size - 1, dt);
  return rc;
}

int MPI_Allgatherv(const void* sendbuf, int sendcount, MPI_Datatype sendtype, void* recvbuf, const int recvcounts[],
                   const int displs[], MPI_Datatype recvtype, MPI_Comm comm) {
  int rank, size;
  rank_size(comm, &rank, &size);
  const double t0 = PMPI_Wtime();
  const int rc = PMPI_Allgatherv(sendbuf, sendcount, sendtype, recvbuf, recvcounts, displs, recvtype, comm);
  const double dt = PMPI_Wtime() - t0;
  const double rb = type_bytes(recvtype);
  double received = 0;
  for (int r = 0; r < size; ++r)
    if (r != rank) received += recvcounts[r] * rb;
  add(recvcounts[rank] * rb * (size - 1), received, size - 1, dt);
  return rc;
}

int MPI_Allgather(const void* sendbuf, int sendcount, MPI_Datatype sendtype, void* recvbuf, int recvcount,
                  MPI_Datatype recvtype, MPI_Comm comm) {
  int rank, size;
  rank_size(comm, &rank, &size);
  const double t0 = PMPI_Wtime();
  const int rc = PMPI_Allgather(sendbuf, sendcount, sendtype, recvbuf, recvcount, recvtype, comm);
  const double dt = PMPI_Wtime() - t0;
  const double part = recvcount * type_bytes(recvtype);
  add(part * (size - 1), part * (size - 1), size - 1, dt);
  return rc;
}

int MPI_Allreduce(const void* sendbuf, void* recvbuf, int count, MPI_Datatype datatype, MPI_Op op, MPI_Comm comm) {
  int rank, size;
  rank_size(comm, &rank, &size);
  const double t0 = PMPI_Wtime();
  const int rc = PMPI_Allreduce(sendbuf, recvbuf, count, datatype, op, comm);
  const double dt = PMPI_Wtime() - t0;
  const double n = size > 1 ? count * type_bytes(datatype) : 0;
  add(n, n, ceil_log2(size), dt);
  return rc;
}

int MPI_Bcast(void* buffer, int count, MPI_Datatype datatype, int root, MPI_Comm comm) {
  int rank, size;
  rank_size(comm, &rank, &size);
  const double t0 = PMPI_Wtime();
  const int rc = PMPI_Bcast(buffer, count, datatype, root, comm);
  const double dt = PMPI_Wtime() - t0;
  const double n = size > 1 ? count * type_bytes(datatype) : 0;
  add(rank == root ? n * (size - 1) : 0, rank == root ? 0 : n, ceil_log2(size), dt);
  return rc;
}

/* Point to point: what FFTW's parallel transforms (the PM mesh) may use. */
int MPI_Send(const void* buf, int count, MPI_Datatype datatype, int dest, int tag, MPI_Comm comm) {
  const double t0 = PMPI_Wtime();
  const int rc = PMPI_Send(buf, count, datatype, dest, tag, comm);
  add(count * type_bytes(datatype), 0, 1, PMPI_Wtime() - t0);
  return rc;
}
int MPI_Isend(const void* buf, int count, MPI_Datatype datatype, int dest, int tag, MPI_Comm comm,
              MPI_Request* request) {
  const double t0 = PMPI_Wtime();
  const int rc = PMPI_Isend(buf, count, datatype, dest, tag, comm, request);
  add(count * type_bytes(datatype), 0, 1, PMPI_Wtime() - t0);
  return rc;
}
int MPI_Recv(void* buf, int count, MPI_Datatype datatype, int source, int tag, MPI_Comm comm, MPI_Status* status) {
  MPI_Status local;
  if (status == MPI_STATUS_IGNORE) status = &local;
  const double t0 = PMPI_Wtime();
  const int rc = PMPI_Recv(buf, count, datatype, source, tag, comm, status);
  int got = 0;
  PMPI_Get_count(status, datatype, &got);
  add(0, got * type_bytes(datatype), 0, PMPI_Wtime() - t0);
  return rc;
}
int MPI_Sendrecv(const void* sendbuf, int sendcount, MPI_Datatype sendtype, int dest, int sendtag, void* recvbuf,
                 int recvcount, MPI_Datatype recvtype, int source, int recvtag, MPI_Comm comm, MPI_Status* status) {
  int rank, size;
  rank_size(comm, &rank, &size);
  const double t0 = PMPI_Wtime();
  const int rc = PMPI_Sendrecv(sendbuf, sendcount, sendtype, dest, sendtag, recvbuf, recvcount, recvtype, source,
                               recvtag, comm, status);
  const double dt = PMPI_Wtime() - t0;
  const int to_other = dest != rank && dest != MPI_PROC_NULL, from_other = source != rank && source != MPI_PROC_NULL;
  add(to_other ? sendcount * type_bytes(sendtype) : 0, from_other ? recvcount * type_bytes(recvtype) : 0, to_other, dt);
  return rc;
}
