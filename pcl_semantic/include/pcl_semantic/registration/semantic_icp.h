#pragma once
/// \file semantic_icp.h
/// ICP that pairs points only with points of their own semantic label, searching a forest of
/// approximate kd-trees (Nüchter et al. 2005, section 3), as a pcl::Registration.

#include <pcl_semantic/registration/convergence_rule.h>
#include <pcl_semantic/registration/distance_schedule.h>
#include <pcl_semantic/registration/error_metric.h>
#include <pcl_semantic/registration/icp_core.h>
#include <pcl_semantic/registration/icp_settings.h>
#include <pcl_semantic/registration/label_aware_normals.h>
#include <pcl_semantic/registration/point_to_plane_estimation.h>
#include <pcl_semantic/registration/detail/lazy_kd_tree.h>
#include <pcl_semantic/registration/prepared_target.h>
#include <pcl_semantic/registration/registration_result.h>
#include <pcl_semantic/registration/detail/source_subset.h>
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/search/kd_tree_forest.h>

#include <pcl/registration/registration.h>

#include <limits>
#include <memory>
#include <vector>

namespace pcl_semantic
{
/// A pcl::Registration for labelled points (PointXYZSemantic, pcl::PointXYZL,
/// pcl::PointXYZRGBL): setInputSource / setInputTarget / align(output, guess) as for
/// pcl::IterativeClosestPoint. A thin adaptor: it translates its settings and PCL's members
/// into IcpSettings at align() time and runs alignToTarget (icp_align.h) against a
/// PreparedTarget it keeps between align() calls; a program without pcl::Registration calls
/// those two directly.
///
/// Each iteration pairs every source point (moved by the current estimate) with the closest
/// target point of the same label, searched with d_max as the search bound, and estimates a new
/// transform from the ORIGINAL source points and their current partners, so the source cloud is
/// never copied per iteration. What the estimate minimises is the error metric
/// (setErrorMetric):
/// - ErrorMetric::PointToPlane (default): each pair's distance along the partner's surface
///   normal, the normals from the target's labels and local geometry (LabelAwareNormals,
///   computed with the trees), robustly weighted, one Gauss–Newton step per iteration
///   (PointToPlaneEstimation). The coarse schedule steps (those whose d_max is not the last
///   step's) use point to point (setCoarseStepsPointToPoint): from far off, every pair pulls
///   towards its partner, along walls too, where a plane's pair only pulls along its normal.
/// - ErrorMetric::PointToPoint (the paper's): E(R, t) = 1/N Σ ‖m_i − (R d_i + t)‖² (eq. 2),
///   solved by the transformation estimator (default ArunTransformationEstimation, Arun et al.).
///
/// d_max schedule (DistanceSchedule): until setMaxDistanceSchedule or
/// setMaxCorrespondenceDistance is called, the metric's DistanceSchedule::withGuess: 0.3 m for
/// iterations 0..4 (point to point), then 0.25 m (point to plane), or 0.15 m for iterations
/// 0..14, then 0.05 m (point to point, the paper's).
/// Convergence (ConvergenceRule): at the LAST schedule step, the change of the estimate
/// between two iterations is below the translation AND rotation epsilons (defaults 0.1 mm,
/// 0.001 rad), or the mean squared pair distance changed by at most the relative epsilon
/// (default 1e-6). Passing the test at an earlier step moves on to the next step at once
/// (setAdvanceOnConvergence(false) keeps the paper's fixed iteration counts). Reaching the
/// iteration cap (default 50) is NOT convergence: hasConverged() is false.
///
/// Two additions to the paper, both switchable: Besl–McKay acceleration (on by default, see
/// BeslMcKayAcceleration) and a source subset first (on by default with point to plane, see
/// SourceSubset: every 8th source point until the last d_max settles under 5× the epsilons,
/// then all points).
///
/// The target is prepared (PreparedTarget) once per setInputTarget(); repeated align() calls
/// reuse it while the target settings stay as they were. Artefact points (robot, scanner mount) are never paired unless setMatchArtefacts().
/// Pairing runs in parallel over the source points (OpenMP); results are deterministic.
///
/// What the inherited pcl::Registration settings do (PCL's setters are not virtual, so each
/// is read in align(); align() throws InputError for those this class cannot honour):
/// - setMaxCorrespondenceDistance(d): the one-step schedule {0, d}. The last one set wins:
///   a later setMaxDistanceSchedule replaces it, and writes the schedule's last d_max into
///   PCL's value (getMaxCorrespondenceDistance() returns it). Setting exactly the value PCL's
///   member already holds is not seen as a change.
/// - setMaximumIterations: the iteration cap.
/// - setTransformationEpsilon(e) (PCL: squared translation, m²): translation epsilon √e.
/// - setTransformationRotationEpsilon(c) (PCL: cosine of the angle): rotation epsilon
///   acos(c); c <= 0 means 1 − transformation epsilon, as in pcl::IterativeClosestPoint.
/// - setEuclideanFitnessEpsilon(e): relative MSE epsilon e (< 0: off), which is what
///   pcl::IterativeClosestPoint makes of it (DefaultConvergenceCriteria::setRelativeMSE).
///   setConvergenceEpsilons / setConvergenceRule write these three PCL members too, so for
///   each epsilon the last one set wins.
/// - addCorrespondenceRejector: honoured as in pcl::IterativeClosestPoint: each iteration the
///   rejectors run in order on the pairs, before estimation, with the moved source / the
///   target as PCLPointCloud2 where they require points; a rejector that requires normals
///   makes align() throw (labelled points have none).
/// - registerVisualizationCallback: called each iteration as pcl::IterativeClosestPoint does
///   (the source moved by the new estimate, the paired source and target indices).
/// - getFitnessScore (PCL's, not virtual): label-blind, against all finite target points in
///   an exact kd-tree built on its first call (LazyKdTree as tree_); as PCL, max_range is
///   compared with the SQUARED distance. The label-aware score is getSemanticFitnessScore.
/// - setTransformationEstimation: used by the point-to-point metric; with the point-to-plane
///   metric align() throws unless it is an ArunTransformationEstimation (PointToPlaneEstimation
///   is then used instead; configure it with setPointToPlaneOptions).
/// - setCorrespondenceEstimation: align() throws (pairs are this class's own; use
///   pcl::IterativeClosestPoint with SemanticCorrespondenceEstimation for PCL's loop).
/// - setSearchMethodTarget / setSearchMethodSource with another tree, setPointRepresentation:
///   align() throws (the trees are this class's own; use setBucketSize / setSearchMode).
/// - setRANSACIterations / setRANSACOutlierRejectionThreshold: not used, as in
///   pcl::IterativeClosestPoint.
///
/// Errors: InputError for a missing / empty / all-NaN source or target.
template <typename PointT, typename Scalar = float>
class SemanticIterativeClosestPoint : public pcl::Registration<PointT, PointT, Scalar>
{
public:
  using Base = pcl::Registration<PointT, PointT, Scalar>;
  using typename Base::Matrix4;
  using typename Base::PointCloudSource;
  using typename Base::PointCloudTarget;
  using typename Base::PointCloudTargetConstPtr;
  using Ptr = std::shared_ptr<SemanticIterativeClosestPoint<PointT, Scalar>>;
  using ConstPtr = std::shared_ptr<const SemanticIterativeClosestPoint<PointT, Scalar>>;
  using Tree = ApproximateKdTree<PointT>;
  using Forest = KdTreeForest<PointT>;
  using SearchMode = IcpSearchMode;
  using DistanceStep = pcl_semantic::DistanceStep;

