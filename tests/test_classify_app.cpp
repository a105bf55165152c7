// pcl_semantic_classify end to end on unorganized .pcd files: a shuffled simulated scan (scan
// grid recovered), a voxel-filtered one (local surfaces), the sensor and up-axis flags, the
// method line, agreement with ground truth, and bad flag values (exit 2, the flag named).
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/kdtree/kdtree_flann.h>

#include "test_support.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>
#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace pcl_semantic;

namespace
{
const std::string kBinDir = PCL_SEMANTIC_BIN_DIR;

using test_support::ToolRun;

ToolRun
classify(const std::vector<std::string>& args)
{
  return test_support::runTool("classify", args);
}

class ClassifyApp : public ::testing::Test
{
protected:
  void
  SetUp() override
  {
    if (!fs::exists(kBinDir + "/pcl_semantic_classify"))
      GTEST_SKIP() << kBinDir << "/pcl_semantic_classify not built";
    ScanSimulator sim(Scene::byName("corridor"), ScannerModel());
    const SimulatedScan scan = sim.simulateSequence(1, 21)[0];
    std::vector<int> valid;
    for (std::size_t i = 0; i < scan.cloud->size(); ++i)
      if (std::isfinite((*scan.cloud)[i].x))
        valid.push_back(static_cast<int>(i));
    std::shuffle(valid.begin(), valid.end(), std::mt19937(5));
    for (const int i : valid) {
      shuffled_.push_back((*scan.cloud)[i]);
      shuffled_truth_.push_back((*scan.labels)[i].label);
    }
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setLeafSize(0.05f, 0.05f, 0.05f);
    grid.setInputCloud(shuffled_.makeShared());
    grid.filter(voxel_);
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(shuffled_.makeShared());
    pcl::Indices nn(1);
    std::vector<float> d(1);
    for (const auto& p : voxel_) {
      tree.nearestKSearch(p, 1, nn, d);
      voxel_truth_.push_back(shuffled_truth_[nn[0]]);
    }
    ASSERT_EQ(pcl::io::savePCDFileBinary(dir_ / "shuffled.pcd", shuffled_), 0);
    ASSERT_EQ(pcl::io::savePCDFileBinary(dir_ / "voxel.pcd", voxel_), 0);
  }

  /// Agreement of a labelled output file with the ground truth (floor, object, ceiling points).
  double
  agreement(const std::string& path, const std::vector<std::uint32_t>& truth) const
  {
    const auto labelled = loadLabelledScan(path);
    EXPECT_EQ(labelled->size(), truth.size());
    EXPECT_EQ(labelled->height, 1u);
    std::size_t good = 0, total = 0;
    for (std::size_t i = 0; i < std::min(truth.size(), labelled->size()); ++i)
      if (truth[i] >= 1 && truth[i] <= 3) {
        ++total;
        good += (*labelled)[i].label == truth[i];
      }
    return total ? double(good) / total : 0.0;
  }

  test_support::TempDir dir_{"classify_app"};
  pcl::PointCloud<pcl::PointXYZ> shuffled_, voxel_;
  std::vector<std::uint32_t> shuffled_truth_, voxel_truth_;
};
} // namespace

