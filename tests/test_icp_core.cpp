#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/registration/arun_transformation_estimation.h>
#include <pcl_semantic/registration/icp_core.h>
#include <pcl_semantic/registration/detail/same_label_pairing.h>

#include <pcl/common/transforms.h>
#include <gtest/gtest.h>

#include <random>

using namespace pcl_semantic;
using Cloud = pcl::PointCloud<PointXYZSemantic>;
using Core = IcpCore<float>;
using Verdict = ConvergenceRule::Verdict;

namespace
{
/// A loop under the paper's schedule {0: 0.15, 15: 0.05} and no subset.
Core
paperCore()
{
  Core core;
  core.settings.schedule = IcpSettings::paperSchedule();
  core.settings.source_subset = SourceSubset{1, 1.0};
  return core;
}

Eigen::Matrix4f
pose(float yaw_deg, float x, float y, float z)
{
  Eigen::Affine3f t(Eigen::AngleAxisf(yaw_deg * float(M_PI) / 180.f, Eigen::Vector3f::UnitZ()));
  t.translation() << x, y, z;
  return t.matrix();
}

/// A room-like labelled cloud (floor, four walls, a box side) as the source and the same
/// points moved by `truth` as the target: every point has an exact partner.
struct Problem
{
  Cloud::Ptr source, target;
  Eigen::Matrix4f truth;
  KdTreeForest<PointXYZSemantic> forest;
  ArunTransformationEstimation<PointXYZSemantic, PointXYZSemantic> arun;

  Problem() : source(new Cloud), target(new Cloud), truth(pose(2.f, 0.04f, -0.03f, 0.01f))
  {
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> u(-2.f, 2.f), h(0.f, 2.f);
    for (int i = 0; i < 3000; ++i) {
      source->push_back(PointXYZSemantic(u(rng), u(rng), 0.f, 1));                    // floor
      source->push_back(PointXYZSemantic(i % 2 ? -2.f : 2.f, u(rng), h(rng), 2));     // walls x
      source->push_back(PointXYZSemantic(u(rng) * 0.5f, i % 2 ? -2.f : 3.f, h(rng), 2)); // walls y
      source->push_back(PointXYZSemantic(0.5f + 0.1f * u(rng), 0.3f, 0.2f * h(rng), 3)); // box side
    }
    pcl::transformPointCloud(*source, *target, truth); // target = truth · source
    forest.setInputCloud(target);
  }

  Core::Pairer
  pairer() const
  {
    return [this](const Eigen::Matrix4f& p, const PairingQuery& q) { return pairSameLabel(forest, *source, p, q); };
  }
  Core::Estimator
  estimator() const
  {
    return [this](const pcl::Correspondences& pairs, const Eigen::Matrix4f&, double, Eigen::Matrix4f& t) {
      arun.estimateRigidTransformation(*source, *target, pairs, t);
    };
  }
};

double
translationError(const Eigen::Matrix4f& a, const Eigen::Matrix4f& b)
{
  return (a.topRightCorner<3, 1>() - b.topRightCorner<3, 1>()).norm();
}
} // namespace

TEST(DistanceSchedule, IsThePapersByDefaultAndValidated)
{
  const DistanceSchedule paper;
  ASSERT_EQ(paper.size(), 2u);
  EXPECT_EQ(paper.steps()[0].first_iteration, 0);
  EXPECT_DOUBLE_EQ(paper.maxDistance(0), 0.15);
  EXPECT_EQ(paper.steps()[1].first_iteration, 15);
  EXPECT_DOUBLE_EQ(paper.finalMaxDistance(), 0.05);
  EXPECT_EQ(paper.stepAt(14, 0), 0u);
  EXPECT_EQ(paper.stepAt(15, 0), 1u);
  EXPECT_EQ(paper.stepAt(3, 1), 1u) << "a schedule never goes back";
  EXPECT_TRUE(paper.isLast(1));
  EXPECT_FALSE(paper.isLast(0));
  EXPECT_EQ(DistanceSchedule::constant(0.2).size(), 1u);
  EXPECT_THROW(DistanceSchedule(std::vector<DistanceStep>()), InputError);
  EXPECT_THROW(DistanceSchedule({{1, 0.1}}), InputError);
  EXPECT_THROW(DistanceSchedule({{0, 0.1}, {0, 0.05}}), InputError);
  EXPECT_THROW(DistanceSchedule({{0, -0.1}}), InputError);
  EXPECT_THROW(DistanceSchedule::constant(std::numeric_limits<double>::infinity()), InputError);
}

