#pragma once

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/detail/takes_part.h>
#include <pcl_semantic/registration/detail/same_label_pairing.h>
#include <pcl_semantic/registration/semantic_correspondence_estimation.h>

#include <algorithm>
#include <vector>

namespace pcl_semantic
{
template <typename PointT, typename Scalar>
void
SemanticCorrespondenceEstimation<PointT, Scalar>::prepareForest(KdTreeForest<PointT>& forest,
                                                                const typename Cloud::ConstPtr& cloud,
                                                                const pcl::IndicesConstPtr& indices,
                                                                bool cloud_updated,
                                                                std::shared_ptr<const Cloud>& built_for)
{
  // PCL's ICP sets the same source cloud, moved in place, every iteration: its dirty flag,
  // not the pointer, says whether the forest is stale.
  if (built_for == cloud && !cloud_updated)
    return;
  forest.setMissingLabelPolicy(policy_);
  forest.setExcludedLabels(excludedLabels(match_artefacts_));
  forest.setInputCloud(cloud, indices);
  built_for = cloud;
}

template <typename PointT, typename Scalar>
PairingQuery
SemanticCorrespondenceEstimation<PointT, Scalar>::query(double max_distance, const pcl::Indices* indices) const
{
  PairingQuery query;
  query.mode = mode_;
  query.max_distance = max_distance;
  query.indices = indices;
  query.match_artefacts = match_artefacts_;
  return query;
}

template <typename PointT, typename Scalar>
pcl::Correspondences
SemanticCorrespondenceEstimation<PointT, Scalar>::pairWithTarget(double max_distance)
{
  if (!this->input_ || !this->target_)
    throw InputError("SemanticCorrespondenceEstimation: source and target must be set");
  // PCLBase::initCompute fills indices_; the base class's initCompute would build FLANN.
  if (!pcl::PCLBase<PointT>::initCompute())
    throw InputError("SemanticCorrespondenceEstimation: the source cloud is empty");
  prepareForest(target_forest_, this->target_, pcl::IndicesConstPtr(), this->target_cloud_updated_, built_for_);
  this->target_cloud_updated_ = false;
  return pairSameLabel(target_forest_, *this->input_, Eigen::Matrix4f::Identity(),
                       query(max_distance, this->indices_.get()), sourceLabels())
      .pairs;
}

template <typename PointT, typename Scalar>
void
SemanticCorrespondenceEstimation<PointT, Scalar>::determineCorrespondences(pcl::Correspondences& correspondences,
                                                                           double max_distance)
{
  correspondences = pairWithTarget(max_distance);
  this->deinitCompute();
}

template <typename PointT, typename Scalar>
void
SemanticCorrespondenceEstimation<PointT, Scalar>::determineReciprocalCorrespondences(
    pcl::Correspondences& correspondences, double max_distance)
{
  const pcl::Correspondences forward = pairWithTarget(max_distance);
  // The source forest needs the labels too: copy them in when they come from elsewhere.
  typename Cloud::ConstPtr source = this->input_;
  if (const Cloud* labels = sourceLabels()) {
    typename Cloud::Ptr labelled(new Cloud(*this->input_));
    for (std::size_t i = 0; i < labelled->size(); ++i)
      (*labelled)[i].label = (*labels)[i].label;
    source = labelled;
  }
  prepareForest(source_forest_, source, this->indices_, this->source_cloud_updated_ || source != this->input_,
                source_built_for_);
  this->source_cloud_updated_ = false;

  // Each matched target point's own partner in the source (a target point matched twice
  // is searched once).
  pcl::Indices matched;
  matched.reserve(forward.size());
  for (const auto& c : forward)
    matched.push_back(c.index_match);
  std::sort(matched.begin(), matched.end());
  matched.erase(std::unique(matched.begin(), matched.end()), matched.end());
  const LabelPairs back = pairSameLabel(source_forest_, *this->target_, Eigen::Matrix4f::Identity(),
                                        query(max_distance, &matched));
  std::vector<pcl::index_t> partner(this->target_->size(), -1);
  for (const auto& c : back.pairs)
    partner[c.index_query] = c.index_match;

  correspondences.clear();
  for (const auto& c : forward)
    if (partner[c.index_match] == c.index_query) // mutual nearest neighbours
      correspondences.push_back(c);
  this->deinitCompute();
}
} // namespace pcl_semantic
