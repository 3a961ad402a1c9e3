// The per-injection turbulence log (turbulence_log.hpp).
#include "turbulence/turbulence_log.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/error.hpp"

namespace gcturb::turbulence {

std::string injection_log_header() {
  return "# time injection sign amplitude dE_target dE_injected n_kicked dPx dPy dPz dLx dLy dLz max_dv applied";
}

std::string format_injection_line(double time, const InjectionRecord& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%.10e %llu %+d %.10e %.10e %.10e %llu %.6e %.6e %.6e %.6e %.6e %.6e %.6e %d", time,
                static_cast<unsigned long long>(r.injection), r.sign, r.amplitude, r.energy_target,
                r.energy_injected, static_cast<unsigned long long>(r.particles_kicked), r.momentum_added.x,
                r.momentum_added.y, r.momentum_added.z, r.angular_momentum_added.x, r.angular_momentum_added.y,
                r.angular_momentum_added.z, r.max_kick_speed, r.applied ? 1 : 0);
  return buf;
}

TurbulenceLog::TurbulenceLog(const std::string& path, bool write, bool append, std::int64_t cut_to) : path_(path) {
  if (!write) return;
  std::error_code ec;
  if (append && cut_to >= 0 && std::filesystem::file_size(path, ec) > static_cast<std::uintmax_t>(cut_to) && !ec) {
    std::filesystem::resize_file(path, static_cast<std::uintmax_t>(cut_to), ec);
    if (ec) throw Error("OutTestTurbFile " + path + ": cannot cut it back to the restart point: " + ec.message());
  }
  file_ = std::fopen(path.c_str(), append ? "a" : "w");
  if (!file_) throw Error("OutTestTurbFile " + path + ": cannot open: " + std::strerror(errno));
  if (!append || std::filesystem::file_size(path, ec) == 0) {  // a new file, or one cut back to nothing
    std::fprintf(file_, "%s\n", injection_log_header().c_str());
    std::fflush(file_);
  }
}

std::int64_t TurbulenceLog::length() const {
  std::error_code ec;
  const auto size = file_ ? std::filesystem::file_size(path_, ec) : 0;
  return file_ && !ec ? static_cast<std::int64_t>(size) : -1;
}

TurbulenceLog::~TurbulenceLog() {
  if (file_) std::fclose(file_);
}

void TurbulenceLog::record(double time, const InjectionRecord& rec) {
  if (!file_) return;
  std::fprintf(file_, "%s\n", format_injection_line(time, rec).c_str());
  if (!rec.warning.empty()) std::fprintf(file_, "# warning: %s\n", rec.warning.c_str());
  std::fflush(file_);
}

}  // namespace gcturb::turbulence
