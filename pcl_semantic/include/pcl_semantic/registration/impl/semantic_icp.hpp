#pragma once

#include <pcl_semantic/registration/arun_transformation_estimation.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/registration/semantic_icp.h>

#include <pcl/common/transforms.h>
#include <pcl/registration/transformation_estimation_svd.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_semantic
{
namespace detail
{
inline double
millisecondsSince(std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}
} // namespace detail

template <typename PointT, typename Scalar>
SemanticIterativeClosestPoint<PointT, Scalar>::SemanticIterativeClosestPoint()
{
  reg_name_ = "SemanticIterativeClosestPoint";
  max_iterations_ = 50;
  // Arun's SVD estimate (a TransformationEstimationSVD, one pass over the pairs).
  transformation_estimation_.reset(new ArunTransformationEstimation<PointT, PointT, Scalar>());
  all_points_tree_.reset(new Tree());
  // Our trees replace pcl::Registration's FLANN tree: Registration::initCompute must not
  // build one (that alone would cost more than our whole registration).
  this->setSearchMethodTarget(all_points_tree_, true);
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::setInputTarget(const PointCloudTargetConstPtr& cloud)
{
  // pcl::Registration only logs and ignores an empty cloud: that would silently keep the old one.
  if (!cloud || cloud->empty())
    throw InputError("SemanticIterativeClosestPoint: the target cloud is empty");
  Base::setInputTarget(cloud);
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
double
SemanticIterativeClosestPoint<PointT, Scalar>::getFitnessScore(double max_range)
{
  if (!input_ || !target_)
    throw InputError("SemanticIterativeClosestPoint: getFitnessScore needs source and target");
  if (trees_outdated_)
    buildTrees();
  const Eigen::Matrix4f t = final_transformation_.template cast<float>();
  const float limit = static_cast<float>(std::min(max_range, 1e30));
  forest_.setMaxDistance(std::numeric_limits<float>::infinity());
  forest_.setSearchMode(KdSearchMode::Exact);
  all_points_tree_->setMaxDistance(std::numeric_limits<float>::infinity());
  all_points_tree_->setSearchMode(KdSearchMode::Exact);
  double sum = 0.0;
  std::size_t count = 0;
  for (const auto& p : *input_) {
    const Tree* tree = treeFor(p);
    if (!tree)
      continue;
    PointT q = p;
    q.getVector3fMap() = t.topLeftCorner<3, 3>() * p.getVector3fMap() + t.topRightCorner<3, 1>();
    int index;
    float sq_dist;
    if (tree->nearest(q, index, sq_dist) && sq_dist <= limit * limit) {
      sum += sq_dist;
      ++count;
    }
  }
  return count ? sum / count : std::numeric_limits<double>::max();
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
SemanticIterativeClosestPoint<PointT, Scalar>::setMaxDistanceSchedule(
    const std::vector<DistanceStep>& schedule)
{
  if (schedule.empty() || schedule.front().first_iteration != 0)
    throw InputError("SemanticIterativeClosestPoint: the d_max schedule must start at iteration 0");
  for (std::size_t i = 0; i < schedule.size(); ++i) {
    if (!(schedule[i].max_distance > 0.0) || !std::isfinite(schedule[i].max_distance))
      throw InputError("SemanticIterativeClosestPoint: d_max must be finite and > 0");
    if (i > 0 && schedule[i].first_iteration <= schedule[i - 1].first_iteration)
      throw InputError("SemanticIterativeClosestPoint: schedule steps must start at increasing iterations");
  }
  schedule_ = schedule;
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
SemanticIterativeClosestPoint<PointT, Scalar>::setConvergenceEpsilons(double translation,
                                                                      double rotation,
                                                                      double relative_mse)
{
  if (!(translation >= 0) || !(rotation >= 0) || !(relative_mse >= 0))
    throw InputError("SemanticIterativeClosestPoint: convergence epsilons must be >= 0");
  translation_epsilon_ = translation;
  rotation_epsilon_ = rotation;
  relative_mse_epsilon_ = relative_mse;
}

template <typename PointT, typename Scalar>
bool
SemanticIterativeClosestPoint<PointT, Scalar>::isMatchable(const PointT& p) const
{
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
         (match_artefacts_ || p.label != static_cast<std::uint32_t>(SemanticLabel::Artefact));
}

template <typename PointT, typename Scalar>
const typename SemanticIterativeClosestPoint<PointT, Scalar>::Tree*
SemanticIterativeClosestPoint<PointT, Scalar>::treeFor(const PointT& p) const
{
  if (!isMatchable(p))
    return nullptr;
  return semantic_ ? forest_.getTree(p.label) : all_points_tree_.get();
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::buildTrees()
{
  // Target points taking part: finite, and not on the robot unless asked for.
  pcl::IndicesPtr usable(new pcl::Indices);
  usable->reserve(target_->size());
  for (std::size_t i = 0; i < target_->size(); ++i)
    if (isMatchable((*target_)[i]))
      usable->push_back(static_cast<pcl::index_t>(i));
  if (usable->empty())
    throw InputError("SemanticIterativeClosestPoint: the target has no finite, matchable points");
  // Only the trees this mode searches: one of all points, or the forest.
  all_points_tree_->setBucketSize(bucket_size_);
  if (semantic_) {
    all_points_tree_->setInputCloud(PointCloudTargetConstPtr(new PointCloudTarget)); // empty: frees memory
    forest_.setBucketSize(bucket_size_);
    forest_.setMissingLabelPolicy(missing_label_policy_);
    std::vector<std::uint32_t> excluded;
    if (!match_artefacts_)
      excluded.push_back(static_cast<std::uint32_t>(SemanticLabel::Artefact));
    forest_.setExcludedLabels(excluded);
    forest_.setInputCloud(target_);
  }
  else
    all_points_tree_->setInputCloud(target_, usable);
  target_points_ = usable->size();
  trees_outdated_ = false;
}

template <typename PointT, typename Scalar>
void
SemanticIterativeClosestPoint<PointT, Scalar>::computeTransformation(PointCloudSource& output,
                                                                     const Matrix4& guess)
{
  const auto start = std::chrono::steady_clock::now();
  result_ = RegistrationResult();
  if (!input_ || input_->empty())
    throw InputError("SemanticIterativeClosestPoint: the source cloud is empty");
  if (!target_ || target_->empty())
    throw InputError("SemanticIterativeClosestPoint: the target cloud is empty");

  if (trees_outdated_) {
    const auto build_start = std::chrono::steady_clock::now();
    buildTrees();
    result_.build_ms = detail::millisecondsSince(build_start);
    result_.target_points = target_points_;
  }
  else
    result_.target_points = target_points_;

  // The default estimator sums in parallel: with the pairing's thread count.
  if (auto arun = std::dynamic_pointer_cast<ArunTransformationEstimation<PointT, PointT, Scalar>>(
          transformation_estimation_))
    arun->setNumberOfThreads(threads_);

  // Source points taking part, and the tree each one searches (fixed for the whole run).
  std::vector<int> source_index;
  std::vector<const Tree*> source_tree;
  source_index.reserve(indices_->size());
  source_tree.reserve(indices_->size());
  for (const auto idx : *indices_) {
    const Tree* tree = treeFor((*input_)[idx]);
    if (!tree)
      continue; // not matchable, or its label is absent from the target (policy Skip)
    source_index.push_back(static_cast<int>(idx));
    source_tree.push_back(tree);
  }
  result_.source_points = source_index.size();
  if (source_index.empty())
    throw InputError("SemanticIterativeClosestPoint: no source point has a partner label in the "
                     "target (or the source has no finite points)");

  const std::size_t n = source_index.size();
  std::vector<int> match(n, -1);
  std::vector<float> match_sq_dist(n, 0.f);
  std::vector<int> leaf_hint(n, -1);
  std::size_t cache_hits = 0, cache_queries = 0;
  pcl::Correspondences pairs;
  pairs.reserve(n);

  Matrix4 estimate = guess;
  converged_ = false;
  std::size_t step = 0;
  double previous_mse = std::numeric_limits<double>::max();
  result_.stop_reason = "iteration cap";
  KdSearchMode tree_mode =
      search_mode_ == SearchMode::Exact ? KdSearchMode::Exact : KdSearchMode::Approximate;
  bool refining = false; // the exact-search refinement after approximate convergence

  // Acceleration (Besl & McKay 1992, section IV-C): when consecutive updates of the 6D
  // parameters q = (L·rotation vector, translation) point the same way, ICP is creeping along
  // a valley; jump ahead by the geometric sum of the remaining steps. L (the RMS radius of the
  // source) makes radians comparable to metres.
  double radius_sq = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    radius_sq += (*input_)[source_index[i]].getVector3fMap().squaredNorm();
  const double lever = std::max(0.1, std::sqrt(radius_sq / n));
  auto parameters = [lever](const Matrix4& m) {
    Eigen::Matrix<double, 6, 1> q;
    const Eigen::AngleAxisd aa(Eigen::Matrix3d(m.template topLeftCorner<3, 3>().template cast<double>()));
    q.head<3>() = lever * aa.angle() * aa.axis();
    q.tail<3>() = m.template topRightCorner<3, 1>().template cast<double>();
    return q;
  };
  auto fromParameters = [lever](const Eigen::Matrix<double, 6, 1>& q) {
    Matrix4 m = Matrix4::Identity();
    const Eigen::Vector3d rv = q.head<3>() / lever;
    const double angle = rv.norm();
    const Eigen::Matrix3d r = angle > 0 ? Eigen::AngleAxisd(angle, rv / angle).toRotationMatrix()
                                        : Eigen::Matrix3d::Identity();
    m.template topLeftCorner<3, 3>() = r.template cast<Scalar>();
    m.template topRightCorner<3, 1>() = q.tail<3>().template cast<Scalar>();
    return m;
  };
  Eigen::Matrix<double, 6, 1> previous_q = parameters(guess), previous_dq = Eigen::Matrix<double, 6, 1>::Zero();

  int iteration = 0;
  for (; iteration < max_iterations_; ++iteration) {
    while (step + 1 < schedule_.size() && iteration >= schedule_[step + 1].first_iteration) {
      ++step;
      previous_mse = std::numeric_limits<double>::max();
    }
    const double d_max = schedule_[step].max_distance;
    const float d_max_sq = static_cast<float>(d_max * d_max);
    const Eigen::Matrix3f rotation = estimate.template topLeftCorner<3, 3>().template cast<float>();
    const Eigen::Vector3f translation = estimate.template topRightCorner<3, 1>().template cast<float>();

    // The search itself is bounded by d_max: unbounded searches slow down on small overlap.
    forest_.setMaxDistance(static_cast<float>(d_max));
    forest_.setSearchMode(tree_mode);
    all_points_tree_->setMaxDistance(static_cast<float>(d_max));
    all_points_tree_->setSearchMode(tree_mode);
    const auto search_start = std::chrono::steady_clock::now();
    std::size_t hits = 0;
    const int num = static_cast<int>(n);
#pragma omp parallel for schedule(static) reduction(+ : hits) num_threads(threads_ > 0 ? threads_ : omp_get_max_threads())
    for (int i = 0; i < num; ++i) {
      PointT query = (*input_)[source_index[i]];
      query.getVector3fMap() = rotation * query.getVector3fMap() + translation;
      int found = -1;
      float sq_dist = 0.f;
      if (search_mode_ == SearchMode::Cached && !refining) {
        bool hit = false;
        found = source_tree[i]->nearestApproximateCached(query, leaf_hint[i], sq_dist, hit);
        hits += hit ? 1 : 0;
      }
      else if (!source_tree[i]->nearest(query, found, sq_dist))
        found = -1;
      match[i] = found;
      match_sq_dist[i] = sq_dist;
    }
    const double search_ms = detail::millisecondsSince(search_start);
    result_.search_ms += search_ms;
    cache_hits += hits;
    cache_queries += (search_mode_ == SearchMode::Cached && !refining) ? n : 0;

    // Compact in source order: deterministic whatever the thread count.
    pairs.clear();
    RegistrationIteration stats;
    stats.max_distance = d_max;
    stats.exact_search = tree_mode == KdSearchMode::Exact;
    stats.search_ms = search_ms;
    double sum_sq = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (match[i] < 0 || match_sq_dist[i] > d_max_sq)
        continue;
      pairs.emplace_back(source_index[i], match[i], match_sq_dist[i]);
      sum_sq += match_sq_dist[i];
      const std::uint32_t label = (*input_)[source_index[i]].label;
      if (label < kNumLabels)
        ++stats.pairs_per_label[label];
    }
    stats.pairs = pairs.size();
    const double mse = pairs.empty() ? 0.0 : sum_sq / pairs.size(); // eq. (2) at pairing time
    stats.rms = std::sqrt(mse);
    result_.per_iteration.push_back(stats);
    if (pairs.size() < std::max<std::size_t>(3, min_number_correspondences_)) {
      result_.stop_reason = "too few pairs (" + std::to_string(pairs.size()) + ") within d_max " +
                            std::to_string(d_max) + " m";
      ++iteration;
      break;
    }

    // Total transform from the ORIGINAL source points to their partners (eq. 2, Arun's SVD).
    Matrix4 updated;
    const auto estimation_start = std::chrono::steady_clock::now();
    transformation_estimation_->estimateRigidTransformation(*input_, *target_, pairs, updated);
    result_.estimation_ms += detail::millisecondsSince(estimation_start);
    const Matrix4 increment = updated * estimate.inverse();
    estimate = updated;
    const Eigen::Matrix<double, 6, 1> q = parameters(updated);
    const Eigen::Matrix<double, 6, 1> dq = q - previous_q;
    previous_q = q;
    if (accelerate_ && previous_dq.norm() > 0 && dq.norm() > 0) {
      const double cos_between = dq.dot(previous_dq) / (dq.norm() * previous_dq.norm());
      const double ratio = dq.norm() / previous_dq.norm();
      if (cos_between > std::cos(10.0 * M_PI / 180.0) && ratio < 1.0) {
        const double lambda = std::min(ratio / (1.0 - ratio), 10.0); // Σ r^k, capped
        estimate = fromParameters(q + lambda * dq);
        previous_q = parameters(estimate);
        previous_dq.setZero(); // the jump itself is no ICP step
      }
      else
        previous_dq = dq;
    }
    else
      previous_dq = dq;
    const double moved = increment.template topRightCorner<3, 1>().norm();
    const double cos_angle =
        std::min(1.0, std::max(-1.0, 0.5 * (double(increment.template topLeftCorner<3, 3>().trace()) - 1.0)));
    const double turned = std::acos(cos_angle);
    const bool small_step = moved < translation_epsilon_ && turned < rotation_epsilon_;
    const bool mse_settled = previous_mse != std::numeric_limits<double>::max() &&
                             std::abs(previous_mse - mse) <= relative_mse_epsilon_ * previous_mse;
    previous_mse = mse;
    if (small_step || mse_settled) {
      const bool last_step = step + 1 >= schedule_.size();
      if (last_step && exact_refinement_ && tree_mode != KdSearchMode::Exact) {
        // Approximate answers are the true nearest point only ~3 times in 4: finish with
        // exact search from the approximate solution.
        tree_mode = KdSearchMode::Exact;
        refining = true;
        previous_mse = std::numeric_limits<double>::max();
        previous_dq.setZero();
        continue;
      }
      if (last_step) {
        converged_ = true;
        result_.stop_reason = refining ? "converged (exact refinement)" : "converged";
        ++iteration;
        break;
      }
      if (advance_on_convergence_) {
        ++step; // the coarse d_max did its job: tighten now
        previous_mse = std::numeric_limits<double>::max();
      }
    }
  }

  nr_iterations_ = iteration;
  previous_transformation_ = transformation_;
  transformation_ = estimate;
  final_transformation_ = estimate;
  pcl::transformPointCloud(output, output, final_transformation_); // align() copied the source in

  result_.converged = converged_;
  result_.iterations = iteration;
  if (!result_.per_iteration.empty()) {
    const auto& last = result_.per_iteration.back();
    result_.pairs = last.pairs;
    result_.pairs_per_label = last.pairs_per_label;
    result_.rms = last.rms;
  }
  result_.cache_hit_rate = cache_queries ? double(cache_hits) / cache_queries : 0.0;
  result_.time_ms = detail::millisecondsSince(start);
}
} // namespace pcl_semantic
