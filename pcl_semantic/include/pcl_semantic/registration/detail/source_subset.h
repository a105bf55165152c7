#pragma once
/// \file source_subset.h
/// The ICP's source subset: a sparse subset of the source finds the way, all points set the
/// answer.

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/registration/convergence_rule.h>

#include <pcl/types.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

namespace pcl_semantic
{
/// Until the loop settles at the last d_max, pair only every stride-th source point, and at
/// the last d_max test with the epsilons times epsilon_scale (earlier steps advance under the
/// rule as it is); then pair all points until the user's epsilons pass. From far off, a pass over an eighth of the points finds the way as well
/// as a pass over all of them at an eighth of the cost, and the iterations that creep by a
/// few tenths of a millimetre at the end are left to the full set, which decides the answer.
/// stride 1: all points throughout, as the paper (epsilon_scale then has no effect).
struct SourceSubset
{
  /// Every stride-th entry of the source indices in the subset phase; 1: no subset phase.
  int stride = 8;
  /// The convergence epsilons (translation, rotation, relative MSE change) of the subset
  /// phase, as multiples of the rule's (>= 1).
  double epsilon_scale = 5.0;
  /// The subset keeps at least this many points: the stride shrinks (down to 1, no
  /// subset phase) for smaller clouds, whose passes cost little anyway.
  static constexpr std::size_t kMinPoints = 4096;

  /// Throws InputError for a stride below 1 or an epsilon_scale below 1 or not finite.
  void
  validate() const
  {
    if (stride < 1 || !(epsilon_scale >= 1.0) || !std::isfinite(epsilon_scale))
      throw InputError("SourceSubset: stride must be >= 1 and epsilon_scale a finite number >= 1, got " +
                       std::to_string(stride) + " and " + std::to_string(epsilon_scale));
  }

  /// The stride used for `points` source points: stride, shrunk to keep kMinPoints.
  std::size_t
  strideFor(std::size_t points) const
  {
    if (stride <= 1)
      return 1;
    return std::max<std::size_t>(1, std::min<std::size_t>(static_cast<std::size_t>(stride), points / kMinPoints));
  }

  /// Every strideFor(all.size())-th entry of `all` into `subset`; false (subset empty) when
  /// that stride is 1: no subset phase.
  bool
  subset(const pcl::Indices& all, pcl::Indices& subset) const
  {
    subset.clear();
    const std::size_t step = strideFor(all.size());
    if (step <= 1)
      return false;
    subset.reserve(all.size() / step + 1);
    for (std::size_t i = 0; i < all.size(); i += step)
      subset.push_back(all[i]);
    return true;
  }

  /// The subset phase's rule: `rule` with its three epsilons times epsilon_scale.
  ConvergenceRule
  subsetRule(const ConvergenceRule& rule) const
  {
    ConvergenceRule looser = rule;
    looser.translation_epsilon *= epsilon_scale;
    looser.rotation_epsilon *= epsilon_scale;
    if (looser.relative_mse_epsilon >= 0)
      looser.relative_mse_epsilon *= epsilon_scale;
    return looser;
  }
};
} // namespace pcl_semantic
