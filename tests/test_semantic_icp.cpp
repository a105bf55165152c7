#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/simulation/scan_simulator.h>
#include <pcl_semantic/registration/icp_align.h>
#include <pcl_semantic/registration/semantic_icp.h>
#include <pcl_semantic/mapping/trajectory_error.h>

#include <pcl_semantic/registration/semantic_correspondence_estimation.h>

#include <pcl/common/transforms.h>
#include <pcl/registration/correspondence_rejection_distance.h>
#include <pcl/registration/correspondence_rejection_surface_normal.h>
#include <pcl/registration/correspondence_rejection_trimmed.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>
#include <gtest/gtest.h>

#include <functional>
#include <limits>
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
  // The simulated robot is a Kurt3D: its self-hits as artefacts (the classifier assumes no
  // robot by default), so these pairs are the ones the tests were written for.
  c.setArtefactRegion(0.40, -1.0, 0.20);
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
  EXPECT_DOUBLE_EQ(r.per_iteration.front().max_distance, DistanceSchedule::kPlaneGuessFirst); // the default schedule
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
  EXPECT_EQ(icp.getResult().stop, StopReason::IterationCap);
  EXPECT_EQ(icp.getResult().stop_reason.rfind("iteration cap (2 iterations)", 0), 0u) << icp.getResult().stop_reason;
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

