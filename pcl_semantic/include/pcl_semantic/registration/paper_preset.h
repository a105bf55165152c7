#pragma once
/// \file paper_preset.h
/// The paper's method exactly (Nüchter et al. 2005), as one call each for the registration and
/// for the classifier. What the library adds to the paper is switched off; what the paper does
/// not fix (iteration cap, epsilons, bucket size, thread count) is left as it is.

#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/registration/arun_transformation_estimation.h>
#include <pcl_semantic/registration/semantic_icp.h>

#include <memory>

namespace pcl_semantic
{
/// The paper's d_max schedule (section 3): 0.15 m for iterations 0..14, then 0.05 m.
inline std::vector<DistanceStep>
paperDistanceSchedule()
{
  return IcpSettings::paperSchedule().steps();
}

/// Configures `icp` as the paper's ICP (section 3): IcpSettings::setPaperMethod (the forest
/// of approximate kd-trees, one per label, with `forest`, else one tree of all points; d_max
/// 0.15 m for 15 iterations, then 0.05 m, without the early drop; no acceleration, no source
/// subset; point to point) and Arun, Huang and Blostein's SVD estimate
/// (ArunTransformationEstimation). What the paper does not fix (iteration cap, epsilons,
/// bucket size, thread count) is left as it is.
template <typename PointT, typename Scalar>
void
setPaperPreset(SemanticIterativeClosestPoint<PointT, Scalar>& icp, bool forest = true)
{
  IcpSettings settings = icp.getSettings();
  settings.setPaperMethod(forest);
  icp.setSettings(settings);
  icp.setTransformationEstimation(std::make_shared<ArunTransformationEstimation<PointT, PointT, Scalar>>());
}

/// Configures `classifier` with the paper's gradient rule (section 2): the backward difference
/// over the first step beyond d_min (GradientClassifier::Mode::Paper).
template <typename PointInT, typename PointOutT>
void
setPaperPreset(GradientClassifier<PointInT, PointOutT>& classifier)
{
  classifier.setMode(GradientClassifier<PointInT, PointOutT>::Mode::Paper);
}
} // namespace pcl_semantic
