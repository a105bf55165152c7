#pragma once
/// \file icp_settings.h
/// Every setting of one semantic ICP registration, as one value: what PreparedTarget is built
/// from and what the core's loop (alignToTarget) runs with.

#include <pcl_semantic/registration/convergence_rule.h>
#include <pcl_semantic/registration/distance_schedule.h>
#include <pcl_semantic/registration/error_metric.h>
#include <pcl_semantic/registration/icp_search_mode.h>
#include <pcl_semantic/registration/label_aware_normals.h>
#include <pcl_semantic/registration/point_to_plane_estimation.h>
#include <pcl_semantic/registration/detail/source_subset.h>
#include <pcl_semantic/search/kd_tree_forest.h>

#include <cstddef>

namespace pcl_semantic
{
/// The settings of the semantic ICP (paper, section 3, and what the library adds), with the
/// library's defaults. The defaults that depend on the error metric (the d_max schedule and the
/// source subset) live here only: setMetric sets them, paper() is the paper's method.
struct IcpSettings
{
  // --- The target (PreparedTarget): a change needs a new PreparedTarget.
  /// Pair only points of equal labels in a forest of trees, one per label (false: one tree of
  /// all points, the paper's "kd-tree" rows).
  bool semantic = true;
  static constexpr int kDefaultBucketSize = 10; ///< ApproximateKdTree::kDefaultBucketSize
  int bucket_size = kDefaultBucketSize; ///< points per leaf of the kd-trees
  /// Source labels without a target tree: skip those points, or search all target points.
  MissingLabelPolicy missing_label_policy = MissingLabelPolicy::Skip;
  /// Pair artefact points (robot body, scanner mount) too.
  bool match_artefacts = false;
  /// How the point-to-plane metric finds the target's surfaces.
  LabelAwareNormalsOptions normals;

  // --- What each iteration minimises.
  ErrorMetric metric = ErrorMetric::PointToPlane;
  PointToPlaneOptions point_to_plane;
  /// Point to plane: the steps whose d_max is not the last step's use point to point (from far
  /// off every pair pulls towards its partner, along walls too).
  bool coarse_steps_point_to_point = true;

  // --- The loop.
  IcpSearchMode search_mode = IcpSearchMode::Approximate;
  /// d_max per iteration; the metric's (DistanceSchedule::withGuess) until set.
  DistanceSchedule schedule = DistanceSchedule::withGuess(ErrorMetric::PointToPlane);
  ConvergenceRule convergence;
  bool acceleration = true; ///< Besl–McKay acceleration (BeslMcKayAcceleration)
  /// A source subset first (SourceSubset); the metric's until set: point to plane every 8th
  /// point under 5× the epsilons, point to point none (measured for point to plane only).
  SourceSubset source_subset;
  int max_iterations = 50; ///< the iteration cap, which is not convergence (0: the guess itself)
  /// Fewer pairs than max(3, min_pairs) stop the loop (StopReason::TooFewPairs).
  std::size_t min_pairs = 3;
  int threads = 0; ///< pairing and sums, 0 = OpenMP's default; the answers do not depend on it

  /// The metric's schedule: DistanceSchedule::withGuess(metric).
  static DistanceSchedule
  scheduleFor(ErrorMetric metric) { return DistanceSchedule::withGuess(metric); }
  /// The metric's source subset: SourceSubset() for point to plane, none for point to point.
  static SourceSubset
  sourceSubsetFor(ErrorMetric metric) { return metric == ErrorMetric::PointToPlane ? SourceSubset() : SourceSubset{1, 1.0}; }
  /// Sets the metric and its defaults (schedule, source subset).
  void
  setMetric(ErrorMetric m)
  {
    metric = m;
    schedule = scheduleFor(m);
    source_subset = sourceSubsetFor(m);
  }

  /// The paper's method exactly (section 3) in place; what the paper does not fix (iteration
  /// cap, epsilons, bucket size, threads, artefacts) is left as it is:
  /// - the forest of approximate kd-trees (`forest`) or one tree of all points (Table 1's
  ///   "kd-tree" rows), approximate answers;
  /// - d_max 0.15 m for the first 15 iterations, then 0.05 m, without the early drop to 0.05 m
  ///   when the first stage converges;
  /// - no Besl–McKay acceleration, all points in every iteration (no source subset);
  /// - the point-to-point metric (Arun, Huang and Blostein's SVD estimate).
  void
  setPaperMethod(bool forest = true)
  {
    semantic = forest;
    search_mode = IcpSearchMode::Approximate;
    setMetric(ErrorMetric::PointToPoint); // the paper's schedule and no subset
    schedule = paperSchedule();
    convergence.advance_on_convergence = false;
    acceleration = false;
  }
  /// The library's defaults with setPaperMethod(forest).
  static IcpSettings
  paper(bool forest = true)
  {
    IcpSettings settings;
    settings.setPaperMethod(forest);
    return settings;
  }
  /// The paper's d_max schedule (section 3): 0.15 m for iterations 0..14, then 0.05 m.
  static DistanceSchedule
  paperSchedule() { return DistanceSchedule({{0, 0.15}, {15, 0.05}}); }

  /// Throws InputError for a bucket size < 1, a negative iteration cap, or a broken rule / subset.
  void
  validate() const
  {
    if (bucket_size < 1)
      throw InputError("IcpSettings: bucket size must be >= 1, got " + std::to_string(bucket_size));
    if (max_iterations < 0)
      throw InputError("IcpSettings: max_iterations must be >= 0, got " + std::to_string(max_iterations));
    convergence.validate();
    source_subset.validate();
  }
};
} // namespace pcl_semantic
