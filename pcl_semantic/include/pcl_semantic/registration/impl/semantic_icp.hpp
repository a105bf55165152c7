#pragma once

#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/registration/arun_transformation_estimation.h>
#include <pcl_semantic/common/run_both.h>
#include <pcl_semantic/registration/same_label_pairing.h>
#include <pcl_semantic/registration/semantic_icp.h>

#include <pcl/common/transforms.h>
#include <pcl/conversions.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

namespace pcl_semantic
{
template <typename PointT, typename Scalar>
SemanticIterativeClosestPoint<PointT, Scalar>::SemanticIterativeClosestPoint()
{
  reg_name_ = "SemanticIterativeClosestPoint";
  max_iterations_ = 50;
  // Arun's SVD estimate (a TransformationEstimationSVD, one pass over the pairs).
  transformation_estimation_.reset(new ArunTransformationEstimation<PointT, PointT, Scalar>());
  // pcl::Registration's tree_ is only searched by its getFitnessScore: built on that first
  // call, not by Registration::initCompute (a FLANN tree would cost more than our whole
  // registration). Recomputed, so that align() hands it a point representation to see.
  fitness_tree_.reset(new LazyKdTree<PointT>());
  this->setSearchMethodTarget(fitness_tree_, false);
  own_reciprocal_tree_ = tree_reciprocal_;
  own_representation_ = fitness_tree_->getPointRepresentation();
  setMaxDistanceSchedule(DistanceSchedule::withGuess(error_metric_).steps());
  schedule_follows_metric_ = true;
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
  trees_outdated_ = true;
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
SemanticIterativeClosestPoint<PointT, Scalar>::setSemantic(bool semantic)
{
  if (semantic != semantic_)
    trees_outdated_ = true;
  semantic_ = semantic;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setSourceSubset(const SourceSubset& source_subset)
{
  source_subset.validate();
  source_subset_ = source_subset;
  subset_follows_metric_ = false;
}

template <typename PointT, typename Scalar>
SourceSubset
SemanticIterativeClosestPoint<PointT, Scalar>::getSourceSubset() const
{
  if (!subset_follows_metric_)
    return source_subset_;
  return error_metric_ == ErrorMetric::PointToPlane ? SourceSubset() : SourceSubset{1, 1.0};
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setBucketSize(int bucket_size)
{
  if (bucket_size < 1)
    throw InputError("SemanticIterativeClosestPoint: bucket size must be >= 1, got " +
                     std::to_string(bucket_size));
  bucket_size_ = bucket_size;
  trees_outdated_ = true;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setMaxDistanceSchedule(const std::vector<DistanceStep>& schedule)
{
  schedule_ = DistanceSchedule(schedule);
  schedule_follows_metric_ = false;
  // PCL's value follows, so a later setMaxCorrespondenceDistance is seen as a change.
  corr_dist_threshold_ = schedule_corr_dist_ = schedule_.finalMaxDistance();
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setErrorMetric(ErrorMetric metric)
{
  if (metric != error_metric_)
    trees_outdated_ = true; // the point-to-plane metric needs the target's normals
  error_metric_ = metric;
  if (schedule_follows_metric_ && corr_dist_threshold_ == schedule_corr_dist_) {
    setMaxDistanceSchedule(DistanceSchedule::withGuess(metric).steps());
    schedule_follows_metric_ = true;
  }
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setNormalOptions(const typename LabelAwareNormals<PointT>::Options& options)
{
  normals_.setOptions(options);
  trees_outdated_ = true;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setPointToPlaneOptions(
    const typename PointToPlaneEstimation<PointT, Scalar>::Options& options)
{
  plane_estimation_.setOptions(options);
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setMissingLabelPolicy(MissingLabelPolicy policy)
{
  missing_label_policy_ = policy;
  trees_outdated_ = true;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setMatchArtefacts(bool match)
{
  match_artefacts_ = match;
  trees_outdated_ = true;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setConvergenceEpsilons(double translation, double rotation,
                                                                      double relative_mse)
{
  if (!(translation >= 0) || !(rotation >= 0) || !(relative_mse >= 0))
    throw InputError("SemanticIterativeClosestPoint: convergence epsilons must be >= 0");
  rule_.translation_epsilon = translation;
  rule_.rotation_epsilon = rotation;
  rule_.relative_mse_epsilon = relative_mse;
  writePclEpsilons();
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setConvergenceRule(const ConvergenceRule& rule)
{
  rule.validate();
  rule_ = rule;
  writePclEpsilons();
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::writePclEpsilons()
{
  transformation_epsilon_ = written_transformation_epsilon_ = rule_.translation_epsilon * rule_.translation_epsilon;
  transformation_rotation_epsilon_ = written_rotation_epsilon_ = std::cos(rule_.rotation_epsilon);
  euclidean_fitness_epsilon_ = written_fitness_epsilon_ = rule_.relative_mse_epsilon;
}

template <typename PointT, typename Scalar>
DistanceSchedule
SemanticIterativeClosestPoint<PointT, Scalar>::scheduleInForce() const
{
  if (corr_dist_threshold_ == schedule_corr_dist_)
    return schedule_;
  if (!(corr_dist_threshold_ > 0) || !std::isfinite(corr_dist_threshold_))
    throw InputError("SemanticIterativeClosestPoint: setMaxCorrespondenceDistance needs a finite distance > 0 "
                     "(it sets the one-step d_max schedule), got " + std::to_string(corr_dist_threshold_));
  return DistanceSchedule::constant(corr_dist_threshold_);
}

template <typename PointT, typename Scalar>
ConvergenceRule
SemanticIterativeClosestPoint<PointT, Scalar>::ruleInForce() const
{
  ConvergenceRule rule = rule_;
  if (transformation_epsilon_ != written_transformation_epsilon_) {
    if (!(transformation_epsilon_ >= 0))
      throw InputError("SemanticIterativeClosestPoint: setTransformationEpsilon needs a squared translation "
                       ">= 0 (m²), got " + std::to_string(transformation_epsilon_));
    rule.translation_epsilon = std::sqrt(transformation_epsilon_);
  }
  if (transformation_rotation_epsilon_ != written_rotation_epsilon_) {
    // PCL's ICP: a cosine <= 0 means "not set", 1 − transformation epsilon is used then.
    const double cos_angle =
        transformation_rotation_epsilon_ > 0 ? transformation_rotation_epsilon_ : 1.0 - transformation_epsilon_;
    if (std::isnan(cos_angle))
      throw InputError("SemanticIterativeClosestPoint: setTransformationRotationEpsilon needs a cosine, got nan");
    rule.rotation_epsilon = std::acos(std::min(1.0, std::max(-1.0, cos_angle)));
  }
  if (euclidean_fitness_epsilon_ != written_fitness_epsilon_) {
    if (std::isnan(euclidean_fitness_epsilon_))
      throw InputError("SemanticIterativeClosestPoint: setEuclideanFitnessEpsilon needs a number, got nan");
    rule.relative_mse_epsilon = euclidean_fitness_epsilon_; // < 0 (PCL's default): off
  }
  return rule;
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
  if (error_metric_ == ErrorMetric::PointToPlane &&
      !std::dynamic_pointer_cast<ArunTransformationEstimation<PointT, PointT, Scalar>>(transformation_estimation_))
    throw InputError(name + "setTransformationEstimation is for the point-to-point metric; the point-to-plane "
                     "metric estimates with its own PointToPlaneEstimation (setPointToPlaneOptions)");
  for (const auto& rejector : correspondence_rejectors_)
    if (rejector->requiresSourceNormals() || rejector->requiresTargetNormals())
      throw InputError(name + "addCorrespondenceRejector: " + rejector->getClassName() +
                       " needs normals, which labelled points do not have");
}

template <typename PointT, typename Scalar>
double
SemanticIterativeClosestPoint<PointT, Scalar>::getSemanticFitnessScore(double max_range)
{
  if (!input_ || !target_)
    throw InputError("SemanticIterativeClosestPoint: getSemanticFitnessScore needs source and target");
  if (trees_outdated_)
    buildTrees();
  PairingQuery query;
  query.mode = KdSearchMode::Exact;
  query.max_distance = max_range;
  query.match_artefacts = match_artefacts_;
  query.threads = threads_;
  const Eigen::Matrix4f pose = final_transformation_.template cast<float>();
  const LabelPairs pairs = semantic_ ? pairSameLabel(forest_, *input_, pose, query)
                                     : pairClosest(*single_tree_, *input_, pose, query);
  double sum = 0.0;
  for (const auto& c : pairs.pairs)
    sum += c.distance;
  return pairs.pairs.empty() ? std::numeric_limits<double>::max() : sum / pairs.pairs.size();
}

template <typename PointT, typename Scalar>
std::size_t
SemanticIterativeClosestPoint<PointT, Scalar>::getTargetMemoryBytes() const
{
  std::size_t bytes = target_normals_.capacity() * sizeof(SurfaceNormal);
  if (single_tree_) {
    const pcl::IndicesConstPtr& indices = single_tree_->getIndices();
    bytes += single_tree_->getMemoryBytes() + (indices ? indices->capacity() * sizeof(pcl::index_t) : 0);
  }
  else
    bytes += forest_.getMemoryBytes();
  return bytes;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::buildTrees()
{
  // Target points taking part: finite, and not on the robot unless asked for.
  pcl::IndicesPtr usable(new pcl::Indices);
  usable->reserve(target_->size());
  for (std::size_t i = 0; i < target_->size(); ++i) {
    const PointT& p = (*target_)[i];
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
        (match_artefacts_ || p.label != static_cast<std::uint32_t>(SemanticLabel::Artefact)))
      usable->push_back(static_cast<pcl::index_t>(i));
  }
  if (usable->empty())
    throw InputError("SemanticIterativeClosestPoint: the target has no finite, matchable points");
  // Only the trees this mode searches: the forest, or one tree of all points. The normals
  // need no tree: both are built at once when there are two threads.
  auto build_search = [&] {
    if (semantic_) {
      single_tree_.reset();
      forest_.setBucketSize(bucket_size_);
      forest_.setMissingLabelPolicy(missing_label_policy_);
      std::vector<std::uint32_t> excluded;
      if (!match_artefacts_)
        excluded.push_back(static_cast<std::uint32_t>(SemanticLabel::Artefact));
      forest_.setExcludedLabels(excluded);
      forest_.setInputCloud(target_);
    }
    else {
      single_tree_.reset(new Tree());
      single_tree_->setBucketSize(bucket_size_);
      single_tree_->setInputCloud(target_, usable);
    }
  };
  auto build_normals = [&] {
    std::vector<SurfaceNormal>().swap(target_normals_); // not kept beside the new ones
    if (error_metric_ == ErrorMetric::PointToPlane)
      target_normals_ = normals_.compute(*target_);
    else
      target_normals_.clear();
  };
  runBoth(threads_, build_search, build_normals);
  target_points_ = usable->size();
  trees_outdated_ = false;
}

template <typename PointT, typename Scalar>
IcpCore<Scalar>
SemanticIterativeClosestPoint<PointT, Scalar>::makeCore() const
{
  IcpCore<Scalar> core;
  core.schedule = scheduleInForce();
  core.convergence = ruleInForce();
  core.search_mode = search_mode_;
  core.exact_refinement = exact_refinement_;
  core.source_subset = getSourceSubset();
  core.max_iterations = max_iterations_;
  core.min_pairs = min_number_correspondences_;
  core.pairing.indices = indices_.get();
  core.pairing.match_artefacts = match_artefacts_;
  core.pairing.threads = threads_;
  return core;
}

template <typename PointT, typename Scalar>
typename IcpCore<Scalar>::Pairer
SemanticIterativeClosestPoint<PointT, Scalar>::pairer() const
{
  if (semantic_)
    return [this](const Eigen::Matrix4f& pose, const PairingQuery& query) {
      return pairSameLabel(forest_, *input_, pose, query);
    };
  return [this](const Eigen::Matrix4f& pose, const PairingQuery& query) {
    return pairClosest(*single_tree_, *input_, pose, query);
  };
}

template <typename PointT, typename Scalar>
typename IcpCore<Scalar>::Estimator
SemanticIterativeClosestPoint<PointT, Scalar>::estimator()
{
  // The default estimator sums in parallel: with the pairing's thread count.
  if (auto arun = std::dynamic_pointer_cast<ArunTransformationEstimation<PointT, PointT, Scalar>>(
          transformation_estimation_))
    arun->setNumberOfThreads(threads_);
  if (error_metric_ == ErrorMetric::PointToPlane) {
    plane_estimation_.setNumberOfThreads(threads_);
    // Coarse steps point to point: every step whose d_max is not the last step's.
    const double final_distance = scheduleInForce().finalMaxDistance();
    const bool coarse_point_to_point = coarse_point_to_point_;
    return [this, final_distance, coarse_point_to_point](const pcl::Correspondences& pairs, const Matrix4& current,
                                                         double max_distance, Matrix4& transform) {
      if (coarse_point_to_point && max_distance != final_distance)
        transformation_estimation_->estimateRigidTransformation(*input_, *target_, pairs, transform);
      else
        plane_estimation_.estimate(*input_, *target_, target_normals_, pairs, current, max_distance, transform);
    };
  }
  return [this](const pcl::Correspondences& pairs, const Matrix4&, double, Matrix4& transform) {
    transformation_estimation_->estimateRigidTransformation(*input_, *target_, pairs, transform);
  };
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
  IcpCore<Scalar> core = makeCore();
  double build_ms = 0.0;
  if (trees_outdated_) {
    const Stopwatch build_start;
    buildTrees();
    build_ms = build_start.elapsedMs();
  }
  target_blob_.reset(new pcl::PCLPointCloud2);
  for (const auto& rejector : correspondence_rejectors_)
    if (rejector->requiresTargetPoints() && target_blob_->data.empty())
      pcl::toPCLPointCloud2(*target_, *target_blob_);

  // Source points taking part, fixed for the whole run.
  const pcl::Indices source = semantic_ ? SameLabelPairing<PointT>::pairable(forest_, *input_, core.pairing)
                                        : SameLabelPairing<PointT>::pairable(*single_tree_, *input_, core.pairing);
  if (source.empty())
    throw InputError("SemanticIterativeClosestPoint: no source point has a partner label in the "
                     "target (or the source has no finite points)");
  core.pairing.indices = &source;
  const BeslMcKayAcceleration<Scalar> acceleration(BeslMcKayAcceleration<Scalar>::leverOf(*input_, source),
                                                   accelerate_);
  Matrix4 estimate;
  result_ = core.align(pairer(), estimator(), acceleration, guess, estimate, callbacks());
  result_.build_ms = build_ms;
  result_.source_points = source.size();
  result_.target_points = target_points_;

  converged_ = result_.converged;
  nr_iterations_ = result_.iterations;
  previous_transformation_ = transformation_;
  transformation_ = estimate;
  final_transformation_ = estimate;
  pcl::transformPointCloud(output, output, final_transformation_); // align() copied the source in
  result_.time_ms = start.elapsedMs();
}
} // namespace pcl_semantic
