#pragma once
/// \file natural_order.h
/// The order in which a person numbers files: "scan2" before "scan10". Header-only, so the
/// tests can check it without linking the tools.

#include <cstddef>
#include <string>

namespace pcl_semantic
{
/// Strict weak order on names that compares runs of digits as numbers ("scan2" < "scan10",
/// "scan02" == "scan2" as numbers) and everything else byte by byte. Ties between different
/// spellings of one number fall back to the plain byte order ("scan02" < "scan2"), so any two
/// different names are ordered.
inline bool
naturalLess(const std::string& a, const std::string& b)
{
  const auto digit = [](char c) { return c >= '0' && c <= '9'; };
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (!digit(a[i]) || !digit(b[j])) {
      if (a[i] != b[j])
        return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i, ++j;
      continue;
    }
    // Two digit runs: without leading zeros, the longer is the larger number; of equal length,
    // the first differing digit decides.
    std::size_t end_a = i, end_b = j;
    while (end_a < a.size() && digit(a[end_a]))
      ++end_a;
    while (end_b < b.size() && digit(b[end_b]))
      ++end_b;
    while (i + 1 < end_a && a[i] == '0')
      ++i;
    while (j + 1 < end_b && b[j] == '0')
      ++j;
    if (end_a - i != end_b - j)
      return end_a - i < end_b - j;
    const int order = a.compare(i, end_a - i, b, j, end_b - j);
    if (order != 0)
      return order < 0;
    i = end_a, j = end_b;
  }
  if (i < a.size() || j < b.size()) // one is a prefix of the other, numbers read as numbers
    return j < b.size();
  return a < b; // equal as numbers, e.g. "scan02" and "scan2"
}
} // namespace pcl_semantic
