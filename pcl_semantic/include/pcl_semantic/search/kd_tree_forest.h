#pragma once
/// \file kd_tree_forest.h
/// The paper's forest of kd-trees (section 3.2): one ApproximateKdTree per semantic label.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/common/point_types.h>

namespace pcl_semantic
{
/// What a query of a label without a tree (no target point has it, it is excluded, or it is
/// not a SemanticLabel value) searches.
enum class MissingLabelPolicy
{
  Skip,         ///< nothing: the query finds no partner
  FallBackToAll ///< one extra tree of all (non-excluded) points, built on first need
};

/// One ApproximateKdTree per label of a labelled cloud (PointT with a `label` field:
/// PointXYZSemantic, pcl::PointXYZL, pcl::PointXYZRGBL): "for every color, i.e., semantic
/// label, a separate search kd-tree is created" (paper, section 3.2).  A query with label L is
/// answered from the points of label L only; indices returned are into the original cloud.
///
/// Labels 0..4 (SemanticLabel) get a tree each, built in one pass over the cloud.  Points with
/// any other label value get no label tree (they are counted, see getNumInvalidLabelPoints, and
/// belong to the all-points tree); a query with such a label follows the MissingLabelPolicy.
/// Points of excluded labels (setExcludedLabels, e.g. artefact) are in no tree at all.
/// Non-finite points are skipped.
///
/// Configured by its build settings (bucket size, split rule, excluded labels, missing-label
/// policy; the first three apply to every tree and rebuild when changed), then immutable:
/// every query passes its own KdSearchParams (mode, max distance), so threads and ICP
/// iterations with different parameters share one forest.  All const queries are safe to call from several threads at
/// once, also while the all-points tree is built on first need.  The trees' own PCL-interface
/// defaults (ApproximateKdTree::setSearchMode) stay at approximate, no max distance.
template <typename PointT>
class KdTreeForest
{
public:
  using Tree = ApproximateKdTree<PointT>;
  using PointCloud = pcl::PointCloud<PointT>;
  using PointCloudConstPtr = typename PointCloud::ConstPtr;
  using Ptr = std::shared_ptr<KdTreeForest<PointT>>;
  using ConstPtr = std::shared_ptr<const KdTreeForest<PointT>>;

  KdTreeForest() = default;
  KdTreeForest(const KdTreeForest&) = delete;
  KdTreeForest&
  operator=(const KdTreeForest&) = delete;

  /// Builds one tree per label present in `cloud` (or in its `indices`).  Throws InputError for
  /// a null cloud or an index outside it.  The all-points tree is dropped and rebuilt on need.
  void
  setInputCloud(const PointCloudConstPtr& cloud,
                const pcl::IndicesConstPtr& indices = pcl::IndicesConstPtr());
  PointCloudConstPtr
  getInputCloud() const { return input_; }
  pcl::IndicesConstPtr
  getIndices() const { return indices_; }

  /// Rebuilds the trees if the value changes and a cloud is set.
  void
  setBucketSize(int bucket_size);
  int
  getBucketSize() const { return bucket_size_; }
  void
  setSplitRule(KdSplitRule rule);
  KdSplitRule
  getSplitRule() const { return split_rule_; }

  void
  setMissingLabelPolicy(MissingLabelPolicy policy) { policy_ = policy; }
  MissingLabelPolicy
  getMissingLabelPolicy() const { return policy_; }

  /// Labels whose points go into no tree (any values).  Rebuilds if they change and a cloud
  /// is set.
  void
  setExcludedLabels(const std::vector<std::uint32_t>& labels);
  const std::vector<std::uint32_t>&
  getExcludedLabels() const { return excluded_labels_; }
  bool
  isExcluded(std::uint32_t label) const;

  /// The tree of exactly this label, or nullptr (no point has it, excluded, or not 0..4).
  const Tree*
  getLabelTree(std::uint32_t label) const;
  bool
  hasLabelTree(std::uint32_t label) const { return getLabelTree(label) != nullptr; }
  /// The tree a query of this label searches: its label tree, else per the policy nullptr
  /// (Skip) or the all-points tree (FallBackToAll, built here on first need).  nullptr before
  /// setInputCloud.
  const Tree*
  getTree(std::uint32_t label) const;
  /// The tree of all non-excluded finite points, built on the first call after setInputCloud
  /// (thread-safe).  nullptr before setInputCloud.
  const Tree*
  getAllPointsTree() const;
  /// Builds the all-points tree now (e.g. before a parallel loop, to keep its cost out of it).
  void
  buildAllPointsTree() const { getAllPointsTree(); }