  SemanticIterativeClosestPoint();

  /// Throws InputError for a null or empty cloud (pcl::Registration would ignore it).
  void setInputTarget(const PointCloudTargetConstPtr& cloud) override;
  void setInputSource(const typename Base::PointCloudSourceConstPtr& cloud) override;

  /// All settings at once (the PCL members they stand for are written too: the iteration
  /// cap, the minimum pairs, d_max and the three epsilons); the schedule and subset given
  /// no longer follow the metric.
  void setSettings(const IcpSettings& settings);
  /// The settings align() uses: ours with PCL's members, set since, applied.
  IcpSettings getSettings() const { return settingsInForce(); }

  /// Pair only points of equal labels (default) or use one tree of all points (false: the
  /// paper's "kd-trees" rows).
  void setSemantic(bool semantic) { settings_.semantic = semantic; }
  bool getSemantic() const { return settings_.semantic; }
  void setSearchMode(SearchMode mode) { settings_.search_mode = mode; }
  SearchMode getSearchMode() const { return settings_.search_mode; }
  /// Points per leaf bucket of the kd-trees (rebuilds on the next align()).
  void setBucketSize(int bucket_size);
  int getBucketSize() const { return settings_.bucket_size; }
  /// Steps must start at iteration 0, have increasing first_iteration and d_max > 0
  /// (InputError). Replaces an earlier setMaxCorrespondenceDistance.
  void setMaxDistanceSchedule(const std::vector<DistanceStep>& schedule);
  /// The schedule align() uses: the last set, or {0, d} after setMaxCorrespondenceDistance(d).
  std::vector<DistanceStep> getMaxDistanceSchedule() const { return scheduleInForce().steps(); }
  /// Source labels without a target tree: skip those points (default) or search all points.
  void setMissingLabelPolicy(MissingLabelPolicy policy) { settings_.missing_label_policy = policy; }
  MissingLabelPolicy getMissingLabelPolicy() const { return settings_.missing_label_policy; }
  void setMatchArtefacts(bool match) { settings_.match_artefacts = match; }
  bool getMatchArtefacts() const { return settings_.match_artefacts; }
  /// Translation (m), rotation (rad) and relative MSE epsilons, all >= 0 (InputError).
  void setConvergenceEpsilons(double translation, double rotation, double relative_mse);
  /// The whole rule (also the absolute MSE epsilon and advance_on_convergence).
  void setConvergenceRule(const ConvergenceRule& rule);
  /// The rule align() uses, with the PCL epsilons set since applied.
  ConvergenceRule getConvergenceRule() const { return ruleInForce(); }
  void setAdvanceOnConvergence(bool advance) { settings_.convergence.advance_on_convergence = advance; }
  /// Besl–McKay acceleration of the parameter updates (default on).
  void setAcceleration(bool accelerate) { settings_.acceleration = accelerate; }
  bool getAcceleration() const { return settings_.acceleration; }
  /// A source subset first (SourceSubset): every stride-th source point under looser epsilons
  /// until the last d_max settles, then all points under the rule's; stride 1: all points
  /// throughout, as setPaperPreset sets. Until it is set it follows the metric: stride 8 and
  /// epsilons ×5 for point to plane, none for point to point (the stride and scale were
  /// measured for point to plane only). Throws InputError for a stride < 1 or a scale < 1.
  void setSourceSubset(const SourceSubset& source_subset);
  /// The subset align() uses: the last set, or the metric's (IcpSettings::sourceSubsetFor).
  SourceSubset getSourceSubset() const { return settings_.source_subset; }
  /// What each iteration minimises (default ErrorMetric::PointToPlane; setPaperPreset sets the
  /// paper's PointToPoint). While no schedule was set, the schedule follows the metric
  /// (IcpSettings::setMetric).
  void setErrorMetric(ErrorMetric metric);
  ErrorMetric getErrorMetric() const { return settings_.metric; }
  /// How the point-to-plane metric finds the target's surfaces (recomputed on the next align()).
  void setNormalOptions(const typename LabelAwareNormals<PointT>::Options& options);
  const typename LabelAwareNormals<PointT>::Options& getNormalOptions() const { return settings_.normals; }
  /// The point-to-plane estimator's settings (point weight ε, kernel scale).
  void setPointToPlaneOptions(const typename PointToPlaneEstimation<PointT, Scalar>::Options& options);
  const typename PointToPlaneEstimation<PointT, Scalar>::Options&
  getPointToPlaneOptions() const { return settings_.point_to_plane; }
  /// Point-to-plane metric: the steps whose d_max is not the last step's use point to point
  /// (default true).
  void setCoarseStepsPointToPoint(bool point_to_point) { settings_.coarse_steps_point_to_point = point_to_point; }
  bool getCoarseStepsPointToPoint() const { return settings_.coarse_steps_point_to_point; }
  /// The target's surfaces the point-to-plane metric used in the last align() (empty before, or
  /// with the point-to-point metric).
  const std::vector<SurfaceNormal>& getTargetNormals() const;

