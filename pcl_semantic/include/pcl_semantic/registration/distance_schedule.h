#pragma once
/// \file distance_schedule.h
/// The d_max schedule of the semantic ICP: which maximum pair distance applies at which
/// iteration (paper, section 3: 0.15 m for the first 15 iterations, then 0.05 m).

#include <cstddef>
#include <vector>

namespace pcl_semantic
{
/// d_max = max_distance (m) from iteration first_iteration on.
struct DistanceStep
{
  int first_iteration;
  double max_distance;
};

/// A validated list of DistanceSteps: the first starts at iteration 0, the others at
/// increasing iterations, every d_max finite and > 0. Immutable after construction.
class DistanceSchedule
{
public:
  /// The paper's schedule: 0.15 m for iterations 0..14, then 0.05 m.
  DistanceSchedule();
  /// Throws InputError naming the broken rule.
  explicit DistanceSchedule(std::vector<DistanceStep> steps);
  /// One step: d_max for every iteration (what pcl::Registration::setMaxCorrespondenceDistance means).
  static DistanceSchedule
  constant(double max_distance);

  const std::vector<DistanceStep>&
  steps() const { return steps_; }
  std::size_t
  size() const { return steps_.size(); }
  double
  maxDistance(std::size_t step) const { return steps_[step].max_distance; }
  /// d_max of the last step (the one convergence is tested at).
  double
  finalMaxDistance() const { return steps_.back().max_distance; }
  bool
  isLast(std::size_t step) const { return step + 1 >= steps_.size(); }
  /// The step in force at `iteration`, moving on from `step` (a schedule never goes back:
  /// the ICP may have advanced early on convergence).
  std::size_t
  stepAt(int iteration, std::size_t step) const
  {
    while (step + 1 < steps_.size() && iteration >= steps_[step + 1].first_iteration)
      ++step;
    return step;
  }

private:
  std::vector<DistanceStep> steps_;
};
} // namespace pcl_semantic
