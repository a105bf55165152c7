#pragma once
/// \file trajectory_error.h
/// Error of an estimated trajectory against ground truth, both in one map frame.

#include <pcl_semantic/mapping/sequence_error.h>

#include <Eigen/Geometry>
#include <vector>

namespace pcl_semantic
{
struct TrajectoryError
{
  double translation_rmse = 0.0;   ///< m, RMSE of positions (absolute trajectory error)
  double translation_max = 0.0;    ///< m
  double rotation_rmse_deg = 0.0;  ///< degrees, RMSE of the rotation angle error
  double rotation_max_deg = 0.0;
};

/// Compares poses after expressing both trajectories relative to their first pose (so a
/// different choice of map frame does not count as error); scan 0 is excluded from the RMSE.
/// Throws InputError if the lists differ in length or hold fewer than two poses.
TrajectoryError
compareTrajectories(const std::vector<Eigen::Isometry3d>& estimated,
                    const std::vector<Eigen::Isometry3d>& groundtruth);

/// Evaluates a scan sequence's estimated poses against a reference, matched by order: the
/// ATE (as compareTrajectories), the loop end, the error of each consecutive relative pose,
/// the reference's path length and the drift (see SequenceError). `step_threshold_m` is the
/// step error steps_over_threshold counts above. Throws InputError if the lists differ in
/// length or hold fewer than two poses.
SequenceError
evaluateSequence(const std::vector<Eigen::Isometry3d>& estimated,
                 const std::vector<Eigen::Isometry3d>& reference, double step_threshold_m = 0.10);

/// Rotation angle of a rotation matrix, degrees.
double
rotationAngleDeg(const Eigen::Matrix3d& rotation);
} // namespace pcl_semantic
