// The exact accumulator (exact_sum.hpp).
#include "domain/exact_sum.hpp"

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace gcturb::domain {
namespace {

// Bit 0 of digit 0 is worth 2^-kBias. A double m 2^(e - 53) (m a 53-bit integer, e from
// frexp, -1073 <= e <= 1024) has its lowest bit at e - 53 + kBias >= 12.
constexpr int kBias = 1138;

}  // namespace

void ExactSum::add(double x) {
  if (x == 0) return;
  if (!std::isfinite(x)) throw Error("ExactSum: a non-finite term");
  int e = 0;
  const double f = std::frexp(std::abs(x), &e);
  const auto mantissa = static_cast<std::uint64_t>(std::ldexp(f, 53));  // exact: 53 bits
  const int p = e - 53 + kBias;
  const int q = p >> 5, o = p & 31;
  // mantissa << o (at most 85 bits) in three 32-bit digits
  const std::int64_t lo = static_cast<std::int64_t>((mantissa << o) & 0xffffffffu);
  const std::int64_t mid = static_cast<std::int64_t>((mantissa >> (32 - o)) & 0xffffffffu);
  const std::int64_t hi = o > 11 ? static_cast<std::int64_t>(mantissa >> (64 - o)) : 0;
  if (x > 0) {
    digits[q] += lo; digits[q + 1] += mid; digits[q + 2] += hi;
  } else {
    digits[q] -= lo; digits[q + 1] -= mid; digits[q + 2] -= hi;
  }
  if (++pending_ >= (1u << 30)) normalise();
}

void ExactSum::normalise() {
  for (int k = 0; k + 1 < kDigits; ++k) {
    const std::int64_t carry = digits[k] >> 32;  // floor division by 2^32
    digits[k] -= carry * (std::int64_t{1} << 32);
    digits[k + 1] += carry;
  }
  pending_ = 0;
}

double ExactSum::value() const {
  ExactSum m = *this;
  m.normalise();
  double sign = 1;
  if (m.digits[kDigits - 1] < 0) {  // negative: take the magnitude
    for (auto& d : m.digits) d = -d;
    m.normalise();
    sign = -1;
  }
  int top = kDigits - 1;
  while (top >= 0 && m.digits[top] == 0) --top;
  if (top < 0) return 0.0;
  long double v = 0;
  for (int k = top; k >= 0 && k >= top - 2; --k) v = v * 4294967296.0L + static_cast<long double>(m.digits[k]);
  const int low = top >= 2 ? top - 2 : 0;
  return sign * static_cast<double>(std::ldexp(v, 32 * low - kBias));
}

std::vector<double> exact_global_sums(std::span<ExactSum> sums, MPI_Comm comm) {
  std::vector<std::int64_t> digits(sums.size() * ExactSum::kDigits);
  for (std::size_t s = 0; s < sums.size(); ++s) {
    sums[s].normalise();  // digits below 2^32: the sum over ranks cannot overflow
    for (int k = 0; k < ExactSum::kDigits; ++k) digits[s * ExactSum::kDigits + k] = sums[s].digits[k];
  }
  MPI_Allreduce(MPI_IN_PLACE, digits.data(), static_cast<int>(digits.size()), MPI_INT64_T, MPI_SUM, comm);
  std::vector<double> out(sums.size());
  for (std::size_t s = 0; s < sums.size(); ++s) {
    ExactSum total;
    for (int k = 0; k < ExactSum::kDigits; ++k) total.digits[k] = digits[s * ExactSum::kDigits + k];
    out[s] = total.value();
  }
  return out;
}

}  // namespace gcturb::domain
