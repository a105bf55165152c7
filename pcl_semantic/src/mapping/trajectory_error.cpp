#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/trajectory_error.h>

#include <algorithm>
#include <cmath>

namespace pcl_semantic
{
double
rotationAngleDeg(const Eigen::Matrix3d& rotation)
{
  const double c = std::clamp(0.5 * (rotation.trace() - 1.0), -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

TrajectoryError
compareTrajectories(const std::vector<Eigen::Isometry3d>& estimated,
                    const std::vector<Eigen::Isometry3d>& groundtruth)
{
  if (estimated.size() != groundtruth.size() || estimated.size() < 2)
    throw InputError("compareTrajectories: needs two trajectories of equal length >= 2 (got " +
                     std::to_string(estimated.size()) + " and " + std::to_string(groundtruth.size()) + ")");
  TrajectoryError e;
  const Eigen::Isometry3d est0_inv = estimated.front().inverse();
  const Eigen::Isometry3d gt0_inv = groundtruth.front().inverse();
  double sum_t = 0, sum_r = 0;
  for (std::size_t i = 1; i < estimated.size(); ++i) {
    const Eigen::Isometry3d est = est0_inv * estimated[i];
    const Eigen::Isometry3d gt = gt0_inv * groundtruth[i];
    const double dt = (est.translation() - gt.translation()).norm();
    const double dr = rotationAngleDeg(gt.rotation().transpose() * est.rotation());
    sum_t += dt * dt;
    sum_r += dr * dr;
    e.translation_max = std::max(e.translation_max, dt);
    e.rotation_max_deg = std::max(e.rotation_max_deg, dr);
  }
  const double n = static_cast<double>(estimated.size() - 1);
  e.translation_rmse = std::sqrt(sum_t / n);
  e.rotation_rmse_deg = std::sqrt(sum_r / n);
  return e;
}
} // namespace pcl_semantic
