#pragma once
/// \file label_pairs.h
/// What one pairing pass found.

#include <pcl_semantic/common/point_types.h>

#include <pcl/correspondence.h>
#include <pcl/point_cloud.h>

#include <array>
#include <cstddef>

namespace pcl_semantic
{
/// Pairs as PCL has them (index_query = source index, index_match = target index, distance =
/// SQUARED distance), in source order, with counts by the source point's label.
struct LabelPairs
{
  pcl::Correspondences pairs;
  std::array<std::size_t, kNumLabels> per_label{}; ///< labels outside SemanticLabel are not counted
  std::size_t cache_queries = 0;                   ///< queries answered through a leaf hint
  std::size_t cache_hits = 0;                      ///< of which needed no descent

  /// Recounts per_label from `pairs` (after pairs were dropped, e.g. by a rejector).
  template <typename PointT>
  void
  countLabels(const pcl::PointCloud<PointT>& source)
  {
    per_label.fill(0);
    for (const auto& c : pairs)
      if (source[c.index_query].label < kNumLabels)
        ++per_label[source[c.index_query].label];
  }
};
} // namespace pcl_semantic
