#include "horizontal_plane.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <random>

namespace pcl_semantic
{
namespace detail
{
HorizontalPlane
fitHorizontalPlane(const std::vector<Eigen::Vector3d>& points, double tolerance, double max_tilt,
                   std::size_t min_points)
{
  HorizontalPlane plane;
  if (points.size() < min_points)
    return plane;
  // Candidates are scored on at most 4000 points, evenly taken.
  const std::size_t stride = std::max<std::size_t>(1, points.size() / 4000);
  std::mt19937 random(12345);
  std::uniform_int_distribution<std::size_t> pick(0, points.size() - 1);
  const double min_cos = std::cos(max_tilt);
  Eigen::Vector3d best_normal = Eigen::Vector3d::UnitZ();
  double best_d = 0.0;
  std::size_t best_count = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d& p0 = points[pick(random)];
    const Eigen::Vector3d& p1 = points[pick(random)];
    const Eigen::Vector3d& p2 = points[pick(random)];
    Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
    if (n.norm() < 1e-9)
      continue;
    n.normalize();
    if (n.z() < 0)
      n = -n;
    if (n.z() < min_cos)
      continue;
    const double d = -n.dot(p0);
    std::size_t count = 0;
    for (std::size_t k = 0; k < points.size(); k += stride)
      count += std::abs(n.dot(points[k]) + d) <= tolerance;
    if (count > best_count) {
      best_count = count;
      best_normal = n;
      best_d = d;
    }
  }
  // Least squares z = a·x + b·y + c on the inliers of the best candidate.
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atz = Eigen::Vector3d::Zero();
  std::size_t inliers = 0;
  for (const auto& p : points)
    if (std::abs(best_normal.dot(p) + best_d) <= tolerance) {
      const Eigen::Vector3d row(p.x(), p.y(), 1.0);
      ata += row * row.transpose();
      atz += row * p.z();
      ++inliers;
    }
  if (inliers < min_points || std::abs(ata.determinant()) < 1e-12)
    return plane;
  const Eigen::Vector3d abc = ata.ldlt().solve(atz);
  plane.found = abc.allFinite();
  plane.a = abc.x();
  plane.b = abc.y();
  plane.c = abc.z();
  return plane;
}
} // namespace detail
} // namespace pcl_semantic
