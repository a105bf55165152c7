#pragma once
/// \file convergence_rule.h
/// When the semantic ICP stops, or moves on to the next d_max step.

#include <pcl_semantic/common/errors.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_semantic
{
/// The estimate has settled when the last iteration's increment moved less than
/// translation_epsilon AND turned less than rotation_epsilon, or the mean squared pair
/// distance (eq. 2 at pairing time) changed by at most relative_mse_epsilon of its previous
/// value, or by less than absolute_mse_epsilon. Settled at the LAST schedule step is
/// convergence; settled at an earlier step moves on to the next step at once when
/// advance_on_convergence (false keeps the paper's fixed iteration counts per step).
/// Reaching the iteration cap is never convergence (the loop decides that, not this rule).
struct ConvergenceRule
{
  enum class Verdict
  {
    Continue, ///< iterate on at this step
    Advance,  ///< settled before the last step: go to the next d_max now
    Converged ///< settled at the last step
  };

  /// No previous MSE (first iteration of a step): the MSE tests cannot pass.
  static constexpr double kNoMse = std::numeric_limits<double>::max();

  double translation_epsilon = 1e-4;  ///< m
  double rotation_epsilon = 1e-3;     ///< rad
  double relative_mse_epsilon = 1e-6; ///< of the previous MSE; < 0 = off
  double absolute_mse_epsilon = 0.0;  ///< m²; 0 (or < 0) = off
  bool advance_on_convergence = true;

  /// Throws InputError for a negative or NaN translation / rotation epsilon, or a NaN MSE one.
  void
  validate() const
  {
    if (!(translation_epsilon >= 0) || !(rotation_epsilon >= 0) || std::isnan(relative_mse_epsilon) ||
        std::isnan(absolute_mse_epsilon))
      throw InputError("ConvergenceRule: the translation and rotation epsilons must be >= 0, the MSE "
                       "epsilons numbers");
  }

  /// `increment`: this iteration's change of the estimate; `mse` this iteration's mean squared
  /// pair distance, `previous_mse` the last one at the same step (or kNoMse).
  template <typename Scalar>
  Verdict
  check(const Eigen::Matrix<Scalar, 4, 4>& increment, double mse, double previous_mse, bool last_step) const
  {
    const double moved = increment.template topRightCorner<3, 1>().norm();
    const double cos_angle =
        std::min(1.0, std::max(-1.0, 0.5 * (double(increment.template topLeftCorner<3, 3>().trace()) - 1.0)));
    const double turned = std::acos(cos_angle);
    const bool small_step = moved < translation_epsilon && turned < rotation_epsilon;
    const bool have_mse = previous_mse != kNoMse;
    const double mse_change = std::abs(previous_mse - mse);
    const bool mse_settled = have_mse && ((relative_mse_epsilon >= 0 && mse_change <= relative_mse_epsilon * previous_mse) ||
                                          mse_change < absolute_mse_epsilon);
    if (!small_step && !mse_settled)
      return Verdict::Continue;
    if (last_step)
      return Verdict::Converged;
    return advance_on_convergence ? Verdict::Advance : Verdict::Continue;
  }
};
} // namespace pcl_semantic
