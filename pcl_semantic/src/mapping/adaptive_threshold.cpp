#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/adaptive_threshold.h>

#include <cmath>
#include <string>

namespace pcl_semantic
{
AdaptiveThreshold::AdaptiveThreshold(double initial_sigma, double min_motion)
    : min_motion_(min_motion), sum_sq_(initial_sigma * initial_sigma), samples_(1)
{
  if (!(initial_sigma > 0) || !std::isfinite(initial_sigma) || !(min_motion >= 0) || !std::isfinite(min_motion))
    throw InputError("AdaptiveThreshold: the initial sigma must be finite and > 0 and the minimum motion finite "
                     "and >= 0, got " + std::to_string(initial_sigma) + " and " + std::to_string(min_motion));
}

double
AdaptiveThreshold::modelError(const Eigen::Isometry3d& deviation, double range)
{
  const double theta = Eigen::AngleAxisd(deviation.rotation()).angle();
  return deviation.translation().norm() + 2.0 * range * std::sin(theta / 2.0); // eq. (5)
}

void
AdaptiveThreshold::addDeviation(const Eigen::Isometry3d& deviation, double range)
{
  const double error = modelError(deviation, range);
  if (!std::isfinite(error) || error < min_motion_)
    return;
  sum_sq_ += error * error;
  ++samples_;
}

double
AdaptiveThreshold::sigma() const
{
  return std::sqrt(sum_sq_ / samples_); // eq. (6)
}
} // namespace pcl_semantic
