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
  return {{0, 0.15}, {15, 0.05}};
}

/// Configures `icp` as the paper's ICP (section 3):
/// - the forest of approximate kd-trees, one per label (`forest` true), or one approximate
///   kd-tree of all points (false: Table 1's "kd-tree" rows);
/// - approximate search by plain descent to the query's bucket, no backtracking and no leaf
///   cache (IcpSearchMode::Approximate: the cache returns the same pairs, only faster);
/// - d_max 0.15 m for the first 15 iterations, then 0.05 m, without the early drop to 0.05 m
///   when the first stage converges (setAdvanceOnConvergence(false));
/// - no Besl–McKay acceleration, no exact-search refinement, all points in every iteration
///   (no source subset);
/// - the point-to-point metric with Arun, Huang and Blostein's SVD estimate
///   (ArunTransformationEstimation).
template <typename PointT, typename Scalar>
void
setPaperPreset(SemanticIterativeClosestPoint<PointT, Scalar>& icp, bool forest = true)
{
  icp.setSemantic(forest);
  icp.setSearchMode(IcpSearchMode::Approximate);
  icp.setMaxDistanceSchedule(paperDistanceSchedule());
  icp.setAdvanceOnConvergence(false);
  icp.setAcceleration(false);
  icp.setExactRefinement(false);
  icp.setSourceSubset(SourceSubset{1, 1.0});
  icp.setErrorMetric(ErrorMetric::PointToPoint);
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
