#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/registration/distance_schedule.h>

#include <cmath>
#include <string>
#include <utility>

namespace pcl_semantic
{
DistanceSchedule::DistanceSchedule() : steps_{{0, 0.15}, {15, 0.05}} {}

DistanceSchedule::DistanceSchedule(std::vector<DistanceStep> steps) : steps_(std::move(steps))
{
  if (steps_.empty() || steps_.front().first_iteration != 0)
    throw InputError("DistanceSchedule: the d_max schedule must start at iteration 0");
  for (std::size_t i = 0; i < steps_.size(); ++i) {
    if (!(steps_[i].max_distance > 0.0) || !std::isfinite(steps_[i].max_distance))
      throw InputError("DistanceSchedule: d_max must be finite and > 0, got " +
                       std::to_string(steps_[i].max_distance));
    if (i > 0 && steps_[i].first_iteration <= steps_[i - 1].first_iteration)
      throw InputError("DistanceSchedule: schedule steps must start at increasing iterations");
  }
}

DistanceSchedule
DistanceSchedule::constant(double max_distance)
{
  return DistanceSchedule({{0, max_distance}});
}
} // namespace pcl_semantic
