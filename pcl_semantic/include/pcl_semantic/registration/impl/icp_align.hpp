#pragma once

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/registration/arun_transformation_estimation.h>
#include <pcl_semantic/registration/detail/besl_mckay_acceleration.h>
#include <pcl_semantic/registration/icp_align.h>
#include <pcl_semantic/registration/point_to_plane_estimation.h>

#include <memory>

namespace pcl_semantic
{
namespace icp_align_detail
{
/// The estimate of each iteration: point to point with `point_to_point`, or point to plane
/// with `plane` (its coarse steps point to point with coarse_steps_point_to_point).
template <typename PointT, typename Scalar>
typename IcpCore<Scalar>::Estimator
estimator(const pcl::PointCloud<PointT>& source, const PreparedTarget<PointT>& target, const IcpSettings& settings,
          const typename IcpHooks<PointT, Scalar>::PointToPointEstimator& point_to_point,
          const PointToPlaneEstimation<PointT, Scalar>& plane)
{
  using Matrix4 = Eigen::Matrix<Scalar, 4, 4>;
  if (settings.metric != ErrorMetric::PointToPlane)
    return [&](const pcl::Correspondences& pairs, const Matrix4&, double, Matrix4& transform) {
      point_to_point.estimateRigidTransformation(source, target.cloud(), pairs, transform);
    };
  // Coarse steps point to point: every step whose d_max is not the last step's.
  const double final_distance = settings.schedule.finalMaxDistance();
  const bool coarse_point_to_point = settings.coarse_steps_point_to_point;
  return [&, final_distance, coarse_point_to_point](const pcl::Correspondences& pairs, const Matrix4& current,
                                                   double max_distance, Matrix4& transform) {
    if (coarse_point_to_point && max_distance != final_distance)
      point_to_point.estimateRigidTransformation(source, target.cloud(), pairs, transform);
    else
      plane.estimate(source, target.cloud(), target.normals(), pairs, current, max_distance, transform);
  };
}
} // namespace icp_align_detail

template <typename PointT, typename Scalar>
RegistrationResult
alignToTarget(const pcl::PointCloud<PointT>& source, const PreparedTarget<PointT>& target,
              const Eigen::Matrix<Scalar, 4, 4>& guess, const IcpSettings& settings,
              Eigen::Matrix<Scalar, 4, 4>& transform, const IcpHooks<PointT, Scalar>& hooks)
{
  using Arun = ArunTransformationEstimation<PointT, PointT, Scalar>;
  const Stopwatch start;
  if (source.empty())
    throw InputError("SemanticIterativeClosestPoint: the source cloud is empty");
  settings.validate();
  if (!target.fits(settings))
    throw InputError("alignToTarget: the target was prepared under other target settings (semantic, bucket size, "
                     "missing-label policy, artefacts, metric's surfaces): prepare it with these");
  IcpCore<Scalar> core;
  core.settings = settings;
  // Source points taking part, fixed for the whole run.
  PairingQuery selection;
  selection.indices = hooks.source_indices;
  selection.match_artefacts = settings.match_artefacts;
  const pcl::Indices taking_part = target.pairable(source, selection);
  if (taking_part.empty())
    throw InputError("SemanticIterativeClosestPoint: no source point has a partner label in the "
                     "target (or the source has no finite points)");
  core.indices = &taking_part;
  // The default estimator sums in parallel: with the pairing's thread count.
  const std::shared_ptr<typename IcpHooks<PointT, Scalar>::PointToPointEstimator> point_to_point =
      hooks.point_to_point ? hooks.point_to_point : std::make_shared<Arun>();
  if (auto arun = std::dynamic_pointer_cast<Arun>(point_to_point))
    arun->setNumberOfThreads(settings.threads);
  PointToPlaneEstimation<PointT, Scalar> plane(settings.point_to_plane);
  plane.setNumberOfThreads(settings.threads);
  const BeslMcKayAcceleration<Scalar> acceleration(BeslMcKayAcceleration<Scalar>::leverOf(source, taking_part),
                                                   settings.acceleration);
  const auto pair = [&](const Eigen::Matrix4f& pose, const PairingQuery& query) {
    return target.pair(source, pose, query);
  };
  RegistrationResult result =
      core.align(pair, icp_align_detail::estimator<PointT, Scalar>(source, target, settings, *point_to_point, plane),
                 acceleration, guess, transform, hooks.callbacks);
  result.source_points = taking_part.size();
  result.target_points = target.points();
  result.time_ms = start.elapsedMs();
  return result;
}
} // namespace pcl_semantic
