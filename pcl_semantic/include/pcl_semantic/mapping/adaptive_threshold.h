#pragma once
/// \file adaptive_threshold.h
/// How far off a predicted pose is expected to be, learnt from the sequence so far (KISS-ICP's
/// adaptive threshold: Vizzo et al., "KISS-ICP", RA-L 2023, section III-C).

#include <Eigen/Geometry>

#include <cstddef>

namespace pcl_semantic
{
/// Each registered scan tells how far its prediction was off: the deviation
/// ΔT = T_pred⁻¹ · T_reg. Its effect on a point at range r is bounded by
///
///     δ = ‖Δt‖ + 2 r sin(θ/2)        (θ: rotation angle of ΔT; KISS-ICP eq. 5)
///
/// and σ = sqrt(Σ δ² / N) over the deviations seen (eq. 6), so that d_max = 3σ lets almost
/// every point of the next scan find its partner. Deviations below `min_motion` are not
/// counted: a robot standing still says nothing about how far a moving one may be off. The
/// prior `initial_sigma` counts as the first sample, so σ starts there and moves with the data.
class AdaptiveThreshold
{
public:
  /// Throws InputError unless both are finite, initial_sigma > 0 and min_motion >= 0.
  explicit AdaptiveThreshold(double initial_sigma = 1.0 / 3.0, double min_motion = 0.1);

  /// `deviation`: predicted pose⁻¹ · registered pose; `range`: the typical point range of the
  /// scan (m), which turns the rotation error into a displacement.
  void
  addDeviation(const Eigen::Isometry3d& deviation, double range);
  /// σ (m): the RMS of the model errors seen, the prior included.
  double
  sigma() const;
  /// Model errors counted, the prior included.
  std::size_t
  samples() const { return samples_; }

  /// δ of `deviation` at `range` (eq. 5).
  static double
  modelError(const Eigen::Isometry3d& deviation, double range);

private:
  double min_motion_;
  double sum_sq_;
  std::size_t samples_;
};
} // namespace pcl_semantic
