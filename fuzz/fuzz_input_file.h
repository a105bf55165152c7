#pragma once
/// \file fuzz_input_file.h
/// The readers under test take file paths, so each fuzz input is written to one temporary file
/// (created once per fuzzing process, removed at exit) and the reader is given its path.
/// Expected outcomes of bad input are pcl_semantic::InputError and IoError; any other
/// exception is a bug, reported as a crash with the exception's message.

#include <pcl_semantic/common/errors.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <unistd.h>

namespace pcl_semantic_fuzz
{
class FuzzInputFile
{
public:
  explicit FuzzInputFile(const char* suffix)
  {
    const char* tmp = std::getenv("TMPDIR");
    path_ = std::string(tmp && *tmp ? tmp : "/tmp") + "/pcl_semantic_fuzz_XXXXXX" + suffix;
    const int fd = ::mkstemps(path_.data(), static_cast<int>(std::string(suffix).size()));
    if (fd < 0) {
      std::perror("pcl_semantic fuzz: mkstemps");
      std::abort();
    }
    ::close(fd);
  }
  ~FuzzInputFile() { std::remove(path_.c_str()); }

  /// Replaces the file's contents with the fuzz input; returns its path.
  const std::string&
  write(const std::uint8_t* data, std::size_t size)
  {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    if (!f || (size > 0 && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0) {
      std::perror("pcl_semantic fuzz: writing the input file");
      std::abort();
    }
    return path_;
  }

private:
  std::string path_;
};

/// Runs read(); InputError / IoError are the documented answers to bad input. Anything else
/// escaping the reader aborts, so libFuzzer saves the input as a crash.
template <typename Read>
void
expectOnlyDocumentedErrors(const char* reader, Read&& read)
{
  try {
    read();
  }
  catch (const pcl_semantic::InputError&) {
  }
  catch (const pcl_semantic::IoError&) {
  }
  catch (const std::exception& e) {
    std::fprintf(stderr, "%s threw an undocumented exception: %s\n", reader, e.what());
    std::abort();
  }
  catch (...) {
    std::fprintf(stderr, "%s threw a non-std exception\n", reader);
    std::abort();
  }
}
} // namespace pcl_semantic_fuzz