TEST(DistanceSchedule, CoarseToFineHalvesDownToTheFinalDistance)
{
  // The paper's schedule is the two-step case.
  const DistanceSchedule paper = DistanceSchedule::coarseToFine(0.15, 0.05, 15);
  ASSERT_EQ(paper.size(), 2u);
  EXPECT_EQ(paper.steps()[1].first_iteration, 15);
  EXPECT_DOUBLE_EQ(paper.maxDistance(0), 0.15);
  EXPECT_DOUBLE_EQ(paper.finalMaxDistance(), 0.05);
  const DistanceSchedule wide = DistanceSchedule::coarseToFine(1.0, 0.1, 10);
  ASSERT_EQ(wide.size(), 4u);
  const double expected[] = {1.0, 0.5, 0.25, 0.1}; // 0.125 is within 1.5 x 0.1: straight to 0.1
  for (std::size_t i = 0; i < wide.size(); ++i) {
    EXPECT_DOUBLE_EQ(wide.maxDistance(i), expected[i]) << "step " << i;
    EXPECT_EQ(wide.steps()[i].first_iteration, int(10 * i));
  }
  EXPECT_EQ(DistanceSchedule::coarseToFine(0.05, 0.1, 10).size(), 1u) << "first <= final: one step";
  EXPECT_DOUBLE_EQ(DistanceSchedule::coarseToFine(0.05, 0.1, 10).finalMaxDistance(), 0.1);
  EXPECT_THROW(DistanceSchedule::coarseToFine(1.0, 0.0, 10), InputError);
  EXPECT_THROW(DistanceSchedule::coarseToFine(NAN, 0.1, 10), InputError);
  EXPECT_THROW(DistanceSchedule::coarseToFine(1.0, 0.1, 0), InputError);
  const DistanceSchedule without_guess = DistanceSchedule::withoutGuess(ErrorMetric::PointToPoint);
  EXPECT_DOUBLE_EQ(without_guess.maxDistance(0), DistanceSchedule::kWithoutGuessFirst);
  EXPECT_DOUBLE_EQ(without_guess.finalMaxDistance(), DistanceSchedule::kWithoutGuessFinal);
  const DistanceSchedule plane_without_guess = DistanceSchedule::withoutGuess(ErrorMetric::PointToPlane);
  ASSERT_EQ(plane_without_guess.size(), 3u);
  EXPECT_DOUBLE_EQ(plane_without_guess.maxDistance(0), DistanceSchedule::kWithoutGuessFirst);
  EXPECT_DOUBLE_EQ(plane_without_guess.finalMaxDistance(), DistanceSchedule::kPlaneFinal);
  const DistanceSchedule plane_guess = DistanceSchedule::withGuess(ErrorMetric::PointToPlane);
  ASSERT_EQ(plane_guess.size(), 2u);
  EXPECT_DOUBLE_EQ(plane_guess.maxDistance(0), DistanceSchedule::kPlaneGuessFirst);
  EXPECT_EQ(plane_guess.steps()[1].first_iteration, DistanceSchedule::kWithoutGuessIterationsPerStep);
  const DistanceSchedule point_guess = DistanceSchedule::withGuess(ErrorMetric::PointToPoint);
  ASSERT_EQ(point_guess.size(), 2u) << "point to point with a guess: the paper's";
  EXPECT_DOUBLE_EQ(point_guess.maxDistance(0), 0.15);
  EXPECT_DOUBLE_EQ(point_guess.finalMaxDistance(), 0.05);
  EXPECT_EQ(point_guess.steps()[1].first_iteration, 15);
}

TEST(ConvergenceRule, SaysWhatTheLastStepChangedAgainstTheEpsilons)
{
  const ConvergenceRule rule;
  const ConvergenceRule::Change change = ConvergenceRule::measure(pose(0.f, 4e-4f, 0.f, 0.f), 1.0e-4, 1.1e-4);
  EXPECT_NEAR(change.translation, 4e-4, 1e-9);
  EXPECT_NEAR(change.rotation, 0.0, 1e-6);
  EXPECT_NEAR(change.mse_change, 1e-5, 1e-12);
  EXPECT_FALSE(rule.settled(change));
  const std::string text = rule.describe(change);
  EXPECT_NE(text.find("moved 0.4 mm"), std::string::npos) << text;
  EXPECT_NE(text.find("needs < 0.1 mm"), std::string::npos) << text;
  EXPECT_NE(text.find("the MSE changed by 0.091 of itself (needs <= 1e-06)"), std::string::npos) << text;
  const auto first = ConvergenceRule::measure(pose(0.f, 4e-4f, 0.f, 0.f), 1.0e-4, ConvergenceRule::kNoMse);
  EXPECT_TRUE(std::isnan(first.mse_change));
  EXPECT_NE(rule.describe(first).find("no MSE at this d_max before it"), std::string::npos);
}

