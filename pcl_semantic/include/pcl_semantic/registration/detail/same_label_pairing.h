#pragma once
/// \file same_label_pairing.h
/// pairSameLabel: the one place where pcl_semantic pairs points (the semantic ICP, the
/// SemanticCorrespondenceEstimation for PCL's registrations and the mapper's global relaxation).

#include <pcl_semantic/registration/detail/label_pairs.h>
#include <pcl_semantic/registration/detail/pairing_query.h>
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/search/kd_tree_forest.h>

#include <pcl/point_cloud.h>

#include <Eigen/Core>

namespace pcl_semantic
{
/// Pairing of a source cloud, moved by a pose, with the target points in a forest (same label)
/// or in one tree (any label, the paper's single-tree rows).
///
/// A source point takes part when it is finite, is not an artefact (unless
/// query.match_artefacts; takesPart) and its label has a tree (the forest's MissingLabelPolicy
/// decides for labels without one). Each such point, moved by `pose`, is paired with its
/// nearest target point within query.max_distance (exact or approximate per query.mode,
/// through the cache when query.nearest_hints is given). Runs in parallel over the points
/// (OpenMP): each thread pairs one contiguous range (at least 1024 points per thread, else
/// fewer threads) and writes its pairs straight into that range of the result, whose gaps are
/// closed afterwards in order, so the result is the same whatever the thread count and no
/// buffer is kept beside it. The target structures are only read: passes may run concurrently.
template <typename PointT>
class SameLabelPairing
{
public:
  using Cloud = pcl::PointCloud<PointT>;
  using Tree = ApproximateKdTree<PointT>;
  using Forest = KdTreeForest<PointT>;

  /// `labels`: take each source point's label from this cloud (same size and order) instead
  /// of from the source (PCL's ICP drops the labels of its moved copy), nullptr for none.
  static LabelPairs
  pairSameLabel(const Forest& forest, const Cloud& source, const Eigen::Matrix4f& pose,
                const PairingQuery& query, const Cloud* labels = nullptr);
  /// Label-blind: the nearest target point of any label in `tree`.
  static LabelPairs
  pairClosest(const Tree& tree, const Cloud& source, const Eigen::Matrix4f& pose, const PairingQuery& query);

  /// The source points a pass would try to pair (query.indices, or all points, minus the
  /// points that take no part), e.g. to pass them as query.indices to every later pass.
  static pcl::Indices
  pairable(const Forest& forest, const Cloud& source, const PairingQuery& query, const Cloud* labels = nullptr);
  static pcl::Indices
  pairable(const Tree& tree, const Cloud& source, const PairingQuery& query);

private:
  /// The pass itself; tree_for(label) is the tree a point of that label searches (or nullptr).
  template <typename TreeFor>
  static LabelPairs
  pair(const TreeFor& tree_for, const Cloud& source, const Eigen::Matrix4f& pose, const PairingQuery& query,
       const Cloud* labels);
  template <typename TreeFor>
  static pcl::Indices
  select(const TreeFor& tree_for, const Cloud& source, const PairingQuery& query, const Cloud* labels);
};

/// SameLabelPairing<PointT>::pairSameLabel.
template <typename PointT>
inline LabelPairs
pairSameLabel(const KdTreeForest<PointT>& forest, const pcl::PointCloud<PointT>& source,
              const Eigen::Matrix4f& pose, const PairingQuery& query,
              const pcl::PointCloud<PointT>* labels = nullptr)
{
  return SameLabelPairing<PointT>::pairSameLabel(forest, source, pose, query, labels);
}

/// SameLabelPairing<PointT>::pairClosest.
template <typename PointT>
inline LabelPairs
pairClosest(const ApproximateKdTree<PointT>& tree, const pcl::PointCloud<PointT>& source,
            const Eigen::Matrix4f& pose, const PairingQuery& query)
{
  return SameLabelPairing<PointT>::pairClosest(tree, source, pose, query);
}
} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/registration/impl/same_label_pairing.hpp>
#else
#include <pcl_semantic/common/detail/point_type_lists.h>
#define PCL_INSTANTIATE_ExternSameLabelPairing(T) extern template class pcl_semantic::SameLabelPairing<T>;
PCL_INSTANTIATE(ExternSameLabelPairing, PCL_SEMANTIC_LABELLED_POINT_TYPES)
#endif
