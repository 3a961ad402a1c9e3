// The turbulence log (OutTestTurbFile, the thesis code's key): one line per injection,
// written by rank 0 and flushed at once. Columns (code units; the header line names them):
//   time injection sign amplitude dE_target dE_injected n_kicked dPx dPy dPz dLx dLy dLz
//   max_dv applied
// and a "# warning:" line after any injection that was not applied, saying why.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "turbulence/kick_injector.hpp"

namespace gcturb::turbulence {

// The line for one injection, without the newline.
std::string format_injection_line(double time, const InjectionRecord& rec);
std::string injection_log_header();

class TurbulenceLog {
 public:
  // Opened on the writing rank only (write = true there); `append` continues a restarted
  // run's file instead of starting a new one, first cut back to `cut_to` bytes if it is longer
  // (a restart from restart files: the injections after them are made and logged again); a
  // file that is empty then gets the header, as a new one.
  TurbulenceLog(const std::string& path, bool write, bool append, std::int64_t cut_to = -1);
  ~TurbulenceLog();
  TurbulenceLog(const TurbulenceLog&) = delete;
  TurbulenceLog& operator=(const TurbulenceLog&) = delete;

  void record(double time, const InjectionRecord& rec);
  // The file's length (every record is flushed at once), or -1 where it is not written.
  std::int64_t length() const;

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
};

}  // namespace gcturb::turbulence