  /// Threads for the pairing and for an ArunTransformationEstimation (the default estimator),
  /// 0 = the default: OpenMP's, less the cores other processes keep busy (threadsToUse, see
  /// thread_budget.h); a count > 0 is used as it is.
  void setNumberOfThreads(int threads) { settings_.threads = threads; }

  /// Mean squared distance from the aligned source points to their same-label nearest target
  /// point within max_range (m; exact search), or to the nearest of the one tree with
  /// setSemantic(false). std::numeric_limits<double>::max() when no point has a partner.
  double getSemanticFitnessScore(double max_range = std::numeric_limits<double>::max());

  /// Statistics of the last align().
  const RegistrationResult& getResult() const { return result_; }

  /// Bytes kept for the target between align() calls: its search trees with their index lists,
  /// and its normals (not the clouds).  0 before the first align().  What one align() adds on
  /// top, for as long as it runs, is per source point: a search hint (28 B), a pair (12 B) and
  /// an index (4 B).
  std::size_t getTargetMemoryBytes() const;

protected:
  using Base::converged_;
  using Base::corr_dist_threshold_;
  using Base::correspondence_estimation_;
  using Base::correspondence_rejectors_;
  using Base::euclidean_fitness_epsilon_;
  using Base::final_transformation_;
  using Base::indices_;
  using Base::input_;
  using Base::max_iterations_;
  using Base::min_number_correspondences_;
  using Base::nr_iterations_;
  using Base::previous_transformation_;
  using Base::reg_name_;
  using Base::target_;
  using Base::transformation_;
  using Base::transformation_epsilon_;
  using Base::transformation_estimation_;
  using Base::transformation_rotation_epsilon_;
  using Base::tree_;
  using Base::tree_reciprocal_;
  using Base::update_visualizer_;

