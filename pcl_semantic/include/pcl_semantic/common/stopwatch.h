#pragma once
/// \file stopwatch.h
/// The one timer of pcl_semantic: wall time in milliseconds on the steady clock.

#include <chrono>

namespace pcl_semantic
{
/// Starts at construction; elapsedMs() reads it without stopping it, restart() sets it to now.
class Stopwatch
{
public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}

  double
  elapsedMs() const
  {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }

  void
  restart() { start_ = std::chrono::steady_clock::now(); }

private:
  std::chrono::steady_clock::time_point start_;
};
} // namespace pcl_semantic
