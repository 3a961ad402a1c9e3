// RunLog::warning: a warning that repeats (every turbulence injection, say) is written in
// full the first RunLog::kWarningsInFull times, then once at each power of ten with the count,
// and once more with the total when the log closes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/build_info.hpp"
#include "core/params.hpp"
#include "core/run_log.hpp"

namespace {

using namespace gcturb;

std::string read(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

long count(const std::string& text, const std::string& piece) {
  long n = 0;
  for (std::size_t at = text.find(piece); at != std::string::npos; at = text.find(piece, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(RunLog, RepeatedWarningsAreThrottledWithTheirCount) {
  const auto dir = std::filesystem::temp_directory_path() / ("gcturb_run_log_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string text = "InitCondFile ics\nOutputDir " + dir.string() +
                           "\nTimeBegin 0\nTimeMax 1\nTimeBetSnapshot 1\nTimeOfFirstSnapshot 0\n"
                           "UnitLength_in_cm 1\nUnitMass_in_g 1\nUnitVelocity_in_cm_per_s 1\n";
  const auto p = params::parse_parameter_text(text, "run.param", current_build());
  {
    RunLog log(p, 0, 1);
    for (int k = 1; k <= 250; ++k) log.warning("turbulence injection", "turbulence injection " + std::to_string(k) + ": no kick");
    log.warning("other", "something else");
  }
  const std::string info = read(dir / "info.txt");
  std::filesystem::remove_all(dir);
  EXPECT_EQ(count(info, "warning: turbulence injection"), 3 + 3) << info;  // 3 in full, 10, 100, total
  EXPECT_NE(info.find("warning: turbulence injection 3: no kick"), std::string::npos);
  EXPECT_EQ(info.find("warning: turbulence injection 4: no kick"), std::string::npos);
  EXPECT_NE(info.find("warning: turbulence injection: 10 times so far"), std::string::npos);
  EXPECT_NE(info.find("warning: turbulence injection: 100 times so far"), std::string::npos);
  EXPECT_NE(info.find("warning: turbulence injection: 250 times in all"), std::string::npos);
  EXPECT_NE(info.find("warning: something else"), std::string::npos);
  EXPECT_EQ(count(info, "\n"), 7) << info;
}
