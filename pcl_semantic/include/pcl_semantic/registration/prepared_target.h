#pragma once
/// \file prepared_target.h
/// What the semantic ICP searches in a target cloud, built once: the forest of trees (or one
/// tree), the surfaces of the point-to-plane metric, the points that take part.

#include <pcl_semantic/registration/icp_settings.h>
#include <pcl_semantic/registration/label_aware_normals.h>
#include <pcl_semantic/registration/detail/label_pairs.h>
#include <pcl_semantic/registration/detail/pairing_query.h>
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/search/kd_tree_forest.h>

#include <pcl/point_cloud.h>

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace pcl_semantic
{
/// A target cloud prepared for registration under the target part of IcpSettings (semantic,
/// bucket_size, missing_label_policy, match_artefacts, normals; the metric says whether the
/// surfaces are needed). Immutable after construction: any number of registrations, also
/// concurrent ones, may search it (alignToTarget), so a target registered against more than
/// once (a retry, a loop) is built once.
///
/// The points that take part are the finite ones that are not artefacts unless
/// match_artefacts (takesPart). The forest holds them by label (KdTreeForest, artefacts
/// excluded); with semantic false one ApproximateKdTree holds them all. The surfaces
/// (LabelAwareNormals) are computed beside the trees when there are two threads.
template <typename PointT>
class PreparedTarget
{
public:
  using Cloud = pcl::PointCloud<PointT>;
  using CloudConstPtr = typename Cloud::ConstPtr;
  using Tree = ApproximateKdTree<PointT>;
  using Forest = KdTreeForest<PointT>;
  using ConstPtr = std::shared_ptr<const PreparedTarget<PointT>>;

  /// Throws InputError for a null or empty cloud, one without points that take part, or
  /// invalid settings.
  PreparedTarget(const CloudConstPtr& cloud, const IcpSettings& settings);
  PreparedTarget(const PreparedTarget&) = delete;
  PreparedTarget& operator=(const PreparedTarget&) = delete;

  const Cloud& cloud() const { return *cloud_; }
  const CloudConstPtr& cloudPtr() const { return cloud_; }
  /// Whether it was prepared as `settings` ask: the same target settings, and surfaces exactly
  /// when the metric is point to plane.
  bool fits(const IcpSettings& settings) const;
  /// Target points that take part.
  std::size_t points() const { return points_; }
  /// The surface of each target point (point to plane; empty for point to point).
  const std::vector<SurfaceNormal>& normals() const { return normals_; }
  /// How long the preparation took (ms).
  double buildMs() const { return build_ms_; }
  /// Bytes kept: the trees with their index lists, and the surfaces (not the cloud).
  std::size_t memoryBytes() const;

  /// Pairs `source` moved by `pose`: each point with the nearest target point of its label
  /// (pairSameLabel), or of any label with semantic false (pairClosest).
  LabelPairs pair(const Cloud& source, const Eigen::Matrix4f& pose, const PairingQuery& query) const;
  /// The source points a pass would try to pair (SameLabelPairing::pairable).
  pcl::Indices pairable(const Cloud& source, const PairingQuery& query) const;

private:
  CloudConstPtr cloud_;
  IcpSettings built_for_; ///< the settings it was prepared with (fits)
  std::size_t points_ = 0;
  Forest forest_;             ///< semantic
  std::shared_ptr<Tree> tree_; ///< not semantic: one tree of all points
  std::vector<SurfaceNormal> normals_;
  double build_ms_ = 0.0;
};
} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/registration/impl/prepared_target.hpp>
#else
#include <pcl_semantic/common/detail/point_type_lists.h>
#define PCL_INSTANTIATE_ExternPreparedTarget(T) extern template class pcl_semantic::PreparedTarget<T>;
PCL_INSTANTIATE(ExternPreparedTarget, PCL_SEMANTIC_LABELLED_POINT_TYPES)
#endif
