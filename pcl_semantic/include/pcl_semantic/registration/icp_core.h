#pragma once
/// \file icp_core.h
/// The semantic ICP's align loop, free of pcl::Registration (paper, section 3): pair, estimate,
/// accelerate, test convergence, under a d_max schedule.

#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/registration/detail/besl_mckay_acceleration.h>
#include <pcl_semantic/registration/convergence_rule.h>
#include <pcl_semantic/registration/distance_schedule.h>
#include <pcl_semantic/registration/icp_settings.h>
#include <pcl_semantic/registration/detail/label_pairs.h>
#include <pcl_semantic/registration/detail/pairing_query.h>
#include <pcl_semantic/registration/registration_result.h>
#include <pcl_semantic/registration/detail/source_subset.h>

#include <pcl/correspondence.h>

#include <Eigen/Core>

#include <chrono>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// The loop of one registration, as small_gicp's Registration: the settings are a plain
/// member, the target search and the estimator are callables given to align() (alignToTarget
/// binds them to a PreparedTarget; tests bind them to synthetic problems).
///
/// Each iteration pairs the source, moved by the current estimate, under the d_max of the
/// schedule's step, and estimates the total transform from the ORIGINAL source points to
/// their partners minimising E(R, t) = 1/N Σ ‖m_i − (R d_i + t)‖² (eq. 2), which the
/// acceleration may extrapolate. The convergence rule then stops the loop, moves on to the
/// next step, or goes on. With source_subset the loop first pairs a subset of the source
/// under a looser rule, and settling at the last d_max step moves on to all points, which
/// must converge again. Fewer than max(3, min_pairs) pairs stop it,
/// and so does the iteration cap (not convergence).
template <typename Scalar = float>
class IcpCore
{
public:
  using Matrix4 = Eigen::Matrix<Scalar, 4, 4>;
  /// Pairs the source moved by `pose` under `query` (pairSameLabel or pairClosest bound to
  /// the target's trees and the source).
  using Pairer = std::function<LabelPairs(const Eigen::Matrix4f& pose, const PairingQuery& query)>;
  /// The total transform from the original source points to their `pairs` partners; `current`
  /// is the estimate the pairs were made at and `max_distance` their d_max (a closed form such
  /// as Arun's needs neither; a linearised one such as PointToPlaneEstimation needs both).
  using Estimator = std::function<void(const pcl::Correspondences& pairs, const Matrix4& current,
                                       double max_distance, Matrix4& transform)>;

  /// Optional steps of an iteration (the pcl::Registration adaptor's rejectors and
  /// visualization callback).
  struct Callbacks
  {
    /// After pairing at `pose`, before estimation: may drop pairs (keep per_label right).
    std::function<void(const Matrix4& pose, LabelPairs& pairs)> reject;
    /// After estimation: the new estimate and the pairs it came from.
    std::function<void(const Matrix4& estimate, const pcl::Correspondences& pairs)> observe;
  };

  /// schedule, convergence, search_mode, source_subset, max_iterations, min_pairs,
  /// match_artefacts and threads are the loop's; the rest is the callables'.
  IcpSettings settings;
  /// The source points taking part (all of them: nullptr). source_subset's subset is taken
  /// from these; without them there is no subset phase.
  const pcl::Indices* indices = nullptr;

  /// Runs the loop from `guess`; `estimate` is the final transform. The result has all fields
  /// but source_points, target_points, build_ms and time_ms (the caller's).
  RegistrationResult
  align(const Pairer& pair, const Estimator& estimate_transform, BeslMcKayAcceleration<Scalar> acceleration,
        const Matrix4& guess, Matrix4& estimate, const Callbacks& callbacks = Callbacks()) const;

private:
  /// Where the loop is: the schedule step, the previous MSE at it, the search phase.
  struct State
  {
    std::size_t step = 0;
    double previous_mse = ConvergenceRule::kNoMse;
    bool subset = false;   ///< pairing source_subset's subset
    pcl::Indices subset_indices; ///< SourceSubset::subset of indices
    std::vector<KdNearestHint> nearest_hints; ///< the approximate search's cache, per source point
    std::vector<KdNearestHint> subset_hints;  ///< the same for the subset
    std::size_t cache_queries = 0, cache_hits = 0;
    ConvergenceRule::Change change; ///< of the last iteration that estimated
    bool have_change = false;
  };
  /// What the convergence test makes of an iteration.
  enum class Next
  {
    Iterate,
    AllPoints, ///< the subset has settled: all points from now on
    Stop       ///< converged
  };

  /// Moves to schedule step `step` (a new step has no previous MSE).
  static void
  enterStep(State& state, std::size_t step);
  PairingQuery
  queryFor(State& state) const;
  /// The iteration's statistics into `result`; returns its mean squared pair distance (eq. 2).
  static double
  record(RegistrationResult& result, State& state, const LabelPairs& pairs, const PairingQuery& query,
         double search_ms);
  /// The new estimate from `pairs` (eq. 2), accelerated; returns the increment it made.
  Matrix4
  estimateStep(const Estimator& estimate_transform, const LabelPairs& pairs, const PairingQuery& query,
               BeslMcKayAcceleration<Scalar>& acceleration, Matrix4& estimate, RegistrationResult& result) const;
  /// The convergence test of the iteration's change; moves the state on as it says.
  Next
  decide(State& state, double mse, const ConvergenceRule& subset_rule,
         BeslMcKayAcceleration<Scalar>& acceleration) const;
  /// stop_reason texts: how many pairs, at which d_max; where the cap came (which step, what
  /// the last iteration still changed).
  static std::string
  tooFewPairsReason(std::size_t pairs, std::size_t needed, double max_distance, int iteration);
  std::string
  iterationCapReason(const State& state) const;
  /// The iteration's statistics (`subset`: of source_subset's subset); `mse` the mean squared
  /// pair distance (eq. 2 at pairing time).
  static RegistrationIteration
  statistics(const LabelPairs& pairs, const PairingQuery& query, bool subset, double search_ms, double& mse);
  /// The last change, stop reason and totals into `result`.
  void
  summarise(RegistrationResult& result, int iterations, const State& state) const;
};

} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/registration/impl/icp_core.hpp>
#else
extern template class pcl_semantic::IcpCore<float>;
extern template class pcl_semantic::IcpCore<double>;
#endif
