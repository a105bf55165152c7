#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/simulation/scan_simulator.h>
#include <pcl_semantic/registration/semantic_icp.h>
#include <pcl_semantic/mapping/trajectory_error.h>

#include <pcl/common/transforms.h>
#include <pcl/registration/icp.h>
#include <gtest/gtest.h>

#include <thread>

using namespace pcl_semantic;
using Icp = SemanticIterativeClosestPoint<PointXYZSemantic>;
using Cloud = pcl::PointCloud<PointXYZSemantic>;

namespace
{
struct Pair
{
  Cloud::Ptr source, target;
  Eigen::Isometry3d truth; ///< source sensor frame in target sensor frame
};

Cloud::Ptr
classify(const pcl::PointCloud<pcl::PointXYZ>::Ptr& scan)
{
  GradientClassifier<pcl::PointXYZ, PointXYZSemantic> c;
  c.setInputCloud(scan);
  Cloud::Ptr out(new Cloud);
  c.filter(*out);
  return out;
}

Pair
simulatePair(const std::string& scene, std::uint32_t seed)
{
  ScanSimulator sim(Scene::byName(scene), ScannerModel());
  const auto path = sim.groundTruthPath(2, seed);
  Pair p;
  p.target = classify(sim.simulate(path[0], seed).cloud);
  p.source = classify(sim.simulate(path[1], seed + 100).cloud);
  p.truth = path[0].inverse() * path[1];
  return p;
}

Eigen::Matrix4f
perturbedGuess(const Eigen::Isometry3d& truth)
{
  // 20 cm and 5° in yaw, plus small roll / pitch: the worst initial error.
  Eigen::Isometry3d error = Eigen::Isometry3d::Identity();
  error.translation() = Eigen::Vector3d(0.14, -0.14, 0.02);
  error.linear() = (Eigen::AngleAxisd(5.0 * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(1.0 * M_PI / 180, Eigen::Vector3d::UnitX()) *
                    Eigen::AngleAxisd(-1.0 * M_PI / 180, Eigen::Vector3d::UnitY())).toRotationMatrix();
  return (truth * error).matrix().cast<float>();
}

void
errors(Icp& icp, const Eigen::Isometry3d& truth, double& dt, double& dr)
{
  const Eigen::Isometry3d est(icp.getFinalTransformation().cast<double>());
  const Eigen::Isometry3d diff = truth.inverse() * est;
  dt = diff.translation().norm();
  dr = rotationAngleDeg(diff.rotation());
}
} // namespace

class SimulatedPairs : public ::testing::TestWithParam<std::string>
{};

TEST_P(SimulatedPairs, BothModesRegisterFromTheWorstInitialError)
{
  // Summed over three pairs: one pair's iteration count is too noisy to compare modes.
  int iterations[2] = {0, 0};
  double worst_dt[2] = {0, 0}, worst_dr[2] = {0, 0};
  for (std::uint32_t seed : {3u, 4u, 5u}) {
    const Pair pair = simulatePair(GetParam(), seed);
    for (int semantic = 0; semantic < 2; ++semantic) {
      Icp icp;
      icp.setMaximumIterations(100); // 26-45 typical; a few corridor pairs need more than 50
      icp.setSemantic(semantic == 1);
      icp.setInputSource(pair.source);
      icp.setInputTarget(pair.target);
      Cloud aligned;
      icp.align(aligned, perturbedGuess(pair.truth));
      double dt, dr;
      errors(icp, pair.truth, dt, dr);
      worst_dt[semantic] = std::max(worst_dt[semantic], dt);
      worst_dr[semantic] = std::max(worst_dr[semantic], dr);
      iterations[semantic] += icp.getResult().iterations;
      if (semantic == 1)
        EXPECT_TRUE(icp.hasConverged()) << "seed " << seed;
      EXPECT_EQ(aligned.size(), pair.source->size());
      EXPECT_GT(icp.getResult().pairs, 10000u);
    }
  }
  EXPECT_LT(worst_dt[1], 0.02) << "semantic translation error";
  EXPECT_LT(worst_dr[1], 0.2) << "semantic rotation error (deg)";
  EXPECT_LT(worst_dt[0], 0.03) << "single-tree translation error";
  EXPECT_LT(worst_dr[0], 0.3) << "single-tree rotation error (deg)";
  // Semantic vs single tree (iterations, error) is measured by bench_registration over the
  // 31 pairs of a sequence, not asserted on three: see README.
  RecordProperty("iterations_semantic", iterations[1]);
  RecordProperty("iterations_single_tree", iterations[0]);
}

INSTANTIATE_TEST_SUITE_P(Scenes, SimulatedPairs, ::testing::Values("corridor", "arena"));

TEST(SemanticIcp, PairsOnlyEqualLabelsAndNeverArtefacts)
{
  const Pair pair = simulatePair("arena", 5);
  Icp icp;
  icp.setInputSource(pair.source);
  icp.setInputTarget(pair.target);
  Cloud aligned;
  icp.align(aligned, pair.truth.matrix().cast<float>());
  const auto& r = icp.getResult();
  EXPECT_EQ(r.pairs_per_label[static_cast<int>(SemanticLabel::Artefact)], 0u);
  EXPECT_GT(r.pairs_per_label[1], 0u);
  EXPECT_GT(r.pairs_per_label[2], 0u);
  EXPECT_GT(r.pairs_per_label[3], 0u);
  std::size_t sum = 0;
  for (auto c : r.pairs_per_label)
    sum += c;
  EXPECT_EQ(sum, r.pairs);
  ASSERT_FALSE(r.per_iteration.empty());
  EXPECT_DOUBLE_EQ(r.per_iteration.front().max_distance, 0.15);
}

TEST(SemanticIcp, IterationCapIsNotConvergence)
{
  const Pair pair = simulatePair("corridor", 3);
  Icp icp;
  icp.setMaximumIterations(2);
  icp.setInputSource(pair.source);
  icp.setInputTarget(pair.target);
  Cloud aligned;
  icp.align(aligned, perturbedGuess(pair.truth));
  EXPECT_FALSE(icp.hasConverged());
  EXPECT_EQ(icp.getResult().iterations, 2);
  EXPECT_EQ(icp.getResult().stop_reason, "iteration cap");
}

TEST(SemanticIcp, ReusesTheTargetTreesAcrossAlignCalls)
{
  const Pair pair = simulatePair("corridor", 3);
  Icp icp;
  icp.setInputSource(pair.source);
  icp.setInputTarget(pair.target);
  Cloud aligned;
  icp.align(aligned, perturbedGuess(pair.truth));
  EXPECT_GT(icp.getResult().build_ms, 0.0);
  const Eigen::Matrix4f first = icp.getFinalTransformation();
  icp.align(aligned, perturbedGuess(pair.truth));
  EXPECT_EQ(icp.getResult().build_ms, 0.0);
  EXPECT_TRUE(first.isApprox(icp.getFinalTransformation()));
}

TEST(SemanticIcp, ResultsAreDeterministicAcrossThreadCounts)
{
  const Pair pair = simulatePair("arena", 9);
  Eigen::Matrix4f result[2];
  for (int t = 0; t < 2; ++t) {
    Icp icp;
    icp.setNumberOfThreads(t + 1);
    icp.setInputSource(pair.source);
    icp.setInputTarget(pair.target);
    Cloud aligned;
    icp.align(aligned, perturbedGuess(pair.truth));
    result[t] = icp.getFinalTransformation();
  }
  EXPECT_EQ(result[0], result[1]);
}

TEST(SemanticIcp, ExactModeIsAccurateFromASmallInitialError)
{
  // From the full 5° start the exact mode can stop in a local minimum (see the issue note).
  const Pair pair = simulatePair("arena", 3);
  Eigen::Isometry3d small_error = Eigen::Isometry3d::Identity();
  small_error.translation() = Eigen::Vector3d(0.05, -0.05, 0.0);
  small_error.linear() = Eigen::AngleAxisd(2.0 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (auto mode : {Icp::SearchMode::Exact}) {
    Icp icp;
    // default cap of 50
    icp.setSearchMode(mode);
    icp.setInputSource(pair.source);
    icp.setInputTarget(pair.target);
    Cloud aligned;
    icp.align(aligned, (pair.truth * small_error).matrix().cast<float>());
    double dt, dr;
    errors(icp, pair.truth, dt, dr);
    EXPECT_LT(dt, 0.02);
    EXPECT_LT(dr, 0.2);
  }
}

TEST(SemanticIcp, ExactRefinementIsOffByDefaultAndEndsWithExactIterations)
{
  const Pair pair = simulatePair("corridor", 4);
  Eigen::Isometry3d small_error = Eigen::Isometry3d::Identity();
  small_error.translation() = Eigen::Vector3d(0.05, 0.03, 0.0);
  small_error.linear() = Eigen::AngleAxisd(1.5 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix4f guess = (pair.truth * small_error).matrix().cast<float>();
  Cloud aligned;

  Icp plain;
  EXPECT_FALSE(plain.getExactRefinement());
  plain.setInputSource(pair.source);
  plain.setInputTarget(pair.target);
  plain.align(aligned, guess);
  ASSERT_TRUE(plain.hasConverged());
  for (const auto& it : plain.getResult().per_iteration)
    EXPECT_FALSE(it.exact_search);
  EXPECT_EQ(plain.getResult().stop_reason, "converged");

  Icp refined;
  refined.setExactRefinement(true);
  refined.setInputSource(pair.source);
  refined.setInputTarget(pair.target);
  refined.align(aligned, guess);
  ASSERT_TRUE(refined.hasConverged());
  const auto& steps = refined.getResult().per_iteration;
  ASSERT_GT(steps.size(), plain.getResult().per_iteration.size());
  // The approximate iterations are those of the plain run; exact ones follow, none before.
  for (std::size_t i = 0; i < steps.size(); ++i)
    EXPECT_EQ(steps[i].exact_search, i >= plain.getResult().per_iteration.size()) << "iteration " << i;
  EXPECT_EQ(refined.getResult().stop_reason, "converged (exact refinement)");
  double dt, dr;
  errors(refined, pair.truth, dt, dr);
  EXPECT_LT(dt, 0.02);
  EXPECT_LT(dr, 0.2);
}

TEST(SemanticIcp, CachedModeIsTheDefaultAndGivesExactlyTheApproximateResult)
{
  // The leaf cache only skips descents whose answer it already knows: same pairs, same
  // iterations, bit-identical transform.
  const Pair pair = simulatePair("arena", 3);
  EXPECT_EQ(Icp().getSearchMode(), Icp::SearchMode::Cached);
  Eigen::Matrix4f result[2];
  int iterations[2];
  double hit_rate = 0;
  for (int cached = 0; cached < 2; ++cached) {
    Icp icp;
    icp.setSearchMode(cached ? Icp::SearchMode::Cached : Icp::SearchMode::Approximate);
    icp.setInputSource(pair.source);
    icp.setInputTarget(pair.target);
    Cloud aligned;
    icp.align(aligned, perturbedGuess(pair.truth));
    result[cached] = icp.getFinalTransformation();
    iterations[cached] = icp.getResult().iterations;
    if (cached)
      hit_rate = icp.getResult().cache_hit_rate;
  }
  EXPECT_GT(hit_rate, 0.5);
  EXPECT_EQ(iterations[0], iterations[1]);
  EXPECT_EQ(result[0], result[1]);
}

TEST(SemanticIcp, ParallelRegistrationsOnSharedTargetsEqualSequentialOnes)
{
  const Pair pair = simulatePair("corridor", 11);
  auto run = [&](Eigen::Matrix4f& out) {
    Icp icp;
    icp.setNumberOfThreads(1);
    icp.setInputSource(pair.source);
    icp.setInputTarget(pair.target);
    Cloud aligned;
    icp.align(aligned, perturbedGuess(pair.truth));
    out = icp.getFinalTransformation();
  };
  Eigen::Matrix4f sequential, parallel[3];
  run(sequential);
  std::vector<std::thread> threads;
  for (auto& p : parallel)
    threads.emplace_back(run, std::ref(p));
  for (auto& t : threads)
    t.join();
  for (const auto& p : parallel)
    EXPECT_EQ(p, sequential);
}

TEST(SemanticIcp, BadInputGetsClearErrors)
{
  Icp icp;
  Cloud::Ptr empty(new Cloud);
  Cloud::Ptr one(new Cloud);
  one->push_back(PointXYZSemantic(1, 2, 3, 2));
  Cloud aligned;
  icp.setInputSource(one);
  EXPECT_THROW(icp.setInputTarget(empty), InputError);
  EXPECT_THROW(icp.setInputSource(empty), InputError);
  // A label missing from the target: those points are skipped, and with no label in common
  // the registration says so.
  Cloud::Ptr floor_only(new Cloud);
  for (int i = 0; i < 50; ++i)
    floor_only->push_back(PointXYZSemantic(0.1f * i, 0.05f * i, -0.5f, 1));
  icp.setInputTarget(floor_only);
  EXPECT_THROW(icp.align(aligned), InputError);
  Cloud::Ptr nan_cloud(new Cloud);
  nan_cloud->push_back(PointXYZSemantic(NAN, NAN, NAN, 2));
  icp.setInputSource(nan_cloud);
  EXPECT_THROW(icp.align(aligned), InputError);
  EXPECT_THROW(icp.setMaxDistanceSchedule({}), InputError);
  EXPECT_THROW(icp.setMaxDistanceSchedule({{0, 0.1}, {0, 0.05}}), InputError);
  EXPECT_THROW(icp.setMaxDistanceSchedule({{0, -0.1}}), InputError);
}

TEST(SemanticIcp, FitnessScoreIsTheSameLabelResidualAndDropsWithAlignment)
{
  const Pair pair = simulatePair("arena", 5);
  Icp icp;
  icp.setInputSource(pair.source);
  icp.setInputTarget(pair.target);
  Cloud aligned;
  icp.align(aligned, perturbedGuess(pair.truth));
  const double aligned_score = icp.getFitnessScore(0.1);
  EXPECT_GT(aligned_score, 0.0);
  EXPECT_LT(aligned_score, 0.05 * 0.05);
  for (bool semantic : {true, false}) {
    Icp off;
    off.setSemantic(semantic);
    off.setMaximumIterations(1);
    off.setInputSource(pair.source);
    off.setInputTarget(pair.target);
    off.align(aligned, perturbedGuess(pair.truth));
    EXPECT_GT(off.getFitnessScore(0.1), aligned_score) << semantic;
  }
}