  void computeTransformation(PointCloudSource& output, const Matrix4& guess) override;

private:
  /// The target prepared under `settings`: the kept one if it fits, else a new one
  /// (`build_ms` its time, else 0).
  const PreparedTarget<PointT>& prepare(const IcpSettings& settings, double& build_ms);
  /// Throws InputError for the pcl::Registration settings this class does not honour.
  void checkPclSettings() const;
  /// settings_ with PCL's members applied where they were set since our setters wrote them:
  /// a PCL member that differs from what settings_ translates to was set through PCL.
  IcpSettings settingsInForce() const;
  DistanceSchedule scheduleInForce() const;
  ConvergenceRule ruleInForce() const;
  /// Writes settings_'s epsilons into PCL's members.
  void writePclEpsilons();
  typename IcpCore<Scalar>::Callbacks callbacks() const;
  /// The correspondence rejectors on pairs made at `pose` (PCL's ICP order).
  void reject(const Matrix4& pose, LabelPairs& pairs) const;
  /// The visualization callback with the source moved by `estimate`.
  void visualize(const Matrix4& estimate, const pcl::Correspondences& pairs) const;

  /// Everything but PCL's own members (iteration cap, minimum pairs, d_max, epsilons), which
  /// stay PCL's and are read at align() time.
  IcpSettings settings_;
  bool subset_follows_metric_ = true;   ///< no subset set yet: the metric's default
  bool schedule_follows_metric_ = true; ///< no schedule set yet: the metric's default
  typename PreparedTarget<PointT>::ConstPtr prepared_; ///< of target_, kept between align() calls
  typename LazyKdTree<PointT>::Ptr fitness_tree_;            ///< tree_, for PCL's getFitnessScore
  typename Base::KdTreeReciprocalPtr own_reciprocal_tree_;    ///< tree_reciprocal_ as constructed
  /// tree_'s point representation as constructed: Registration::align hands it a user's
  /// setPointRepresentation (the member itself is private).
  typename Tree::PointRepresentationConstPtr own_representation_;
  pcl::PCLPointCloud2::Ptr target_blob_;                      ///< for rejectors needing target points
  RegistrationResult result_;
};
} // namespace pcl_semantic

#ifdef PCL_NO_PRECOMPILE
#include <pcl_semantic/registration/impl/semantic_icp.hpp>
#else
#include <pcl_semantic/common/detail/point_type_lists.h>
#define PCL_INSTANTIATE_ExternSemanticIterativeClosestPoint(T) extern template class pcl_semantic::SemanticIterativeClosestPoint<T, float>;
PCL_INSTANTIATE(ExternSemanticIterativeClosestPoint, PCL_SEMANTIC_LABELLED_POINT_TYPES)
#endif