TEST(SemanticIcp, ApproximateSearchThroughTheCacheIsTheDefault)
{
  const Pair pair = simulatePair("corridor", 4);
  Eigen::Isometry3d small_error = Eigen::Isometry3d::Identity();
  small_error.translation() = Eigen::Vector3d(0.05, 0.03, 0.0);
  small_error.linear() = Eigen::AngleAxisd(1.5 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix4f guess = (pair.truth * small_error).matrix().cast<float>();
  Cloud aligned;

  Icp plain;
  EXPECT_EQ(plain.getSearchMode(), IcpSearchMode::Approximate);
  plain.setInputSource(pair.source);
  plain.setInputTarget(pair.target);
  plain.align(aligned, guess);
  ASSERT_TRUE(plain.hasConverged());
  for (const auto& it : plain.getResult().per_iteration)
    EXPECT_FALSE(it.exact_search);
  EXPECT_EQ(plain.getResult().stop_reason, "converged");
  EXPECT_GT(plain.getResult().cache_hit_rate, 0.5);
  double dt, dr;
  errors(plain, pair.truth, dt, dr);
  EXPECT_LT(dt, 0.02);
  EXPECT_LT(dr, 0.2);
}

TEST(SemanticIcp, TheCoreAloneGivesTheAdaptorsAnswer)
{
  // alignToTarget on a PreparedTarget is the whole registration: the pcl::Registration adaptor
  // only translates settings. Both metrics, bit-identical transforms and iterations.
  const Pair pair = simulatePair("arena", 3);
  for (const ErrorMetric metric : {ErrorMetric::PointToPlane, ErrorMetric::PointToPoint}) {
    Icp icp;
    icp.setErrorMetric(metric);
    icp.setInputSource(pair.source);
    icp.setInputTarget(pair.target);
    Cloud aligned;
    icp.align(aligned, perturbedGuess(pair.truth));

    IcpSettings settings;
    settings.setMetric(metric);
    EXPECT_EQ(icp.getSettings().schedule.steps().size(), settings.schedule.steps().size());
    const PreparedTarget<PointXYZSemantic> target(pair.target, settings);
    Eigen::Matrix4f transform;
    const RegistrationResult r = alignToTarget(*pair.source, target, perturbedGuess(pair.truth), settings, transform);
    EXPECT_EQ(r.iterations, icp.getResult().iterations) << errorMetricName(metric);
    EXPECT_EQ(r.converged, icp.hasConverged());
    EXPECT_EQ(r.source_points, icp.getResult().source_points);
    EXPECT_EQ(r.target_points, icp.getResult().target_points);
    EXPECT_EQ(transform, icp.getFinalTransformation()) << errorMetricName(metric);
    // The same prepared target again: the same answer (it is only read).
    Eigen::Matrix4f again;
    alignToTarget(*pair.source, target, perturbedGuess(pair.truth), settings, again);
    EXPECT_EQ(again, transform);
  }
}

TEST(SemanticIcp, PreparedTargetKeepsWhatTakesPartAndSaysWhatItFits)
{
  const Pair pair = simulatePair("corridor", 5);
  Cloud::Ptr target(new Cloud(*pair.target));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  (*target)[0].x = nan;
  std::size_t expected = 0, artefacts = 0;
  for (const auto& p : *target) {
    const bool finite = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
    const bool artefact = p.label == static_cast<std::uint32_t>(SemanticLabel::Artefact);
    expected += finite && !artefact ? 1 : 0;
    artefacts += finite && artefact ? 1 : 0;
  }
  IcpSettings settings;
  const PreparedTarget<PointXYZSemantic> prepared(target, settings);
  EXPECT_EQ(prepared.points(), expected);
  EXPECT_EQ(prepared.normals().size(), target->size()); // point to plane: one surface per point
  EXPECT_GT(prepared.memoryBytes(), 0u);
  EXPECT_EQ(prepared.cloudPtr(), target);
  EXPECT_TRUE(prepared.fits(settings));

  IcpSettings loop = settings; // the loop's settings need no new target
  loop.schedule = DistanceSchedule::constant(0.5);
  loop.max_iterations = 3;
  loop.acceleration = false;
  EXPECT_TRUE(prepared.fits(loop));
  for (auto change : std::vector<std::function<void(IcpSettings&)>>{
           [](IcpSettings& s) { s.semantic = false; }, [](IcpSettings& s) { s.bucket_size = 4; },
           [](IcpSettings& s) { s.match_artefacts = true; }, [](IcpSettings& s) { s.normals.voxel_size = 0.5; },
           [](IcpSettings& s) { s.setMetric(ErrorMetric::PointToPoint); }}) {
    IcpSettings other = settings;
    change(other);
    EXPECT_FALSE(prepared.fits(other));
    Eigen::Matrix4f transform;
    EXPECT_THROW(alignToTarget(*pair.source, prepared, Eigen::Matrix4f(Eigen::Matrix4f::Identity()), other, transform),
                 InputError);
  }
  IcpSettings with_artefacts = settings;
  with_artefacts.match_artefacts = true;
  EXPECT_EQ(PreparedTarget<PointXYZSemantic>(target, with_artefacts).points(), expected + artefacts);
  IcpSettings point_to_point = settings;
  point_to_point.setMetric(ErrorMetric::PointToPoint);
  EXPECT_TRUE(PreparedTarget<PointXYZSemantic>(target, point_to_point).normals().empty());

  Cloud::Ptr none(new Cloud);
  EXPECT_THROW(PreparedTarget<PointXYZSemantic>(none, settings), InputError);
  Cloud::Ptr only_nan(new Cloud);
  only_nan->push_back((*target)[0]);
  EXPECT_THROW(PreparedTarget<PointXYZSemantic>(only_nan, settings), InputError);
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
  EXPECT_THROW(icp.setSourceSubset(SourceSubset{0, 5.0}), InputError);
  EXPECT_THROW(icp.setSourceSubset(SourceSubset{8, 0.0}), InputError);
  EXPECT_EQ(icp.getSourceSubset().stride, 8) << "a refused setting must leave the last good one";
  // Until set, the subset follows the metric: none for point to point.
  icp.setErrorMetric(ErrorMetric::PointToPoint);
  EXPECT_EQ(icp.getSourceSubset().stride, 1);
  icp.setSourceSubset(SourceSubset{4, 2.0});
  icp.setErrorMetric(ErrorMetric::PointToPlane);
  EXPECT_EQ(icp.getSourceSubset().stride, 4) << "a subset set by the user must stay";
}

TEST(SemanticIcp, SourceSubsetIsOnByDefaultAndEndsOnAllPointsAsAccurateAsWithout)
{
  const Pair pair = simulatePair("corridor", 5);
  double dt[2], dr[2];
  RegistrationResult r[2];
  for (int off = 0; off < 2; ++off) {
    Icp icp;
    if (off)
      icp.setSourceSubset(SourceSubset{1, 1.0});
    icp.setInputSource(pair.source);
    icp.setInputTarget(pair.target);
    Cloud aligned;
    icp.align(aligned, perturbedGuess(pair.truth));
    r[off] = icp.getResult();
    errors(icp, pair.truth, dt[off], dr[off]);
    ASSERT_TRUE(r[off].converged) << r[off].stop_reason;
  }
  ASSERT_GT(r[0].subset_iterations, 0) << "the default no longer starts on a subset";
  EXPECT_EQ(r[1].subset_iterations, 0);
  EXPECT_FALSE(r[0].per_iteration.back().subset);
  EXPECT_EQ(r[0].pairs, r[0].per_iteration.back().pairs);
  EXPECT_GT(r[0].pairs, 4 * r[0].per_iteration.front().pairs) << "the subset is not an eighth";
  // The full set decides: the error within 2 mm and 0.02° of the run without the subset (the
  // approximate search ends within a few tenths of a millimetre per step of where it settles).
  EXPECT_LT(std::abs(dt[0] - dt[1]), 0.002) << dt[0] << " vs " << dt[1];
  EXPECT_LT(std::abs(dr[0] - dr[1]), 0.02) << dr[0] << " vs " << dr[1];
  EXPECT_LT(dt[0], 0.02);
}

TEST(SemanticIcp, SemanticFitnessScoreIsTheSameLabelResidualAndDropsWithAlignment)
{
  const Pair pair = simulatePair("arena", 5);
  Icp icp;
  icp.setInputSource(pair.source);
  icp.setInputTarget(pair.target);
  Cloud aligned;
  icp.align(aligned, perturbedGuess(pair.truth));
  const double aligned_score = icp.getSemanticFitnessScore(0.1);
  EXPECT_GT(aligned_score, 0.0);
  EXPECT_LT(aligned_score, 0.05 * 0.05);
  for (bool semantic : {true, false}) {
    Icp off;
    off.setSemantic(semantic);
    off.setMaximumIterations(1);
    off.setInputSource(pair.source);
    off.setInputTarget(pair.target);
    off.align(aligned, perturbedGuess(pair.truth));
    EXPECT_GT(off.getSemanticFitnessScore(0.1), aligned_score) << semantic;
  }
}

// ---- the pcl::Registration contract ----

namespace
{
using Registration = pcl::Registration<PointXYZSemantic, PointXYZSemantic>;

/// align() must throw an InputError whose message names `setting`.
template <typename Configure>
void
expectAlignRefuses(const Configure& configure, const std::string& setting, const std::string& advice)
{
  const Pair pair = simulatePair("arena", 3);
  Icp icp;
  icp.setInputSource(pair.source);
  icp.setInputTarget(pair.target);
  configure(icp);
  Cloud aligned;
  try {
    static_cast<Registration&>(icp).align(aligned, perturbedGuess(pair.truth));
    ADD_FAILURE() << "align() accepted " << setting;
  }
  catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(setting), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(advice), std::string::npos) << e.what();
  }
}
} // namespace

