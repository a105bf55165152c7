#pragma once
/// \file icp_search_mode.h
/// How the semantic ICP searches partners.

namespace pcl_semantic
{
/// Approximate: the paper's approximate kd-tree answers (the closest point of the query's leaf
/// bucket), through a cache per source point (KdNearestHint): a point that stays inside its
/// last leaf's cell needs no descent, and one that stays inside the ball in which its last
/// answer holds needs no scan, so the pairs are the paper's plain descent's at ~40 % less
/// search time. Exact: the same trees with backtracking (the true nearest point of the
/// label), kept as the benches' comparison.
enum class IcpSearchMode
{
  Approximate,
  Exact
};
} // namespace pcl_semantic
