// The paper mode: setPaperPreset (ICP and classifier), ScanMapper::Options::paper(), and the
// tools' --paper flag. The paper's method keeps d_max 0.15 m for all of the first 15
// iterations, searches by plain descent without the leaf cache, and has no acceleration.
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <pcl_semantic/registration/paper_preset.h>
#include <pcl_semantic/registration/semantic_icp.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include "test_support.h"

#include <gtest/gtest.h>

#include <fstream>

#include <filesystem>

using namespace pcl_semantic;
using Icp = SemanticIterativeClosestPoint<PointXYZSemantic>;
using Cloud = pcl::PointCloud<PointXYZSemantic>;
using Classifier = GradientClassifier<pcl::PointXYZ, PointXYZSemantic>;

namespace
{
Cloud::Ptr
classify(const pcl::PointCloud<pcl::PointXYZ>::Ptr& scan)
{
  Classifier c;
  c.setInputCloud(scan);
  Cloud::Ptr out(new Cloud);
  c.filter(*out);
  return out;
}

/// Two consecutive corridor scans and a guess 3 cm and 0.5° off the truth: close enough for
/// the defaults' first stage to converge well before iteration 15.
struct SimulatedPair
{
  Cloud::Ptr source, target;
  Eigen::Matrix4f guess;
};

SimulatedPair
simulatePair()
{
  ScanSimulator sim(Scene::byName("corridor"), ScannerModel());
  const auto path = sim.groundTruthPath(2, 5);
  SimulatedPair p;
  p.target = classify(sim.simulate(path[0], 5).cloud);
  p.source = classify(sim.simulate(path[1], 105).cloud);
  Eigen::Isometry3d error = Eigen::Isometry3d::Identity();
  error.translation() = Eigen::Vector3d(0.03, -0.01, 0.0);
  error.linear() = Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.guess = ((path[0].inverse() * path[1]) * error).matrix().cast<float>();
  return p;
}

RegistrationResult
align(Icp& icp, const SimulatedPair& p)
{
  icp.setInputSource(p.source);
  icp.setInputTarget(p.target);
  Cloud aligned;
  icp.align(aligned, p.guess);
  return icp.getResult();
}
} // namespace

TEST(PaperPreset, SwitchesOffEveryAdditionAndSetsThePapersSchedule)
{
  Icp icp;
  ASSERT_TRUE(icp.getAcceleration()); // the defaults differ from the paper: the test means something
  setPaperPreset(icp);
  EXPECT_TRUE(icp.getSemantic());
  EXPECT_EQ(icp.getSearchMode(), IcpSearchMode::Approximate);
  EXPECT_FALSE(icp.getAcceleration());
  EXPECT_FALSE(icp.getConvergenceRule().advance_on_convergence);
  const auto schedule = icp.getMaxDistanceSchedule();
  ASSERT_EQ(schedule.size(), 2u);
  EXPECT_EQ(schedule[0].first_iteration, 0);
  EXPECT_DOUBLE_EQ(schedule[0].max_distance, 0.15);
  EXPECT_EQ(schedule[1].first_iteration, 15);
  EXPECT_DOUBLE_EQ(schedule[1].max_distance, 0.05);

  Icp tree;
  setPaperPreset(tree, false);
  EXPECT_FALSE(tree.getSemantic()); // Table 1's single-tree rows

  Classifier classifier;
  ASSERT_NE(classifier.getMode(), Classifier::Mode::Paper);
  setPaperPreset(classifier);
  EXPECT_EQ(classifier.getMode(), Classifier::Mode::Paper);
}