TEST(ConvergenceRule, SettledAtTheLastStepConvergesEarlierItAdvances)
{
  ConvergenceRule rule;
  const Eigen::Matrix4f still = Eigen::Matrix4f::Identity();
  const Eigen::Matrix4f moving = pose(1.f, 0.01f, 0.f, 0.f);
  const double none = ConvergenceRule::kNoMse;
  EXPECT_EQ(rule.check(still, 1e-4, none, true), Verdict::Converged);
  EXPECT_EQ(rule.check(still, 1e-4, none, false), Verdict::Advance);
  EXPECT_EQ(rule.check(moving, 1e-4, none, true), Verdict::Continue);
  // The relative MSE test, not without a previous MSE.
  EXPECT_EQ(rule.check(moving, 1e-4, 1e-4 * (1 + 1e-7), true), Verdict::Converged);
  EXPECT_EQ(rule.check(moving, 1e-4, 1e-4 * (1 + 1e-5), true), Verdict::Continue);
  // Translation AND rotation must be small.
  EXPECT_EQ(rule.check(pose(0.f, 5e-5f, 0.f, 0.f), 1.0, 2.0, true), Verdict::Converged);
  EXPECT_EQ(rule.check(pose(0.f, 2e-4f, 0.f, 0.f), 1.0, 2.0, true), Verdict::Continue);
  EXPECT_EQ(rule.check(pose(0.1f, 0.f, 0.f, 0.f), 1.0, 2.0, true), Verdict::Continue);
  // The absolute MSE test (off by default), the relative one switched off.
  rule.relative_mse_epsilon = -1;
  EXPECT_EQ(rule.check(moving, 1e-4, 1e-4 * (1 + 1e-7), true), Verdict::Continue);
  rule.absolute_mse_epsilon = 1e-9;
  EXPECT_EQ(rule.check(moving, 1e-4, 1e-4 + 1e-10, true), Verdict::Converged);
  rule.advance_on_convergence = false;
  EXPECT_EQ(rule.check(still, 1e-4, none, false), Verdict::Continue);
  rule.translation_epsilon = -1;
  EXPECT_THROW(rule.validate(), InputError);
}

TEST(BeslMcKayAcceleration, JumpsAheadAlongAValley)
{
  BeslMcKayAcceleration<float> acceleration(1.0);
  acceleration.start(Eigen::Matrix4f::Identity());
  EXPECT_EQ(acceleration.update(pose(0.f, 0.1f, 0.f, 0.f)), pose(0.f, 0.1f, 0.f, 0.f)); // nothing to compare
  // Second update: the same direction, half as long: jump by Σ (1/2)^k = 1 more step.
  const Eigen::Matrix4f jumped = acceleration.update(pose(0.f, 0.15f, 0.f, 0.f));
  EXPECT_NEAR(jumped(0, 3), 0.2f, 1e-6f);
  // The jump is no step: the next update is not compared with it.
  EXPECT_EQ(acceleration.update(pose(0.f, 0.21f, 0.f, 0.f)), pose(0.f, 0.21f, 0.f, 0.f));
  // A turn (here back) is no valley.
  EXPECT_EQ(acceleration.update(pose(0.f, 0.2f, 0.f, 0.f)), pose(0.f, 0.2f, 0.f, 0.f));

  BeslMcKayAcceleration<float> off(1.0, false);
  off.start(Eigen::Matrix4f::Identity());
  off.update(pose(0.f, 0.1f, 0.f, 0.f));
  EXPECT_EQ(off.update(pose(0.f, 0.15f, 0.f, 0.f)), pose(0.f, 0.15f, 0.f, 0.f));
}

