#pragma once
/// \file command_line.h
/// The flag parser shared by the pcl_semantic_* tools: declared switches and valued options,
/// positional arguments, range-checked numbers; anything else is a usage error.

#include <array>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// Bad command line: the tool prints the message and its usage and exits 2.
class UsageError : public std::runtime_error
{
public:
  explicit UsageError(const std::string& what) : std::runtime_error(what) {}
};

class CommandLine
{
public:
  /// switches: flags without a value (e.g. "--metascan"); options: flags taking one value.
  /// "--help" / "-h" is always known. Throws UsageError for an unknown flag or a missing value,
  /// and for a flag of `removed` its message (what replaces the flag).
  CommandLine(int argc, const char* const* argv, const std::set<std::string>& switches,
              const std::set<std::string>& options, const std::map<std::string, std::string>& removed = {});

  bool helpRequested() const { return help_; }
  bool has(const std::string& flag) const;
  std::string get(const std::string& option, const std::string& fallback) const;
  /// A number within [min, max]; UsageError names the flag otherwise.
  double getNumber(const std::string& option, double fallback, double min, double max) const;
  int getInteger(const std::string& option, int fallback, int min, int max) const;
  const std::vector<std::string>& positional() const { return positional_; }
  /// UsageError unless min ≤ count ≤ max positional arguments were given.
  void requirePositional(std::size_t min, std::size_t max) const;

private:
  bool help_ = false;
  std::set<std::string> switches_given_;
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
};

/// Parses a d_max schedule "ITER:METRES,ITER:METRES,..." (e.g. "0:0.15,15:0.05"); UsageError
/// names the flag on a malformed entry. Ordering and ranges are checked by the ICP itself.
std::vector<std::pair<int, double>> parseDistanceSchedule(const std::string& flag, const std::string& text);

/// Parses "X,Y,Z": three comma-separated finite numbers; UsageError "FLAG expects EXPECTED,
/// got 'TEXT'" otherwise.
std::array<double, 3> parseVector3(const std::string& flag, const std::string& text, const std::string& expected);

/// Parses a robot box "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX" (metres, sensor frame); UsageError
/// naming the flag for anything but six finite numbers with min < max on every axis.
std::array<double, 6> parseRobotBox(const std::string& flag, const std::string& text);

/// Runs a tool's body: prints "<tool>: error: <message>" for exceptions, and the usage for
/// UsageError; returns the exit code (0 ok, 1 error, 2 usage). `removed`: flags that were
/// removed, each with the message saying what replaces it.
int runTool(const char* tool, const char* usage, int (*body)(const CommandLine&), int argc,
            const char* const* argv, const std::set<std::string>& switches,
            const std::set<std::string>& options, const std::map<std::string, std::string>& removed = {});
} // namespace pcl_semantic
