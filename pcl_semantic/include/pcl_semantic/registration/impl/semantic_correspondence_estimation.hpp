#pragma once

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/registration/semantic_correspondence_estimation.h>

#include <cmath>

namespace pcl_semantic
{
template <typename PointT, typename Scalar>
void
SemanticCorrespondenceEstimation<PointT, Scalar>::prepareForest(
    KdTreeForest<PointT>& forest, const typename pcl::PointCloud<PointT>::ConstPtr& cloud,
    std::shared_ptr<const pcl::PointCloud<PointT>>& built_for, double max_distance)
{
  if (built_for != cloud) { // a new cloud (ICP sets the same target every iteration)
    forest.setMissingLabelPolicy(policy_);
    std::vector<std::uint32_t> excluded;
    if (!match_artefacts_)
      excluded.push_back(static_cast<std::uint32_t>(SemanticLabel::Artefact));
    forest.setExcludedLabels(excluded);
    forest.setInputCloud(cloud);
    built_for = cloud;
  }
  forest.setSearchMode(mode_);
  forest.setMaxDistance(max_distance < 1e30 ? static_cast<float>(max_distance)
                                            : std::numeric_limits<float>::infinity());
}

template <typename PointT, typename Scalar>
void
SemanticCorrespondenceEstimation<PointT, Scalar>::pair(const pcl::PointCloud<PointT>& queries,
                                                       const pcl::Indices& indices,
                                                       const KdTreeForest<PointT>& forest,
                                                       const pcl::PointCloud<PointT>* labels,
                                                       std::vector<int>& match,
                                                       std::vector<float>& sq_dist) const
{
  const int n = static_cast<int>(indices.size());
  match.assign(n, -1);
  sq_dist.assign(n, 0.f);
  // Resolve the lazily built fall-back tree before the parallel loop.
  for (std::uint32_t label = 0; label < kNumLabels; ++label)
    forest.getTree(label);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < n; ++i) {
    const PointT& q = queries[indices[i]];
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z))
      continue;
    const std::uint32_t label = labels ? (*labels)[indices[i]].label : q.label;
    if (!match_artefacts_ && label == static_cast<std::uint32_t>(SemanticLabel::Artefact))
      continue;
    int index;
    float d;
    if (forest.nearest(label, q, index, d)) {
      match[i] = index;
      sq_dist[i] = d;
    }
  }
}

template <typename PointT, typename Scalar>
void
SemanticCorrespondenceEstimation<PointT, Scalar>::pairWithTarget(double max_distance, std::vector<int>& match,
                                                                 std::vector<float>& sq_dist)
{
  if (!this->input_ || !this->target_)
    throw InputError("SemanticCorrespondenceEstimation: source and target must be set");
  // PCLBase::initCompute fills indices_; the base class's initCompute would build FLANN.
  if (!pcl::PCLBase<PointT>::initCompute())
    throw InputError("SemanticCorrespondenceEstimation: the source cloud is empty");
  prepareForest(target_forest_, this->target_, built_for_, max_distance);
  pair(*this->input_, *this->indices_, target_forest_, sourceLabels(), match, sq_dist);
}

template <typename PointT, typename Scalar>
void
SemanticCorrespondenceEstimation<PointT, Scalar>::determineCorrespondences(
    pcl::Correspondences& correspondences, double max_distance)
{
  std::vector<int> match;
  std::vector<float> sq_dist;
  pairWithTarget(max_distance, match, sq_dist);
  correspondences.clear();
  for (std::size_t i = 0; i < match.size(); ++i)
    if (match[i] >= 0)
      correspondences.emplace_back((*this->indices_)[i], match[i], sq_dist[i]);
  this->deinitCompute();
}

template <typename PointT, typename Scalar>
void
SemanticCorrespondenceEstimation<PointT, Scalar>::determineReciprocalCorrespondences(
    pcl::Correspondences& correspondences, double max_distance)
{
  std::vector<int> match, back;
  std::vector<float> sq_dist, back_dist;
  pairWithTarget(max_distance, match, sq_dist);
  prepareForest(source_forest_, this->input_, source_built_for_, max_distance);
  pcl::Indices matched;
  for (int m : match)
    if (m >= 0)
      matched.push_back(m);
  pair(*this->target_, matched, source_forest_, nullptr, back, back_dist);
  correspondences.clear();
  std::size_t k = 0;
  for (std::size_t i = 0; i < match.size(); ++i) {
    if (match[i] < 0)
      continue;
    if (back[k++] == (*this->indices_)[i]) // mutual nearest neighbours
      correspondences.emplace_back((*this->indices_)[i], match[i], sq_dist[i]);
  }
  this->deinitCompute();
}
} // namespace pcl_semantic
