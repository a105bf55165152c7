#pragma once
/// \file icp_core.h
/// The semantic ICP's align loop, free of pcl::Registration (paper, section 3): pair, estimate,
/// accelerate, test convergence, under a d_max schedule.

#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/registration/besl_mckay_acceleration.h>
#include <pcl_semantic/registration/convergence_rule.h>
#include <pcl_semantic/registration/distance_schedule.h>
#include <pcl_semantic/registration/label_pairs.h>
#include <pcl_semantic/registration/pairing_query.h>
#include <pcl_semantic/registration/registration_result.h>
#include <pcl_semantic/registration/source_subset.h>

#include <pcl/correspondence.h>

#include <Eigen/Core>

#include <chrono>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// How the ICP searches partners: the paper's approximate tree (descend from the root every
/// time), the same tree with backtracking (exact), or the paper's approximate answers with a
/// leaf cache per source point (the same pairs, ~40 % less search time, because a point that
/// stays inside its last leaf's cell needs no descent, and one that stays inside the ball in
/// which its last scan's answer holds needs no scan: KdNearestHint).
enum class IcpSearchMode
{
  Approximate,
  Exact,
  Cached
};

/// Settings and loop of one registration, as small_gicp's Registration: the policies are
/// plain members, the target search and the estimator are callables given to align().
///
/// Each iteration pairs the source, moved by the current estimate, under the d_max of the
/// schedule's step, and estimates the total transform from the ORIGINAL source points to
/// their partners minimising E(R, t) = 1/N Σ ‖m_i − (R d_i + t)‖² (eq. 2), which the
/// acceleration may extrapolate. The convergence rule then stops the loop, moves on to the
/// next step, or goes on. With source_subset the loop first pairs a subset of the source
/// under a looser rule, and settling at the last d_max step moves on to all points, which
/// must converge again; after convergence with approximate search, exact_refinement goes on
/// with exact search until it converges again. Fewer than max(3, min_pairs) pairs stop it,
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

  DistanceSchedule schedule;
  ConvergenceRule convergence;
  IcpSearchMode search_mode = IcpSearchMode::Cached;
  /// After converging with approximate search, go on with exact search until it converges.
  bool exact_refinement = false;
  /// A subset of pairing.indices until the loop settles at the last d_max, then all of them
  /// (SourceSubset; without pairing.indices no subset phase). Default: none (stride 1).
  SourceSubset source_subset{1, 1.0};
  int max_iterations = 50;
  std::size_t min_pairs = 3;
  /// The fixed part of every iteration's query (indices, match_artefacts, threads); the loop
  /// sets max_distance, mode and nearest_hints.
  PairingQuery pairing;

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
    bool refining = false; ///< the exact-search refinement after approximate convergence
    bool subset = false;   ///< pairing source_subset's subset
    pcl::Indices subset_indices; ///< SourceSubset::subset of pairing.indices
    std::vector<KdNearestHint> nearest_hints; ///< of the cached search (IcpSearchMode::Cached)
    std::vector<KdNearestHint> subset_hints;  ///< the same for the subset
    std::size_t cache_queries = 0, cache_hits = 0;
  };

  PairingQuery
  queryFor(State& state) const;
  /// stop_reason texts: how many pairs, at which d_max; where the cap came (which step, what
  /// the last iteration still changed).
  static std::string
  tooFewPairsReason(std::size_t pairs, std::size_t needed, double max_distance, int iteration);
  std::string
  iterationCapReason(const State& state, const ConvergenceRule::Change* change) const;
  /// The iteration's statistics (`subset`: of source_subset's subset); `mse` the mean squared
  /// pair distance (eq. 2 at pairing time).
  static RegistrationIteration
  statistics(const LabelPairs& pairs, const PairingQuery& query, bool subset, double search_ms, double& mse);
  static void
  summarise(RegistrationResult& result, int iterations, const State& state);
};

} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/registration/impl/icp_core.hpp>
#else
extern template class pcl_semantic::IcpCore<float>;
extern template class pcl_semantic::IcpCore<double>;
#endif