  /// Bytes the forest keeps (its trees, ApproximateKdTree::getMemoryBytes, and their index
  /// lists; the all-points tree once built), not counting the cloud.
  std::size_t
  getMemoryBytes() const;

  /// Points in the tree of a label (0 if none).
  std::size_t
  getNumPoints(std::uint32_t label) const;
  /// Finite, non-excluded points whose label is not a SemanticLabel value.
  std::size_t
  getNumInvalidLabelPoints() const { return num_invalid_label_points_; }

  // ---- queries: the label is the query's own unless given; params and results as in
  // ApproximateKdTree.  A label without a tree follows the MissingLabelPolicy.

  bool
  nearest(const PointT& query, const KdSearchParams& params, int& index, float& sq_dist) const
  {
    return nearest(query.label, query, params, index, sq_dist);
  }
  bool
  nearest(std::uint32_t label, const PointT& query, const KdSearchParams& params, int& index,
          float& sq_dist) const;

  /// ApproximateKdTree::nearestHinted on the label's tree (params.mode is ignored: always the
  /// approximate answer); the hint belongs to that tree (a query's label does not change
  /// between ICP iterations).  -1 and cache_hit = false when the label has no tree.
  int
  nearestHinted(const PointT& query, const KdSearchParams& params, KdNearestHint& hint, float& sq_dist,
                bool& cache_hit) const
  {
    return nearestHinted(query.label, query, params, hint, sq_dist, cache_hit);
  }
  int
  nearestHinted(std::uint32_t label, const PointT& query, const KdSearchParams& params, KdNearestHint& hint,
                float& sq_dist, bool& cache_hit) const;

  int
  nearestKSearch(const PointT& query, int k, const KdSearchParams& params,
                 pcl::Indices& k_indices, std::vector<float>& k_sqr_distances) const
  {
    return nearestKSearch(query.label, query, k, params, k_indices, k_sqr_distances);
  }
  int
  nearestKSearch(std::uint32_t label, const PointT& query, int k, const KdSearchParams& params,
                 pcl::Indices& k_indices, std::vector<float>& k_sqr_distances) const;

  int
  radiusSearch(const PointT& query, double radius, const KdSearchParams& params,
               pcl::Indices& k_indices, std::vector<float>& k_sqr_distances,
               unsigned int max_nn = 0) const
  {
    return radiusSearch(query.label, query, radius, params, k_indices, k_sqr_distances, max_nn);
  }
  int
  radiusSearch(std::uint32_t label, const PointT& query, double radius,
               const KdSearchParams& params, pcl::Indices& k_indices,
               std::vector<float>& k_sqr_distances, unsigned int max_nn = 0) const;

private:
  void
  rebuild();
  /// Calls visit(index, label) for every finite, non-excluded point of the input (label
  /// kNumLabels for a label that is no SemanticLabel value), in index order.
  template <typename Visit>
  void
  forEachPoint(const Visit& visit) const;
  void
  configure(typename Tree::Ptr& tree) const;

  PointCloudConstPtr input_;
  pcl::IndicesConstPtr indices_;
  int bucket_size_ = Tree::kDefaultBucketSize;
  KdSplitRule split_rule_ = Tree::kDefaultSplitRule;
  MissingLabelPolicy policy_ = MissingLabelPolicy::Skip;
  std::vector<std::uint32_t> excluded_labels_;

  std::array<typename Tree::Ptr, kNumLabels> label_trees_;
  std::array<bool, kNumLabels> label_present_{};
  std::size_t num_invalid_label_points_ = 0;

  mutable std::mutex all_tree_mutex_;
  mutable std::atomic<bool> all_tree_built_{false};
  mutable typename Tree::Ptr all_tree_;
};

} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/search/impl/kd_tree_forest.hpp>
#else
#include <pcl_semantic/common/detail/point_type_lists.h>
#define PCL_INSTANTIATE_ExternKdTreeForest(T) extern template class pcl_semantic::KdTreeForest<T>;
PCL_INSTANTIATE(ExternKdTreeForest, PCL_SEMANTIC_LABELLED_POINT_TYPES)
#endif
