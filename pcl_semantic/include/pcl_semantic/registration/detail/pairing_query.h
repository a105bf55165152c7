#pragma once
/// \file pairing_query.h
/// How pairSameLabel searches: the d_max, the search mode, the points, the threads.

#include <pcl_semantic/search/kd_search_params.h>

#include <pcl/types.h>

#include <limits>
#include <vector>

namespace pcl_semantic
{
/// One pairing pass. A plain value: the trees it searches stay const.
struct PairingQuery
{
  /// d_max (m): a partner farther away is no partner (a pair at exactly d_max is kept). The
  /// search itself is bounded by it too: unbounded searches slow down on small overlap.
  double max_distance = std::numeric_limits<double>::infinity();
  /// Exact: the true nearest point of the label; Approximate: the paper's (the closest point
  /// of the query's leaf bucket).
  KdSearchMode mode = KdSearchMode::Approximate;
  /// Approximate search through a cache (KdNearestHint: the leaf of the last descent and the
  /// ball in which the last answer still holds; the same pairs as without): one entry per
  /// query point (per entry of `indices`), kept by the caller between passes; sized and reset
  /// on first use. nullptr: no cache.
  std::vector<KdNearestHint>* nearest_hints = nullptr;
  /// The source points to pair (nullptr: all of them).
  const pcl::Indices* indices = nullptr;
  /// Pair points labelled artefact (robot, scanner mount) too.
  bool match_artefacts = false;
  /// OpenMP threads, 0 = the default (threadsToUse: OpenMP's, less the cores other processes
  /// keep busy). The result does not depend on it.
  int threads = 0;

  /// The per-call search parameters of the trees.
  KdSearchParams
  searchParams() const
  {
    KdSearchParams params;
    params.mode = mode;
    params.max_distance = max_distance < std::numeric_limits<float>::max()
                              ? static_cast<float>(max_distance)
                              : std::numeric_limits<float>::infinity();
    return params;
  }
  /// Squared d_max as the pairs are filtered with (a float, as the pairs' distances).
  float
  maxSquaredDistance() const { return static_cast<float>(max_distance * max_distance); }
};
} // namespace pcl_semantic