TEST(SemanticIcpAsPclRegistration, RegistersASimulatedPairThroughTheBaseClassOnly)
{
  const Pair pair = simulatePair("corridor", 4);
  Icp icp;
  Registration& registration = icp; // from here on only pcl::Registration's interface
  registration.setInputSource(pair.source);
  registration.setInputTarget(pair.target);
  registration.setMaxCorrespondenceDistance(0.15);
  registration.setMaximumIterations(100);
  registration.setTransformationEpsilon(1e-4 * 1e-4);
  registration.setEuclideanFitnessEpsilon(1e-6);
  Cloud aligned;
  registration.align(aligned, perturbedGuess(pair.truth));
  EXPECT_TRUE(registration.hasConverged());
  const Eigen::Isometry3d diff = pair.truth.inverse() * Eigen::Isometry3d(registration.getFinalTransformation().cast<double>());
  EXPECT_LT(diff.translation().norm(), 0.03);
  EXPECT_LT(rotationAngleDeg(diff.rotation()), 0.3);
  // PCL's label-blind fitness (max_range compared with the squared distance, as PCL does).
  const double fitness = registration.getFitnessScore(0.1 * 0.1);
  EXPECT_GT(fitness, 0.0);
  EXPECT_LT(fitness, 0.05 * 0.05);
  EXPECT_LT(registration.getFitnessScore(), std::numeric_limits<double>::max());

  // What the base-class calls did: a one-step schedule, the iteration cap.
  ASSERT_FALSE(icp.getResult().per_iteration.empty());
  for (const auto& it : icp.getResult().per_iteration)
    EXPECT_DOUBLE_EQ(it.max_distance, 0.15);
  EXPECT_LE(icp.getResult().iterations, 100);

  // No iterations: the guess itself, which fits worse.
  registration.setMaximumIterations(0);
  registration.align(aligned, perturbedGuess(pair.truth));
  EXPECT_FALSE(registration.hasConverged());
  EXPECT_GT(registration.getFitnessScore(0.1 * 0.1), 1.5 * fitness);
}

