#pragma once
/// \file run_both.h
/// Two independent jobs on two threads when there are two, with their exceptions kept.

#include <exception>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_semantic
{
/// Runs `first` and `second`, concurrently when `threads` (0 = OpenMP's default) allows two,
/// else one after the other. An exception of either is rethrown after both have finished
/// (the first's if both threw): an exception must not leave an OpenMP region.
template <typename First, typename Second>
void
runBoth(int threads, const First& first, const Second& second)
{
#ifdef _OPENMP
  const int team = threads > 0 ? threads : omp_get_max_threads();
  if (team >= 2) {
    std::exception_ptr errors[2];
#pragma omp parallel sections num_threads(2)
    {
#pragma omp section
      {
        try {
          first();
        }
        catch (...) {
          errors[0] = std::current_exception();
        }
      }
#pragma omp section
      {
        try {
          second();
        }
        catch (...) {
          errors[1] = std::current_exception();
        }
      }
    }
    for (const std::exception_ptr& error : errors)
      if (error)
        std::rethrow_exception(error);
    return;
  }
#endif
  (void)threads;
  first();
  second();
}
} // namespace pcl_semantic
