#pragma once
/// \file convergence_rule.h
/// When the semantic ICP stops, or moves on to the next d_max step.

#include <pcl_semantic/common/errors.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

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

  /// What one iteration changed: what the test compares with the epsilons.
  struct Change
  {
    double translation = 0.0;  ///< m, of the increment
    double rotation = 0.0;     ///< rad, of the increment
    double mse_change = 0.0;   ///< |previous MSE − MSE| (m²); NaN without a previous MSE
    double previous_mse = 0.0; ///< the MSE it is relative to (kNoMse: none)
  };

  /// `increment`: this iteration's change of the estimate; `mse` this iteration's mean squared
  /// pair distance, `previous_mse` the last one at the same step (or kNoMse).
  template <typename Scalar>
  static Change
  measure(const Eigen::Matrix<Scalar, 4, 4>& increment, double mse, double previous_mse)
  {
    Change change;
    change.translation = increment.template topRightCorner<3, 1>().norm();
    const double cos_angle =
        std::min(1.0, std::max(-1.0, 0.5 * (double(increment.template topLeftCorner<3, 3>().trace()) - 1.0)));
    change.rotation = std::acos(cos_angle);
    change.previous_mse = previous_mse;
    change.mse_change = previous_mse != kNoMse ? std::abs(previous_mse - mse)
                                               : std::numeric_limits<double>::quiet_NaN();
    return change;
  }

  /// Whether `change` settles the estimate: a small step, or a settled MSE.
  bool
  settled(const Change& change) const
  {
    const bool small_step = change.translation < translation_epsilon && change.rotation < rotation_epsilon;
    const bool have_mse = change.previous_mse != kNoMse && !std::isnan(change.mse_change);
    const bool mse_settled =
        have_mse && ((relative_mse_epsilon >= 0 && change.mse_change <= relative_mse_epsilon * change.previous_mse) ||
                     change.mse_change < absolute_mse_epsilon);
    return small_step || mse_settled;
  }

  Verdict
  check(const Change& change, bool last_step) const
  {
    if (!settled(change))
      return Verdict::Continue;
    if (last_step)
      return Verdict::Converged;
    return advance_on_convergence ? Verdict::Advance : Verdict::Continue;
  }

  template <typename Scalar>
  Verdict
  check(const Eigen::Matrix<Scalar, 4, 4>& increment, double mse, double previous_mse, bool last_step) const
  {
    return check(measure(increment, mse, previous_mse), last_step);
  }

  /// Why `change` did not settle, in words with its numbers and the epsilons, e.g. "the last
  /// step moved 0.42 mm and turned 0.0031° (needs < 0.1 mm and < 0.057°); the MSE changed by
  /// 3.2e-04 of itself (needs <= 1e-06)".
  std::string
  describe(const Change& change) const
  {
    char buf[320];
    std::snprintf(buf, sizeof(buf), "the last step moved %.3g mm and turned %.3g deg (needs < %.3g mm and < %.3g deg)",
                  change.translation * 1e3, change.rotation * 180.0 / M_PI, translation_epsilon * 1e3,
                  rotation_epsilon * 180.0 / M_PI);
    std::string text = buf;
    if (std::isnan(change.mse_change) || change.previous_mse == kNoMse)
      return text + "; no MSE at this d_max before it to compare with";
    const double relative = change.previous_mse > 0 ? change.mse_change / change.previous_mse : 0.0;
    if (relative_mse_epsilon >= 0)
      std::snprintf(buf, sizeof(buf), "; the MSE changed by %.2g of itself (needs <= %.2g)", relative,
                    relative_mse_epsilon);
    else
      std::snprintf(buf, sizeof(buf), "; the MSE changed by %.2g of itself (relative MSE test off)", relative);
    return text + buf;
  }
};
} // namespace pcl_semantic