TEST(SemanticIcpAsPclRegistration, MaxCorrespondenceDistanceAndScheduleLastOneSetWins)
{
  Icp icp;
  // The default (point-to-plane) schedule's last d_max.
  EXPECT_DOUBLE_EQ(icp.getMaxCorrespondenceDistance(), DistanceSchedule::kPlaneFinal);
  EXPECT_EQ(icp.getMaxDistanceSchedule().size(), 2u);
  icp.setErrorMetric(ErrorMetric::PointToPoint); // no schedule set yet: the paper's follows
  EXPECT_DOUBLE_EQ(icp.getMaxCorrespondenceDistance(), 0.05);
  icp.setMaxCorrespondenceDistance(0.2);
  ASSERT_EQ(icp.getMaxDistanceSchedule().size(), 1u);
  EXPECT_DOUBLE_EQ(icp.getMaxDistanceSchedule()[0].max_distance, 0.2);
  icp.setMaxDistanceSchedule({{0, 0.3}, {5, 0.1}});
  EXPECT_EQ(icp.getMaxDistanceSchedule().size(), 2u);
  EXPECT_DOUBLE_EQ(icp.getMaxCorrespondenceDistance(), 0.1);
  icp.setMaxCorrespondenceDistance(0.12);

  const Pair pair = simulatePair("arena", 5);
  icp.setInputSource(pair.source);
  icp.setInputTarget(pair.target);
  Cloud aligned;
  icp.align(aligned, pair.truth.matrix().cast<float>());
  ASSERT_FALSE(icp.getResult().per_iteration.empty());
  for (const auto& it : icp.getResult().per_iteration)
    EXPECT_DOUBLE_EQ(it.max_distance, 0.12);
  icp.setMaxDistanceSchedule({{0, 0.3}, {5, 0.1}});
  icp.align(aligned, pair.truth.matrix().cast<float>());
  EXPECT_DOUBLE_EQ(icp.getResult().per_iteration.front().max_distance, 0.3);

  expectAlignRefuses([](Icp& i) { i.setMaxCorrespondenceDistance(-1.0); }, "setMaxCorrespondenceDistance", "> 0");
}

