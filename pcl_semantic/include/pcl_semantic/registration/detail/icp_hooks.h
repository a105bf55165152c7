#pragma once
/// \file icp_hooks.h
/// What a caller may add to alignToTarget: the pcl::Registration adaptor's source indices,
/// point-to-point estimator, rejectors and visualizer.

#include <pcl_semantic/registration/icp_core.h>

#include <pcl/registration/transformation_estimation.h>
#include <pcl/types.h>

#include <memory>

namespace pcl_semantic
{
/// Optional parts of one alignToTarget call; the default runs the library's own.
template <typename PointT, typename Scalar = float>
struct IcpHooks
{
  using PointToPointEstimator = pcl::registration::TransformationEstimation<PointT, PointT, Scalar>;

  /// The source points to register (pcl::Registration::setIndices); nullptr: all of them.
  const pcl::Indices* source_indices = nullptr;
  /// The point-to-point estimate (and point to plane's coarse steps); nullptr: Arun's SVD
  /// (ArunTransformationEstimation), summed with IcpSettings::threads, as is one given here.
  std::shared_ptr<PointToPointEstimator> point_to_point;
  /// Each iteration's rejection and observation (IcpCore::Callbacks).
  typename IcpCore<Scalar>::Callbacks callbacks;
};
} // namespace pcl_semantic
