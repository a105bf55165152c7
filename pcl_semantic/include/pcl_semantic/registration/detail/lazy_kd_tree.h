#pragma once
/// \file lazy_kd_tree.h
/// An ApproximateKdTree that builds on its first query through PCL's search interface: the
/// semantic ICP's pcl::Registration::tree_, for PCL's label-blind getFitnessScore.

#include <pcl_semantic/search/approximate_kd_tree.h>

#include <limits>
#include <memory>
#include <mutex>

namespace pcl_semantic
{
/// setInputCloud only records the cloud; the tree (exact search, no distance limit) is built
/// by the first nearestKSearch or radiusSearch, once, also when several threads query at the
/// same time (std::call_once). So pcl::Registration::getFitnessScore, which is not virtual
/// and searches `tree_`, gets true nearest neighbours of all target points, and a
/// registration that never asks pays nothing. Until then the other (non-virtual) queries of
/// ApproximateKdTree see an empty tree. setInputCloud must not race with queries.
///
/// Unlike ApproximateKdTree, nearestKSearch(point, k >= 1, ...) that finds nothing (a NaN
/// query, an empty cloud) still leaves one slot: index -1, squared distance +infinity.
/// pcl::Registration::getFitnessScore reads that slot without looking at the count, and skips
/// +infinity as beyond any range.
template <typename PointT>
class LazyKdTree : public ApproximateKdTree<PointT>
{
public:
  using Base = ApproximateKdTree<PointT>;
  using typename Base::IndicesConstPtr;
  using typename Base::PointCloudConstPtr;
  using Ptr = std::shared_ptr<LazyKdTree<PointT>>;
  using Base::nearestKSearch;
  using Base::radiusSearch;

  LazyKdTree() : Base(KdSearchMode::Exact), once_(new std::once_flag) {}

  void
  setInputCloud(const PointCloudConstPtr& cloud, const IndicesConstPtr& indices = IndicesConstPtr()) override
  {
    // Drop the old tree now, keep the new cloud for getInputCloud() and the build.
    Base::setInputCloud(PointCloudConstPtr(new typename Base::PointCloud));
    this->input_ = pending_cloud_ = cloud;
    this->indices_ = pending_indices_ = indices;
    once_.reset(new std::once_flag);
  }

  /// Builds the tree now if a cloud is pending (thread-safe).
  void
  build() const
  {
    std::call_once(*once_, [this] {
      if (pending_cloud_)
        const_cast<LazyKdTree*>(this)->Base::setInputCloud(pending_cloud_, pending_indices_);
    });
  }

  int
  nearestKSearch(const PointT& point, int k, pcl::Indices& k_indices, std::vector<float>& k_sqr_distances) const override
  {
    build();
    const int found = Base::nearestKSearch(point, k, k_indices, k_sqr_distances);
    if (k > 0 && found == 0) {
      k_indices.assign(1, -1);
      k_sqr_distances.assign(1, std::numeric_limits<float>::infinity());
    }
    return found;
  }

  int
  radiusSearch(const PointT& point, double radius, pcl::Indices& k_indices, std::vector<float>& k_sqr_distances,
               unsigned int max_nn = 0) const override
  {
    build();
    return Base::radiusSearch(point, radius, k_indices, k_sqr_distances, max_nn);
  }

private:
  PointCloudConstPtr pending_cloud_;
  IndicesConstPtr pending_indices_;
  std::unique_ptr<std::once_flag> once_;
};
} // namespace pcl_semantic