TEST_F(ClassifyApp, AShuffledScanIsClassifiedOnItsRecoveredGrid)
{
  const ToolRun r = classify({dir_ / "shuffled.pcd", dir_ / "out.pcd"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("method: recovered profiles"), std::string::npos) << r.out;
  EXPECT_GE(agreement(dir_ / "out.pcd", shuffled_truth_), 0.95);
  // Told not to, it uses local surfaces.
  const ToolRun local = classify({dir_ / "shuffled.pcd", dir_ / "out_local.pcd", "--no-grid"});
  ASSERT_EQ(local.exit_code, 0) << local.err;
  EXPECT_NE(local.out.find("method: local surface, sensor from VIEWPOINT"), std::string::npos) << local.out;
  EXPECT_GE(agreement(dir_ / "out_local.pcd", shuffled_truth_), 0.95);
}

TEST_F(ClassifyApp, AVoxelFilteredCloudIsClassifiedOnLocalSurfaces)
{
  const ToolRun r = classify({dir_ / "voxel.pcd", dir_ / "out.pcd"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("method: local surface, sensor from VIEWPOINT at 0,0,0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("floor"), std::string::npos);
  EXPECT_GE(agreement(dir_ / "out.pcd", voxel_truth_), 0.95);

  const ToolRun unknown = classify({dir_ / "voxel.pcd", dir_ / "out_unknown.pcd", "--sensor", "unknown"});
  ASSERT_EQ(unknown.exit_code, 0) << unknown.err;
  EXPECT_NE(unknown.out.find("sensor unknown: height rule"), std::string::npos) << unknown.out;
  EXPECT_GE(agreement(dir_ / "out_unknown.pcd", voxel_truth_), 0.95);

  const ToolRun given = classify({dir_ / "voxel.pcd", dir_ / "out_given.pcd", "--sensor", "0,0,0", "--k", "30"});
  ASSERT_EQ(given.exit_code, 0) << given.err;
  EXPECT_NE(given.out.find("sensor given at 0,0,0"), std::string::npos) << given.out;
  EXPECT_GE(agreement(dir_ / "out_given.pcd", voxel_truth_), 0.95);

  const ToolRun radius = classify({dir_ / "voxel.pcd", dir_ / "out_radius.pcd", "--radius", "0.2"});
  ASSERT_EQ(radius.exit_code, 0) << radius.err;
  EXPECT_GE(agreement(dir_ / "out_radius.pcd", voxel_truth_), 0.9);
}

TEST_F(ClassifyApp, UpAxisAndSensorFlagsForACloudInAnotherFrame)
{
  // The voxel cloud in a frame with y up, the sensor at (1, 2, 3).
  const Eigen::Matrix3f rotation = Eigen::AngleAxisf(-M_PI / 2, Eigen::Vector3f::UnitX()).toRotationMatrix(); // z → y
  pcl::PointCloud<pcl::PointXYZ> moved = voxel_;
  for (auto& p : moved)
    p.getVector3fMap() = rotation * p.getVector3fMap() + Eigen::Vector3f(1, 2, 3);
  ASSERT_EQ(pcl::io::savePCDFileBinary(dir_ / "moved.pcd", moved), 0);
  const ToolRun r = classify({dir_ / "moved.pcd", dir_ / "out.pcd", "--up", "y", "--sensor", "1,2,3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("sensor given at 1,2,3"), std::string::npos) << r.out;
  EXPECT_GE(agreement(dir_ / "out.pcd", voxel_truth_), 0.95);
  // The same axis as a vector, and no sensor: the VIEWPOINT (0,0,0) lies below this floor
  // (y ≈ 1.5), so the height rule decides.
  const ToolRun vector = classify({dir_ / "moved.pcd", dir_ / "out_vector.pcd", "--up", "0,2,0"});
  ASSERT_EQ(vector.exit_code, 0) << vector.err;
  EXPECT_NE(vector.out.find("sensor unknown"), std::string::npos) << vector.out;
  EXPECT_GE(agreement(dir_ / "out_vector.pcd", voxel_truth_), 0.95);
  // Told nothing, z is up and the corridor's walls become floor and ceiling.
  const ToolRun z_up = classify({dir_ / "moved.pcd", dir_ / "out_z.pcd"});
  ASSERT_EQ(z_up.exit_code, 0) << z_up.err;
  EXPECT_LT(agreement(dir_ / "out_z.pcd", voxel_truth_), 0.8);
}

TEST_F(ClassifyApp, BadFlagValuesExit2NamingTheFlag)
{
  const std::string in = dir_ / "voxel.pcd", out = dir_ / "never.pcd";
  const std::vector<std::vector<std::string>> cases = {
      {"--up", "w"},       {"--up", "0,0,0"},   {"--up", "1,2"},       {"--sensor", "1,2"},
      {"--sensor", "abc"}, {"--sensor", "1,2,3,4"}, {"--sensor", "nan,0,0"}, {"--k", "2"},
      {"--k", "many"},     {"--radius", "-1"},  {"--radius", "0"},     {"--up"},
      {"--robot-box", "1,2,3"}, {"--robot-box", "0,0,0,-1,1,1"}, {"--robot-box", "0,0,nan,1,1,1"},
      {"--robot-box", "0,0,0,1,1,1,1"}, {"--learn-from", ""}};
  for (const auto& flags : cases) {
    std::vector<std::string> args = {in, out};
    args.insert(args.end(), flags.begin(), flags.end());
    const ToolRun r = classify(args);
    SCOPED_TRACE(flags[0] + (flags.size() > 1 ? " " + flags[1] : ""));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    const std::string first = r.err.substr(0, r.err.find('\n'));
    EXPECT_EQ(first.rfind("pcl_semantic_classify: ", 0), 0u) << r.err;
    EXPECT_NE(first.find(flags[0]), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST_F(ClassifyApp, HelpDocumentsTheNewFlags)
{
  const ToolRun r = classify({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const char* flag : {"--up", "--sensor", "--k", "--radius", "--no-grid", "unorganized", "--robot-box",
                           "--learn-from", "--no-artefacts"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
}

// Self-hits: none by default for one scan; a robot box; a region learned from more scans of
// the same robot (the compact robot, on which the former fixed cylinder removed floor).
TEST_F(ClassifyApp, SelfHitsFromARobotBoxOrLearnedFromMoreScans)
{
  ScannerModel scanner;
  scanner.setRangeNoiseSigma(0.03);
  ScanSimulator sim(Scene::byName("corridor"), scanner);
  sim.setRobot(RobotModel::compact());
  const auto scans = sim.simulateSequence(6, 3);
  std::vector<std::string> files;
  for (std::size_t k = 0; k < scans.size(); ++k) {
    files.push_back(dir_ / ("compact" + std::to_string(k) + ".pcd"));
    saveScan(files.back(), *scans[k].cloud);
  }
  // Counts of (truth robot, marked) and (truth floor, marked) in an output file.
  const auto marked = [&](const std::string& path, std::size_t& robot, std::size_t& floor) {
    const auto labelled = loadLabelledScan(path);
    robot = floor = 0;
    for (std::size_t i = 0; i < labelled->size(); ++i) {
      robot += (*labelled)[i].label == 4 && (*scans[0].labels)[i].label == 4;
      floor += (*labelled)[i].label == 4 && (*scans[0].labels)[i].label == 1;
    }
  };
  std::size_t truth_robot = 0;
  for (const auto& p : *scans[0].labels)
    truth_robot += p.label == 4;
  std::size_t robot = 0, floor = 0;

  const ToolRun single = classify({files[0], dir_ / "single.pcd"});
  ASSERT_EQ(single.exit_code, 0) << single.err;
  EXPECT_NE(single.out.find("self-hits: none: one scan has nothing to learn from"), std::string::npos) << single.out;
  marked(dir_ / "single.pcd", robot, floor);
  EXPECT_EQ(robot + floor, 0u);

  // The robot's box (x ±0.15, y ±0.12, z −0.26 … −0.07) plus 10 cm, the range noise's 3σ,
  // to the sides and up (the mount's top is 7 cm from the scanner), 1 cm down (the floor).
  const ToolRun box = classify({files[0], dir_ / "box.pcd", "--robot-box", "-0.25,-0.22,-0.27,0.25,0.22,0.05"});
  ASSERT_EQ(box.exit_code, 0) << box.err;
  EXPECT_NE(box.out.find("self-hits: robot box"), std::string::npos) << box.out;
  marked(dir_ / "box.pcd", robot, floor);
  EXPECT_GE(double(robot), 0.9 * truth_robot);
  EXPECT_LE(double(floor), 0.001 * scans[0].cloud->size()); // noise tails of the floor's edge only

  std::string others = files[1];
  for (std::size_t k = 2; k < files.size(); ++k)
    others += "," + files[k];
  const ToolRun learned = classify({files[0], dir_ / "learned.pcd", "--learn-from", others});
  ASSERT_EQ(learned.exit_code, 0) << learned.err;
  EXPECT_NE(learned.out.find("self-hits: learned:"), std::string::npos) << learned.out;
  marked(dir_ / "learned.pcd", robot, floor);
  EXPECT_GE(double(robot), 0.8 * truth_robot);
  EXPECT_LE(double(floor), 0.002 * scans[0].cloud->size());

  const ToolRun off = classify({files[0], dir_ / "off.pcd", "--learn-from", others, "--no-artefacts"});
  ASSERT_EQ(off.exit_code, 0) << off.err;
  marked(dir_ / "off.pcd", robot, floor);
  EXPECT_EQ(robot + floor, 0u);
}
