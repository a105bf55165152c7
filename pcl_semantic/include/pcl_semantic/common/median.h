#pragma once
/// \file median.h
/// The one median of pcl_semantic (readers, mapper, benchmarks).

#include <algorithm>
#include <cstddef>
#include <vector>

namespace pcl_semantic
{
/// Median of `values` (taken by value: reordered in the copy): the middle value, or the mean of
/// the two middle values for an even count. Empty input gives 0.
inline double
median(std::vector<double> values)
{
  if (values.empty())
    return 0.0;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1)
    return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + mid); // nth_element put the lower half first
  return 0.5 * (lower + upper);
}
} // namespace pcl_semantic
