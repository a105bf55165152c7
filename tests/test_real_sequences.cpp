#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/mapping/trajectory_error.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <filesystem>

using namespace pcl_semantic;
namespace fs = std::filesystem;

namespace
{
const std::string kData = PCL_SEMANTIC_DATA_DIR;

std::vector<Eigen::Isometry3d>
posesOf(const std::string& path)
{
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& [index, pose] : readTumPoses(path))
    poses.push_back(pose);
  return poses;
}
} // namespace

// The real-sequences issue's bar for Hannover1 001-065, converted and mapped with defaults:
// the loop found, registered and closed, its end within 0.3 m and 1° of 3DTK's GraphSLAM, and
// the scanner's elevation offset found (without it the map climbs metres).
TEST(RealSequences, Hannover1ClosesItsLoopWithDefaults)
{
  const std::string folder = kData + "/hannover1_001_065";
  REQUIRE_SAMPLE_DATA(folder + "/reference_3dtk_graphslam.txt");
  test_support::TempDir dir("pcl_semantic_hannover1");
  const auto convert = test_support::runTool("convert", {"--format", "3dtk", folder + "/scans", dir / "seq"});
  ASSERT_EQ(convert.exit_code, 0) << convert.err;
  const auto map = test_support::runTool("map", {dir / "seq", "--out", dir / "map", "--quiet"}, ".", "", 600);
  ASSERT_EQ(map.exit_code, 0) << map.err;
  EXPECT_NE(map.err.find("scanner elevation offset: the floor rises"), std::string::npos) << map.err;
  EXPECT_NE(map.err.find(": corrected"), std::string::npos) << map.err;
  EXPECT_NE(map.out.find("global relaxation (pose graph of"), std::string::npos) << map.out;
  EXPECT_NE(map.out.find("(kept:"), std::string::npos) << map.out;
  const std::string report = test_support::slurp(dir / "map/report.json");
  EXPECT_NE(report.find("\"accepted\": true"), std::string::npos) << report.substr(report.find("\"loops\""), 2000);
  EXPECT_NE(report.find("\"closed\": true"), std::string::npos) << "no scan's own loop entry says it closed";
  const SequenceError e =
      evaluateSequence(posesOf(dir / "map/poses.txt"), posesOf(folder + "/reference_3dtk_graphslam.txt"));
  RecordProperty("ate_m", std::to_string(e.ate_m));
  RecordProperty("loop_end_m", std::to_string(e.loop_end_m));
  EXPECT_LE(e.loop_end_m, 0.3);
  EXPECT_LE(e.loop_end_deg, 1.0);
  EXPECT_LE(e.ate_m, 1.0);

  // --no-loop-closing: no loop searched, the registered poses as they are (metres off there).
  const auto open = test_support::runTool("map", {dir / "seq", "--out", dir / "open", "--quiet", "--no-loop-closing"},
                                          ".", "", 600);
  ASSERT_EQ(open.exit_code, 0) << open.err;
  EXPECT_EQ(open.out.find("global relaxation"), std::string::npos) << open.out;
  EXPECT_NE(test_support::slurp(dir / "open/report.json").find("\"loop_closing\": false"), std::string::npos);
  const SequenceError without =
      evaluateSequence(posesOf(dir / "open/poses.txt"), posesOf(folder + "/reference_3dtk_graphslam.txt"));
  EXPECT_GT(without.loop_end_m, 1.0);
}

// The lidar walk's scan 4 oscillated 7 cm / 1° off from every wide start; the narrow retry
// from the most consistent of them converges (ScanMapper::Retry).
TEST(RealSequences, ALidarWalkStepThatOscillatesConvergesOnTheNarrowRetry)
{
  const std::string folder = kData + "/lidar_walk_060_119";
  REQUIRE_SAMPLE_DATA(folder + "/reference_balm.txt");
  test_support::TempDir dir("pcl_semantic_walk");
  fs::create_directories(dir / "seq");
  for (int i = 0; i <= 5; ++i) {
    const std::string name = "scan00" + std::to_string(i) + ".pcd";
    fs::create_symlink(folder + "/" + name, dir / ("seq/" + name));
  }
  const auto map = test_support::runTool("map", {dir / "seq", "--out", dir / "map", "--quiet"}, ".", "", 600);
  ASSERT_EQ(map.exit_code, 0) << map.err;
  const std::string report = test_support::slurp(dir / "map/report.json");
  EXPECT_NE(report.find(", narrow"), std::string::npos) << "no narrow retry in the report";
  std::vector<Eigen::Isometry3d> reference = posesOf(folder + "/reference_balm.txt");
  reference.resize(6);
  const SequenceError e = evaluateSequence(posesOf(dir / "map/poses.txt"), reference);
  RecordProperty("step_max_mm", std::to_string(e.step_max_m * 1000));
  EXPECT_LT(e.step_max_m, 0.02) << "step " << e.step_max_index;
}

// --metascan: each prediction registered against the metascan alone kept the lidar walk's
// scans 4 and 6-8 10-108 cm and up to 13° off (the metascan overlaps well at wrong poses too);
// anchored on the pairwise steps (LocalMap::pairwise_anchor) every step stays within 2 cm.
TEST(RealSequences, ThePairwiseStepsAnchorALidarWalksMetascanSteps)
{
  const std::string folder = kData + "/lidar_walk_060_119";
  REQUIRE_SAMPLE_DATA(folder + "/reference_balm.txt");
  test_support::TempDir dir("pcl_semantic_walk_metascan");
  fs::create_directories(dir / "seq");
  const int n = 9;
  for (int i = 0; i < n; ++i) {
    const std::string name = "scan00" + std::to_string(i) + ".pcd";
    fs::create_symlink(folder + "/" + name, dir / ("seq/" + name));
  }
  const auto map =
      test_support::runTool("map", {dir / "seq", "--out", dir / "map", "--quiet", "--metascan"}, ".", "", 900);
  ASSERT_EQ(map.exit_code, 0) << map.err;
  const std::string report = test_support::slurp(dir / "map/report.json");
  EXPECT_NE(report.find("\"start\": \"metascan from the prediction\""), std::string::npos) << "no metascan attempt";
  EXPECT_NE(report.find("\"start\": \"metascan from the pairwise pose\""), std::string::npos)
      << "no metascan pose was refused: the anchor did nothing on these scans";
  std::vector<Eigen::Isometry3d> reference = posesOf(folder + "/reference_balm.txt");
  reference.resize(n);
  const SequenceError e = evaluateSequence(posesOf(dir / "map/poses.txt"), reference);
  RecordProperty("step_max_mm", std::to_string(e.step_max_m * 1000));
  EXPECT_LT(e.step_max_m, 0.02) << "step " << e.step_max_index;
}
