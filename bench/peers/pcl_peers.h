#pragma once
/// \file pcl_peers.h
/// PCL's registrations as benchmark peers, under the rules every method of the benches gets:
/// our d_max schedule (one align() per step, chained through the guess), our iteration cap,
/// our epsilons in PCL's terms, and "converged" computed as for our ICP (the test passed at
/// the last step, also on the last iteration; reaching the cap with it failing does not
/// count, although PCL's hasConverged() is true then too).

#include <pcl_semantic/registration/convergence_rule.h>
#include <pcl_semantic/registration/distance_schedule.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/ndt.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace pcl_semantic
{
namespace bench
{
/// What a peer did on one pair.
struct PeerOutcome
{
  Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
  int iterations = 0;
  bool converged = false;
};

/// `rule`'s step test on a last increment (translation and rotation only: PCL does not expose
/// its MSE values).
inline bool
smallStep(const Eigen::Matrix4f& increment, const ConvergenceRule& rule)
{
  return rule.check(increment, 0.0, ConvergenceRule::kNoMse, true) == ConvergenceRule::Verdict::Converged;
}

/// pcl::IterativeClosestPoint that tells its iteration count and why it stopped.
class CountingIcp : public pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>
{
public:
  int
  iterations() const { return nr_iterations_; }
  /// Its own test passed before the cap, or `rule`'s step test on the last increment
  /// (transformation_ is the last increment).
  bool
  testPassed(const ConvergenceRule& rule) const
  {
    using Criteria = pcl::registration::DefaultConvergenceCriteria<float>;
    const auto state = convergence_criteria_->getConvergenceState();
    return state == Criteria::CONVERGENCE_CRITERIA_TRANSFORM || state == Criteria::CONVERGENCE_CRITERIA_ABS_MSE ||
           state == Criteria::CONVERGENCE_CRITERIA_REL_MSE || smallStep(transformation_, rule);
  }
};

class CountingGicp : public pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>
{
public:
  int
  iterations() const { return nr_iterations_; }
  /// GICP's transformation_ is the whole estimate: the increment is its last change.
  bool
  testPassed(const ConvergenceRule& rule) const
  {
    return smallStep(transformation_ * previous_transformation_.inverse(), rule);
  }
};

class CountingNdt : public pcl::NormalDistributionsTransform<pcl::PointXYZ, pcl::PointXYZ>
{
public:
  int
  iterations() const { return nr_iterations_; }
  /// NDT's transformation_ is the last increment.
  bool
  testPassed(const ConvergenceRule& rule) const { return smallStep(transformation_, rule); }
};

/// `rule`'s epsilons in the terms of pcl::IterativeClosestPoint and NDT: the SQUARED
/// translation, the cosine of the angle, the relative MSE change.
template <typename Registration>
void
setPclEpsilons(Registration& reg, const ConvergenceRule& rule)
{
  reg.setTransformationEpsilon(rule.translation_epsilon * rule.translation_epsilon);
  reg.setTransformationRotationEpsilon(std::cos(rule.rotation_epsilon));
  reg.setEuclideanFitnessEpsilon(rule.relative_mse_epsilon);
}

/// GICP compares each matrix entry of the step: translation entries with the transformation
/// epsilon (m), rotation entries with its rotation epsilon (~rad).
inline void
setGicpEpsilons(CountingGicp& gicp, const ConvergenceRule& rule)
{
  gicp.setTransformationEpsilon(rule.translation_epsilon);
  gicp.setRotationEpsilon(rule.rotation_epsilon);
}

/// A PCL registration under `schedule`: one align() per step, chained through the guess, each
/// capped at the step's share of `max_iterations` minus what earlier steps used; a step whose
/// test passes early hands over to the next at once (as our default early drop).
template <typename Registration>
PeerOutcome
pclScheduled(Registration& reg, const typename pcl::PointCloud<pcl::PointXYZ>::ConstPtr& source,
             const typename pcl::PointCloud<pcl::PointXYZ>::ConstPtr& target, const Eigen::Matrix4f& guess,
             const DistanceSchedule& schedule, int max_iterations, const ConvergenceRule& rule)
{
  pcl::PointCloud<pcl::PointXYZ> aligned;
  reg.setInputSource(source);
  reg.setInputTarget(target);
  PeerOutcome o;
  Eigen::Matrix4f estimate = guess;
  const auto& steps = schedule.steps();
  for (std::size_t s = 0; s < steps.size() && o.iterations < max_iterations; ++s) {
    const int end = schedule.isLast(s) ? max_iterations : std::min(max_iterations, steps[s + 1].first_iteration);
    reg.setMaxCorrespondenceDistance(steps[s].max_distance);
    reg.setMaximumIterations(std::max(1, end - o.iterations));
    reg.align(aligned, estimate);
    estimate = reg.getFinalTransformation();
    o.iterations += reg.iterations();
    o.converged = schedule.isLast(s) && reg.testPassed(rule);
  }
  o.transform = estimate;
  return o;
}

/// NDT with its own parameters (PCL tutorial: 1 m cells, line-search step 0.1), our
/// translation and rotation epsilons and cap; it has no correspondence distance to schedule.
inline void
setNdtParameters(CountingNdt& ndt, const ConvergenceRule& rule, int max_iterations)
{
  setPclEpsilons(ndt, rule);
  ndt.setResolution(1.0f);
  ndt.setStepSize(0.1);
  ndt.setMaximumIterations(max_iterations);
}

inline PeerOutcome
ndtAlign(CountingNdt& ndt, const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& source,
         const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& target, const Eigen::Matrix4f& guess,
         const ConvergenceRule& rule)
{
  pcl::PointCloud<pcl::PointXYZ> aligned;
  ndt.setInputSource(source);
  ndt.setInputTarget(target);
  ndt.align(aligned, guess);
  return {ndt.getFinalTransformation(), ndt.iterations(), ndt.testPassed(rule)};
}
} // namespace bench
} // namespace pcl_semantic
