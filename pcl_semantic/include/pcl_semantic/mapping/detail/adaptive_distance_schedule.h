#pragma once
/// \file adaptive_distance_schedule.h
/// The d_max schedule a scan is registered with, by how its start was predicted, and what the
/// predictions' errors so far say about the next one (KISS-ICP's adaptive threshold).

#include <pcl_semantic/mapping/adaptive_threshold.h>
#include <pcl_semantic/registration/distance_schedule.h>

#include <Eigen/Geometry>

#include <vector>

namespace pcl_semantic
{
/// Where a scan's initial pose came from.
enum class PosePrediction
{
  Odometry,         ///< the odometry increment (or, for scan 0, its odometry pose)
  ConstantVelocity, ///< the last registered increment repeated
  PreviousPose,     ///< no motion known yet (scan 1 without odometry), or scan 0 at the identity
};
const char*
posePredictionName(PosePrediction prediction);

/// Options::schedule where odometry is given (while its learnt σ allows); for a predicted pose
/// a first d_max of 3σ of the prediction errors seen so far, halved down to its final d_max.
class AdaptiveDistanceSchedule
{
public:
  /// d_max for a scan whose pose is predicted, not measured: coarse to fine
  /// (DistanceSchedule::coarseToFine) from 3σ of AdaptiveThreshold to final_max_distance.
  struct Options
  {
    bool enabled = true;              ///< false: Options::schedule for every scan
    /// Prior σ before any prediction error was seen (m). 3σ = 1 m: the first prediction
    /// knows no velocity yet, and a car at 10 m/s moves 1 m per 10 Hz sweep.
    double initial_sigma = 1.0 / 3.0;
    double min_motion = 0.1;          ///< m: smaller prediction errors are not counted (KISS-ICP's)
    /// m, the last step, as DistanceSchedule::withoutGuess for the default point-to-plane
    /// metric (measured there); Options::paper() and point to point: kWithoutGuessFinal.
    double final_max_distance = DistanceSchedule::kPlaneFinal;
    /// Before halving d_max (earlier when a step converges).
    int iterations_per_step = DistanceSchedule::kWithoutGuessIterationsPerStep;
    /// What the scans support: the first d_max is at most this share of the scan's median
    /// range (0: unbounded). A partner further off than the typical range is as likely another
    /// surface as the same one, so a larger d_max adds wrong pairs, not reach (a swaying
    /// sensor's 3σ grew to 5.2 m and its scan ended 1.79 m off). Not half the range: the
    /// simulated corridor's median range is 1.3 m, its stop-and-go steps about 1 m, and 0.5
    /// took it from 74 cm to 181 cm off without odometry.
    double max_share_of_range = 1.0;
    /// Odometry's own σ (m), learnt from its prediction errors the same way: while 3σ stays
    /// within twice the first d_max of Options::schedule (and within 0.6 m, twice the plane
    /// metric's, for any metric) that schedule is used; beyond it d_max starts at 3σ (bounded
    /// as above) and ends at the schedule's last d_max. Poor wheel odometry (Hannover1: steps up to 1 m off) is
    /// otherwise out of the ICP's reach at every step.
    bool odometry = true;
  };

  /// Starts the learnt prediction errors afresh from their priors; odometry's prior is what
  /// `schedule`'s first d_max assumes (3σ). Throws InputError for invalid settings.
  void setOptions(const Options& adaptive, const std::vector<DistanceStep>& schedule);

  /// The d_max schedule for a scan predicted by `prediction`, and the σ it came from (0: none).
  std::vector<DistanceStep> scheduleFor(PosePrediction prediction, double median_range, double& sigma) const;
  /// d_max for a start of `sigma` (m) on a scan of `median_range`: 3σ bounded by the range,
  /// halved down to `final_max_distance`.
  std::vector<DistanceStep> coarseToFine(double sigma, double median_range, double final_max_distance) const;
  /// What a trusted registration says the prediction missed (KISS-ICP's model deviation).
  void addDeviation(PosePrediction prediction, const Eigen::Isometry3d& deviation, double median_range);
  /// σ of the constant-velocity and previous-pose prediction errors so far (m).
  double sigma() const { return threshold_.sigma(); }

private:
  Options options_;
  std::vector<DistanceStep> schedule_;
  AdaptiveThreshold threshold_;          ///< of constant-velocity and previous-pose predictions
  AdaptiveThreshold odometry_threshold_; ///< of odometry predictions
};
} // namespace pcl_semantic
