#pragma once
/// \file semantic_correspondence_estimation.h
/// The semantic ICP's pairing as a pcl::registration::CorrespondenceEstimationBase, so a
/// user's own pcl::IterativeClosestPoint (or any PCL registration) pairs points by label.

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/registration/detail/pairing_query.h>
#include <pcl_semantic/search/kd_tree_forest.h>

#include <pcl/registration/correspondence_estimation.h>

#include <memory>

namespace pcl_semantic
{
/// Each source point is paired with the closest target point of the same label, searched in
/// a KdTreeForest built from the target (rebuilt when the target is set again); artefact
/// points are never paired unless setMatchArtefacts(true). Use it with
///   icp.setCorrespondenceEstimation(SemanticCorrespondenceEstimation<PointT>::Ptr(new ...));
/// PCL's own FLANN tree of the target is not used by this class (give the registration an
/// ApproximateKdTree via setSearchMethodTarget to avoid building it at all).
/// Pairing is pairSameLabel's: in parallel (OpenMP) and deterministic.
///
/// With pcl::IterativeClosestPoint and a non-identity guess, call setLabelSource(source):
/// PCL 1.13's ICP copies only x, y, z into its moved copy of the source when a guess is given
/// (IterativeClosestPoint::transformCloud), so every label there reads 0; the labels are then
/// taken by index from the cloud given here.
template <typename PointT, typename Scalar = float>
class SemanticCorrespondenceEstimation
  : public pcl::registration::CorrespondenceEstimationBase<PointT, PointT, Scalar>
{
public:
  using Base = pcl::registration::CorrespondenceEstimationBase<PointT, PointT, Scalar>;
  using Cloud = pcl::PointCloud<PointT>;
  using Ptr = std::shared_ptr<SemanticCorrespondenceEstimation<PointT, Scalar>>;
  using ConstPtr = std::shared_ptr<const SemanticCorrespondenceEstimation<PointT, Scalar>>;

  SemanticCorrespondenceEstimation() { this->corr_name_ = "SemanticCorrespondenceEstimation"; }

  void setSearchMode(KdSearchMode mode) { mode_ = mode; }
  KdSearchMode getSearchMode() const { return mode_; }
  void setMatchArtefacts(bool match) { match_artefacts_ = match; forgetForests(); }
  void setMissingLabelPolicy(MissingLabelPolicy policy) { policy_ = policy; forgetForests(); }
  /// Take source labels by index from this cloud (same size and order as the source) instead
  /// of from the source itself; nullptr to undo. See the class comment for why.
  void setLabelSource(const typename Cloud::ConstPtr& labels) { label_source_ = labels; forgetForests(); }

  /// Pairs within max_distance (the search itself is bounded by it). Throws InputError
  /// without source or target.
  void determineCorrespondences(pcl::Correspondences& correspondences,
                                double max_distance = std::numeric_limits<double>::max()) override;
  /// Pairs that are mutual same-label nearest neighbours (searches a forest of the source
  /// too, rebuilt whenever the source was set again: PCL's ICP moves the same cloud).
  void determineReciprocalCorrespondences(pcl::Correspondences& correspondences,
                                          double max_distance = std::numeric_limits<double>::max()) override;

  typename Base::Ptr clone() const override
  {
    Ptr copy(new SemanticCorrespondenceEstimation<PointT, Scalar>());
    copy->mode_ = mode_;
    copy->match_artefacts_ = match_artefacts_;
    copy->policy_ = policy_;
    copy->label_source_ = label_source_;
    return copy;
  }

private:
  /// (Re)builds a forest of `cloud` (indices: of it) if the cloud is another or was set again.
  void prepareForest(KdTreeForest<PointT>& forest, const typename Cloud::ConstPtr& cloud,
                     const pcl::IndicesConstPtr& indices, bool cloud_updated,
                     std::shared_ptr<const Cloud>& built_for);
  /// Checks the inputs, builds the target forest if needed and pairs the source points.
  pcl::Correspondences pairWithTarget(double max_distance);
  PairingQuery query(double max_distance, const pcl::Indices* indices) const;
  void forgetForests()
  {
    built_for_.reset();
    source_built_for_.reset();
  }

  /// The label cloud to use for the source, or nullptr for the source's own labels; checked
  /// against the source size (InputError on a mismatch).
  const Cloud* sourceLabels() const
  {
    if (!label_source_)
      return nullptr;
    if (label_source_->size() != this->input_->size())
      throw InputError("SemanticCorrespondenceEstimation: the label source has " +
                       std::to_string(label_source_->size()) + " points, the source " +
                       std::to_string(this->input_->size()));
    return label_source_.get();
  }

  KdSearchMode mode_ = KdSearchMode::Approximate;
  bool match_artefacts_ = false;
  MissingLabelPolicy policy_ = MissingLabelPolicy::Skip;
  KdTreeForest<PointT> target_forest_, source_forest_;
  std::shared_ptr<const Cloud> built_for_, source_built_for_;
  typename Cloud::ConstPtr label_source_;
};
} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/registration/impl/semantic_correspondence_estimation.hpp>
#else
#include <pcl_semantic/common/detail/point_type_lists.h>
#define PCL_INSTANTIATE_ExternSemanticCorrespondenceEstimation(T) extern template class pcl_semantic::SemanticCorrespondenceEstimation<T, float>;
PCL_INSTANTIATE(ExternSemanticCorrespondenceEstimation, PCL_SEMANTIC_LABELLED_POINT_TYPES)
#endif