TEST(SemanticIcpAsPclRegistration, PclEpsilonsMapOntoTheConvergenceRuleLastOneSetWins)
{
  Icp icp;
  // Ours written into PCL's members, in PCL's units.
  EXPECT_DOUBLE_EQ(icp.getTransformationEpsilon(), 1e-4 * 1e-4);
  EXPECT_DOUBLE_EQ(icp.getTransformationRotationEpsilon(), std::cos(1e-3));
  EXPECT_DOUBLE_EQ(icp.getEuclideanFitnessEpsilon(), 1e-6);
  EXPECT_EQ(icp.getConvergenceRule().translation_epsilon, 1e-4);
  EXPECT_EQ(icp.getConvergenceRule().rotation_epsilon, 1e-3);
  // PCL's setters, PCL's meaning: squared translation, cosine, relative MSE (as its ICP).
  icp.setTransformationEpsilon(4e-6);
  icp.setTransformationRotationEpsilon(std::cos(0.01));
  icp.setEuclideanFitnessEpsilon(1e-3);
  EXPECT_DOUBLE_EQ(icp.getConvergenceRule().translation_epsilon, 2e-3);
  EXPECT_NEAR(icp.getConvergenceRule().rotation_epsilon, 0.01, 1e-9);
  EXPECT_DOUBLE_EQ(icp.getConvergenceRule().relative_mse_epsilon, 1e-3);
  // Ours again: they win, and PCL's members follow.
  icp.setConvergenceEpsilons(1e-5, 1e-4, 1e-7);
  EXPECT_EQ(icp.getConvergenceRule().translation_epsilon, 1e-5);
  EXPECT_EQ(icp.getConvergenceRule().rotation_epsilon, 1e-4);
  EXPECT_EQ(icp.getConvergenceRule().relative_mse_epsilon, 1e-7);
  EXPECT_DOUBLE_EQ(icp.getTransformationEpsilon(), 1e-10);
  // One PCL setter after ours changes only its epsilon.
  icp.setTransformationEpsilon(1e-6);
  EXPECT_DOUBLE_EQ(icp.getConvergenceRule().translation_epsilon, 1e-3);
  EXPECT_EQ(icp.getConvergenceRule().rotation_epsilon, 1e-4);
  EXPECT_EQ(icp.getConvergenceRule().relative_mse_epsilon, 1e-7);
  // PCL's default "off" (-max) switches the MSE test off.
  icp.setEuclideanFitnessEpsilon(-std::numeric_limits<double>::max());
  EXPECT_LT(icp.getConvergenceRule().relative_mse_epsilon, 0.0);

  // And align() obeys them: a loose fitness epsilon stops sooner than the default.
  const Pair pair = simulatePair("corridor", 3);
  int iterations[2];
  for (int loose = 0; loose < 2; ++loose) {
    Icp run;
    if (loose)
      static_cast<Registration&>(run).setEuclideanFitnessEpsilon(0.05);
    run.setInputSource(pair.source);
    run.setInputTarget(pair.target);
    Cloud aligned;
    run.align(aligned, perturbedGuess(pair.truth));
    EXPECT_TRUE(run.hasConverged());
    iterations[loose] = run.getResult().iterations;
  }
  EXPECT_LT(iterations[1], iterations[0]);
}

TEST(SemanticIcpAsPclRegistration, SettingsItCannotHonourMakeAlignThrowSayingWhatToUse)
{
  expectAlignRefuses(
      [](Icp& icp) {
        icp.setCorrespondenceEstimation(std::make_shared<SemanticCorrespondenceEstimation<PointXYZSemantic>>());
      },
      "setCorrespondenceEstimation", "pcl::IterativeClosestPoint with SemanticCorrespondenceEstimation");
  expectAlignRefuses(
      [](Icp& icp) { icp.setSearchMethodTarget(std::make_shared<pcl::search::KdTree<PointXYZSemantic>>()); },
      "setSearchMethodTarget", "setBucketSize / setSearchMode");
  expectAlignRefuses(
      [](Icp& icp) { icp.setSearchMethodSource(std::make_shared<pcl::search::KdTree<PointXYZSemantic>>()); },
      "setSearchMethodSource", "setBucketSize / setSearchMode");
  expectAlignRefuses(
      [](Icp& icp) {
        icp.setPointRepresentation(std::make_shared<pcl::DefaultPointRepresentation<PointXYZSemantic>>());
      },
      "setPointRepresentation", "x, y, z");
  expectAlignRefuses(
      [](Icp& icp) {
        icp.addCorrespondenceRejector(
            std::make_shared<pcl::registration::CorrespondenceRejectorSurfaceNormal>());
      },
      "addCorrespondenceRejector", "normals");
}

