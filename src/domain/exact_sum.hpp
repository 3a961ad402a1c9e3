// Sums of doubles that are exact, hence the same bits whatever the number of ranks and the
// order of the terms (the global sums behind RankCountInvariant 1).
//
// A long fixed-point accumulator (Kulisch & Miranker 1981): every finite double is an
// integer multiple of 2^-1074, so sum x_i is an integer in those units, held here in 32-bit
// digits (int64 each, so carries can wait for 2^30 additions) spanning 2^-1138 .. 2^1102.
// Integer addition is associative, so the local digits of all ranks can be added by
// MPI_SUM in any order; the exact total is then rounded to a double by one fixed rule (its
// top 96 bits), the same on every rank. A term costs a frexp and three integer additions.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <mpi.h>

namespace gcturb::domain {

class ExactSum {
 public:
  static constexpr int kDigits = 70;  // 32 bits each: 2^-1138 .. 2^1102 with headroom for carries

  void add(double x);
  ExactSum& operator+=(double x) { add(x); return *this; }
  // This accumulator's total rounded to a double (its top 96 bits, then to nearest).
  double value() const;
  // Propagates carries: digits 0 .. kDigits-2 in [0, 2^32), the top one signed.
  void normalise();

  std::array<std::int64_t, kDigits> digits{};

 private:
  std::uint32_t pending_ = 0;  // additions since the last normalisation
};

// The exact totals over all ranks of each rank's accumulators (the same count on every
// rank), one MPI_Allreduce of integers; every rank gets the same doubles. Collective.
std::vector<double> exact_global_sums(std::span<ExactSum> sums, MPI_Comm comm);

}  // namespace gcturb::domain
