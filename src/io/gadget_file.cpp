// Header encoding and the per-particle checks shared by the format readers.
#include "io/gadget_file.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <sstream>

#include "core/error.hpp"
#include "core/number_text.hpp"

namespace gcturb::io {

static_assert(std::endian::native == std::endian::little,
              "gcturb writes little-endian Gadget files and assumes a little-endian host");

std::uint64_t particles_in_file(const GadgetHeader& h) {
  std::uint64_t n = 0;
  for (auto k : h.npart) n += k;
  return n;
}

std::uint64_t particles_with_mass_block(const GadgetHeader& h) {
  std::uint64_t n = 0;
  for (int t = 0; t < kNumTypes; ++t)
    if (h.mass[t] == 0) n += h.npart[t];
  return n;
}

std::array<std::uint64_t, 6> total_counts(const GadgetHeader& h) {
  std::array<std::uint64_t, 6> n{};
  for (int t = 0; t < kNumTypes; ++t)
    n[t] = std::uint64_t{h.npart_total[t]} | (std::uint64_t{h.npart_total_high_word[t]} << 32);
  return n;
}

void set_total_counts(GadgetHeader& h, const std::array<std::uint64_t, 6>& total) {
  for (int t = 0; t < kNumTypes; ++t) {
    h.npart_total[t] = static_cast<std::uint32_t>(total[t] & 0xffffffffu);
    h.npart_total_high_word[t] = static_cast<std::uint32_t>(total[t] >> 32);
  }
}

namespace {

// Byte offsets of Gadget-2's struct io_header (allvars.h): int npart[6], double mass[6],
// double time, redshift, int flag_sfr, flag_feedback, unsigned npartTotal[6], int flag_cooling,
// num_files, double BoxSize, Omega0, OmegaLambda, HubbleParam, int flag_stellarage,
// flag_metals, unsigned npartTotalHighWord[6], int flag_entropy_instead_u, char fill[60].
enum Offset : std::size_t {
  kNpart = 0, kMass = 24, kTime = 72, kRedshift = 80, kFlagSfr = 88, kFlagFeedback = 92,
  kNpartTotal = 96, kFlagCooling = 120, kNumFiles = 124, kBoxSize = 128, kOmega0 = 136,
  kOmegaLambda = 144, kHubbleParam = 152, kFlagStellarAge = 160, kFlagMetals = 164,
  kNpartTotalHighWord = 168, kFlagEntropy = 192, kFillStart = 196
};
static_assert(kFillStart + 60 == kHeaderBytes);

template <class T>
void put(char* out, std::size_t offset, const T& v) { std::memcpy(out + offset, &v, sizeof(T)); }

template <class T>
T get(const char* in, std::size_t offset, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, in + offset, sizeof(T));
  if (swap)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

}  // namespace

std::array<char, kHeaderBytes> encode_header(const GadgetHeader& h) {
  std::array<char, kHeaderBytes> b{};
  for (int t = 0; t < kNumTypes; ++t) {
    put(b.data(), kNpart + 4 * t, h.npart[t]);
    put(b.data(), kMass + 8 * t, h.mass[t]);
    put(b.data(), kNpartTotal + 4 * t, h.npart_total[t]);
    put(b.data(), kNpartTotalHighWord + 4 * t, h.npart_total_high_word[t]);
  }
  put(b.data(), kTime, h.time);
  put(b.data(), kRedshift, h.redshift);
  put(b.data(), kFlagSfr, h.flag_sfr);
  put(b.data(), kFlagFeedback, h.flag_feedback);
  put(b.data(), kFlagCooling, h.flag_cooling);
  put(b.data(), kNumFiles, h.num_files);
  put(b.data(), kBoxSize, h.box_size);
  put(b.data(), kOmega0, h.omega0);
  put(b.data(), kOmegaLambda, h.omega_lambda);
  put(b.data(), kHubbleParam, h.hubble_param);
  put(b.data(), kFlagStellarAge, h.flag_stellarage);
  put(b.data(), kFlagMetals, h.flag_metals);
  put(b.data(), kFlagEntropy, h.flag_entropy_instead_u);
  return b;
}

GadgetHeader decode_header(const char* b, bool swap) {
  GadgetHeader h;
  for (int t = 0; t < kNumTypes; ++t) {
    h.npart[t] = get<std::uint32_t>(b, kNpart + 4 * t, swap);
    h.mass[t] = get<double>(b, kMass + 8 * t, swap);
    h.npart_total[t] = get<std::uint32_t>(b, kNpartTotal + 4 * t, swap);
    h.npart_total_high_word[t] = get<std::uint32_t>(b, kNpartTotalHighWord + 4 * t, swap);
  }
  h.time = get<double>(b, kTime, swap);
  h.redshift = get<double>(b, kRedshift, swap);
  h.flag_sfr = get<std::int32_t>(b, kFlagSfr, swap);
  h.flag_feedback = get<std::int32_t>(b, kFlagFeedback, swap);
  h.flag_cooling = get<std::int32_t>(b, kFlagCooling, swap);
  h.num_files = get<std::int32_t>(b, kNumFiles, swap);
  h.box_size = get<double>(b, kBoxSize, swap);
  h.omega0 = get<double>(b, kOmega0, swap);
  h.omega_lambda = get<double>(b, kOmegaLambda, swap);
  h.hubble_param = get<double>(b, kHubbleParam, swap);
  h.flag_stellarage = get<std::int32_t>(b, kFlagStellarAge, swap);
  h.flag_metals = get<std::int32_t>(b, kFlagMetals, swap);
  h.flag_entropy_instead_u = get<std::int32_t>(b, kFlagEntropy, swap);
  return h;
}

std::string describe_particle(const GadgetHeader& h, int type, std::uint64_t index_in_type) {
  std::uint64_t offset = 0;
  for (int t = 0; t < type; ++t) offset += h.npart[t];
  std::ostringstream s;
  s << "particle type " << type << " (" << kTypeNames[type] << ") #" << index_in_type
    << " of its type in the file (#" << offset + index_in_type << " in the file's blocks)";
  return s.str();
}

std::string describe_particle(const GadgetHeader& h, int type, std::uint64_t index_in_type,
                              std::uint64_t id) {
  return describe_particle(h, type, index_in_type) + ", ID " + std::to_string(id);
}

void assign_types_and_table_masses(GadgetFile& f) {
  std::size_t i = 0;
  for (int t = 0; t < kNumTypes; ++t)
    for (std::uint32_t k = 0; k < f.header.npart[t]; ++k, ++i) {
      f.particles.type[i] = static_cast<std::uint8_t>(t);
      if (f.header.mass[t] != 0) f.particles.mass[i] = f.header.mass[t];
    }
}

namespace {
// Nine significant digits: a file's float32 values to the digit (core/number_text.hpp).
std::string num(double x) { return number_text(x, 9); }
std::string vec_text(const Vec3& v) { return number_text(v, 9); }
}  // namespace

void check_header_values(const GadgetHeader& h, const std::string& path) {
  auto refuse = [&](const std::string& field, const std::string& value, const std::string& why) {
    throw Error(path + ": header: " + field + " is " + value + ": " + why +
                " (a damaged or foreign header; the file is not read)");
  };
  auto plausible_real = [](double x) {
    return std::isfinite(x) && x >= 0 && (x == 0 || std::fpclassify(x) == FP_NORMAL);
  };
  for (int t = 0; t < kNumTypes; ++t) {
    if (h.npart[t] > 0x7fffffffu)
      refuse("NumPart_ThisFile[" + std::to_string(t) + "]", std::to_string(h.npart[t]),
             "more than a Gadget int holds (2^31 - 1; as Gadget-2 reads it, negative)");
    if (!plausible_real(h.mass[t]))
      refuse("MassTable[" + std::to_string(t) + "] (" + kTypeNames[t] + ")", num(h.mass[t]),
             "a mass must be 0 (masses in the MASS block) or a positive normal double");
  }
  if (!std::isfinite(h.time) || (h.time != 0 && std::fpclassify(h.time) != FP_NORMAL))
    refuse("Time", num(h.time), "a time must be 0 or a finite normal double");
  if (!plausible_real(h.box_size)) refuse("BoxSize", num(h.box_size), "a box size must be 0 or a positive normal double");
}

void check_particle_values(const GadgetFile& f, const std::string& path) {
  const ParticleStore& p = f.particles;
  std::size_t i = 0;
  for (int t = 0; t < kNumTypes; ++t) {
    if (!(f.header.mass[t] >= 0) || !std::isfinite(f.header.mass[t]))
      throw Error(path + ": header: MassTable entry for type " + std::to_string(t) + " (" +
                  kTypeNames[t] + ") is " + num(f.header.mass[t]) +
                  "; a mass must be positive (or 0: masses in the MASS block)");
    for (std::uint32_t k = 0; k < f.header.npart[t]; ++k, ++i) {
      auto where = [&](const char* block) {
        return path + ": " + block + " block: " + describe_particle(f.header, t, k, p.id[i]);
      };
      if (!is_finite(p.position[i]))
        throw Error(where("POS") + ": non-finite position " + vec_text(p.position[i]));
      if (!is_finite(p.velocity[i]))
        throw Error(where("VEL") + ": non-finite velocity " + vec_text(p.velocity[i]));
      if (!(p.mass[i] > 0) || !std::isfinite(p.mass[i]))
        throw Error(where("MASS") + ": mass " + num(p.mass[i]) +
                    " (a mass must be finite and > 0)");
      if (t == kGasType && !std::isfinite(p.internal_energy[i]))
        throw Error(where("U") + ": non-finite internal energy");
      if (t == kGasType && p.internal_energy[i] < 0)
        throw Error(where("U") + ": negative internal energy " + num(p.internal_energy[i]) +
                    " (u must be >= 0; 0 takes InitGasTemp)");
      if (t == kGasType && f.layout.density && !std::isfinite(p.density[i]))
        throw Error(where("RHO") + ": non-finite density");
      if (t == kGasType && f.layout.smoothing_length && !std::isfinite(p.smoothing_length[i]))
        throw Error(where("HSML") + ": non-finite smoothing length");
    }
  }
}

}  // namespace gcturb::io