TEST(SemanticIcpAsPclRegistration, CorrespondenceRejectorsRunOnEveryIteration)
{
#if defined(__SANITIZE_ADDRESS__)
  // Under ASan, Eigen allocates with its handmade alignment in our instrumented code while
  // PCL's uninstrumented libpcl_registration frees with plain free (and the other way round):
  // an ABI mismatch of the sanitizer build only. The Release build runs this test.
  GTEST_SKIP() << "Eigen allocations cross into uninstrumented PCL code under ASan";
#endif
  const Pair pair = simulatePair("arena", 5);
  auto run = [&](const pcl::registration::CorrespondenceRejector::Ptr& rejector) {
    Icp icp;
    // The paper's metric: with the plane metric, the 3 cm distance rejector below keeps the
    // estimate creeping (0.9 mm per iteration at the cap), as any cut inside the range noise.
    icp.setErrorMetric(ErrorMetric::PointToPoint);
    if (rejector)
      icp.addCorrespondenceRejector(rejector);
    icp.setInputSource(pair.source);
    icp.setInputTarget(pair.target);
    Cloud aligned;
    icp.align(aligned, perturbedGuess(pair.truth));
    EXPECT_TRUE(icp.hasConverged()) << (rejector ? rejector->getClassName() : "none") << ": " << icp.getResult().stop_reason;
    return icp.getResult();
  };
  const RegistrationResult plain = run(nullptr);
  // Distance rejection from the moved source and the target PCL gets as points: every kept
  // pair within 3 cm (so the blobs were right), fewer pairs than d_max alone keeps.
  auto distance = std::make_shared<pcl::registration::CorrespondenceRejectorDistance>();
  distance->setMaximumDistance(0.03);
  const RegistrationResult rejected = run(distance);
  EXPECT_LT(rejected.per_iteration.front().pairs, plain.per_iteration.front().pairs);
  for (const auto& it : rejected.per_iteration) {
    EXPECT_LE(it.rms, 0.03);
    std::size_t sum = 0;
    for (auto c : it.pairs_per_label)
      sum += c;
    EXPECT_EQ(sum, it.pairs);
  }
  // A rejector needing no points: the best half of the pairs.
  auto trimmed = std::make_shared<pcl::registration::CorrespondenceRejectorTrimmed>();
  trimmed->setOverlapRatio(0.5f);
  trimmed->setMinCorrespondences(0);
  const RegistrationResult halved = run(trimmed);
  EXPECT_LE(halved.per_iteration.front().pairs, plain.per_iteration.front().pairs / 2 + 1);
}

TEST(SemanticIcpAsPclRegistration, VisualizationCallbackSeesEachIteration)
{
  const Pair pair = simulatePair("arena", 5);
  Icp icp;
  icp.setInputSource(pair.source);
  icp.setInputTarget(pair.target);
  int calls = 0;
  Cloud last;
  std::size_t last_pairs = 0;
  std::function<Registration::UpdateVisualizerCallbackSignature> callback =
      [&](const Cloud& source, const pcl::Indices& source_indices, const Cloud& target, const pcl::Indices& target_indices) {
        ++calls;
        last = source;
        last_pairs = source_indices.size();
        EXPECT_EQ(source_indices.size(), target_indices.size());
        EXPECT_EQ(target.size(), pair.target->size());
      };
  ASSERT_TRUE(icp.registerVisualizationCallback(callback));
  EXPECT_EQ(calls, 1); // PCL calls it once at registration
  Cloud aligned;
  icp.align(aligned, perturbedGuess(pair.truth));
  EXPECT_EQ(calls, 1 + icp.getResult().iterations);
  EXPECT_EQ(last_pairs, icp.getResult().pairs);
  // The last call showed the source moved by the final estimate.
  ASSERT_EQ(last.size(), aligned.size());
  for (std::size_t i = 0; i < last.size(); i += 997)
    if (std::isfinite(last[i].x))
      EXPECT_NEAR(last[i].x, aligned[i].x, 1e-5f);
}

