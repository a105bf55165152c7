#pragma once
/// \file kd_search_params.h
/// Per-call parameters of the kd-tree queries (as nanoflann's SearchParameters and small_gicp's
/// KnnSetting): a built tree is immutable, every query says how it wants to be answered.

#include <limits>

namespace pcl_semantic
{
/// How a kd-tree answers nearest-neighbour queries.
enum class KdSearchMode
{
  /// Paper, section 3.2: descend to the leaf bucket the query lies in and return the closest
  /// point of that bucket; no ball-within-bounds tests, no backtracking.
  Approximate,
  /// Same tree with backtracking: the true nearest neighbours (equals brute force).
  Exact
};

/// Parameters of one query of ApproximateKdTree / KdTreeForest.  A plain value: pass a
/// different one per call (per ICP iteration, per thread) instead of reconfiguring a shared
/// tree.
struct KdSearchParams
{
  KdSearchMode mode = KdSearchMode::Approximate;
  /// Results farther than this (metres) are not returned; a point at exactly this distance is.
  /// Exact mode prunes the search with it.  +infinity: no limit.  0 finds only points
  /// coinciding with the query; negative or NaN finds nothing (no exception: queries run
  /// inside parallel loops).
  float max_distance = std::numeric_limits<float>::infinity();
};

} // namespace pcl_semantic
