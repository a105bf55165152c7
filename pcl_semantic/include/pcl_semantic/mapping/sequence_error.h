#pragma once
/// \file sequence_error.h
/// The figures of an estimated scan sequence against a reference trajectory (see
/// evaluateSequence in trajectory_error.h).

#include <cstddef>

namespace pcl_semantic
{
/// One estimated trajectory against a reference, poses matched by order. Step i is the
/// relative pose from scan i-1 to scan i (i = 1 .. scans-1), so a step's index is the scan
/// it ends at.
struct SequenceError
{
  std::size_t scans = 0;
  double ate_m = 0.0;             ///< RMSE of positions, both trajectories relative to their first pose
  double ate_rotation_deg = 0.0;  ///< RMSE of the rotation errors, likewise
  /// Loop end: first⁻¹ · last against the reference's. Its translation error is also the last
  /// pose's position error (both differ only by a rotation).
  double loop_end_m = 0.0;
  double loop_end_deg = 0.0;
  double step_median_m = 0.0;           ///< translation error of a step, median over all steps
  double step_max_m = 0.0;
  std::size_t step_max_index = 0;       ///< the step with step_max_m (the first such)
  std::size_t steps_over_threshold = 0; ///< steps whose translation error exceeds the threshold
  double step_threshold_m = 0.10;       ///< the threshold steps_over_threshold counts against
  double step_median_deg = 0.0;         ///< rotation error of a step, median
  double step_max_deg = 0.0;
  double path_length_m = 0.0;           ///< the reference's: sum of its step translations
  double drift_percent = 0.0;           ///< 100 · loop_end_m / path_length_m (0 for a zero path)
};
} // namespace pcl_semantic