TEST(PaperPreset, KeepsTheFirstDistanceForAllFifteenIterationsWhereTheDefaultsDropEarly)
{
  // A scan against itself from the identity: every estimate is settled at once, so any early
  // drop of d_max would show at iteration 1.
  SimulatedPair same = simulatePair();
  same.source = same.target;
  same.guess = Eigen::Matrix4f::Identity();
  Icp paper;
  setPaperPreset(paper);
  const RegistrationResult r = align(paper, same);
  ASSERT_GT(r.iterations, 15) << r.stop_reason;
  for (int i = 0; i < 15; ++i)
    EXPECT_DOUBLE_EQ(r.per_iteration[i].max_distance, 0.15) << "iteration " << i;
  for (int i = 15; i < r.iterations; ++i)
    EXPECT_DOUBLE_EQ(r.per_iteration[i].max_distance, 0.05) << "iteration " << i;
  EXPECT_TRUE(r.converged) << r.stop_reason;

  // The defaults (early drop on) leave 0.15 m at once on the same pair (the paper's metric
  // and schedule with the defaults' extras).
  Icp defaults;
  defaults.setErrorMetric(ErrorMetric::PointToPoint);
  const RegistrationResult d = align(defaults, same);
  ASSERT_GE(d.iterations, 2) << d.stop_reason;
  EXPECT_DOUBLE_EQ(d.per_iteration[1].max_distance, 0.05)
      << "the defaults no longer drop d_max early: this test compares nothing";
  EXPECT_LT(d.iterations, 15);

  // And the paper's first stage really runs: on the offset pair the paper needs more than 15.
  const SimulatedPair pair = simulatePair();
  Icp paper_offset;
  setPaperPreset(paper_offset);
  const RegistrationResult o = align(paper_offset, pair);
  ASSERT_GT(o.iterations, 15);
  EXPECT_DOUBLE_EQ(o.per_iteration[14].max_distance, 0.15);
}

TEST(PaperPreset, GivesTheSameResultAsTheSettingsSpelledOut)
{
  const SimulatedPair pair = simulatePair();
  Icp preset;
  setPaperPreset(preset);
  Icp spelled;
  spelled.setErrorMetric(ErrorMetric::PointToPoint);
  spelled.setSearchMode(IcpSearchMode::Approximate);
  spelled.setMaxDistanceSchedule({{0, 0.15}, {15, 0.05}});
  spelled.setAdvanceOnConvergence(false);
  spelled.setAcceleration(false);
  spelled.setSourceSubset(SourceSubset{1, 1.0});
  EXPECT_EQ(preset.getSourceSubset().stride, 1);
  const RegistrationResult a = align(preset, pair);
  const RegistrationResult b = align(spelled, pair);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_TRUE(preset.getFinalTransformation().isApprox(spelled.getFinalTransformation(), 1e-6f));
}

TEST(PaperPreset, ScanMapperOptionsReachTheIcp)
{
  const ScanMapper::Options paper = ScanMapper::Options::paper();
  EXPECT_TRUE(paper.icp.semantic);
  EXPECT_EQ(paper.icp.search_mode, IcpSearchMode::Approximate);
  EXPECT_FALSE(paper.icp.acceleration);
  EXPECT_FALSE(paper.icp.convergence.advance_on_convergence);
  EXPECT_EQ(paper.icp.metric, ErrorMetric::PointToPoint);
  EXPECT_EQ(paper.icp.source_subset.stride, 1);
  EXPECT_FALSE(paper.retry.enabled) << "one registration per scan, as the paper's";
  EXPECT_FALSE(paper.adaptive.enabled);
  ASSERT_EQ(paper.icp.schedule.size(), 2u);
  EXPECT_EQ(paper.icp.schedule.steps()[1].first_iteration, 15);
  EXPECT_FALSE(ScanMapper::Options::paper(false).icp.semantic);
  // The paper preset is written once: the mapper's is the ICP's.
  const IcpSettings icp_paper = IcpSettings::paper();
  EXPECT_EQ(paper.icp.schedule.steps().size(), icp_paper.schedule.steps().size());
  EXPECT_EQ(paper.icp.schedule.finalMaxDistance(), icp_paper.schedule.finalMaxDistance());
  const ScanMapper::Options defaults;
  EXPECT_TRUE(defaults.icp.acceleration);
  EXPECT_TRUE(defaults.icp.convergence.advance_on_convergence);
  EXPECT_EQ(defaults.icp.source_subset.stride, 1) << "the mapper's default: no source subset";

  // The mapper's scan 1 keeps 0.15 m for 15 iterations in paper mode.
  ScanSimulator sim(Scene::byName("corridor"), ScannerModel());
  const auto scans = sim.simulateSequence(2, 9);
  ScanMapper mapper;
  mapper.setOptions(paper);
  mapper.addScan(scans[0].cloud, scans[0].odometry_pose);
  const auto& record = mapper.addScan(scans[1].cloud, scans[1].odometry_pose);
  EXPECT_EQ(record.attempts.size(), 1u);
  const auto& iterations = record.registration.per_iteration;
  ASSERT_FALSE(iterations.empty());
  for (int i = 0; i < std::min<int>(15, static_cast<int>(iterations.size()) - 1); ++i)
    EXPECT_DOUBLE_EQ(iterations[i].max_distance, 0.15) << "iteration " << i;
}

