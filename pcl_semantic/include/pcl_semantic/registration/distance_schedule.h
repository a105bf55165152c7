#pragma once
/// \file distance_schedule.h
/// The d_max schedule of the semantic ICP: which maximum pair distance applies at which
/// iteration (paper, section 3: 0.15 m for the first 15 iterations, then 0.05 m).

#include <pcl_semantic/registration/error_metric.h>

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
  /// Coarse to fine for a guess of unknown quality: d_max `first` (m), halved every
  /// `iterations_per_step` iterations (or earlier, when a step converges and the ICP advances
  /// on convergence) down to `final`. A halving that would land within 1.5 · final goes to
  /// final directly, so no step is almost the last: coarseToFine(0.15, 0.05, 15) is the
  /// paper's {0: 0.15, 15: 0.05}, coarseToFine(1, 0.1, 10) is {0: 1, 10: 0.5, 20: 0.25, 30: 0.1}.
  /// first <= final gives the one step {0: final}. Throws InputError for d_max not finite > 0
  /// or iterations_per_step < 1.
  static DistanceSchedule
  coarseToFine(double first, double final, int iterations_per_step);
  /// For a guess from odometry or a constant-velocity prediction:
  /// - point to point: the paper's {0: 0.15, 15: 0.05};
  /// - point to plane: {0: kPlaneGuessFirst, 5: kPlaneFinal} = {0: 0.3, 5: 0.25}, the first step
  ///   point to point (SemanticIterativeClosestPoint::setCoarseStepsPointToPoint).
  static DistanceSchedule
  withGuess(ErrorMetric metric);
  /// For a guess of unknown quality (none given: the identity), e.g. two sweeps of a car:
  /// coarseToFine(kWithoutGuessFirst, final, kWithoutGuessIterationsPerStep), final
  /// kWithoutGuessFinal for point to point ({0: 1, 5: 0.5, 10: 0.25, 15: 0.125, 20: 0.05}) and
  /// kPlaneFinal for point to plane ({0: 1, 5: 0.5, 10: 0.25}). Measured (README, "Convergence
  /// without a good guess"), point to point: KITTI 0.57 cm / 0.05° from ground truth, simulated
  /// car-lidar pairs 0.44 cm; a final 0.1 m ended 0.65 / 0.70 cm, 0.25 m 1.3 / 2.7 cm.
  static DistanceSchedule
  withoutGuess(ErrorMetric metric);
  static constexpr double kWithoutGuessFirst = 1.0;           ///< m: a car at 10 m/s moves 1 m per 10 Hz sweep
  static constexpr double kWithoutGuessFinal = 0.05;          ///< m: the paper's final d_max
  static constexpr int kWithoutGuessIterationsPerStep = 5;    ///< coarse steps need not converge
  /// m: the point-to-plane metric's final d_max. It must not cut into the residuals of true
  /// partners: with range noise σ = 1–3 cm along the ray a 5 cm cut drops the far side of
  /// noisy pairs and biases the estimate (the paper's cut, and point to point's error floor);
  /// outliers are left to the robust kernel (scale d_max / 3 ≈ 8 cm ≈ 3σ).
  static constexpr double kPlaneFinal = 0.25;
  /// m: the first d_max after a guess, for the point-to-plane metric (point to point, 5
  /// iterations): twice the paper's 0.15 m, so that the first step covers the worst odometry
  /// error the tests start from (20 cm and 5°). Measured: 0.15 m left an arena pair from that
  /// guess 6.9 cm off (5 iterations are too few to close it); 0.5 m let the simulated corridor,
  /// which repeats along its axis, slide (a 9-scan metascan ended 37 cm off). A guess further
  /// off (the room sample's 0.7 m) needs a schedule of its own.
  static constexpr double kPlaneGuessFirst = 0.3;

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
