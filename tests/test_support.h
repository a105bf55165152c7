#pragma once
/// \file test_support.h
/// Small helpers shared by the tests: running the tools, a deterministic generator.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>
#include <sys/wait.h>

namespace test_support
{
/// Deterministic generator (no std:: distribution, whose output is implementation-defined).
struct Lcg
{
  std::uint64_t s;
  std::uint32_t
  next()
  {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<std::uint32_t>(s >> 33);
  }
  /// A multiple of 1/64 in [-range, range): every difference, square and sum of three squares
  /// below 10 m is exact in float, so the answers are the same on every platform and compiler.
  float
  dyadic(int range)
  {
    return static_cast<float>(static_cast<int>(next() % (128u * range)) - 64 * range) / 64.0f;
  }
};

/// A fresh directory under the system temp folder, removed with everything in it at scope end.
struct TempDir
{
  std::filesystem::path path;
  explicit TempDir(const std::string& prefix)
  {
    std::string pattern = (std::filesystem::temp_directory_path() / (prefix + "_XXXXXX")).string();
    path = mkdtemp(pattern.data());
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string
  operator/(const std::string& name) const { return (path / name).string(); }
};

/// The whole content of a file ("" if it cannot be read).
inline std::string
slurp(const std::string& path)
{
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// `arg` quoted for /bin/sh.
inline std::string
shellQuote(const std::string& arg)
{
  std::string q = "'";
  for (char c : arg)
    q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// What one run of a tool did.
struct ToolRun
{
  int exit_code = -1;  ///< 124: killed by the timeout; > 128: killed by a signal
  std::string command, out, err;
};

/// Runs `PCL_SEMANTIC_BIN_DIR/pcl_semantic_<tool> args...` from `cwd` (so a default output
/// lands there), after the shell commands of `prefix` (e.g. a file size limit), killed after
/// `timeout_seconds` (a tool that hangs is as wrong as one that crashes).
inline ToolRun
runTool(const std::string& tool, const std::vector<std::string>& args, const std::string& cwd = ".",
        const std::string& prefix = "", int timeout_seconds = 120)
{
  TempDir logs("tool_logs");
  ToolRun run;
  run.command = "timeout " + std::to_string(timeout_seconds) + " " +
                shellQuote(std::string(PCL_SEMANTIC_BIN_DIR) + "/pcl_semantic_" + tool);
  for (const auto& a : args)
    run.command += " " + shellQuote(a);
  const std::string shell =
      "cd " + shellQuote(cwd) + " && " + prefix + run.command + " >" + (logs / "out") + " 2>" + (logs / "err");
  const int status = std::system(shell.c_str());
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = slurp(logs / "out");
  run.err = slurp(logs / "err");
  return run;
}
} // namespace test_support

namespace test_support
{
/// Whether the sample data must be present (CI sets PCL_SEMANTIC_REQUIRE_DATA=1): then a test
/// whose data is missing fails instead of skipping, so CI never skips the data tests silently.
inline bool
sampleDataRequired()
{
  const char* value = std::getenv("PCL_SEMANTIC_REQUIRE_DATA");
  return value && *value && std::string(value) != "0";
}
} // namespace test_support

/// In a test body: skips the test, naming the missing file or folder, when the shared sample
/// data (`../shared/data` beside the clone, PCL_SEMANTIC_DATA_DIR) is absent, as in a user's
/// clone; fails instead where PCL_SEMANTIC_REQUIRE_DATA is set.
#define REQUIRE_SAMPLE_DATA(path)                                                                    \
  do {                                                                                               \
    const std::string sample_data_path_ = (path);                                                    \
    if (!std::filesystem::exists(sample_data_path_)) {                                               \
      if (test_support::sampleDataRequired())                                                        \
        FAIL() << "sample data missing: " << sample_data_path_ << " (PCL_SEMANTIC_REQUIRE_DATA is set)"; \
      GTEST_SKIP() << "sample data not found: " << sample_data_path_                                 \
                   << " (the shared data folder beside the clone; set PCL_SEMANTIC_DATA_DIR at configure time)"; \
    }                                                                                                \
  } while (0)

namespace test_support
{
/// Writes a synthetic 3DTK .3d scan as a yawing 2D laser at height_cm above the points' origin
/// would record it (3DTK frame, cm, 0.1 cm as Hannover1): vertical fans every 2° of azimuth,
/// beams from -40° to +50° in 1° steps, in a 12 m x 8 m yard (ground y = 0, walls 3 m high).
/// Missing returns are dropped, not written: beams over the walls (sky) and every 7th beam.
/// Returns the number of points written.
inline std::size_t
writeYawingUosScan(const std::string& path, double height_cm)
{
  std::ofstream out(path);
  std::size_t written = 0, beam_count = 0;
  const double deg = M_PI / 180.0;
  for (int profile = 0; profile < 180; ++profile) {
    const double azimuth = profile * 2.0 * deg;
    for (int beam = 0; beam <= 90; ++beam) {
      const double elevation = (-40.0 + beam) * deg;
      const double dx = std::cos(elevation) * std::sin(azimuth), dy = std::sin(elevation),
                   dz = std::cos(elevation) * std::cos(azimuth);
      const double t_wall = std::min(dx != 0.0 ? 600.0 / std::abs(dx) : 1e9, dz != 0.0 ? 400.0 / std::abs(dz) : 1e9);
      const double t = dy < 0.0 ? std::min(t_wall, height_cm / -dy) : t_wall;
      const double y = height_cm + t * dy;
      if (y > 300.0 || ++beam_count % 7 == 0)
        continue;  // no return: dropped
      char line[96];
      std::snprintf(line, sizeof line, "%.1f %.1f %.1f\n", t * dx, y, t * dz);
      out << line;
      ++written;
    }
  }
  return written;
}
} // namespace test_support