TEST(SemanticIcpAsPclRegistration, FitnessScoreThroughTheBaseIsPclsOnALazyExactTree)
{
  const Pair pair = simulatePair("arena", 3);
  Icp icp;
  Registration& registration = icp;
  registration.setInputSource(pair.source);
  registration.setInputTarget(pair.target);
  Cloud aligned;
  registration.align(aligned, perturbedGuess(pair.truth));
  // The semantic align() never built the base class's tree.
  const auto tree = std::dynamic_pointer_cast<ApproximateKdTree<PointXYZSemantic>>(registration.getSearchMethodTarget());
  ASSERT_TRUE(tree);
  EXPECT_EQ(tree->size(), 0u);
  const double fitness = registration.getFitnessScore(0.1 * 0.1);
  EXPECT_GT(tree->size(), 0u);

  // PCL's own definition with FLANN's exact tree: the same number.
  Cloud moved;
  pcl::transformPointCloud(*pair.source, moved, registration.getFinalTransformation());
  pcl::search::KdTree<PointXYZSemantic> flann;
  flann.setInputCloud(pair.target);
  double sum = 0.0;
  int count = 0;
  pcl::Indices index;
  std::vector<float> sq_dist;
  for (const auto& p : moved)
    if (std::isfinite(p.x) && flann.nearestKSearch(p, 1, index, sq_dist) == 1 && sq_dist[0] <= 0.1 * 0.1) {
      sum += sq_dist[0];
      ++count;
    }
  ASSERT_GT(count, 0);
  EXPECT_NEAR(fitness, sum / count, 1e-9);
  // A source of NaN points only: no partner at all, PCL's "no score", no crash.
  Cloud::Ptr nan_cloud(new Cloud);
  nan_cloud->push_back(PointXYZSemantic(NAN, NAN, NAN, 2));
  registration.setInputSource(nan_cloud);
  EXPECT_EQ(registration.getFitnessScore(), std::numeric_limits<double>::max());
}

TEST(SemanticIcp, KeepsOnlyTheTargetsTreesAndNormals)
{
  // Trees (about 26 B a point), their index lists (4 B) and the normals (16 B): the build
  // scratch is not kept, nor the previous target's trees or normals.
  const Pair pair = simulatePair("corridor", 3);
  Icp icp;
  EXPECT_EQ(icp.getTargetMemoryBytes(), 0u);
  icp.setInputSource(pair.source);
  icp.setInputTarget(pair.target);
  Cloud aligned;
  icp.align(aligned, perturbedGuess(pair.truth));
  ASSERT_TRUE(icp.hasConverged());
  // Per point in the trees (finite, not on the robot); the normals cover every target point.
  std::size_t in_trees = 0;
  for (const auto& p : *pair.target)
    in_trees += pcl::isFinite(p) && p.label != static_cast<std::uint32_t>(pcl_semantic::SemanticLabel::Artefact);
  ASSERT_GT(in_trees, 10000u);
  const double normal_bytes = static_cast<double>(pair.target->size() * sizeof(pcl_semantic::SurfaceNormal));
  EXPECT_EQ(icp.getTargetNormals().capacity(), pair.target->size());
  const double per_point = (static_cast<double>(icp.getTargetMemoryBytes()) - normal_bytes) / in_trees;
  EXPECT_GT(per_point, 20.0);
  EXPECT_LT(per_point, 36.0);
  // A new target replaces what was kept.
  icp.setInputTarget(pair.source);
  icp.setInputSource(pair.target);
  icp.align(aligned, perturbedGuess(pair.truth.inverse()));
  EXPECT_LT(static_cast<double>(icp.getTargetMemoryBytes()) / pair.source->size(), 16.0 + 36.0);
}