TEST(PaperFlag, RegisterAndMapRunThePaperAndRefuseFlagsThatContradictIt)
{
  namespace fs = std::filesystem;
  if (!fs::exists(std::string(PCL_SEMANTIC_BIN_DIR) + "/pcl_semantic_register"))
    GTEST_SKIP() << "tools not built";
  test_support::TempDir dir("paper_flag");
  ScanSimulator sim(Scene::byName("corridor"), ScannerModel());
  const auto scans = sim.simulateSequence(2, 9);
  std::filesystem::create_directory(dir / "seq");
  PoseList odometry;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    saveScan(dir / ("seq/" + scanFileName(static_cast<int>(i))), *scans[i].cloud);
    odometry.emplace_back(static_cast<int>(i), scans[i].odometry_pose);
  }
  writeTumPoses(dir / "seq/odometry.txt", odometry);
  const std::string source = dir / "seq/scan001.pcd", target = dir / "seq/scan000.pcd";

  for (const char* other : {"search = exact", "metric = point-to-plane"}) {
    std::ofstream(dir / "other.conf") << other << "\n";
    const auto r = test_support::runTool(
        "register", {source, target, "--paper", "--config", dir / "other.conf", "--out", dir / "a.pcd"}, dir.path.string());
    EXPECT_EQ(r.exit_code, 2) << r.command << "\n" << r.err;
    EXPECT_NE(r.err.find("--paper"), std::string::npos) << r.err;
    const auto m = test_support::runTool("map", {dir / "seq", "--paper", "--config", dir / "other.conf", "--out", dir / "m"},
                                         dir.path.string());
    EXPECT_EQ(m.exit_code, 2) << m.command << "\n" << m.err;
  }
  EXPECT_FALSE(fs::exists(dir / "a.pcd"));

  const auto r = test_support::runTool("register", {source, target, "--paper", "--out", dir / "a.pcd"},
                                       dir.path.string());
  EXPECT_NE(r.exit_code, 2) << r.err;
  EXPECT_TRUE(fs::exists(dir / "a.pcd")) << r.out << r.err;
  EXPECT_NE(r.out.find("(0 on the source subset)"), std::string::npos) << "the paper pairs all points\n" << r.out;

  // The defaults start on the source subset; all_points = true does not.
  const std::string guess = dir / "guess.txt";
  {
    const Eigen::Matrix4d g = (scans[0].odometry_pose.inverse() * scans[1].odometry_pose).matrix();
    std::ofstream out(guess);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        out << g(i, j) << (j < 3 ? " " : "\n");
  }
  const auto d = test_support::runTool("register", {source, target, "--guess", guess, "--out", dir / "d.pcd"},
                                       dir.path.string());
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(d.out.find("(0 on the source subset)"), std::string::npos) << d.out;
  std::ofstream(dir / "all.conf") << "all_points = true\n";
  const auto all = test_support::runTool(
      "register", {source, target, "--guess", guess, "--config", dir / "all.conf", "--out", dir / "e.pcd"},
      dir.path.string());
  ASSERT_EQ(all.exit_code, 0) << all.err;
  EXPECT_NE(all.out.find("(0 on the source subset)"), std::string::npos) << all.out;
  const auto m = test_support::runTool("map", {dir / "seq", "--paper", "--quiet", "--out", dir / "m"},
                                       dir.path.string());
  EXPECT_EQ(m.exit_code, 0) << m.err;
  EXPECT_NE(test_support::slurp(dir / "m/report.json").find("\"paper\": true"), std::string::npos)
      << test_support::slurp(dir / "m/report.json");
}
