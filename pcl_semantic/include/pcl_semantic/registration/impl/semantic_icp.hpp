#pragma once

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/stopwatch.h>
#include <pcl_semantic/registration/arun_transformation_estimation.h>
#include <pcl_semantic/registration/icp_align.h>
#include <pcl_semantic/registration/semantic_icp.h>

#include <pcl/common/transforms.h>
#include <pcl/conversions.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace pcl_semantic
{
template <typename PointT, typename Scalar>
SemanticIterativeClosestPoint<PointT, Scalar>::SemanticIterativeClosestPoint()
{
  reg_name_ = "SemanticIterativeClosestPoint";
  max_iterations_ = settings_.max_iterations;
  min_number_correspondences_ = static_cast<unsigned int>(settings_.min_pairs);
  // Arun's SVD estimate (a TransformationEstimationSVD, one pass over the pairs).
  transformation_estimation_.reset(new ArunTransformationEstimation<PointT, PointT, Scalar>());
  // pcl::Registration's tree_ is only searched by its getFitnessScore: built on that first
  // call, not by Registration::initCompute (a FLANN tree would cost more than our whole
  // registration). Recomputed, so that align() hands it a point representation to see.
  fitness_tree_.reset(new LazyKdTree<PointT>());
  this->setSearchMethodTarget(fitness_tree_, false);
  own_reciprocal_tree_ = tree_reciprocal_;
  own_representation_ = fitness_tree_->getPointRepresentation();
  corr_dist_threshold_ = settings_.schedule.finalMaxDistance();
  writePclEpsilons();
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setInputTarget(const PointCloudTargetConstPtr& cloud)
{
  // pcl::Registration only logs and ignores an empty cloud: that would silently keep the old one.
  if (!cloud || cloud->empty())
    throw InputError("SemanticIterativeClosestPoint: the target cloud is empty");
  Base::setInputTarget(cloud);
  fitness_tree_->setInputCloud(cloud); // cheap: builds on first use
  prepared_.reset();
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setInputSource(const typename Base::PointCloudSourceConstPtr& cloud)
{
  if (!cloud || cloud->empty())
    throw InputError("SemanticIterativeClosestPoint: the source cloud is empty");
  Base::setInputSource(cloud);
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setSettings(const IcpSettings& settings)
{
  settings.validate();
  settings_ = settings;
  subset_follows_metric_ = schedule_follows_metric_ = false;
  max_iterations_ = settings.max_iterations;
  min_number_correspondences_ = static_cast<unsigned int>(settings.min_pairs);
  corr_dist_threshold_ = settings.schedule.finalMaxDistance();
  writePclEpsilons();
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setSourceSubset(const SourceSubset& source_subset)
{
  source_subset.validate();
  settings_.source_subset = source_subset;
  subset_follows_metric_ = false;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setBucketSize(int bucket_size)
{
  if (bucket_size < 1)
    throw InputError("SemanticIterativeClosestPoint: bucket size must be >= 1, got " +
                     std::to_string(bucket_size));
  settings_.bucket_size = bucket_size;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setMaxDistanceSchedule(const std::vector<DistanceStep>& schedule)
{
  settings_.schedule = DistanceSchedule(schedule);
  schedule_follows_metric_ = false;
  // PCL's value follows, so a later setMaxCorrespondenceDistance is seen as a change.
  corr_dist_threshold_ = settings_.schedule.finalMaxDistance();
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setErrorMetric(ErrorMetric metric)
{
  // The metric's defaults (IcpSettings::setMetric) for what was not set apart.
  const DistanceSchedule schedule = settings_.schedule;
  const SourceSubset subset = settings_.source_subset;
  const bool schedule_follows = schedule_follows_metric_ && corr_dist_threshold_ == schedule.finalMaxDistance();
  settings_.setMetric(metric);
  if (!subset_follows_metric_)
    settings_.source_subset = subset;
  if (schedule_follows)
    corr_dist_threshold_ = settings_.schedule.finalMaxDistance();
  else
    settings_.schedule = schedule;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setNormalOptions(const typename LabelAwareNormals<PointT>::Options& options)
{
  LabelAwareNormals<PointT>().setOptions(options); // throws for bad options
  settings_.normals = options;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setPointToPlaneOptions(
    const typename PointToPlaneEstimation<PointT, Scalar>::Options& options)
{
  PointToPlaneEstimation<PointT, Scalar>().setOptions(options); // throws for bad options
  settings_.point_to_plane = options;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setConvergenceEpsilons(double translation, double rotation,
                                                                      double relative_mse)
{
  if (!(translation >= 0) || !(rotation >= 0) || !(relative_mse >= 0))
    throw InputError("SemanticIterativeClosestPoint: convergence epsilons must be >= 0");
  settings_.convergence.translation_epsilon = translation;
  settings_.convergence.rotation_epsilon = rotation;
  settings_.convergence.relative_mse_epsilon = relative_mse;
  writePclEpsilons();
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setConvergenceRule(const ConvergenceRule& rule)
{
  rule.validate();
  settings_.convergence = rule;
  writePclEpsilons();
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::writePclEpsilons()
{
  const ConvergenceRule& rule = settings_.convergence;
  transformation_epsilon_ = rule.translation_epsilon * rule.translation_epsilon;
  transformation_rotation_epsilon_ = std::cos(rule.rotation_epsilon);
  euclidean_fitness_epsilon_ = rule.relative_mse_epsilon;
}

template <typename PointT, typename Scalar>
DistanceSchedule
SemanticIterativeClosestPoint<PointT, Scalar>::scheduleInForce() const
{
  if (corr_dist_threshold_ == settings_.schedule.finalMaxDistance())
    return settings_.schedule;
  if (!(corr_dist_threshold_ > 0) || !std::isfinite(corr_dist_threshold_))
    throw InputError("SemanticIterativeClosestPoint: setMaxCorrespondenceDistance needs a finite distance > 0 "
                     "(it sets the one-step d_max schedule), got " + std::to_string(corr_dist_threshold_));
  return DistanceSchedule::constant(corr_dist_threshold_);
}

template <typename PointT, typename Scalar>
ConvergenceRule
SemanticIterativeClosestPoint<PointT, Scalar>::ruleInForce() const
{
  // A PCL member that differs from what writePclEpsilons makes of ours was set through PCL.
  const ConvergenceRule& ours = settings_.convergence;
  ConvergenceRule rule = ours;
  if (transformation_epsilon_ != ours.translation_epsilon * ours.translation_epsilon) {
    if (!(transformation_epsilon_ >= 0))
      throw InputError("SemanticIterativeClosestPoint: setTransformationEpsilon needs a squared translation "
                       ">= 0 (m²), got " + std::to_string(transformation_epsilon_));
    rule.translation_epsilon = std::sqrt(transformation_epsilon_);
  }
  if (transformation_rotation_epsilon_ != std::cos(ours.rotation_epsilon)) {
    // PCL's ICP: a cosine <= 0 means "not set", 1 − transformation epsilon is used then.
    const double cos_angle =
        transformation_rotation_epsilon_ > 0 ? transformation_rotation_epsilon_ : 1.0 - transformation_epsilon_;
    if (std::isnan(cos_angle))
      throw InputError("SemanticIterativeClosestPoint: setTransformationRotationEpsilon needs a cosine, got nan");
    rule.rotation_epsilon = std::acos(std::min(1.0, std::max(-1.0, cos_angle)));
  }
  if (euclidean_fitness_epsilon_ != ours.relative_mse_epsilon) {
    if (std::isnan(euclidean_fitness_epsilon_))
      throw InputError("SemanticIterativeClosestPoint: setEuclideanFitnessEpsilon needs a number, got nan");
    rule.relative_mse_epsilon = euclidean_fitness_epsilon_; // < 0 (PCL's default): off
  }
  return rule;
}

template <typename PointT, typename Scalar>
IcpSettings
SemanticIterativeClosestPoint<PointT, Scalar>::settingsInForce() const
{
  IcpSettings settings = settings_;
  settings.schedule = scheduleInForce();
  settings.convergence = ruleInForce();
  settings.max_iterations = max_iterations_;
  settings.min_pairs = min_number_correspondences_;
  return settings;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::checkPclSettings() const
{
  const std::string name = "SemanticIterativeClosestPoint: ";
  if (correspondence_estimation_)
    throw InputError(name + "setCorrespondenceEstimation is not used (it pairs same-label nearest neighbours "
                     "in its own trees); use pcl::IterativeClosestPoint with SemanticCorrespondenceEstimation, "
                     "or with your estimation");
  if (tree_ != fitness_tree_)
    throw InputError(name + "setSearchMethodTarget is not used (it builds the target's trees itself); use "
                     "setBucketSize / setSearchMode");
  if (tree_reciprocal_ != own_reciprocal_tree_)
    throw InputError(name + "setSearchMethodSource is not used (there is no reciprocal search); use "
                     "setBucketSize / setSearchMode");
  if (tree_->getPointRepresentation() != own_representation_)
    throw InputError(name + "setPointRepresentation is not used (the trees search x, y, z)");
  if (!transformation_estimation_)
    throw InputError(name + "setTransformationEstimation was given no estimator");
  if (settings_.metric == ErrorMetric::PointToPlane &&
      !std::dynamic_pointer_cast<ArunTransformationEstimation<PointT, PointT, Scalar>>(transformation_estimation_))
    throw InputError(name + "setTransformationEstimation is for the point-to-point metric; the point-to-plane "
                     "metric estimates with its own PointToPlaneEstimation (setPointToPlaneOptions)");
  for (const auto& rejector : correspondence_rejectors_)
    if (rejector->requiresSourceNormals() || rejector->requiresTargetNormals())
      throw InputError(name + "addCorrespondenceRejector: " + rejector->getClassName() +
                       " needs normals, which labelled points do not have");
}

template <typename PointT, typename Scalar>
const PreparedTarget<PointT>&
SemanticIterativeClosestPoint<PointT, Scalar>::prepare(const IcpSettings& settings, double& build_ms)
{
  build_ms = 0.0;
  if (!prepared_ || !prepared_->fits(settings)) {
    prepared_.reset(); // not kept beside the new one
    prepared_ = std::make_shared<const PreparedTarget<PointT>>(target_, settings);
    build_ms = prepared_->buildMs();
  }
  return *prepared_;
}

template <typename PointT, typename Scalar>
const std::vector<SurfaceNormal>&
SemanticIterativeClosestPoint<PointT, Scalar>::getTargetNormals() const
{
  static const std::vector<SurfaceNormal> none;
  return prepared_ ? prepared_->normals() : none;
}

template <typename PointT, typename Scalar>
double
SemanticIterativeClosestPoint<PointT, Scalar>::getSemanticFitnessScore(double max_range)
{
  if (!input_ || !target_)
    throw InputError("SemanticIterativeClosestPoint: getSemanticFitnessScore needs source and target");
  double build_ms = 0.0;
  const PreparedTarget<PointT>& target = prepare(settings_, build_ms);
  PairingQuery query;
  query.mode = KdSearchMode::Exact;
  query.max_distance = max_range;
  query.match_artefacts = settings_.match_artefacts;
  query.threads = settings_.threads;
  const LabelPairs pairs = target.pair(*input_, final_transformation_.template cast<float>(), query);
  double sum = 0.0;
  for (const auto& c : pairs.pairs)
    sum += c.distance;
  return pairs.pairs.empty() ? std::numeric_limits<double>::max() : sum / pairs.pairs.size();
}

template <typename PointT, typename Scalar>
std::size_t
SemanticIterativeClosestPoint<PointT, Scalar>::getTargetMemoryBytes() const
{
  return prepared_ ? prepared_->memoryBytes() : 0;
}

template <typename PointT, typename Scalar>
typename IcpCore<Scalar>::Callbacks
SemanticIterativeClosestPoint<PointT, Scalar>::callbacks() const
{
  typename IcpCore<Scalar>::Callbacks callbacks;
  if (!correspondence_rejectors_.empty())
    callbacks.reject = [this](const Matrix4& pose, LabelPairs& pairs) { reject(pose, pairs); };
  if (update_visualizer_)
    callbacks.observe = [this](const Matrix4& estimate, const pcl::Correspondences& pairs) {
      visualize(estimate, pairs);
    };
  return callbacks;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::reject(const Matrix4& pose, LabelPairs& pairs) const
{
  pcl::PCLPointCloud2::Ptr source_blob;
  pcl::CorrespondencesPtr remaining(new pcl::Correspondences(std::move(pairs.pairs)));
  for (const auto& rejector : correspondence_rejectors_) {
    if (rejector->requiresSourcePoints()) {
      if (!source_blob) {
        PointCloudSource moved;
        pcl::transformPointCloud(*input_, moved, pose);
        source_blob.reset(new pcl::PCLPointCloud2);
        pcl::toPCLPointCloud2(moved, *source_blob);
      }
      rejector->setSourcePoints(source_blob);
    }
    if (rejector->requiresTargetPoints())
      rejector->setTargetPoints(target_blob_);
    pcl::CorrespondencesPtr kept(new pcl::Correspondences);
    rejector->setInputCorrespondences(remaining);
    rejector->getCorrespondences(*kept);
    remaining = kept;
  }
  pairs.pairs = std::move(*remaining);
  pairs.countLabels(*input_);
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::visualize(const Matrix4& estimate, const pcl::Correspondences& pairs) const
{
  PointCloudSource moved;
  pcl::transformPointCloud(*input_, moved, estimate);
  pcl::Indices source_indices, target_indices;
  source_indices.reserve(pairs.size());
  target_indices.reserve(pairs.size());
  for (const auto& c : pairs) {
    source_indices.push_back(c.index_query);
    target_indices.push_back(c.index_match);
  }
  update_visualizer_(moved, source_indices, *target_, target_indices);
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::computeTransformation(PointCloudSource& output, const Matrix4& guess)
{
  const Stopwatch start;
  result_ = RegistrationResult();
  if (!input_ || input_->empty())
    throw InputError("SemanticIterativeClosestPoint: the source cloud is empty");
  if (!target_ || target_->empty())
    throw InputError("SemanticIterativeClosestPoint: the target cloud is empty");
  checkPclSettings();
  const IcpSettings settings = settingsInForce();
  double build_ms = 0.0;
  const PreparedTarget<PointT>& target = prepare(settings, build_ms);
  target_blob_.reset(new pcl::PCLPointCloud2);
  for (const auto& rejector : correspondence_rejectors_)
    if (rejector->requiresTargetPoints() && target_blob_->data.empty())
      pcl::toPCLPointCloud2(*target_, *target_blob_);

  IcpHooks<PointT, Scalar> hooks;
  hooks.source_indices = indices_.get();
  hooks.point_to_point = transformation_estimation_;
  hooks.callbacks = callbacks();
  Matrix4 estimate;
  result_ = alignToTarget(*input_, target, guess, settings, estimate, hooks);
  result_.build_ms = build_ms;

  converged_ = result_.converged;
  nr_iterations_ = result_.iterations;
  previous_transformation_ = transformation_;
  transformation_ = estimate;
  final_transformation_ = estimate;
  pcl::transformPointCloud(output, output, final_transformation_); // align() copied the source in
  result_.time_ms = start.elapsedMs();
}
} // namespace pcl_semantic
