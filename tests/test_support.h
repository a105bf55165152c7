#pragma once
/// \file test_support.h
/// Small helpers shared by the end-to-end tests that run the tools.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace test_support
{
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
} // namespace test_support
