// The self-hit flags of pcl_semantic_map and pcl_semantic_register end to end: the map tool
// learns the region from the sequence before registering, --robot-box is parsed (bad boxes
// exit 2 naming the flag), artefacts = false (settings file) switches it off, register uses only a box.
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include "test_support.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using namespace pcl_semantic;
using test_support::ToolRun;

namespace
{
/// A 6-scan sequence of the compact robot (scanner 0.30 m up) with odometry and ground truth.
void
writeSequence(const fs::path& dir)
{
  ScannerModel scanner;
  scanner.setRangeNoiseSigma(0.03);
  ScanSimulator sim(Scene::byName("corridor"), scanner);
  sim.setRobot(RobotModel::compact());
  const auto scans = sim.simulateSequence(6, 5);
  fs::create_directories(dir);
  PoseList odometry, groundtruth;
  for (std::size_t k = 0; k < scans.size(); ++k) {
    saveScan((dir / scanFileName(static_cast<int>(k))).string(), *scans[k].cloud);
    odometry.emplace_back(static_cast<int>(k), scans[k].odometry_pose);
    groundtruth.emplace_back(static_cast<int>(k), scans[k].groundtruth_pose);
  }
  writeTumPoses((dir / "odometry.txt").string(), odometry);
  writeTumPoses((dir / "groundtruth.txt").string(), groundtruth);
}
} // namespace

TEST(SelfHitsTools, MapLearnsTheRegionFromTheSequenceAndHonoursTheFlags)
{
  if (!fs::exists(std::string(PCL_SEMANTIC_BIN_DIR) + "/pcl_semantic_map"))
    GTEST_SKIP() << "pcl_semantic_map not built";
  test_support::TempDir dir("self_hits_tools");
  writeSequence(fs::path(dir / "seq"));
  const ToolRun learned = test_support::runTool("map", {dir / "seq", "--out", dir / "out", "--quiet"});
  ASSERT_EQ(learned.exit_code, 0) << learned.err;
  EXPECT_NE(learned.err.find("self-hits: learned:"), std::string::npos) << learned.err;
  // The map leaves the self-hits out: the robot's ~11 k points per scan are missing from it.
  const auto map = loadLabelledScan((fs::path(dir / "out") / "map.pcd").string());

  std::ofstream(dir / "off.conf") << "artefacts = false\n";
  const ToolRun off =
      test_support::runTool("map", {dir / "seq", "--out", dir / "out_off", "--quiet", "--config", dir / "off.conf"});
  ASSERT_EQ(off.exit_code, 0) << off.err;
  EXPECT_NE(off.err.find("self-hits: off"), std::string::npos) << off.err;
  const auto map_off = loadLabelledScan((fs::path(dir / "out_off") / "map.pcd").string());
  EXPECT_GT(map_off->size(), map->size() + 6 * 9000) << "the robot's points are not left out";

  std::ofstream(dir / "box.conf") << "learn_self_hits = false\n";
  const ToolRun box = test_support::runTool(
      "map", {dir / "seq", "--out", dir / "out_box", "--quiet", "--config", dir / "box.conf", "--robot-box",
              "-0.25,-0.22,-0.27,0.25,0.22,0.05"});
  ASSERT_EQ(box.exit_code, 0) << box.err;
  EXPECT_NE(box.err.find("self-hits: robot box"), std::string::npos) << box.err;
  EXPECT_EQ(box.err.find("learned"), std::string::npos) << box.err;

  for (const std::string bad : {"1,2,3", "0,0,0,-1,1,1", "0,0,nan,1,1,1"}) {
    const ToolRun r = test_support::runTool("map", {dir / "seq", "--out", dir / "never", "--robot-box", bad});
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("--robot-box"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "never"));
  }
}

TEST(SelfHitsTools, RegisterUsesARobotBoxAndRefusesABadOne)
{
  if (!fs::exists(std::string(PCL_SEMANTIC_BIN_DIR) + "/pcl_semantic_register"))
    GTEST_SKIP() << "pcl_semantic_register not built";
  test_support::TempDir dir("self_hits_register");
  writeSequence(fs::path(dir / "seq"));
  const std::string a = (fs::path(dir / "seq") / scanFileName(0)).string(), b = (fs::path(dir / "seq") / scanFileName(1)).string();
  const ToolRun none = test_support::runTool("register", {a, b, "--out", dir / "aligned.pcd"}, dir.path.string());
  EXPECT_NE(none.out.find("self-hits: none"), std::string::npos) << none.out << none.err;
  const ToolRun box = test_support::runTool(
      "register", {a, b, "--out", dir / "aligned_box.pcd", "--robot-box", "-0.25,-0.22,-0.27,0.25,0.22,0.05"}, dir.path.string());
  EXPECT_NE(box.out.find("self-hits: robot box"), std::string::npos) << box.out << box.err;
  const auto aligned = loadLabelledScan(dir / "aligned_box.pcd");
  std::size_t artefacts = 0;
  for (const auto& p : *aligned)
    artefacts += p.label == 4;
  EXPECT_GT(artefacts, 1000u);
  const ToolRun bad = test_support::runTool("register", {a, b, "--robot-box", "0,0,0,1,1"}, dir.path.string());
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("--robot-box"), std::string::npos) << bad.err;
}
