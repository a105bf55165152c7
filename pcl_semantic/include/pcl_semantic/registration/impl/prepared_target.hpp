#pragma once

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/detail/run_both.h>
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/common/detail/takes_part.h>
#include <pcl_semantic/registration/prepared_target.h>
#include <pcl_semantic/registration/detail/same_label_pairing.h>

#include <tuple>

namespace pcl_semantic
{
namespace prepared_target_detail
{
inline bool
sameNormalOptions(const LabelAwareNormalsOptions& a, const LabelAwareNormalsOptions& b)
{
  return std::tie(a.voxel_size, a.levels, a.min_points, a.min_planarity, a.line_ratio, a.max_horizontal_tilt,
                  a.horizontal_fallback_weight) == std::tie(b.voxel_size, b.levels, b.min_points, b.min_planarity,
                                                            b.line_ratio, b.max_horizontal_tilt,
                                                            b.horizontal_fallback_weight);
}
} // namespace prepared_target_detail

template <typename PointT>
PreparedTarget<PointT>::PreparedTarget(const CloudConstPtr& cloud, const IcpSettings& settings)
    : cloud_(cloud), built_for_(settings)
{
  static_assert(Tree::kDefaultBucketSize == IcpSettings::kDefaultBucketSize, "IcpSettings' bucket size is the tree's");
  const Stopwatch start;
  if (!cloud_ || cloud_->empty())
    throw InputError("PreparedTarget: the target cloud is empty");
  settings.validate();
  pcl::IndicesPtr usable(new pcl::Indices);
  usable->reserve(cloud_->size());
  for (std::size_t i = 0; i < cloud_->size(); ++i)
    if (takesPart((*cloud_)[i], (*cloud_)[i].label, settings.match_artefacts))
      usable->push_back(static_cast<pcl::index_t>(i));
  if (usable->empty())
    throw InputError("SemanticIterativeClosestPoint: the target has no finite, matchable points");
  points_ = usable->size();
  // Only the trees the settings search: the forest, or one tree of all points. The surfaces
  // need no tree: both are built at once when there are two threads.
  auto build_search = [&] {
    if (settings.semantic) {
      forest_.setBucketSize(settings.bucket_size);
      forest_.setMissingLabelPolicy(settings.missing_label_policy);
      forest_.setExcludedLabels(excludedLabels(settings.match_artefacts));
      forest_.setInputCloud(cloud_);
    }
    else {
      tree_.reset(new Tree());
      tree_->setBucketSize(settings.bucket_size);
      tree_->setInputCloud(cloud_, usable);
    }
  };
  auto build_normals = [&] {
    if (settings.metric == ErrorMetric::PointToPlane)
      normals_ = LabelAwareNormals<PointT>(settings.normals).compute(*cloud_);
  };
  runBoth(settings.threads, build_search, build_normals);
  build_ms_ = start.elapsedMs();
}

template <typename PointT>
bool
PreparedTarget<PointT>::fits(const IcpSettings& settings) const
{
  const IcpSettings& b = built_for_;
  const bool normals = settings.metric == ErrorMetric::PointToPlane;
  return settings.semantic == b.semantic && settings.bucket_size == b.bucket_size &&
         (!settings.semantic || settings.missing_label_policy == b.missing_label_policy) &&
         settings.match_artefacts == b.match_artefacts && normals == (b.metric == ErrorMetric::PointToPlane) &&
         (!normals || prepared_target_detail::sameNormalOptions(settings.normals, b.normals));
}

template <typename PointT>
std::size_t
PreparedTarget<PointT>::memoryBytes() const
{
  std::size_t bytes = normals_.capacity() * sizeof(SurfaceNormal);
  if (tree_) {
    const pcl::IndicesConstPtr& indices = tree_->getIndices();
    bytes += tree_->getMemoryBytes() + (indices ? indices->capacity() * sizeof(pcl::index_t) : 0);
  }
  else
    bytes += forest_.getMemoryBytes();
  return bytes;
}

template <typename PointT>
LabelPairs
PreparedTarget<PointT>::pair(const Cloud& source, const Eigen::Matrix4f& pose, const PairingQuery& query) const
{
  return tree_ ? pairClosest(*tree_, source, pose, query) : pairSameLabel(forest_, source, pose, query);
}

template <typename PointT>
pcl::Indices
PreparedTarget<PointT>::pairable(const Cloud& source, const PairingQuery& query) const
{
  return tree_ ? SameLabelPairing<PointT>::pairable(*tree_, source, query)
               : SameLabelPairing<PointT>::pairable(forest_, source, query);
}
} // namespace pcl_semantic
