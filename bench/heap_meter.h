#pragma once
/// \file heap_meter.h
/// Bytes the program has allocated and not freed, and their peak: what bench_scaling reports
/// as a method's memory. Counts every malloc-family call of the process (the library's
/// vectors, PCL's and Eigen's clouds, OpenMP threads), unlike the kernel's peak RSS, which
/// also keeps pages the allocator holds after a free.
///
/// Only in a program that links heap_meter.cpp (it replaces malloc, free and their kin by ELF
/// symbol interposition, as glibc allows); available() is false elsewhere (other C libraries,
/// sanitizer builds, which replace malloc themselves).

#include <cstddef>

namespace pcl_semantic
{
namespace bench
{
namespace heap_meter
{
/// Whether the counts below are kept.
bool
available();
/// Bytes allocated and not yet freed (as malloc_usable_size counts them).
std::size_t
liveBytes();
/// The largest liveBytes() since the last resetPeak() (or the start).
std::size_t
peakBytes();
/// Starts a new peak at the current liveBytes().
void
resetPeak();
} // namespace heap_meter
} // namespace bench
} // namespace pcl_semantic
