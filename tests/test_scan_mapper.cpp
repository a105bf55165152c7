#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <pcl_semantic/simulation/scan_simulator.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/mapping/trajectory_error.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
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
  EXPECT_GT(moved, 0.0);  // LUM had edges: same-label pairs were found
  EXPECT_LT(moved, 0.02); // and moved the registered poses a little only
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
  for (const char* f : {"poses.txt", "map.pcd", "floorplan.png", "map_top.png", "report.json"})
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

  // --refine: scans whose approximate search converged go on with exact search (a scan that
  // reaches the iteration cap first has none).
  ASSERT_EQ(runCommand(bin + "/pcl_semantic_map " + (dir / "seq").string() + " --out " + (dir / "refined").string() +
                       " --refine --quiet"),
            0);
  std::ifstream refined_report((dir / "refined" / "report.json").string());
  std::stringstream refined_text;
  refined_text << refined_report.rdbuf();
  EXPECT_GE(scansWithExactSearch(refined_text.str()), 1u) << refined_text.str();

  // Bad input: no partial outputs.
  EXPECT_NE(runCommand(bin + "/pcl_semantic_map " + (dir / "missing").string() + " --out " + (dir / "out2").string()), 0);
  EXPECT_FALSE(fs::exists(dir / "out2" / "poses.txt"));
  EXPECT_EQ(runCommand(bin + "/pcl_semantic_map " + (dir / "seq").string()), 2); // --out missing
  EXPECT_EQ(runCommand(bin + "/pcl_semantic_map " + (dir / "seq").string() + " --out x --bogus"), 2);
  fs::remove_all(dir);
}
