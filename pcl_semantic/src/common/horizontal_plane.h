#pragma once
/// \file horizontal_plane.h
/// Internal: RANSAC for a floor or ceiling plane (the self-hit learner, the elevation offset).

#include <Eigen/Core>

#include <vector>

namespace pcl_semantic
{
namespace detail
{
/// Plane z = a·x + b·y + c (sensor frame) of a floor or ceiling seen in one scan.
struct HorizontalPlane
{
  bool found = false;
  double a = 0.0, b = 0.0, c = 0.0;
  double offset(const Eigen::Vector3d& p) const { return p.z() - (a * p.x() + b * p.y() + c); }
};

/// RANSAC (100 trials, fixed seed: deterministic) for the plane with a normal within
/// `max_tilt` (rad) of the vertical holding the most of `points` within `tolerance` (m),
/// refined by least squares on those points; not found with fewer than `min_points` inliers.
HorizontalPlane
fitHorizontalPlane(const std::vector<Eigen::Vector3d>& points, double tolerance, double max_tilt,
                   std::size_t min_points = 50);
} // namespace detail
} // namespace pcl_semantic
