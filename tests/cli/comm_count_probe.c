/* Calls with known parts, for tests/cli/test_parallel_reports.py to check what
 * bench/comm/comm_count.c counts: in phase 2 (halo) an all-to-all-v where rank r sends
 * 10 (r + 1) ints to each other rank and 1000 to itself, in phase 3 (tree) an all-gather-v of
 * r + 1 doubles per rank, in phase 1 (domain) a broadcast of 7 ints from rank 0; then one
 * step end. */
#include <mpi.h>
#include <stdlib.h>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank, size;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int *sc = malloc(size * sizeof *sc), *sd = malloc(size * sizeof *sd), *rc = malloc(size * sizeof *rc),
      *rd = malloc(size * sizeof *rd);
  int ns = 0, nr = 0;
  for (int s = 0; s < size; ++s) {
    sc[s] = s == rank ? 1000 : 10 * (rank + 1);
    rc[s] = s == rank ? 1000 : 10 * (s + 1);
    sd[s] = ns;
    rd[s] = nr;
    ns += sc[s];
    nr += rc[s];
  }
  int *sbuf = calloc(ns, sizeof *sbuf), *rbuf = calloc(nr, sizeof *rbuf);
  MPI_Pcontrol(1002);
  MPI_Alltoallv(sbuf, sc, sd, MPI_INT, rbuf, rc, rd, MPI_INT, MPI_COMM_WORLD);
  MPI_Pcontrol(1003);
  double mine[64] = {0}, all[64 * 64];
  int total = 0;
  for (int s = 0; s < size; ++s) {
    rc[s] = s + 1;
    rd[s] = total;
    total += s + 1;
  }
  MPI_Allgatherv(mine, rank + 1, MPI_DOUBLE, all, rc, rd, MPI_DOUBLE, MPI_COMM_WORLD);
  MPI_Pcontrol(1001);
  int seven[7] = {0};
  MPI_Bcast(seven, 7, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Pcontrol(1000);
  MPI_Pcontrol(999);
  free(sc); free(sd); free(rc); free(rd); free(sbuf); free(rbuf);
  MPI_Finalize();
  return 0;
}
