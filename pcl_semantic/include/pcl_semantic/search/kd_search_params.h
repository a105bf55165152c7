#pragma once
/// \file kd_search_params.h
/// Per-call parameters of the kd-tree queries (as nanoflann's SearchParameters and small_gicp's
/// KnnSetting): a built tree is immutable, every query says how it wants to be answered.

#include <cstdint>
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

/// What the ICP's cached search (ApproximateKdTree::nearestHinted) remembers of one query point
/// between passes: the leaf of its last descent and a ball about
/// the point where its last bucket scan ran, inside which the query lies in the same leaf and
/// has the same closest point of the bucket, so that the scan need not run again. Start with a
/// default-constructed hint; a hint of another tree is a miss.
///
/// 28 bytes: the ICP keeps one per source point, so the closest point is kept as its slot in
/// the tree (its coordinates and index are read from there) rather than as a copy.
struct KdNearestHint
{
  float center[3] = {0.f, 0.f, 0.f}; ///< where the ball's scan ran
  float radius_sq = -1.f;            ///< squared radius of the ball; <= 0: no ball
  std::uint32_t slot = 0;            ///< the closest point of the bucket, as a slot of the tree
  int leaf = -1;                     ///< the leaf of the last descent, -1: none
  std::uint32_t tree = 0;            ///< the tree that made the hint (0: none)
};

} // namespace pcl_semantic
