#pragma once
/// \file block_sums.h
/// The fixed-block reduction of the estimators (ArunTransformationEstimation,
/// PointToPlaneEstimation): sums whose value does not depend on the thread count.

#include <pcl_semantic/common/detail/thread_budget.h>

#include <algorithm>
#include <cstddef>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_semantic
{
/// Items per block of blockSums.
constexpr std::size_t kSumBlock = 1024;

/// Σ over items [0, n) of add(sums, i), summed in fixed blocks of kSumBlock items (the blocks
/// in parallel over `threads` OpenMP threads, 0 = the default (threadsToUse: OpenMP's, less
/// the cores other processes keep busy), 1 = no parallel region),
/// then the blocks in order with Sums::add: the same bits for any thread count. `Sums()` is
/// the zero.
template <typename Sums, typename AddItem>
Sums
blockSums(std::size_t n, int threads, const AddItem& add)
{
  const std::size_t blocks = (n + kSumBlock - 1) / kSumBlock;
  if (blocks <= 1) {
    Sums sums;
    for (std::size_t i = 0; i < n; ++i)
      add(sums, i);
    return sums;
  }
  std::vector<Sums> partial(blocks);
  auto block = [&](std::size_t b) {
    Sums& sums = partial[b];
    const std::size_t end = std::min(n, (b + 1) * kSumBlock);
    for (std::size_t i = b * kSumBlock; i < end; ++i)
      add(sums, i);
  };
#ifdef _OPENMP
  const int team = threadsToUse(threads);
  if (team > 1) {
#pragma omp parallel for schedule(static) num_threads(team)
    for (std::ptrdiff_t b = 0; b < static_cast<std::ptrdiff_t>(blocks); ++b)
      block(static_cast<std::size_t>(b));
  }
  else
#endif
  {
    (void)threads;
    for (std::size_t b = 0; b < blocks; ++b)
      block(b);
  }
  Sums total = partial[0];
  for (std::size_t b = 1; b < blocks; ++b)
    total.add(partial[b]);
  return total;
}
} // namespace pcl_semantic
