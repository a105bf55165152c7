#pragma once
/// \file run_both.h
/// Two independent jobs on two threads when there are two, with their exceptions kept.

#include <pcl_semantic/common/detail/thread_budget.h>

#include <exception>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_semantic
{
/// Runs `first` and `second`, concurrently when `threads` (0 = the default, threadsToUse) allows two,
/// else one after the other. Both always run: an exception of either is rethrown after both
/// have finished (the first's if both threw), since an exception must not leave an OpenMP
/// region.
template <typename First, typename Second>
void
runBoth(int threads, const First& first, const Second& second)
{
  std::exception_ptr errors[2];
  auto guarded = [&errors](const auto& job, int k) {
    try {
      job();
    }
    catch (...) {
      errors[k] = std::current_exception();
    }
  };
#ifdef _OPENMP
  const int team = threadsToUse(threads);
  if (team >= 2) {
#pragma omp parallel sections num_threads(2)
    {
#pragma omp section
      guarded(first, 0);
#pragma omp section
      guarded(second, 1);
    }
  }
  else
#endif
  {
    (void)threads;
    guarded(first, 0);
    guarded(second, 1);
  }
  for (const std::exception_ptr& error : errors)
    if (error)
      std::rethrow_exception(error);
}
} // namespace pcl_semantic
