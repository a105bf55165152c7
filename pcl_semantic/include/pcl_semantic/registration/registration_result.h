#pragma once
/// \file registration_result.h
/// What a semantic ICP run did, honestly: iterations, pairs (per label), residual, time.

#include <pcl_semantic/common/point_types.h>

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// One ICP iteration.
struct RegistrationIteration
{
  double max_distance = 0.0;  ///< d_max used for pairing (m)
  bool exact_search = false;  ///< pairs came from exact (backtracking) search
  bool subset = false;        ///< only a subset of the source was paired (SourceSubset)
  double search_ms = 0.0;     ///< time of this iteration's correspondence search
  std::size_t pairs = 0;      ///< point pairs within d_max
  std::array<std::size_t, kNumLabels> pairs_per_label{}; ///< by the source point's label
  double rms = 0.0;           ///< sqrt(mean squared pair distance) at pairing time (m)
  /// The pairs within kCloseDistance and their RMS: a residual that means the same whatever
  /// the schedule's d_max (a 0.25 m d_max takes in outliers a 5 cm one never sees).
  std::size_t close_pairs = 0;
  double close_rms = 0.0;
  static constexpr double kCloseDistance = 0.05; ///< m, the paper's final d_max
};

/// Why an align() call stopped.
enum class StopReason
{
  Converged,   ///< the convergence test passed at the last d_max step
  IterationCap, ///< the iteration cap came first: still moving, or the last d_max never reached
  TooFewPairs  ///< fewer pairs within d_max than the estimate needs
};

/// Summary of one align() call.
struct RegistrationResult
{
  bool converged = false;       ///< the convergence test passed (never "ran out of iterations")
  StopReason stop = StopReason::IterationCap;
  /// Starts with "converged", "iteration cap" or "too few pairs", then says why in numbers,
  /// e.g. "iteration cap (50 iterations), still moving: the last step moved 0.42 mm ...".
  std::string stop_reason;
  /// What the last iteration changed (what the convergence test saw): m, rad, and the change
  /// of the MSE relative to the previous one at the same d_max (NaN: none to compare with).
  double last_translation_change = 0.0;
  double last_rotation_change = 0.0;
  double last_relative_mse_change = 0.0;
  int iterations = 0;
  int subset_iterations = 0;     ///< of which on a subset of the source (SourceSubset)
  std::size_t source_points = 0; ///< source points taking part (finite, label matched)
  std::size_t target_points = 0; ///< target points in the search trees
  std::size_t pairs = 0;         ///< pairs of the last iteration
  std::array<std::size_t, kNumLabels> pairs_per_label{};
  double rms = 0.0;              ///< of the last iteration (m)
  std::size_t close_pairs = 0;   ///< of the last iteration: pairs within 5 cm (RegistrationIteration)
  double close_rms = 0.0;        ///< m, their RMS
  double build_ms = 0.0;         ///< search-tree build time (0 if the target's trees were reused)
  double time_ms = 0.0;          ///< whole align() including any tree build
  double search_ms = 0.0;        ///< of which: correspondence search
  double estimation_ms = 0.0;    ///< of which: transformation estimation
  double cache_hit_rate = 0.0;   ///< fraction of queries answered from the cached leaf (cached mode)
  std::vector<RegistrationIteration> per_iteration;
};
} // namespace pcl_semantic