TEST(IcpCore, ConvergesToTheTruthUnderTheSchedule)
{
  const Problem problem;
  Core core = paperCore();
  core.settings.search_mode = IcpSearchMode::Exact;
  Eigen::Matrix4f estimate;
  const RegistrationResult r =
      core.align(problem.pairer(), problem.estimator(), BeslMcKayAcceleration<float>(2.0),
                 Eigen::Matrix4f::Identity(), estimate);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.stop, StopReason::Converged);
  EXPECT_EQ(r.stop_reason, "converged");
  EXPECT_LT(translationError(estimate, problem.truth), 1e-4);
  ASSERT_EQ(r.per_iteration.size(), static_cast<std::size_t>(r.iterations));
  EXPECT_DOUBLE_EQ(r.per_iteration.front().max_distance, 0.15);
  EXPECT_DOUBLE_EQ(r.per_iteration.back().max_distance, 0.05); // advanced on convergence
  EXPECT_TRUE(r.per_iteration.back().exact_search);
  EXPECT_EQ(r.pairs, r.per_iteration.back().pairs);
  EXPECT_LT(r.rms, 1e-3);
  EXPECT_GT(r.pairs_per_label[1], 0u);
}

TEST(IcpCore, StopsAtTheCapOrOnTooFewPairs)
{
  const Problem problem;
  Eigen::Matrix4f estimate;
  const auto acceleration = BeslMcKayAcceleration<float>(2.0);
  Core capped = paperCore();
  capped.settings.max_iterations = 2;
  RegistrationResult r = capped.align(problem.pairer(), problem.estimator(), acceleration,
                                      Eigen::Matrix4f::Identity(), estimate);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 2);
  EXPECT_EQ(r.stop, StopReason::IterationCap);
  // The cap came at the paper's first step: the reason says the final d_max was never used.
  EXPECT_EQ(r.stop_reason, "iteration cap (2 iterations) before the last d_max: at step 1 of 2 (d_max 0.15 m), "
                           "the final 0.05 m was never used");
  EXPECT_GT(r.cache_hit_rate, 0.0) << "the approximate search runs through the cache";

  // At the last step: still moving, with the numbers the test saw.
  Core one_step = paperCore();
  one_step.settings.schedule = DistanceSchedule::constant(0.15);
  one_step.settings.max_iterations = 2;
  r = one_step.align(problem.pairer(), problem.estimator(), acceleration, Eigen::Matrix4f::Identity(), estimate);
  EXPECT_EQ(r.stop, StopReason::IterationCap);
  EXPECT_EQ(r.stop_reason.rfind("iteration cap (2 iterations), still moving: the last step moved ", 0), 0u)
      << r.stop_reason;
  EXPECT_GT(r.last_translation_change + r.last_rotation_change, 0.0);
  EXPECT_GT(r.last_relative_mse_change, 1e-6) << "not settled by the MSE either";

  Core far = paperCore();
  r = far.align(problem.pairer(), problem.estimator(), acceleration, pose(0.f, 5.f, 0.f, 0.f), estimate);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_EQ(r.stop, StopReason::TooFewPairs);
  EXPECT_EQ(r.stop_reason.rfind("too few pairs: 0 within d_max 0.15 m at iteration 1, at least 3 needed (the guess "
                                "is further off than d_max", 0), 0u) << r.stop_reason;
}

TEST(IcpCore, CallbacksSeeEveryIterationAndRejectionIsUsed)
{
  const Problem problem;
  Core core = paperCore();
  int rejections = 0, observations = 0;
  Core::Callbacks callbacks;
  callbacks.reject = [&](const Eigen::Matrix4f&, LabelPairs& pairs) {
    ++rejections;
    pairs.pairs.resize(pairs.pairs.size() / 2); // keep the first half
    pairs.countLabels(*problem.source);
  };
  callbacks.observe = [&](const Eigen::Matrix4f& estimate, const pcl::Correspondences& pairs) {
    ++observations;
    EXPECT_TRUE(estimate.allFinite());
    EXPECT_FALSE(pairs.empty());
  };
  Eigen::Matrix4f estimate;
  const RegistrationResult r = core.align(problem.pairer(), problem.estimator(), BeslMcKayAcceleration<float>(2.0),
                                          Eigen::Matrix4f::Identity(), estimate, callbacks);
  EXPECT_EQ(rejections, r.iterations);
  EXPECT_EQ(observations, r.iterations);
  std::size_t sum = 0;
  for (auto c : r.pairs_per_label)
    sum += c;
  EXPECT_EQ(sum, r.pairs);
  EXPECT_LE(r.pairs, problem.source->size() / 2);
}

