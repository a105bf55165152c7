#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <pcl_semantic/simulation/scan_simulator.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/mapping/trajectory_error.h>
#include <pcl_semantic/mapping/map_quality.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

using namespace pcl_semantic;
namespace fs = std::filesystem;

namespace
{
struct Mapped
{
  TrajectoryError registered, odometry;
  std::size_t warnings = 0;
};

Mapped
mapSequence(const std::string& scene, bool metascan, double voxel = 0.0)
{
  ScanSimulator sim(Scene::byName(scene), ScannerModel());
  const auto scans = sim.simulateSequence(9, 1);
  ScanMapper mapper;
  ScanMapper::Options options;
  options.metascan = metascan;
  options.voxel_size = voxel;
  mapper.setOptions(options);
  std::vector<Eigen::Isometry3d> truth, odometry;
  for (const auto& s : scans) {
    mapper.addScan(s.cloud, s.odometry_pose);
    truth.push_back(s.groundtruth_pose);
    odometry.push_back(s.odometry_pose);
  }
  Mapped m;
  m.registered = compareTrajectories(mapper.getPoses(), truth);
  m.odometry = compareTrajectories(odometry, truth);
  for (const auto& r : mapper.getRecords())
    m.warnings += r.warnings.size();
  return m;
}

int
runCommand(const std::string& cmd)
{
  const int status = std::system((cmd + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
} // namespace

class MappedScenes : public ::testing::TestWithParam<std::string>
{};

TEST_P(MappedScenes, MetascanMapBeatsOdometryWithinTheBounds)
{
  const Mapped m = mapSequence(GetParam(), true);
  EXPECT_LT(m.registered.translation_rmse, 0.03);
  EXPECT_LT(m.registered.rotation_rmse_deg, 0.5);
  // Registration did the work: odometry alone is several times worse.
  EXPECT_GT(m.odometry.translation_rmse, 4 * m.registered.translation_rmse);
  EXPECT_GT(m.odometry.rotation_rmse_deg, 4 * m.registered.rotation_rmse_deg);
}

INSTANTIATE_TEST_SUITE_P(Scenes, MappedScenes, ::testing::Values("corridor", "arena"));

TEST(ScanMapper, ReducedPointsStillMapWell)
{
  const Mapped m = mapSequence("arena", false, 0.1);
  EXPECT_LT(m.registered.translation_rmse, 0.10);
  EXPECT_LT(m.registered.rotation_rmse_deg, 1.0);
  EXPECT_GT(m.odometry.translation_rmse, 2 * m.registered.translation_rmse);
}

TEST(ScanMapper, GlobalRelaxationOnSameLabelPairsKeepsTheTrajectory)
{
#if defined(__SANITIZE_ADDRESS__)
  // Under ASan, Eigen allocates with its handmade alignment in our instrumented code while
  // PCL's uninstrumented libpcl_registration frees with plain free (and the other way round):
  // an ABI mismatch of the sanitizer build only. The Release build runs this test.
  GTEST_SKIP() << "Eigen allocations cross into uninstrumented PCL code under ASan";
#endif
  ScanSimulator sim(Scene::byName("arena"), ScannerModel());
  const auto scans = sim.simulateSequence(6, 2);
  ScanMapper mapper;
  ScanMapper::Options options;
  options.global_relaxation = true;
  mapper.setOptions(options);
  std::vector<Eigen::Isometry3d> truth;
  for (const auto& s : scans) {
    mapper.addScan(s.cloud, s.odometry_pose);
    truth.push_back(s.groundtruth_pose);
  }
  const TrajectoryError before = compareTrajectories(mapper.getPoses(), truth);
  const double moved = mapper.finish();
  const TrajectoryError after = compareTrajectories(mapper.getPoses(), truth);
  RecordProperty("translation_rmse_before", std::to_string(before.translation_rmse));
  RecordProperty("translation_rmse_after", std::to_string(after.translation_rmse));
  const ScanMapper::Relaxation& r = mapper.getRelaxation();
  RecordProperty("lum_kept", r.kept ? "yes" : "no");
  EXPECT_TRUE(r.ran);
  EXPECT_GT(r.moved, 0.0);  // LUM had edges: same-label pairs were found
  EXPECT_LT(r.moved, 0.02); // and proposed to move the registered poses a little only
  EXPECT_EQ(moved, r.kept ? r.moved : 0.0);
  if (!r.kept) // the check found the consecutive scans less consistent: the registered poses stay
    EXPECT_EQ(after.translation_rmse, before.translation_rmse);
  EXPECT_LT(after.translation_rmse, std::max(0.03, 1.5 * before.translation_rmse));
  EXPECT_LT(after.rotation_rmse_deg, std::max(0.5, 1.5 * before.rotation_rmse_deg));
}

TEST(ScanMapper, FlagsADoubtfulMatchNamingTheScan)
{
  ScanSimulator sim(Scene::byName("corridor"), ScannerModel());
  const auto path = sim.groundTruthPath(2, 1);
  ScanMapper mapper;
  mapper.addScan(sim.simulate(path[0], 1).cloud, path[0], "first.pcd");
  // The second scan's guess is 3 m off: little overlap within d_max.
  Eigen::Isometry3d wrong = path[1];
  wrong.translation() += Eigen::Vector3d(3.0, 1.0, 0.0);
  const auto& record = mapper.addScan(sim.simulate(path[1], 2).cloud, wrong, "second.pcd");
  ASSERT_FALSE(record.warnings.empty());
  EXPECT_NE(record.warnings.front().find("second.pcd"), std::string::npos);
}

TEST(ScanMapper, RejectsBadScans)
{
  ScanMapper mapper;
  pcl::PointCloud<pcl::PointXYZ>::Ptr empty(new pcl::PointCloud<pcl::PointXYZ>);
  EXPECT_THROW(mapper.addScan(empty, Eigen::Isometry3d::Identity()), InputError);
  pcl::PointCloud<pcl::PointXYZ>::Ptr nan(new pcl::PointCloud<pcl::PointXYZ>(4, 4));
  for (auto& p : *nan)
    p.x = p.y = p.z = NAN;
  EXPECT_THROW(mapper.addScan(nan, Eigen::Isometry3d::Identity()), InputError);
  // An unorganized scan is no error: the classifier labels any cloud.
  pcl::PointCloud<pcl::PointXYZ>::Ptr flat(new pcl::PointCloud<pcl::PointXYZ>);
  flat->push_back(pcl::PointXYZ(1, 2, 3));
  flat->push_back(pcl::PointXYZ(1, 2, 4));
  EXPECT_NO_THROW(mapper.addScan(flat, Eigen::Isometry3d::Identity()));
  ScanMapper::Options bad;
  bad.voxel_size = -1;
  EXPECT_THROW(mapper.setOptions(bad), InputError);
}

TEST(MapApp, MapsASimulatedSequenceEndToEnd)
{
  const fs::path dir = fs::temp_directory_path() / ("pcl_semantic_map_app_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string bin = PCL_SEMANTIC_BIN_DIR;
  ASSERT_EQ(runCommand(bin + "/pcl_semantic_simulate " + (dir / "seq").string() + " --scans 4 --seed 2"), 0);
  ASSERT_EQ(runCommand(bin + "/pcl_semantic_map " + (dir / "seq").string() + " --out " + (dir / "map").string() +
                       " --metascan --quiet"),
            0);
  for (const char* f : {"poses.txt", "map.pcd", "floorplan.png", "map_top.png", "map_side.png", "report.json"})
    EXPECT_TRUE(fs::exists(dir / "map" / f)) << f;
  EXPECT_EQ(readTumPoses((dir / "map" / "poses.txt").string()).size(), 4u);
  const auto map = loadLabelledScan((dir / "map" / "map.pcd").string());
  EXPECT_GT(map->size(), 4u * 20000u);
  std::ifstream report((dir / "map" / "report.json").string());
  std::stringstream text;
  text << report.rdbuf();
  EXPECT_NE(text.str().find("\"ate_m\""), std::string::npos);
  // Scans whose registration ran exact-search iterations, from a report's text.
  auto scansWithExactSearch = [](const std::string& json) {
    const std::string key = "\"exact_search_iterations\": ";
    std::size_t scans = 0;
    for (std::size_t at = json.find(key); at != std::string::npos; at = json.find(key, at + 1))
      scans += std::atoi(json.c_str() + at + key.size()) > 0 ? 1 : 0;
    return scans;
  };
  EXPECT_NE(text.str().find("\"exact_search_iterations\": 0"), std::string::npos);
  EXPECT_EQ(scansWithExactSearch(text.str()), 0u) << "approximate search only by default";

  // search = exact (settings file): the registrations run exact search.
  std::ofstream((dir / "exact.conf").string()) << "search = exact\n";
  ASSERT_EQ(runCommand(bin + "/pcl_semantic_map " + (dir / "seq").string() + " --out " + (dir / "exact").string() +
                       " --config " + (dir / "exact.conf").string() + " --quiet"),
            0);
  std::ifstream exact_report((dir / "exact" / "report.json").string());
  std::stringstream exact_text;
  exact_text << exact_report.rdbuf();
  EXPECT_GE(scansWithExactSearch(exact_text.str()), 1u) << exact_text.str();
  // refine (removed in 0.5.0) is refused with a message saying so.
  std::ofstream((dir / "refine.conf").string()) << "refine = true\n";
  EXPECT_EQ(runCommand(bin + "/pcl_semantic_map " + (dir / "seq").string() + " --out " + (dir / "refined").string() +
                       " --config " + (dir / "refine.conf").string() + " --quiet"),
            2);
  EXPECT_FALSE(fs::exists(dir / "refined" / "poses.txt"));

  // Bad input: no partial outputs.
  EXPECT_NE(runCommand(bin + "/pcl_semantic_map " + (dir / "missing").string() + " --out " + (dir / "out2").string()), 0);
  EXPECT_FALSE(fs::exists(dir / "out2" / "poses.txt"));
  EXPECT_EQ(runCommand(bin + "/pcl_semantic_map " + (dir / "seq").string()), 2); // --out missing
  EXPECT_EQ(runCommand(bin + "/pcl_semantic_map " + (dir / "seq").string() + " --out x --bogus"), 2);
  fs::remove_all(dir);
}

namespace
{
/// Scans of a simulated car lidar (multi-beam) sequence, written as a user without odometry
/// has them: scanNNN.pcd and groundtruth.txt, no odometry.txt. Sweeps `step` metres apart
/// along the route (1 m: 10 m/s at 10 Hz), headings within ±`yaw_jitter_deg` of it.
void
writeSequenceWithoutOdometry(const fs::path& dir, const std::string& scene, int scans, double step,
                             double yaw_jitter_deg)
{
  ScanSimulator sim(Scene::byName(scene), ScannerModel::velodyneHdl64e());
  RoutePerturbation route;
  route.step_length = step;
  route.max_yaw_offset_deg = yaw_jitter_deg;
  sim.setRoutePerturbation(route);
  fs::create_directories(dir);
  PoseList truth;
  const auto simulated = sim.simulateSequence(scans, 3);
  for (int i = 0; i < scans; ++i) {
    saveScan((dir / scanFileName(i)).string(), *simulated[i].cloud);
    truth.emplace_back(i, simulated[i].groundtruth_pose);
  }
  writeTumPoses((dir / "groundtruth.txt").string(), truth);
}

bool
isNear(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b)
{
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff() < 1e-9;
}
} // namespace

TEST(ScanMapper, PredictsConstantVelocityWithoutOdometryAndTheOdometryIncrementWithIt)
{
  ScanSimulator sim(Scene::byName("corridor"), ScannerModel());
  const auto scans = sim.simulateSequence(3, 4);
  ScanMapper mapper;
  ScanMapper::Prediction prediction;
  EXPECT_TRUE(isNear(mapper.predictPose(nullptr, prediction), Eigen::Isometry3d::Identity()));
  // Copies: addScan returns a reference into the records, which the next addScan may move.
  const ScanMapper::ScanRecord first = mapper.addScan(scans[0].cloud);
  EXPECT_EQ(first.prediction, ScanMapper::Prediction::PreviousPose);
  EXPECT_FALSE(first.has_odometry);
  const Eigen::Isometry3d pose0 = first.pose;
  const ScanMapper::ScanRecord second = mapper.addScan(scans[1].cloud); // no velocity known yet: from scan 0's pose
  EXPECT_EQ(second.prediction, ScanMapper::Prediction::PreviousPose);
  EXPECT_TRUE(isNear(second.initial_pose, pose0));
  // d_max started at 3 sigma of the prior (no prediction error seen yet), at most the scan's
  // median range.
  ASSERT_FALSE(second.registration.per_iteration.empty());
  EXPECT_DOUBLE_EQ(second.registration.per_iteration.front().max_distance,
                   std::min(3 * second.predicted_sigma, second.median_range));
  {
    // A blown-up sigma is bounded by what the scan supports: its median range.
    ScanMapper wide;
    ScanMapper::Options options;
    options.adaptive.initial_sigma = 3.0; // 3 sigma = 9 m in a corridor whose median range is about 1.3 m
    wide.setOptions(options);
    wide.addScan(scans[0].cloud);
    const ScanMapper::ScanRecord bounded = wide.addScan(scans[1].cloud);
    EXPECT_GT(bounded.median_range, 0.5);
    EXPECT_LT(bounded.median_range, 3.0);
    EXPECT_DOUBLE_EQ(bounded.attempts.front().first_max_distance, bounded.median_range);
  }
  EXPECT_DOUBLE_EQ(second.predicted_sigma, ScanMapper::Options().adaptive.initial_sigma);
  EXPECT_DOUBLE_EQ(second.registration.per_iteration.back().max_distance,
                   ScanMapper::Options().adaptive.final_max_distance);
  const Eigen::Isometry3d pose1 = second.pose;
  const ScanMapper::ScanRecord third = mapper.addScan(scans[2].cloud);
  EXPECT_EQ(third.prediction, ScanMapper::Prediction::ConstantVelocity);
  EXPECT_TRUE(isNear(third.initial_pose, pose1 * (pose0.inverse() * pose1))); // pose_1 · (pose_0⁻¹ · pose_1)
  EXPECT_NE(third.predicted_sigma, second.predicted_sigma) << "scan 1's prediction error was learnt";
  const Eigen::Isometry3d pose2 = third.pose;
  EXPECT_TRUE(isNear(mapper.predictPose(nullptr, prediction), pose2 * (pose1.inverse() * pose2)));
  EXPECT_EQ(prediction, ScanMapper::Prediction::ConstantVelocity);

  // With odometry: the odometry increment, and the fixed schedule.
  ScanMapper with_odometry;
  const ScanMapper::ScanRecord anchor = with_odometry.addScan(scans[0].cloud, scans[0].odometry_pose);
  EXPECT_TRUE(isNear(anchor.pose, scans[0].odometry_pose));
  EXPECT_EQ(anchor.prediction, ScanMapper::Prediction::Odometry);
  const Eigen::Isometry3d anchor_pose = anchor.pose;
  const ScanMapper::ScanRecord next = with_odometry.addScan(scans[1].cloud, scans[1].odometry_pose);
  EXPECT_EQ(next.prediction, ScanMapper::Prediction::Odometry);
  EXPECT_TRUE(isNear(next.initial_pose, anchor_pose * (scans[0].odometry_pose.inverse() * scans[1].odometry_pose)));
  EXPECT_EQ(next.predicted_sigma, 0.0);
  EXPECT_DOUBLE_EQ(next.registration.per_iteration.front().max_distance, ScanMapper::Options().icp.schedule.maxDistance(0));
  // A scan without odometry after scans with it: constant velocity from the registered poses.
  const Eigen::Isometry3d odometry_pose1 = next.pose;
  with_odometry.predictPose(nullptr, prediction);
  EXPECT_EQ(prediction, ScanMapper::Prediction::ConstantVelocity);
  EXPECT_TRUE(isNear(with_odometry.predictPose(nullptr, prediction),
                     odometry_pose1 * (anchor_pose.inverse() * odometry_pose1)));
}

TEST(ScanMapper, ASequenceWithoutOdometryMapsWithinTheBounds)
{
  test_support::TempDir dir("pcl_semantic_no_odometry");
  const fs::path seq_dir = dir.path / "seq";
  writeSequenceWithoutOdometry(seq_dir, "arena", 6, 1.0, 2.0);
  const ScanSequence seq = readSequenceDirectory(seq_dir.string());
  ASSERT_FALSE(seq.hasOdometry());
  ScanMapper mapper;
  ScanMapper::Options options;
  options.metascan = true;
  mapper.setOptions(options);
  std::size_t warnings = 0;
  for (const auto& file : seq.scan_files) {
    const auto& record = mapper.addScan(loadScan(file), fs::path(file).filename().string());
    warnings += record.warnings.size();
    for (const auto& w : record.warnings)
      ADD_FAILURE() << w;
  }
  const TrajectoryError e = compareTrajectories(mapper.getPoses(), seq.groundtruth);
  RecordProperty("ate_cm", std::to_string(e.translation_rmse * 100));
  RecordProperty("rotation_deg", std::to_string(e.rotation_rmse_deg));
  EXPECT_LT(e.translation_rmse, 0.02); // measured 0.35 cm, 0.08°
  EXPECT_LT(e.rotation_rmse_deg, 0.3);
  EXPECT_EQ(warnings, 0u);
  for (std::size_t i = 2; i < mapper.size(); ++i)
    EXPECT_EQ(mapper.getRecords()[i].prediction, ScanMapper::Prediction::ConstantVelocity) << "scan " << i;

  // The tool: accepted, predicted, reported.
  const auto run = test_support::runTool("map", {seq_dir.string(), "--out", dir / "map", "--metascan", "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.err.find("has no odometry.txt: poses are predicted"), std::string::npos) << run.err;
  EXPECT_NE(run.out.find("error vs ground truth"), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find("odometry alone"), std::string::npos) << "there is no odometry to compare";
  const std::string report = test_support::slurp(dir / "map/report.json");
  EXPECT_NE(report.find("\"odometry\": false"), std::string::npos);
  EXPECT_NE(report.find("\"prediction\": \"constant velocity\""), std::string::npos);
  EXPECT_NE(report.find("\"stop_reason\": \"converged\""), std::string::npos);
  EXPECT_EQ(report.find("\"odometry_ate_m\""), std::string::npos);
  const std::size_t ate = report.find("\"ate_m\": ");
  ASSERT_NE(ate, std::string::npos);
  EXPECT_LT(std::atof(report.c_str() + ate + 9), 0.02);
}

TEST(MapApp, AScanAtTheIterationCapSaysWhyInTheReport)
{
  test_support::TempDir dir("pcl_semantic_cap");
  const fs::path seq_dir = dir.path / "seq";
  writeSequenceWithoutOdometry(seq_dir, "arena", 2, 1.0, 2.0);
  std::ofstream(dir / "cap.conf") << "max_iterations = 3\n";
  const auto run =
      test_support::runTool("map", {seq_dir.string(), "--out", dir / "map", "--config", dir / "cap.conf", "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.err.find("scan001.pcd: registration did not converge (iteration cap ("), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("scan001.pcd: doubtful from its prediction; retried"), std::string::npos) << run.err;
  // The first attempt's reason, and the retries (3 times the cap), are in the report.
  const std::string report = test_support::slurp(dir / "map/report.json");
  EXPECT_NE(report.find("scan001.pcd: registration did not converge (iteration cap (3 iterations) before the last d_max: "
                        "at step 1"),
            std::string::npos) << report;
  EXPECT_NE(report.find("\"max_iterations\": 9"), std::string::npos) << report;
}

namespace
{
/// Maps `n` simulated scans (seed 1) of `scene` in metascan mode with `local`.
std::unique_ptr<ScanMapper>
mapMetascan(const std::string& scene, int n, const ScanMapper::LocalMap& local, double voxel = 0.0,
            std::vector<Eigen::Isometry3d>* truth = nullptr, ErrorMetric metric = ErrorMetric::PointToPlane)
{
  ScanSimulator sim(Scene::byName(scene), ScannerModel());
  const auto scans = sim.simulateSequence(n, 1);
  auto owner = std::make_unique<ScanMapper>();
  ScanMapper& mapper = *owner;
  ScanMapper::Options options;
  options.metascan = true;
  options.voxel_size = voxel;
  options.local_map = local;
  options.icp.metric = metric;
  options.icp.schedule = DistanceSchedule::withGuess(metric);
  options.visibility.cull_back_faces = metric == ErrorMetric::PointToPlane; // as the map tool
  options.local_map.median = metric == ErrorMetric::PointToPlane;
  mapper.setOptions(options);
  // The simulated Kurt3D's body, as pcl_semantic_map learns it from the sequence.
  mapper.classifier().setArtefactRegion(0.40, -1.0, 0.20);
  for (const auto& s : scans) {
    mapper.addScan(s.cloud, s.odometry_pose);
    if (truth)
      truth->push_back(s.groundtruth_pose);
  }
  return owner;
}
} // namespace

TEST(ScanMapper, TheCroppedMetascanStaysBoundedAsTheMapGrows)
{
  // 16 corridor scans (all points), 1 m apart, the last four in the lab beside the corridor:
  // the metascan of every point grows by a scan per scan; the voxel map only where new space
  // is seen (and where the noise reaches), and the part within a lab scan's reach is smaller.
  const int n = 16;
  ScanMapper::LocalMap whole;
  whole.crop = false;
  const auto all = mapMetascan("corridor", n, whole);
  const auto cropped = mapMetascan("corridor", n, ScanMapper::LocalMap());
  const auto& a = all->getRecords();
  const auto& c = cropped->getRecords();
  ASSERT_EQ(a.size(), std::size_t(n));
  std::size_t every_point = 0; // the paper's metascan before the last scan
  for (int i = 0; i + 1 < n; ++i)
    every_point += a[i].reduced_points;
  RecordProperty("every_point_metascan_last", std::to_string(every_point));
  RecordProperty("voxel_map_last", std::to_string(a[n - 1].target_points));
  RecordProperty("cropped_voxel_map_last", std::to_string(c[n - 1].target_points));
  EXPECT_LT(a[n - 1].target_points, every_point / 3) << "the voxel map grows like the metascan of every point";
  for (int i = n - 3; i < n; ++i)
    EXPECT_LT(c[i].target_points, 0.8 * a[i].target_points) << "scan " << i << ": the crop kept what it cannot see";
  // The pairwise target is the previous scan.
  ScanMapper pairwise;
  ScanSimulator sim(Scene::byName("arena"), ScannerModel());
  const auto scans = sim.simulateSequence(2, 1);
  pairwise.addScan(scans[0].cloud, scans[0].odometry_pose);
  // Copies: the next addScan moves the records (the reference it returns is the new last one).
  const std::size_t second_target = pairwise.addScan(scans[1].cloud, scans[1].odometry_pose).target_points;
  const std::size_t first_reduced = pairwise.getRecords()[0].reduced_points;
  // Less the surfaces the second scan cannot see from its predicted pose (Visibility).
  EXPECT_LE(second_target, first_reduced);
  EXPECT_GT(second_target, first_reduced * 8 / 10); // measured 90 %
}

TEST(ScanMapper, TheVoxelMapMetascanOfAllPointsDoesNotDrift)
{
  // The demo's corridor (9 scans, seed 1) with all points, point to point, each prediction
  // registered against the metascan (pairwise_anchor off, as the paper): every point of the
  // metascan kept (the paper's) ends 2.25 cm off, scan 4 at the iteration cap; the voxel map
  // measured 1.19 cm / 0.08 deg, no warning. (The point-to-plane default is checked below.)
  ScanMapper::LocalMap paper;
  paper.crop = false;
  paper.voxel_size = 0.0;
  paper.pairwise_anchor = false;
  ScanMapper::LocalMap from_prediction;
  from_prediction.pairwise_anchor = false;
  std::vector<Eigen::Isometry3d> truth;
  const auto old = mapMetascan("corridor", 9, paper, 0.0, &truth, ErrorMetric::PointToPoint);
  std::vector<Eigen::Isometry3d> truth2;
  const auto voxel = mapMetascan("corridor", 9, from_prediction, 0.0, &truth2, ErrorMetric::PointToPoint);
  const TrajectoryError e_old = compareTrajectories(old->getPoses(), truth);
  const TrajectoryError e = compareTrajectories(voxel->getPoses(), truth2);
  RecordProperty("every_point_ate_cm", std::to_string(e_old.translation_rmse * 100));
  RecordProperty("voxel_map_ate_cm", std::to_string(e.translation_rmse * 100));
  RecordProperty("voxel_map_rotation_deg", std::to_string(e.rotation_rmse_deg));
  EXPECT_LT(e.translation_rmse, 0.015);
  EXPECT_LT(e.rotation_rmse_deg, 0.15);
  EXPECT_LT(e.translation_rmse, e_old.translation_rmse);
  for (const auto& r : voxel->getRecords())
    EXPECT_TRUE(r.warnings.empty()) << "the demo's corridor maps without a warning: " << r.warnings.front();
  // Every point kept: the target is the sum of the scans' points.
  EXPECT_EQ(old->getRecords()[2].target_points,
            old->getRecords()[0].reduced_points + old->getRecords()[1].reduced_points);
  EXPECT_LT(voxel->getRecords()[2].target_points, old->getRecords()[2].target_points);

  // The default metascan, anchored on the pairwise steps (which creep along this corridor
  // with point to point: 4.4 cm alone): each metascan pose within 0.15 m of its pairwise pose
  // is kept, so the same 1.19 cm.
  std::vector<Eigen::Isometry3d> truth4;
  const auto refined = mapMetascan("corridor", 9, ScanMapper::LocalMap(), 0.0, &truth4, ErrorMetric::PointToPoint);
  const TrajectoryError er = compareTrajectories(refined->getPoses(), truth4);
  RecordProperty("refined_point_to_point_ate_cm", std::to_string(er.translation_rmse * 100));
  EXPECT_NEAR(er.translation_rmse, e.translation_rmse, 1e-9);

  // The defaults (point to plane, voxel map): issue 15's 1 cm / 0.2 deg, without a warning.
  std::vector<Eigen::Isometry3d> truth3;
  const auto plane = mapMetascan("corridor", 9, ScanMapper::LocalMap(), 0.0, &truth3);
  const TrajectoryError ep = compareTrajectories(plane->getPoses(), truth3);
  RecordProperty("point_to_plane_ate_cm", std::to_string(ep.translation_rmse * 100));
  EXPECT_LT(ep.translation_rmse, 0.01);
  EXPECT_LT(ep.rotation_rmse_deg, 0.2);
  for (const auto& r : plane->getRecords())
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
}

TEST(ScanMapper, LocalMapSettingsAreChecked)
{
  ScanMapper mapper;
  ScanMapper::Options options;
  options.local_map.margin = -1;
  EXPECT_THROW(mapper.setOptions(options), InputError);
  options.local_map.margin = 0.5;
  options.local_map.voxel_size = -0.1;
  EXPECT_THROW(mapper.setOptions(options), InputError);
  options.local_map.voxel_size = NAN;
  EXPECT_THROW(mapper.setOptions(options), InputError);
  options.local_map.voxel_size = 0.0;
  EXPECT_NO_THROW(mapper.setOptions(options));
  EXPECT_FALSE(ScanMapper::Options::paper().local_map.crop);
  EXPECT_EQ(ScanMapper::Options::paper().local_map.voxel_size, 0.0);
}

TEST(ScanMapper, GlobalRelaxationThatMakesTheMapWorseIsDiscarded)
{
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "Eigen allocations cross into uninstrumented PCL code under ASan";
#endif
  ScanSimulator sim(Scene::byName("arena"), ScannerModel());
  const auto scans = sim.simulateSequence(5, 2);
  ScanMapper mapper;
  ScanMapper::Options options;
  options.voxel_size = 0.1;
  mapper.setOptions(options);
  std::vector<Eigen::Isometry3d> truth;
  for (const auto& s : scans) {
    mapper.addScan(s.cloud, s.odometry_pose);
    truth.push_back(s.groundtruth_pose);
  }
  const std::vector<Eigen::Isometry3d> registered = mapper.getPoses();
  const ScanMapper::Consistency good = mapper.consistency(registered);
  EXPECT_GT(good.share, 0.2); // measured 0.38 (reduced points, 6 cm apart on average)
  // Worse poses (scan 3 shifted 4 cm, scan 2 turned 0.5 deg) are detected and refused.
  std::vector<Eigen::Isometry3d> worse = registered;
  worse[3].translation() += Eigen::Vector3d(0.04, 0.0, 0.0);
  worse[2].rotate(Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitZ()));
  EXPECT_FALSE(mapper.proposePoses(worse));
  EXPECT_FALSE(mapper.getRelaxation().kept);
  EXPECT_LT(mapper.getRelaxation().share_after, mapper.getRelaxation().share_before);
  for (std::size_t i = 0; i < registered.size(); ++i)
    EXPECT_TRUE(mapper.getPoses()[i].isApprox(registered[i])) << "scan " << i << " moved";
  // The same poses again are not worse: kept.
  EXPECT_TRUE(mapper.proposePoses(registered));
  EXPECT_THROW(mapper.proposePoses({registered[0]}), InputError);

  // LUM with a pair distance far too large (pairs of different surfaces within 1 m): its
  // result is checked like any proposal, and the map is never left worse than registered.
  options.global_relaxation = true;
  options.relaxation_pair_distance = 1.0;
  ScanMapper bad;
  bad.setOptions(options);
  for (const auto& s : scans)
    bad.addScan(s.cloud, s.odometry_pose);
  const ScanMapper::Consistency before = bad.consistency(bad.getPoses());
  const double moved = bad.finish();
  const ScanMapper::Relaxation& r = bad.getRelaxation();
  RecordProperty("lum_kept", r.kept ? "yes" : "no");
  RecordProperty("lum_share_before", std::to_string(r.share_before));
  RecordProperty("lum_share_after", std::to_string(r.share_after));
  EXPECT_TRUE(r.ran);
  EXPECT_GT(r.moved, 0.0);
  const ScanMapper::Consistency final_c = bad.consistency(bad.getPoses());
  EXPECT_GE(final_c.share, before.share - 1e-3);
  if (!r.kept)
    EXPECT_EQ(moved, 0.0);
}

TEST(MapApp, GlobalRelaxationSaysWhetherItWasKept)
{
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "Eigen allocations cross into uninstrumented PCL code under ASan";
#endif
  test_support::TempDir dir("pcl_semantic_global");
  const fs::path seq_dir = dir.path / "seq";
  writeSequenceWithoutOdometry(seq_dir, "arena", 4, 1.0, 2.0);
  const auto config = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  const auto run = test_support::runTool("map", {seq_dir.string(), "--out", dir / "map", "--global", "--metascan",
                                                 "--config", config("voxel.conf", "metascan_voxel = 0.1\n"), "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("global relaxation (LUM)"), std::string::npos) << run.out;
  const bool kept = run.out.find("on average (kept") != std::string::npos;
  const bool discarded = run.out.find("discarded: it would have made the map worse") != std::string::npos;
  EXPECT_NE(kept, discarded) << run.out;
  const std::string report = test_support::slurp(dir / "map/report.json");
  EXPECT_NE(report.find(std::string("\"kept\": ") + (kept ? "true" : "false")), std::string::npos) << report;
  EXPECT_NE(report.find("\"share_before\""), std::string::npos);
  EXPECT_NE(report.find("\"voxel_size_m\": 0.1"), std::string::npos);
  EXPECT_NE(report.find("\"target_points\""), std::string::npos);
  // Bad local map settings.
  EXPECT_EQ(test_support::runTool("map", {seq_dir.string(), "--out", dir / "m2", "--config",
                                          config("m2.conf", "metascan_voxel = -1\n")}).exit_code,
            2);
  EXPECT_EQ(test_support::runTool("map", {seq_dir.string(), "--out", dir / "m3", "--config",
                                          config("m3.conf", "metascan_voxel = 0.0001\n")}).exit_code,
            2);
  const auto whole = test_support::runTool(
      "map", {seq_dir.string(), "--out", dir / "m4", "--metascan", "--config",
              config("m4.conf", "whole_metascan = true\nmetascan_voxel = 0\n"), "--quiet"});
  EXPECT_EQ(whole.exit_code, 0) << whole.err;
  EXPECT_NE(test_support::slurp(dir / "m4/report.json").find("\"crop\": false"), std::string::npos);
}

namespace
{
/// Stops first..last of the benchmark's 32-scan corridor (pcl_semantic_simulate --scene
/// corridor --scans 32 --seed 1: the same scans, poses and odometry).
std::vector<SimulatedScan>
corridorStops(int first, int last)
{
  ScanSimulator sim(Scene::byName("corridor"), ScannerModel());
  const auto truth = sim.groundTruthPath(32, 1);
  const auto odometry = sim.odometryFromPath(truth, 1);
  std::vector<SimulatedScan> scans;
  for (int k = first; k <= last; ++k) {
    scans.push_back(sim.simulate(truth[k], ScanSimulator::scanSeed(1, k)));
    scans.back().odometry_pose = odometry[k];
  }
  return scans;
}

/// How far each registered step (scan i−1 to scan i) is from the true one (m).
std::vector<double>
stepErrors(const ScanMapper& mapper, const std::vector<SimulatedScan>& scans)
{
  std::vector<double> errors;
  const auto poses = mapper.getPoses();
  for (std::size_t i = 1; i < scans.size(); ++i) {
    const Eigen::Isometry3d truth = scans[i - 1].groundtruth_pose.inverse() * scans[i].groundtruth_pose;
    const Eigen::Isometry3d step = poses[i - 1].inverse() * poses[i];
    errors.push_back((truth.inverse() * step).translation().norm());
  }
  return errors;
}

std::vector<double>
mapStops(const std::vector<SimulatedScan>& scans, ScanMapper::Options options)
{
  ScanMapper mapper;
  mapper.setOptions(options);
  mapper.classifier().setArtefactRegion(0.40, -1.0, 0.20); // the simulated Kurt3D's body
  for (const auto& s : scans)
    mapper.addScan(s.cloud, s.odometry_pose);
  return stepErrors(mapper, scans);
}
} // namespace

TEST(ScanMapper, AScanThroughADoorIsNotPulledOntoTheWallsOtherSide)
{
  // The 32-scan corridor's first door passage: stop 10 in the corridor in front of the lab
  // door, stop 11 just through it, stop 12 in the lab. From the lab the scanner sees the lab
  // side of the 10 cm corridor wall; the corridor scans saw its other side, 10 cm away and
  // well within the plane metric's last d_max (0.25 m): paired with the wrong face, the scan
  // slid back towards the corridor (2.6 cm for stop 11 against stop 10 with all points).
  // Measured at PointToPlaneEstimation's kernel_ratio 0.25 (3.1 cm at 1/3).
  ScanMapper::Options options;
  const auto pair = corridorStops(10, 11);
  const double culled = mapStops(pair, options).front();
  options.visibility.cull_back_faces = false;
  const double every_point = mapStops(pair, options).front();
  RecordProperty("pair_error_mm", std::to_string(culled * 1000));
  RecordProperty("pair_error_mm_without_culling", std::to_string(every_point * 1000));
  EXPECT_LT(culled, 0.005);       // measured 1.5 mm
  EXPECT_GT(every_point, 0.02);   // measured 25.8 mm: the fix is what makes the difference

  // Metascan mode (reduced points, fast), stops 9 to 12: the voxel map holds the corridor
  // side of the wall; from stop 11 on the scans see its lab side.
  const auto passage = corridorStops(9, 12);
  options.metascan = true;
  options.voxel_size = 0.1;
  const std::vector<double> all = mapStops(passage, options);
  options.visibility.cull_back_faces = true;
  const std::vector<double> seen = mapStops(passage, options);
  ASSERT_EQ(seen.size(), 3u);
  RecordProperty("metascan_steps_11_12_mm", std::to_string((seen[1] + seen[2]) * 1000));
  RecordProperty("metascan_steps_11_12_mm_without_culling", std::to_string((all[1] + all[2]) * 1000));
  EXPECT_LT(seen[1] + seen[2], 0.005); // measured 3.1 mm
  EXPECT_GT(all[1] + all[2], 0.006);   // measured 7.6 mm
  for (std::size_t i = 0; i < seen.size(); ++i)
    EXPECT_LT(seen[i], 0.006) << "stop " << i + 10;
}

TEST(ScanMapper, ConsistencyIsTheMapQualityYardstickPooledOverThePairs)
{
  // One way to count the share within 5 cm: ScanMapper::consistency (global relaxation's
  // check) is measureConsecutiveOverlaps on the matching points, pooled over the pairs.
  ScanSimulator sim(Scene::byName("arena"), ScannerModel());
  const auto scans = sim.simulateSequence(3, 1);
  ScanMapper mapper; // all points: the matching points are the finite, labelled ones
  for (const auto& s : scans)
    mapper.addScan(s.cloud, s.odometry_pose);
  std::vector<ScanMapper::LabelledCloud> matching(mapper.size());
  std::vector<const ScanMapper::LabelledCloud*> clouds;
  for (std::size_t i = 0; i < mapper.size(); ++i) {
    for (const auto& p : mapper.getLabelledScan(i))
      if (std::isfinite(p.x) && p.label != static_cast<std::uint32_t>(SemanticLabel::Unknown))
        matching[i].push_back(p);
    clouds.push_back(&matching[i]);
  }
  for (const double distance : {0.05, 0.02}) {
    std::vector<Eigen::Isometry3d> poses = mapper.getPoses();
    poses[2].translation().x() += 0.03; // not only at the registered poses
    const std::vector<PairOverlap> pairs = measureConsecutiveOverlaps(clouds, poses, distance);
    ASSERT_EQ(pairs.size(), 2u);
    const std::size_t points = pairs[0].points + pairs[1].points;
    const std::size_t within = pairs[0].within + pairs[1].within;
    const double sum_sq = pairs[0].rms * pairs[0].rms * pairs[0].within + pairs[1].rms * pairs[1].rms * pairs[1].within;
    const ScanMapper::Consistency c = mapper.consistency(poses, distance);
    EXPECT_DOUBLE_EQ(c.share, double(within) / points) << distance;
    EXPECT_DOUBLE_EQ(c.rms, std::sqrt(sum_sq / within)) << distance;
    EXPECT_GT(c.share, 0.1);
  }
}

TEST(ScanMapper, WithAllPointsTheMetascanHoldsMedianFilteredRanges)
{
  // Matched with its raw points, a scan goes into the metascan with its ranges median-filtered
  // along each profile (LocalMap::median): 3 cm of range noise spreads a wall over several
  // 5 cm voxels, the filtered wall over fewer, so the second scan's target is smaller. With
  // reduced points the matching points are filtered already: the same map either way.
  ScanSimulator sim(Scene::byName("corridor"), ScannerModel());
  const auto scans = sim.simulateSequence(2, 1);
  const auto secondTarget = [&](double voxel, bool median) {
    ScanMapper mapper;
    ScanMapper::Options options;
    options.metascan = true;
    options.voxel_size = voxel;
    options.local_map.median = median;
    mapper.setOptions(options);
    mapper.addScan(scans[0].cloud, scans[0].odometry_pose);
    return mapper.addScan(scans[1].cloud, scans[1].odometry_pose).target_points; // a copy
  };
  const std::size_t filtered = secondTarget(0.0, true), raw = secondTarget(0.0, false);
  RecordProperty("target_filtered", std::to_string(filtered));
  RecordProperty("target_raw", std::to_string(raw));
  EXPECT_LT(filtered, raw * 95 / 100); // measured 19121 against 20556 voxels
  EXPECT_EQ(secondTarget(0.1, true), secondTarget(0.1, false));
  EXPECT_FALSE(ScanMapper::Options::paper().local_map.median);
  EXPECT_FALSE(ScanMapper::Options::paper().visibility.cull_back_faces);
}

namespace
{
/// Yaw `degrees` about the sensor's up axis.
Eigen::Isometry3d
yawed(const Eigen::Isometry3d& pose, double degrees)
{
  return pose * Eigen::AngleAxisd(degrees * M_PI / 180, Eigen::Vector3d::UnitZ());
}

/// `n` stops from `start`, `step` metres apart along its x axis, turned by `turn` degrees
/// to alternating sides: short steps, so the arena's 1 m beams cannot alias them.
std::vector<Eigen::Isometry3d>
zigzag(const Eigen::Isometry3d& start, int n, double step, double turn)
{
  std::vector<Eigen::Isometry3d> stops;
  for (int i = 0; i < n; ++i) {
    Eigen::Isometry3d pose = start;
    pose.translation() += start.rotation() * Eigen::Vector3d(step * i, 0.0, 0.0);
    stops.push_back(yawed(pose, i % 2 ? turn : -turn));
  }
  return stops;
}

/// The largest translation (m) and rotation (degrees) error of a consecutive relative pose.
std::pair<double, double>
worstStep(const std::vector<Eigen::Isometry3d>& poses, const std::vector<Eigen::Isometry3d>& truth)
{
  double t = 0.0, r = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const Eigen::Isometry3d e = (truth[i - 1].inverse() * truth[i]).inverse() * (poses[i - 1].inverse() * poses[i]);
    t = std::max(t, e.translation().norm());
    r = std::max(r, rotationAngleDeg(e.rotation()));
  }
  return {t, r};
}
} // namespace

TEST(ScanMapper, ADoubtfulStepIsRetriedFromTheOtherStartsAndTheMostConsistentKept)
{
  ScanSimulator sim(Scene::byName("arena"), ScannerModel());
  sim.setRobot(RobotModel::none()); // no self-hits to pull the steps towards no motion
  const auto truth = zigzag(sim.groundTruthPath(1, 3)[0], 2, 0.2, 3.0);
  const auto first = sim.simulate(truth[0], 1).cloud, second = sim.simulate(truth[1], 2).cloud;
  // Odometry 1.5 m and 35° off: far beyond the 0.3 m its schedule assumes; the previous
  // pose is 0.2 m and 6° off.
  Eigen::Isometry3d wrong = yawed(truth[1], 35);
  wrong.translation() += Eigen::Vector3d(1.0, -1.1, 0.0);
  const std::vector<Eigen::Isometry3d> odometry{truth[0], wrong};
  ScanMapper::Options no_retry;
  no_retry.retry.enabled = false;
  ScanMapper once;
  once.setOptions(no_retry);
  once.addScan(first, odometry[0]);
  const ScanMapper::ScanRecord lost = once.addScan(second, odometry[1], "second.pcd");
  EXPECT_EQ(lost.attempts.size(), 1u);
  ASSERT_FALSE(lost.warnings.empty()) << "the first registration alone is doubtful";
  EXPECT_GT(worstStep(once.getPoses(), truth).first, 0.1);

  ScanMapper mapper;
  mapper.addScan(first, odometry[0]);
  const ScanMapper::ScanRecord& record = mapper.addScan(second, odometry[1], "second.pcd");
  ASSERT_GT(record.attempts.size(), 1u);
  EXPECT_FALSE(record.attempts.front().kept);
  EXPECT_FALSE(record.attempts.front().doubts.empty());
  int kept = 0;
  for (const auto& a : record.attempts)
    kept += a.kept ? 1 : 0;
  EXPECT_EQ(kept, 1);
  EXPECT_LT(worstStep(mapper.getPoses(), truth).first, 0.02);
  ASSERT_FALSE(record.warnings.empty());
  EXPECT_NE(record.warnings.back().find("retried"), std::string::npos) << record.warnings.back();
}

TEST(ScanMapper, ASensorThatTurnsFastIsFollowedWithoutOdometry)
{
  // A carried sensor turning back and forth by ±12° between scans: constant velocity predicts
  // the opposite turn (48° off from the second step on), and its errors grow σ.
  ScanSimulator sim(Scene::byName("arena"), ScannerModel());
  sim.setRobot(RobotModel::none()); // no self-hits to pull the steps towards no motion
  const auto truth = zigzag(sim.groundTruthPath(1, 5)[0], 7, 0.25, 12.0);
  ScanMapper mapper;
  for (std::size_t i = 0; i < truth.size(); ++i)
    mapper.addScan(sim.simulate(truth[i], 10 + i).cloud, "scan" + std::to_string(i));
  const auto [t, r] = worstStep(mapper.getPoses(), truth);
  EXPECT_LT(t, 0.03);
  EXPECT_LT(r, 0.5);
  std::size_t retried = 0;
  for (const auto& record : mapper.getRecords())
    retried += record.attempts.size() > 1 ? 1 : 0;
  EXPECT_GT(retried, 0u) << "constant velocity is far off here: some step needed a retry";
}

TEST(ScanMapper, OdometryThatIsWorseThanItsScheduleWidensDmaxAndTheScansViewpointIsTheSensor)
{
  ScanSimulator sim(Scene::byName("arena"), ScannerModel());
  sim.setRobot(RobotModel::none()); // no self-hits to pull the steps towards no motion
  const auto truth = zigzag(sim.groundTruthPath(1, 2)[0], 6, 0.3, 0.0);
  ScanMapper mapper;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    // Each odometry increment 0.7 m off sideways: beyond twice the 0.3 m the schedule assumes.
    Eigen::Isometry3d odometry = truth[i];
    odometry.translation() += truth[0].rotation() * Eigen::Vector3d(0.0, 0.7 * double(i), 0.0);
    auto scan = sim.simulate(truth[i], 20 + i).cloud;
    scan->sensor_origin_ = Eigen::Vector4f(0.1f, -0.2f, 0.3f, 0.f); // the viewpoint the reader wrote
    mapper.addScan(scan, odometry);
  }
  const auto& records = mapper.getRecords();
  EXPECT_TRUE(records[1].sensor_origin.isApprox(Eigen::Vector3f(0.1f, -0.2f, 0.3f)));
  EXPECT_GT(records[1].median_range, 0.5);
  // Learnt: the later scans start wider than the schedule's 0.3 m.
  EXPECT_EQ(records[1].predicted_sigma, 0.0);
  EXPECT_GT(records.back().predicted_sigma, 0.2);
  EXPECT_GT(records.back().attempts.front().first_max_distance, ScanMapper::Options().icp.schedule.maxDistance(0));
  EXPECT_LT(worstStep(mapper.getPoses(), truth).first, 0.03);
}
