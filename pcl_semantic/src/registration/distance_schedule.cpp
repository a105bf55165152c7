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

DistanceSchedule
DistanceSchedule::coarseToFine(double first, double final, int iterations_per_step)
{
  if (!(first > 0.0) || !std::isfinite(first) || !(final > 0.0) || !std::isfinite(final))
    throw InputError("DistanceSchedule: coarse-to-fine d_max must be finite and > 0, got first " +
                     std::to_string(first) + ", final " + std::to_string(final));
  if (iterations_per_step < 1)
    throw InputError("DistanceSchedule: coarse-to-fine needs >= 1 iteration per step, got " +
                     std::to_string(iterations_per_step));
  std::vector<DistanceStep> steps;
  double max_distance = first;
  int iteration = 0;
  while (max_distance > final) {
    steps.push_back({iteration, max_distance});
    iteration += iterations_per_step;
    max_distance = max_distance / 2 <= 1.5 * final ? final : max_distance / 2;
  }
  steps.push_back({iteration, final});
  return DistanceSchedule(std::move(steps));
}

DistanceSchedule
DistanceSchedule::withGuess(ErrorMetric metric)
{
  if (metric == ErrorMetric::PointToPlane)
    return DistanceSchedule({{0, kPlaneGuessFirst}, {kWithoutGuessIterationsPerStep, kPlaneFinal}});
  return DistanceSchedule();
}

DistanceSchedule
DistanceSchedule::withoutGuess(ErrorMetric metric)
{
  const double final = metric == ErrorMetric::PointToPlane ? kPlaneFinal : kWithoutGuessFinal;
  return coarseToFine(kWithoutGuessFirst, final, kWithoutGuessIterationsPerStep);
}
} // namespace pcl_semantic
