#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/median.h>
#include <pcl_semantic/mapping/trajectory_error.h>

#include <algorithm>
#include <cmath>
#include <string>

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

namespace
{
/// Translation (m) and rotation (deg) of the error reference⁻¹ · estimate of one relative pose.
std::pair<double, double>
relativeError(const Eigen::Isometry3d& estimated, const Eigen::Isometry3d& reference)
{
  const Eigen::Isometry3d error = reference.inverse() * estimated;
  return {error.translation().norm(), rotationAngleDeg(error.rotation())};
}

/// The per-step figures of `e` (step i: scan i-1 to scan i) and the reference's path length.
void
addStepErrors(const std::vector<Eigen::Isometry3d>& estimated,
              const std::vector<Eigen::Isometry3d>& reference, SequenceError& e)
{
  std::vector<double> translations, rotations;
  for (std::size_t i = 1; i < estimated.size(); ++i) {
    const Eigen::Isometry3d ref_step = reference[i - 1].inverse() * reference[i];
    const auto [dt, dr] = relativeError(estimated[i - 1].inverse() * estimated[i], ref_step);
    translations.push_back(dt);
    rotations.push_back(dr);
    e.path_length_m += ref_step.translation().norm();
    if (i == 1 || dt > e.step_max_m) {
      e.step_max_m = dt;
      e.step_max_index = i;
    }
    e.steps_over_threshold += dt > e.step_threshold_m ? 1 : 0;
    e.step_max_deg = std::max(e.step_max_deg, dr);
  }
  e.step_median_m = median(translations);
  e.step_median_deg = median(rotations);
}
} // namespace

SequenceError
evaluateSequence(const std::vector<Eigen::Isometry3d>& estimated,
                 const std::vector<Eigen::Isometry3d>& reference, double step_threshold_m)
{
  if (estimated.size() != reference.size() || estimated.size() < 2)
    throw InputError("evaluateSequence: needs two trajectories of equal length >= 2 (got " +
                     std::to_string(estimated.size()) + " and " + std::to_string(reference.size()) + " poses)");
  SequenceError e;
  e.scans = estimated.size();
  e.step_threshold_m = step_threshold_m;
  const TrajectoryError ate = compareTrajectories(estimated, reference);
  e.ate_m = ate.translation_rmse;
  e.ate_rotation_deg = ate.rotation_rmse_deg;
  const auto [end_t, end_r] = relativeError(estimated.front().inverse() * estimated.back(),
                                            reference.front().inverse() * reference.back());
  e.loop_end_m = end_t;
  e.loop_end_deg = end_r;
  addStepErrors(estimated, reference, e);
  e.drift_percent = e.path_length_m > 0.0 ? 100.0 * e.loop_end_m / e.path_length_m : 0.0;
  return e;
}
} // namespace pcl_semantic