TEST(SourceSubset, StrideShrinksForSmallCloudsAndTheRuleLoosens)
{
  const SourceSubset subset{8, 5.0};
  EXPECT_EQ(subset.strideFor(100000), 8u);
  EXPECT_EQ(subset.strideFor(12000), 2u); // keeps kMinPoints = 4096
  EXPECT_EQ(subset.strideFor(8000), 1u);
  EXPECT_EQ((SourceSubset{1, 5.0}).strideFor(100000), 1u);

  pcl::Indices all(9000), picked;
  for (std::size_t i = 0; i < all.size(); ++i)
    all[i] = static_cast<pcl::index_t>(3 * i);
  ASSERT_TRUE(subset.subset(all, picked));
  ASSERT_EQ(picked.size(), 4500u);
  EXPECT_EQ(picked[1], 6);
  EXPECT_EQ(picked.back(), 3 * 8998);
  EXPECT_FALSE(subset.subset(pcl::Indices(5000), picked));
  EXPECT_TRUE(picked.empty());

  ConvergenceRule rule;
  rule.relative_mse_epsilon = -1.0; // off stays off
  const ConvergenceRule looser = subset.subsetRule(rule);
  EXPECT_DOUBLE_EQ(looser.translation_epsilon, 5 * rule.translation_epsilon);
  EXPECT_DOUBLE_EQ(looser.rotation_epsilon, 5 * rule.rotation_epsilon);
  EXPECT_LT(looser.relative_mse_epsilon, 0.0);

  EXPECT_THROW((SourceSubset{0, 5.0}).validate(), InputError);
  EXPECT_THROW((SourceSubset{8, 0.5}).validate(), InputError);
  EXPECT_THROW((SourceSubset{8, std::nan("")}).validate(), InputError);
  EXPECT_NO_THROW((SourceSubset{1, 1.0}).validate());
}

TEST(IcpCore, SourceSubsetFindsTheWayAndAllPointsSetTheAnswer)
{
  const Problem problem;
  pcl::Indices all(problem.source->size());
  for (std::size_t i = 0; i < all.size(); ++i)
    all[i] = static_cast<pcl::index_t>(i);
  Core core = paperCore();
  core.settings.search_mode = IcpSearchMode::Exact; // the pairs of random points, not the tree's buckets
  core.indices = &all;
  core.settings.source_subset = SourceSubset{8, 5.0}; // 12000 points: stride 2
  Eigen::Matrix4f estimate;
  const RegistrationResult r = core.align(problem.pairer(), problem.estimator(), BeslMcKayAcceleration<float>(2.0),
                                          Eigen::Matrix4f::Identity(), estimate);
  ASSERT_TRUE(r.converged) << r.stop_reason;
  EXPECT_LT(translationError(estimate, problem.truth), 1e-4);
  ASSERT_GT(r.subset_iterations, 0);
  ASSERT_LT(r.subset_iterations, r.iterations) << "the full set never ran";
  // The subset iterations come first and pair at most half the points; the rest pair them all.
  for (int i = 0; i < r.iterations; ++i) {
    const RegistrationIteration& it = r.per_iteration[i];
    EXPECT_EQ(it.subset, i < r.subset_iterations) << "iteration " << i;
    if (it.subset)
      EXPECT_LE(it.pairs, all.size() / 2) << "iteration " << i;
    else
      EXPECT_GT(it.pairs, all.size() / 2) << "iteration " << i;
  }
  EXPECT_FALSE(r.per_iteration.back().subset);

  // Without source indices (or with stride 1) every iteration pairs all points.
  Core plain = paperCore();
  plain.settings.source_subset = SourceSubset{8, 5.0};
  const RegistrationResult p = plain.align(problem.pairer(), problem.estimator(), BeslMcKayAcceleration<float>(2.0),
                                           Eigen::Matrix4f::Identity(), estimate);
  EXPECT_EQ(p.subset_iterations, 0);
  Core invalid = paperCore();
  invalid.settings.source_subset = SourceSubset{0, 5.0};
  EXPECT_THROW(invalid.align(problem.pairer(), problem.estimator(), BeslMcKayAcceleration<float>(2.0),
                             Eigen::Matrix4f::Identity(), estimate),
               InputError);
}
