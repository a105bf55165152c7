#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/detail/adaptive_distance_schedule.h>

#include <algorithm>
#include <cmath>

namespace pcl_semantic
{
const char*
posePredictionName(PosePrediction prediction)
{
  switch (prediction) {
  case PosePrediction::Odometry:
    return "odometry";
  case PosePrediction::ConstantVelocity:
    return "constant velocity";
  case PosePrediction::PreviousPose:
    return "previous pose";
  }
  return "?";
}

void
AdaptiveDistanceSchedule::setOptions(const Options& adaptive, const std::vector<DistanceStep>& schedule)
{
  if (adaptive.enabled) {
    // Validates the adaptive settings now, not at the first scan without odometry.
    DistanceSchedule::coarseToFine(3 * adaptive.initial_sigma, adaptive.final_max_distance,
                                   adaptive.iterations_per_step);
  }
  if (!(adaptive.max_share_of_range >= 0) || !std::isfinite(adaptive.max_share_of_range))
    throw InputError("ScanMapper: the adaptive d_max's share of the range must be >= 0 (0: unbounded)");
  if (schedule.empty())
    throw InputError("ScanMapper: the d_max schedule is empty");
  // New options start the learnt prediction errors afresh from their priors; odometry's prior
  // is what its schedule's first d_max assumes (3σ).
  threshold_ = AdaptiveThreshold(adaptive.initial_sigma, adaptive.min_motion);
  odometry_threshold_ = AdaptiveThreshold(schedule.front().max_distance / 3, adaptive.min_motion);
  options_ = adaptive;
  schedule_ = schedule;
}

std::vector<DistanceStep>
AdaptiveDistanceSchedule::coarseToFine(double sigma, double median_range, double final_max_distance) const
{
  double first = 3 * sigma;
  if (options_.max_share_of_range > 0 && median_range > 0)
    first = std::min(first, options_.max_share_of_range * median_range); // what the scan supports
  return DistanceSchedule::coarseToFine(first, final_max_distance, options_.iterations_per_step).steps();
}

std::vector<DistanceStep>
AdaptiveDistanceSchedule::scheduleFor(PosePrediction prediction, double median_range, double& sigma) const
{
  sigma = 0.0;
  if (!options_.enabled)
    return schedule_;
  if (prediction == PosePrediction::Odometry) {
    const double odometry_sigma = odometry_threshold_.sigma();
    // Odometry within twice what its schedule assumes keeps it, and within 0.6 m whatever the
    // metric: a wider d_max let the simulated corridor, which repeats along its axis, slide
    // (13 cm at 0.38 m with the plane metric; the paper's 0.15 m schedule 4.6 -> 7.0 cm at 0.32 m).
    const double keep_within = 2 * std::max(schedule_.front().max_distance, DistanceSchedule::kPlaneGuessFirst);
    if (!options_.odometry || 3 * odometry_sigma <= keep_within)
      return schedule_;
    sigma = odometry_sigma;
    // Down to the schedule's own last d_max (the metric's), not the adaptive one's.
    return coarseToFine(sigma, median_range, schedule_.back().max_distance);
  }
  sigma = threshold_.sigma();
  return coarseToFine(sigma, median_range, options_.final_max_distance);
}

void
AdaptiveDistanceSchedule::addDeviation(PosePrediction prediction, const Eigen::Isometry3d& deviation,
                                       double median_range)
{
  AdaptiveThreshold& threshold = prediction == PosePrediction::Odometry ? odometry_threshold_ : threshold_;
  threshold.addDeviation(deviation, median_range);
}
} // namespace pcl_semantic
