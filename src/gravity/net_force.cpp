// Net self-gravity force (net_force.hpp).
#include "gravity/net_force.hpp"

#include <array>
#include <cstddef>

#include "domain/exact_sum.hpp"

namespace gcturb::gravity {
namespace {

// {sum m a_x, sum m a_y, sum m a_z, sum m} over all ranks. The local sums accumulate in
// long double, so their round-off stays far below the double-precision forces' own.
std::array<double, 4> mass_weighted_sums(const std::vector<double>& mass, const std::vector<Vec3>& acceleration,
                                         MPI_Comm comm) {
  long double s[4] = {0, 0, 0, 0};
  for (std::size_t i = 0; i < mass.size(); ++i) {
    const long double m = mass[i];
    s[0] += m * acceleration[i].x;
    s[1] += m * acceleration[i].y;
    s[2] += m * acceleration[i].z;
    s[3] += m;
  }
  std::array<double, 4> out{static_cast<double>(s[0]), static_cast<double>(s[1]), static_cast<double>(s[2]),
                            static_cast<double>(s[3])};
  MPI_Allreduce(MPI_IN_PLACE, out.data(), 4, MPI_DOUBLE, MPI_SUM, comm);
  return out;
}

// The same sums, exact: the double products m a summed without rounding, on any rank count.
std::array<double, 4> exact_mass_weighted_sums(const std::vector<double>& mass, const std::vector<Vec3>& acceleration,
                                               MPI_Comm comm) {
  std::array<domain::ExactSum, 4> s;
  for (std::size_t i = 0; i < mass.size(); ++i) {
    s[0].add(mass[i] * acceleration[i].x);
    s[1].add(mass[i] * acceleration[i].y);
    s[2].add(mass[i] * acceleration[i].z);
    s[3].add(mass[i]);
  }
  const std::vector<double> total = domain::exact_global_sums(s, comm);
  return {total[0], total[1], total[2], total[3]};
}

}  // namespace

Vec3 net_force(const std::vector<double>& mass, const std::vector<Vec3>& acceleration, MPI_Comm comm) {
  const auto s = mass_weighted_sums(mass, acceleration, comm);
  return {s[0], s[1], s[2]};
}

Vec3 remove_net_force(const std::vector<double>& mass, std::vector<Vec3>& acceleration, MPI_Comm comm, bool exact) {
  const auto s = exact ? exact_mass_weighted_sums(mass, acceleration, comm) : mass_weighted_sums(mass, acceleration, comm);
  if (!(s[3] > 0)) return {};
  const Vec3 uniform{s[0] / s[3], s[1] / s[3], s[2] / s[3]};
  for (Vec3& a : acceleration) a -= uniform;
  return uniform;
}

}  // namespace gcturb::gravity
