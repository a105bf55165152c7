// End-to-end tests of pcl_semantic_convert: real 3DTK and room scans, synthetic KITTI sweeps
// and KITTI sequence folders (the shared frames 94/95: ground truth in the Velodyne frame), PCD
// and PLY clouds as they are, pose files (with scan indices or timestamps), no odometry where
// the input has none, natural input order, errors leaving nothing behind, and bad flags.
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/io/uos_reader.h>

#include "../apps/tool_support/natural_order.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <random>
#include <sstream>
#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace pcl_semantic;

namespace
{
const std::string kApp = std::string(PCL_SEMANTIC_BIN_DIR) + "/pcl_semantic_convert";
const std::string kData = PCL_SEMANTIC_DATA_DIR;

using test_support::slurp;

struct TempDir : test_support::TempDir
{
  TempDir() : test_support::TempDir("convert_app") {}
};

struct RunResult
{
  int exit_code = -1;
  std::string out, err;
};


/// Runs the app with the given (already quoted) arguments, capturing stdout and stderr.
RunResult
runApp(const std::string& args)
{
  TempDir logs;
  const std::string command = kApp + " " + args + " >" + (logs / "out") + " 2>" + (logs / "err");
  const int status = std::system(command.c_str());
  RunResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = slurp(logs / "out");
  result.err = slurp(logs / "err");
  return result;
}

std::size_t
countValid(const pcl::PointCloud<pcl::PointXYZ>& cloud)
{
  std::size_t n = 0;
  for (const auto& p : cloud.points)
    n += std::isfinite(p.x) ? 1 : 0;
  return n;
}

std::size_t
countLines(const std::string& text, const std::string& needle)
{
  std::size_t n = 0;
  for (std::size_t pos = text.find(needle); pos != std::string::npos; pos = text.find(needle, pos + 1))
    ++n;
  return n;
}

/// A synthetic HDL-64E sweep: 64 rings (+2° .. -24.33°) of 2000 firings, clockwise from the
/// rear, every 37th return dropped.
void
writeKittiSweep(const std::string& path, std::mt19937& rng)
{
  std::uniform_real_distribution<double> range(5.0, 40.0);
  std::vector<float> values;
  for (int ring = 0; ring < 64; ++ring) {
    const double elevation = (ring < 32 ? 2.0 - ring / 3.0 : -8.83 - 0.5 * (ring - 32)) * M_PI / 180.0;
    for (int k = 0; k < 2000; ++k) {
      if (k % 37 == 5)
        continue;  // some dropped returns
      const double azimuth = (179.9 - 0.18 * k) * M_PI / 180.0, d = range(rng);
      values.insert(values.end(), {float(d * std::cos(elevation) * std::cos(azimuth)),
                                   float(d * std::cos(elevation) * std::sin(azimuth)),
                                   float(d * std::sin(elevation)), 0.5f});
    }
  }
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(values.data()), std::streamsize(values.size() * sizeof(float)));
}

#define REQUIRE_APP() \
  if (!fs::exists(kApp)) \
  GTEST_SKIP() << kApp << " not built"
} // namespace

TEST(ConvertApp, ThreeDtkSamplesBecomeASequence)
{
  REQUIRE_APP();
  const std::string input = kData + "/3dtk_dat";
  REQUIRE_SAMPLE_DATA(input + "/scan000.3d");
  TempDir tmp;
  const std::string out = tmp / "seq";
  const RunResult run = runApp("--format 3dtk '" + input + "' '" + out + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // DESIGN.md's layout: 360 vertical profiles (columns) of 226 raw lines (rows).
  EXPECT_EQ(countLines(run.out, "360 x 226"), 3u) << run.out;
  EXPECT_NE(run.out.find("scan000.pcd <- " + input + "/scan000.3d: 360 x 226, 79879 valid points"), std::string::npos)
      << run.out;

  const ScanSequence seq = readSequenceDirectory(out);
  ASSERT_EQ(seq.indices, (std::vector<int>{0, 1, 2}));
  const auto scan0 = loadScan(seq.scan_files[0]);
  EXPECT_EQ(scan0->width, 360u);
  EXPECT_EQ(scan0->height, 226u);
  EXPECT_EQ(countValid(*scan0), 81360u - 1481u);  // all but the max-range points
  EXPECT_NEAR(scan0->at(90, 100).x, 0.944822, 1e-6);  // the hand-converted point of test_uos_reader
  // Their scanner sits at the points' origin, and the estimate finds it there.
  EXPECT_NE(run.out.find("sensor: estimated 0.000,0.000,0.000 m (median of 3 of 3 scans"), std::string::npos) << run.out;
  EXPECT_LT(scan0->sensor_origin_.head<3>().norm(), 0.01f);
  // Odometry = the converted .pose files.
  ASSERT_EQ(seq.odometry.size(), 3u);
  EXPECT_TRUE(seq.odometry[0].isApprox(Eigen::Isometry3d::Identity(), 1e-9));
  EXPECT_LT((seq.odometry[1].translation() - Eigen::Vector3d(1.56917, 0.0310605, -0.0750803)).norm(), 1e-6);
  const Eigen::Isometry3d expected2 = readUosPose(input + "/scan002.pose");
  EXPECT_LT((seq.odometry[2].matrix() - expected2.matrix()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_TRUE(seq.groundtruth.empty());

  // A second run into the same directory refuses instead of mixing two sequences.
  const RunResult again = runApp("--format 3dtk '" + input + "' '" + out + "'");
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find("already holds a sequence"), std::string::npos) << again.err;
}

TEST(ConvertApp, RoomScansBecomeASequenceWithoutOdometryOrWithGivenPoses)
{
  REQUIRE_APP();
  const std::string input = kData + "/pcl_room_scans";
  REQUIRE_SAMPLE_DATA(input + "/room_scan1.pcd");
  TempDir tmp;
  const RunResult run = runApp("--format profiles '" + input + "' '" + (tmp / "seq") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("room_scan1.pcd: 636 x 181, 112586 valid points"), std::string::npos) << run.out;
  for (const std::string file : {"seq/scan000.pcd", "seq/scan001.pcd"}) {
    const auto cloud = loadScan(tmp / file);
    EXPECT_EQ(cloud->width, 636u);
    EXPECT_EQ(cloud->height, 181u);
  }
  // The room scans have no odometry: no odometry.txt (an identity file would pass for a guess).
  EXPECT_FALSE(fs::exists(tmp / "seq/odometry.txt"));
  EXPECT_FALSE(fs::exists(tmp / "seq/groundtruth.txt"));
  EXPECT_NE(run.out.find("no odometry.txt (the input has no odometry)"), std::string::npos) << run.out;

  // One file in, TUM poses: the tutorial's initial guess for room_scan2 given as scan 0.
  std::ofstream(tmp / "tum.txt") << "# index tx ty tz qx qy qz qw\n0 1.79387 0.720047 0 0 0 0.339655 0.940550\n";
  const RunResult tum = runApp("--format profiles '" + input + "/room_scan2.pcd' '" + (tmp / "tum") +
                               "' --poses '" + (tmp / "tum.txt") + "'");
  ASSERT_EQ(tum.exit_code, 0) << tum.err;
  const ScanSequence tum_seq = readSequenceDirectory(tmp / "tum");
  ASSERT_EQ(tum_seq.odometry.size(), 1u);
  EXPECT_LT((tum_seq.odometry[0].translation() - Eigen::Vector3d(1.79387, 0.720047, 0)).norm(), 1e-6);
  EXPECT_NEAR(Eigen::AngleAxisd(tum_seq.odometry[0].rotation()).angle(), 0.6931, 1e-4);

  // KITTI-style 3x4 poses, one line per scan.
  std::ofstream(tmp / "kitti.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n0 -1 0 1 1 0 0 2 0 0 1 3\n";
  const RunResult kitti = runApp("--format profiles '" + input + "' '" + (tmp / "kitti") + "' --poses '" +
                                 (tmp / "kitti.txt") + "'");
  ASSERT_EQ(kitti.exit_code, 0) << kitti.err;
  const ScanSequence kitti_seq = readSequenceDirectory(tmp / "kitti");
  EXPECT_LT((kitti_seq.odometry[1] * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(1, 3, 3)).norm(), 1e-6);

  // Too few poses: error naming the pose file, nothing written.
  std::ofstream(tmp / "short.txt") << "0 0 0 0 0 0 0 1\n";
  const RunResult short_poses = runApp("--format profiles '" + input + "' '" + (tmp / "short") + "' --poses '" +
                                       (tmp / "short.txt") + "'");
  EXPECT_EQ(short_poses.exit_code, 1);
  EXPECT_NE(short_poses.err.find("short.txt"), std::string::npos) << short_poses.err;
  EXPECT_NE(short_poses.err.find("no pose for scan 1"), std::string::npos) << short_poses.err;
  EXPECT_FALSE(fs::exists(tmp / "short"));
}

TEST(ConvertApp, KittiSweepBecomesA64RowRangeImage)
{
  REQUIRE_APP();
  TempDir tmp;
  fs::create_directory(tmp / "velodyne");
  std::mt19937 rng(1);
  for (const std::string name : {"000001.bin", "000000.bin"})
    writeKittiSweep(tmp / ("velodyne/" + name), rng);
  const RunResult run = runApp("--format kitti '" + (tmp / "velodyne") + "' '" + (tmp / "seq") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // Sorted input order: 000000.bin becomes scan000.
  EXPECT_NE(run.out.find("scan000.pcd <- " + (tmp / "velodyne/000000.bin") + ": 2048 x 64"), std::string::npos)
      << run.out;
  EXPECT_TRUE(fs::exists(tmp / "seq/scan001.pcd"));
  EXPECT_FALSE(fs::exists(tmp / "seq/scan002.pcd"));
  EXPECT_FALSE(fs::exists(tmp / "seq/odometry.txt")) << "a folder of .bin files has no odometry";
  EXPECT_FALSE(fs::exists(tmp / "seq/groundtruth.txt")) << "nor ground truth";
  const auto cloud = loadScan(tmp / "seq/scan000.pcd");
  EXPECT_EQ(cloud->width, 2048u);
  EXPECT_EQ(cloud->height, 64u);
  EXPECT_EQ(countValid(*cloud), 64u * (2000u - 54u));  // k % 37 == 5 drops 54 of 2000
  // Row 0 is the lowest ring (-24.33°), the top row the highest (+2°).
  auto rowElevation = [&](std::uint32_t row) {
    for (std::uint32_t c = 0; c < cloud->width; ++c) {
      const auto& p = cloud->at(c, row);
      if (std::isfinite(p.x))
        return std::atan2(p.z, std::hypot(p.x, p.y)) * 180.0 / M_PI;
    }
    return std::nan("");
  };
  EXPECT_NEAR(rowElevation(0), -24.33, 1e-3);
  EXPECT_NEAR(rowElevation(63), 2.0, 1e-3);

  // A truncated .bin: error naming it, and nothing left in OUT.
  std::ofstream(tmp / "velodyne/000002.bin", std::ios::binary) << "0123456789";
  const RunResult bad = runApp("--format kitti '" + (tmp / "velodyne") + "' '" + (tmp / "bad") + "'");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("000002.bin"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(tmp / "bad"));
}

/// A KITTI sequence folder of two synthetic sweeps (velodyne/000000.bin, 000001.bin) with the
/// given poses.txt and calib.txt texts (none written where empty).
void
writeKittiSequenceFolder(const fs::path& folder, const std::string& poses, const std::string& calib,
                         std::mt19937& rng)
{
  fs::create_directories(folder / "velodyne");
  for (const std::string name : {"000000.bin", "000001.bin"})
    writeKittiSweep((folder / "velodyne" / name).string(), rng);
  if (!poses.empty())
    std::ofstream(folder / "poses.txt") << poses;
  if (!calib.empty())
    std::ofstream(folder / "calib.txt") << calib;
}

TEST(ConvertApp, KittiSequenceFolderGivesVelodyneGroundTruthAndNoOdometry)
{
  REQUIRE_APP();
  const std::string input = kData + "/kitti00_frames_94_95";
  REQUIRE_SAMPLE_DATA(input + "/velodyne/000094.bin");
  TempDir tmp;
  const RunResult run = runApp("--format kitti '" + input + "' '" + (tmp / "seq") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("scan000.pcd <- " + input + "/velodyne/000094.bin: 2048 x 64"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("scan001.pcd <- " + input + "/velodyne/000095.bin: 2048 x 64"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("groundtruth.txt from " + input + "/poses.txt (camera poses) with " + input +
                         "/calib.txt's Tr"),
            std::string::npos)
      << run.out;
  EXPECT_FALSE(fs::exists(tmp / "seq/odometry.txt")) << "KITTI has no odometry: none may be written";

  // Ground truth in the Velodyne frame: frame 95 relative to frame 94 as SOURCE.txt derives it,
  // the car 0.47 m forward (+x) and 1.24° to the left.
  const PoseList groundtruth = readTumPoses(tmp / "seq/groundtruth.txt");
  ASSERT_EQ(groundtruth.size(), 2u);
  EXPECT_EQ(groundtruth[0].first, 0);
  EXPECT_EQ(groundtruth[1].first, 1);
  const Eigen::Isometry3d relative = groundtruth[0].second.inverse() * groundtruth[1].second;
  Eigen::Matrix<double, 3, 4> expected;
  expected << 0.999767117, 0.021564696, 0.000834699, 0.474435680,
             -0.021563603, 0.999766640, -0.001295127, -0.015081705,
             -0.000862430, 0.001276822, 0.999998824, 0.009165138;
  EXPECT_LT((relative.matrix().topRows<3>() - expected).cwiseAbs().maxCoeff(), 2e-6) << relative.matrix();
  EXPECT_NEAR(relative.translation().x(), 0.4744, 1e-4);
  EXPECT_NEAR(Eigen::AngleAxisd(relative.rotation()).angle() * 180.0 / M_PI, 1.239, 1e-3);
  // Absolute pose of frame 94, computed here from the raw numbers of the two files:
  // Tr^-1 * P_94 * Tr (Tr, P as 4x4; the converter re-orthonormalizes, hence the tolerance).
  auto matrixAfter = [](const std::string& text, const std::string& key) {
    std::istringstream fields(text.substr(text.find(key) + key.size()));
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        fields >> m(r, c);
    return m;
  };
  const Eigen::Matrix4d tr = matrixAfter(slurp(input + "/calib.txt"), "Tr:");
  const Eigen::Matrix4d p94 = matrixAfter(slurp(input + "/poses.txt"), "");
  const Eigen::Matrix4d expected94 = tr.inverse() * p94 * tr;
  EXPECT_LT((groundtruth[0].second.matrix() - expected94).cwiseAbs().maxCoeff(), 1e-5) << expected94;
  // About 81.6 m forward of frame 0's Velodyne (the camera's z), 5.3 m to its left.
  EXPECT_NEAR(groundtruth[0].second.translation().x(), 81.64, 0.01);
  EXPECT_NEAR(groundtruth[0].second.translation().y(), 5.26, 0.01);
}

TEST(ConvertApp, ConvertedKittiSequenceIsMappedAgainstItsGroundTruth)
{
  REQUIRE_APP();
  const std::string input = kData + "/kitti00_frames_94_95";
  REQUIRE_SAMPLE_DATA(input + "/velodyne/000094.bin");
  if (!fs::exists(std::string(PCL_SEMANTIC_BIN_DIR) + "/pcl_semantic_map"))
    GTEST_SKIP() << "pcl_semantic_map not built";
  TempDir tmp;
  ASSERT_EQ(runApp("--format kitti '" + input + "' '" + (tmp / "seq") + "'").exit_code, 0);
  // The sequence has no odometry.txt; the map reads it and scores itself against groundtruth.txt.
  const test_support::ToolRun map = test_support::runTool("map", {tmp / "seq", "--out", tmp / "map", "--quiet"});
  ASSERT_EQ(map.exit_code, 0) << map.command << "\n" << map.err;
  const std::string report = slurp(tmp / "map/report.json");
  const std::size_t at = report.find("\"ate_m\": ");
  ASSERT_NE(at, std::string::npos) << "no error vs ground truth in report.json:\n" << report;
  const double ate_m = std::stod(report.substr(at + 9));
  // Ground truth in the wrong frame (the camera's, or Tr applied the wrong way round) puts the
  // 0.47 m step along another axis: an error of tens of centimetres. The map's own error here
  // is below a centimetre; 5 cm leaves room for changes of its defaults.
  EXPECT_LT(ate_m, 0.05) << report;
}

TEST(ConvertApp, KittiDatasetLayoutAndBadSequenceFolders)
{
  REQUIRE_APP();
  TempDir tmp;
  std::mt19937 rng(5);
  // Identity calibration and a camera moving 1 m along its z (forward) = Velodyne x.
  const std::string calib = "P0: 1 0 0 0 0 1 0 0 0 0 1 0\nTr: 0 -1 0 0 0 0 -1 0 1 0 0 0\n";
  const std::string two_poses = "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 1\n";

  // KITTI's dataset layout: dataset/sequences/07 and dataset/poses/07.txt.
  const fs::path sequence = tmp / "dataset/sequences/07";
  writeKittiSequenceFolder(sequence, "", calib, rng);
  fs::create_directories(tmp / "dataset/poses");
  std::ofstream(tmp / "dataset/poses/07.txt") << two_poses;
  const RunResult dataset = runApp("--format kitti '" + sequence.string() + "' '" + (tmp / "seq") + "'");
  ASSERT_EQ(dataset.exit_code, 0) << dataset.err;
  EXPECT_NE(dataset.out.find("poses/07.txt (camera poses)"), std::string::npos) << dataset.out;
  const PoseList groundtruth = readTumPoses(tmp / "seq/groundtruth.txt");
  ASSERT_EQ(groundtruth.size(), 2u);
  EXPECT_LT((groundtruth[1].second.translation() - Eigen::Vector3d(1, 0, 0)).norm(), 1e-9);
  EXPECT_FALSE(fs::exists(tmp / "seq/odometry.txt"));

  // With --poses the odometry is written beside the ground truth.
  std::ofstream(tmp / "odometry.txt") << "0 0 0 0 0 0 0 1\n1 0.9 0 0 0 0 0 1\n";
  const RunResult with_odometry = runApp("--format kitti '" + sequence.string() + "' '" + (tmp / "seq_odo") +
                                         "' --poses '" + (tmp / "odometry.txt") + "'");
  ASSERT_EQ(with_odometry.exit_code, 0) << with_odometry.err;
  EXPECT_TRUE(fs::exists(tmp / "seq_odo/groundtruth.txt"));
  EXPECT_DOUBLE_EQ(readTumPoses(tmp / "seq_odo/odometry.txt").at(1).second.translation().x(), 0.9);

  // No poses at all: scans only.
  writeKittiSequenceFolder(tmp / "bare", "", calib, rng);
  const RunResult bare = runApp("--format kitti '" + (tmp / "bare") + "' '" + (tmp / "seq_bare") + "'");
  ASSERT_EQ(bare.exit_code, 0) << bare.err;
  EXPECT_TRUE(fs::exists(tmp / "seq_bare/scan001.pcd"));
  EXPECT_FALSE(fs::exists(tmp / "seq_bare/groundtruth.txt"));
  EXPECT_FALSE(fs::exists(tmp / "seq_bare/odometry.txt"));

  // Line k belongs to the k-th sweep: three poses for two sweeps is an error, nothing written.
  writeKittiSequenceFolder(tmp / "extra", two_poses + "1 0 0 0 0 1 0 0 0 0 1 2\n", calib, rng);
  const RunResult extra = runApp("--format kitti '" + (tmp / "extra") + "' '" + (tmp / "seq_extra") + "'");
  EXPECT_EQ(extra.exit_code, 1);
  EXPECT_NE(extra.err.find((tmp / "extra/poses.txt") + ": 3 poses for 2 .bin files"), std::string::npos) << extra.err;
  EXPECT_FALSE(fs::exists(tmp / "seq_extra"));

  // Camera poses without calib.txt cannot be turned into sensor poses.
  writeKittiSequenceFolder(tmp / "nocalib", two_poses, "", rng);
  const RunResult nocalib = runApp("--format kitti '" + (tmp / "nocalib") + "' '" + (tmp / "seq_nocalib") + "'");
  EXPECT_EQ(nocalib.exit_code, 1);
  EXPECT_NE(nocalib.err.find((tmp / "nocalib/calib.txt") + ": missing"), std::string::npos) << nocalib.err;
  EXPECT_FALSE(fs::exists(tmp / "seq_nocalib"));

  // A calib.txt without Tr names the file.
  writeKittiSequenceFolder(tmp / "notr", two_poses, "P0: 1 0 0 0 0 1 0 0 0 0 1 0\n", rng);
  const RunResult notr = runApp("--format kitti '" + (tmp / "notr") + "' '" + (tmp / "seq_notr") + "'");
  EXPECT_EQ(notr.exit_code, 1);
  EXPECT_NE(notr.err.find((tmp / "notr/calib.txt") + ": no 'Tr:' line"), std::string::npos) << notr.err;
  EXPECT_FALSE(fs::exists(tmp / "seq_notr"));
}

TEST(ConvertApp, CloudFilesAreTakenAsTheyAre)
{
  REQUIRE_APP();
  TempDir tmp;
  fs::create_directory(tmp / "in");
  // An organized 2x2 PCD with a double x, an int16 y and a uint8 z, a NaN and a VIEWPOINT.
  std::ofstream(tmp / "in/a.pcd") << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 8 2 1\nTYPE F I U\n"
                                     "COUNT 1 1 1\nWIDTH 2\nHEIGHT 2\nVIEWPOINT 1 2 3 1 0 0 0\nPOINTS 4\n"
                                     "DATA ascii\n1.25 -3 7\n2.5 4 8\nnan 0 0\n-4.75 -300 255\n";
  // ASCII PLY with colours and a face; binary little-endian PLY of doubles.
  std::ofstream(tmp / "in/b.ply") << "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                                     "property float z\nproperty uchar red\nelement face 1\n"
                                     "property list uchar int vertex_indices\nend_header\n"
                                     "0.5 1.5 -2.5 255\n3 4 5 0\n3 0 1 1\n";
  {
    std::ofstream binary(tmp / "in/c.ply", std::ios::binary);
    binary << "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
              "property double z\nend_header\n";
    const double xyz[3] = {-1.0, 0.125, 9.0};
    binary.write(reinterpret_cast<const char*>(xyz), sizeof(xyz));
  }
  std::ofstream(tmp / "in/notes.txt") << "not a cloud\n";
  const RunResult run = runApp("--format cloud '" + (tmp / "in") + "' '" + (tmp / "seq") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("scan000.pcd <- " + (tmp / "in/a.pcd") + ": 2 x 2, 3 valid points (organized, as read)"),
            std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find("scan002.pcd <- " + (tmp / "in/c.ply") + ": 1 x 1, 1 valid points (unorganized, as read)"),
            std::string::npos)
      << run.out;
  EXPECT_FALSE(fs::exists(tmp / "seq/scan003.pcd")) << "notes.txt is no cloud";
  EXPECT_FALSE(fs::exists(tmp / "seq/odometry.txt"));

  const auto a = loadScan(tmp / "seq/scan000.pcd");
  ASSERT_EQ(a->width, 2u);
  ASSERT_EQ(a->height, 2u);
  EXPECT_FLOAT_EQ(a->at(1, 1).x, -4.75f);
  EXPECT_FLOAT_EQ(a->at(1, 1).y, -300.0f);
  EXPECT_FLOAT_EQ(a->at(1, 1).z, 255.0f);
  EXPECT_TRUE(std::isnan(a->at(0, 1).x)) << "a missing return stays in its place";
  EXPECT_TRUE(a->sensor_origin_.head<3>().isApprox(Eigen::Vector3f(1, 2, 3)));
  const auto b = loadScan(tmp / "seq/scan001.pcd");
  ASSERT_EQ(b->size(), 2u);
  EXPECT_EQ(b->height, 1u);
  EXPECT_FLOAT_EQ((*b)[0].z, -2.5f);
  EXPECT_FLOAT_EQ((*b)[1].x, 3.0f);
  const auto c = loadScan(tmp / "seq/scan002.pcd");
  ASSERT_EQ(c->size(), 1u);
  EXPECT_FLOAT_EQ((*c)[0].y, 0.125f);

  // The ETH apartment views: unorganized float PCDs, converted point for point (the .vtk
  // originals beside them are not clouds this format reads).
  const std::string eth = kData + "/eth_apartment";
  REQUIRE_SAMPLE_DATA(eth + "/cloud_0.pcd");
  const RunResult eth_run = runApp("--format cloud '" + eth + "' '" + (tmp / "eth") + "'");
  ASSERT_EQ(eth_run.exit_code, 0) << eth_run.err;
  EXPECT_NE(eth_run.out.find("cloud_0.pcd: 36674 x 1, 36674 valid points (unorganized, as read)"), std::string::npos)
      << eth_run.out;
  EXPECT_FALSE(fs::exists(tmp / "eth/scan002.pcd"));
  EXPECT_FALSE(fs::exists(tmp / "eth/odometry.txt"));
  for (const std::string name : {"0", "1"}) {
    const auto original = loadScan(eth + "/cloud_" + name + ".pcd");
    const auto converted = loadScan(tmp / ("eth/scan00" + name + ".pcd"));
    ASSERT_EQ(converted->size(), original->size());
    EXPECT_EQ(converted->height, 1u);
    for (std::size_t i = 0; i < original->size(); ++i)
      ASSERT_TRUE((*converted)[i].getVector3fMap() == (*original)[i].getVector3fMap()) << "point " << i;
  }
}

TEST(ConvertApp, BadCloudFilesNameTheFileAndLeaveNoOutput)
{
  REQUIRE_APP();
  TempDir tmp;
  const std::string good = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                           "property float z\nend_header\n1 2 3\n";
  struct Case
  {
    std::string name, contents, expected;
  };
  for (const Case& bad : {Case{"b.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                         "property float y\nend_header\n1 2\n",
                               "no 'z' property"},
                          Case{"b.ply", "", "empty file"},
                          Case{"b.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 9\nproperty float x\n"
                                        "property float y\nproperty float z\nend_header\nxyz",
                               "truncated"},
                          Case{"b.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n",
                               "b.pcd"},
                          Case{"b.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\n"
                                        "WIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2\n",
                               "z"}}) {
    SCOPED_TRACE(bad.contents);
    fs::remove_all(tmp / "in");
    fs::create_directory(tmp / "in");
    std::ofstream(tmp / "in/a.ply") << good;
    std::ofstream(tmp / ("in/" + bad.name)) << bad.contents;
    const RunResult run = runApp("--format cloud '" + (tmp / "in") + "' '" + (tmp / "out") + "'");
    EXPECT_EQ(run.exit_code, 1);
    EXPECT_NE(run.err.find("pcl_semantic_convert: error: " + (tmp / ("in/" + bad.name))), std::string::npos)
        << run.err;
    EXPECT_NE(run.err.find(bad.expected), std::string::npos) << run.err;
    EXPECT_FALSE(fs::exists(tmp / "out")) << "scan000.pcd of the failed run must be removed";
  }
  std::ofstream(tmp / "cloud.vtk") << "# vtk DataFile Version 3.0\n";
  const RunResult vtk = runApp("--format cloud '" + (tmp / "cloud.vtk") + "' '" + (tmp / "out") + "'");
  EXPECT_EQ(vtk.exit_code, 1);
  EXPECT_NE(vtk.err.find((tmp / "cloud.vtk") + ": --format cloud reads .pcd and .ply files"), std::string::npos)
      << vtk.err;
  EXPECT_FALSE(fs::exists(tmp / "out"));
}

TEST(ConvertApp, CorruptScanLeavesNoOutputAndNamesTheFile)
{
  REQUIRE_APP();
  TempDir tmp;
  fs::create_directory(tmp / "in");
  // scan000 is a valid two-line scan, scan001 breaks on its third line.
  {
    std::ofstream good(tmp / "in/scan000.3d");
    for (int line = 0; line < 2; ++line)
      for (int j = 0; j < 360; ++j) {
        const double fan = j * 0.5 * M_PI / 180.0, pitch = (line * 0.5 - 10.0) * M_PI / 180.0;
        good << 300 * std::cos(fan) << ' ' << 300 * std::sin(fan) * std::sin(pitch) << ' '
             << 300 * std::sin(fan) * std::cos(pitch) << '\n';
      }
    std::ofstream(tmp / "in/scan000.pose") << "0 0 0\n0 0 0\n";
    std::ofstream(tmp / "in/scan001.3d") << "1 2 3\n4 5 6\n7 eight 9\n";
    std::ofstream(tmp / "in/scan001.pose") << "0 0 0\n0 0 0\n";
  }
  const RunResult run = runApp("--format 3dtk '" + (tmp / "in") + "' '" + (tmp / "out") + "'");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("pcl_semantic_convert: error: " + (tmp / "in/scan001.3d") + ":3"), std::string::npos)
      << run.err;
  EXPECT_FALSE(fs::exists(tmp / "out")) << "scan000.pcd of the failed run must be removed";

  // Into an existing empty directory: it stays, empty.
  fs::create_directory(tmp / "existing");
  EXPECT_EQ(runApp("--format 3dtk '" + (tmp / "in") + "' '" + (tmp / "existing") + "'").exit_code, 1);
  EXPECT_TRUE(fs::is_empty(tmp / "existing"));

  // A missing .pose file fails before anything is written.
  fs::remove(tmp / "in/scan001.pose");
  fs::remove(tmp / "in/scan001.3d");
  std::ofstream(tmp / "in/scan002.3d") << "1 2 3\n";
  const RunResult no_pose = runApp("--format 3dtk '" + (tmp / "in") + "' '" + (tmp / "out") + "'");
  EXPECT_EQ(no_pose.exit_code, 1);
  EXPECT_NE(no_pose.err.find("scan002.pose"), std::string::npos) << no_pose.err;
  EXPECT_FALSE(fs::exists(tmp / "out"));
}

TEST(ConvertApp, BadFlagsExitWithUsage)
{
  REQUIRE_APP();
  TempDir tmp;
  for (const std::string args : {std::string(""), std::string("--format"), std::string("--format 3dtk in"),
                                 std::string("--format nope in out"), std::string("in out"),
                                 std::string("--format 3dtk in out --poses"),
                                 std::string("--format 3dtk in out --frobnicate 1"),
                                 std::string("--format 3dtk in out extra")}) {
    const RunResult run = runApp(args);
    EXPECT_EQ(run.exit_code, 2) << "args: " << args;
    EXPECT_NE(run.err.find("usage: pcl_semantic_convert"), std::string::npos) << "args: " << args;
  }
  const RunResult help = runApp("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("usage: pcl_semantic_convert"), std::string::npos);
  // A missing input is a runtime error (1), naming it.
  const RunResult missing = runApp("--format kitti '" + (tmp / "nothing") + "' '" + (tmp / "out") + "'");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find(tmp / "nothing"), std::string::npos) << missing.err;
}

TEST(NaturalOrder, ComparesDigitRunsAsNumbers)
{
  EXPECT_TRUE(naturalLess("scan2", "scan10"));
  EXPECT_FALSE(naturalLess("scan10", "scan2"));
  EXPECT_TRUE(naturalLess("scan9.pcd", "scan10.pcd"));
  EXPECT_TRUE(naturalLess("a1b2", "a1b10"));
  EXPECT_TRUE(naturalLess("a2b1", "a10b1"));
  EXPECT_TRUE(naturalLess("scan", "scan0")) << "a prefix first";
  EXPECT_TRUE(naturalLess("room_scan1.pcd", "room_scan1_b.pcd")) << "'.' (0x2e) < '_' (0x5f)";
  EXPECT_TRUE(naturalLess("000009.bin", "000010.bin")) << "zero-padded names keep their order";
  EXPECT_TRUE(naturalLess("99999999999999999999", "100000000000000000000")) << "no overflow";
  // One number, two spellings: ordered, and consistently.
  EXPECT_TRUE(naturalLess("scan02", "scan2"));
  EXPECT_FALSE(naturalLess("scan2", "scan02"));
  EXPECT_FALSE(naturalLess("scan2", "scan2"));
  std::vector<std::string> names = {"scan10.pcd", "scan2.pcd", "scan1.pcd", "scan02.pcd", "scan100.pcd",
                                    "scan0.pcd", "notes", "scan20.pcd"};
  std::sort(names.begin(), names.end(), naturalLess);
  EXPECT_EQ(names, (std::vector<std::string>{"notes", "scan0.pcd", "scan1.pcd", "scan02.pcd", "scan2.pcd",
                                             "scan10.pcd", "scan20.pcd", "scan100.pcd"}));
}

TEST(ConvertApp, InputsAreTakenInNaturalOrder)
{
  REQUIRE_APP();
  TempDir tmp;
  fs::create_directory(tmp / "in");
  std::mt19937 rng(3);
  for (const std::string name : {"sweep10.bin", "sweep2.bin", "sweep1.bin"})
    writeKittiSweep(tmp / ("in/" + name), rng);
  const RunResult run = runApp("--format kitti '" + (tmp / "in") + "' '" + (tmp / "seq") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::size_t first = run.out.find("scan000.pcd <- " + (tmp / "in/sweep1.bin"));
  const std::size_t second = run.out.find("scan001.pcd <- " + (tmp / "in/sweep2.bin"));
  const std::size_t third = run.out.find("scan002.pcd <- " + (tmp / "in/sweep10.bin"));
  EXPECT_NE(first, std::string::npos) << run.out;
  EXPECT_NE(second, std::string::npos) << run.out;
  EXPECT_NE(third, std::string::npos) << run.out;
}

TEST(ConvertApp, TumPosesWithTimestampsAreMatchedByOrderAndSaySo)
{
  REQUIRE_APP();
  TempDir tmp;
  fs::create_directory(tmp / "in");
  std::mt19937 rng(4);
  for (const std::string name : {"000000.bin", "000001.bin"})
    writeKittiSweep(tmp / ("in/" + name), rng);
  // A trajectory from elsewhere: TUM lines with timestamps in front, not scan numbers.
  const std::string stamped = tmp / "stamped.txt";
  std::ofstream(stamped) << "# timestamp tx ty tz qx qy qz qw\n1305031102.175304 1 0 0 0 0 0 1\n"
                            "1305031102.211214 2 0 0 0 0 0 1\n";
  const RunResult run = runApp("--format kitti '" + (tmp / "in") + "' '" + (tmp / "seq") + "' --poses '" + stamped + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(countLines(run.err, "\n"), 1u) << "one note line:\n" << run.err;
  EXPECT_EQ(run.err.rfind("pcl_semantic_convert: note: " + stamped + ": first column is not a scan index", 0), 0u)
      << run.err;
  EXPECT_NE(run.err.find("k-th scan"), std::string::npos) << run.err;
  const ScanSequence seq = readSequenceDirectory(tmp / "seq");
  ASSERT_EQ(seq.odometry.size(), 2u);
  EXPECT_DOUBLE_EQ(seq.odometry[0].translation().x(), 1.0);
  EXPECT_DOUBLE_EQ(seq.odometry[1].translation().x(), 2.0);

  // A file with scan indices keeps matching by index (lines in any order), without a note.
  const std::string indexed = tmp / "indexed.txt";
  std::ofstream(indexed) << "1 5 0 0 0 0 0 1\n0 3 0 0 0 0 0 1\n";
  const RunResult by_index = runApp("--format kitti '" + (tmp / "in") + "' '" + (tmp / "seq_index") + "' --poses '" +
                                    indexed + "'");
  ASSERT_EQ(by_index.exit_code, 0) << by_index.err;
  EXPECT_EQ(by_index.err, "");
  const ScanSequence index_seq = readSequenceDirectory(tmp / "seq_index");
  EXPECT_DOUBLE_EQ(index_seq.odometry[0].translation().x(), 3.0);
  EXPECT_DOUBLE_EQ(index_seq.odometry[1].translation().x(), 5.0);

  // By order, one pose per scan is required: a 30 Hz trajectory for two scans would be a guess.
  std::ofstream(stamped, std::ios::app) << "1305031102.243211 3 0 0 0 0 0 1\n";
  const RunResult extra = runApp("--format kitti '" + (tmp / "in") + "' '" + (tmp / "seq_extra") + "' --poses '" +
                                 stamped + "'");
  EXPECT_EQ(extra.exit_code, 1);
  EXPECT_EQ(countLines(extra.err, "\n"), 1u) << extra.err;
  EXPECT_NE(extra.err.find(stamped + ": 3 poses without scan indices"), std::string::npos) << extra.err;
  EXPECT_FALSE(fs::exists(tmp / "seq_extra"));
}

namespace
{
/// A 3dtk folder of `count` synthetic yawing scans (test_support::writeYawingUosScan) at
/// height_cm, with identity poses; returns the points of each.
std::vector<std::size_t>
writeYawingFolder(const std::string& folder, int count, double height_cm)
{
  fs::create_directories(folder);
  std::vector<std::size_t> points;
  for (int i = 0; i < count; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "/scan%03d", i);
    points.push_back(test_support::writeYawingUosScan(folder + name + ".3d", height_cm));
    std::ofstream(folder + name + ".pose") << "0 0 " << 100 * i << "\n0 0 0\n";
  }
  return points;
}
} // namespace

TEST(ConvertApp, ThreeDtkScansWithDroppedReturnsBecomeUnorganizedWithTheEstimatedViewpoint)
{
  REQUIRE_APP();
  TempDir tmp;
  const std::vector<std::size_t> points = writeYawingFolder(tmp / "in", 3, 123.4);
  const RunResult run = runApp("--format 3dtk '" + (tmp / "in") + "' '" + (tmp / "out") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("sensor: estimated 0.000,0.000,1.2"), std::string::npos) << run.out;
  EXPECT_EQ(countLines(run.out, "unorganized: no scan grid fits"), 3u) << run.out;
  const ScanSequence seq = readSequenceDirectory(tmp / "out");
  ASSERT_EQ(seq.scan_files.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto scan = loadScan(seq.scan_files[i]);
    EXPECT_EQ(scan->height, 1u);
    EXPECT_EQ(scan->size(), points[i]);  // every return
    EXPECT_EQ(countValid(*scan), points[i]);
    EXPECT_NEAR(scan->sensor_origin_.z(), 1.234, 0.03);
    EXPECT_EQ(scan->sensor_origin_.x(), 0.0f);
    EXPECT_EQ(scan->sensor_origin_.y(), 0.0f);
  }
  // Only the viewpoint is set: odometry stays the .pose files' (scan k 1 m further along 3DTK z).
  ASSERT_EQ(seq.odometry.size(), 3u);
  EXPECT_LT((seq.odometry[2].translation() - Eigen::Vector3d(2.0, 0.0, 0.0)).norm(), 1e-9);

  // --sensor overrides the estimate; origin keeps (0,0,0).
  const RunResult given = runApp("--format 3dtk '" + (tmp / "in") + "' '" + (tmp / "given") + "' --sensor 0.1,-0.2,1.5");
  ASSERT_EQ(given.exit_code, 0) << given.err;
  EXPECT_NE(given.out.find("sensor: given (--sensor) 0.1,-0.2,1.5 m"), std::string::npos) << given.out;
  const auto given_scan = loadScan(tmp / "given/scan001.pcd");
  EXPECT_LT((given_scan->sensor_origin_.head<3>() - Eigen::Vector3f(0.1f, -0.2f, 1.5f)).norm(), 1e-6f);
  const RunResult origin = runApp("--format 3dtk '" + (tmp / "in") + "' '" + (tmp / "origin") + "' --sensor origin");
  ASSERT_EQ(origin.exit_code, 0) << origin.err;
  EXPECT_NE(origin.out.find("sensor: origin (--sensor origin)"), std::string::npos) << origin.out;
  EXPECT_EQ(loadScan(tmp / "origin/scan002.pcd")->sensor_origin_.head<3>().norm(), 0.0f);
}

TEST(ConvertApp, MalformedSensorExitsWithUsageNamingTheFlag)
{
  REQUIRE_APP();
  TempDir tmp;
  writeYawingFolder(tmp / "in", 1, 100.0);
  for (const std::string value : {"1,2", "1,2,3,4", "a,b,c", "1;2;3", "nan,0,0", "", "Origin"}) {
    const RunResult run = runApp("--format 3dtk '" + (tmp / "in") + "' '" + (tmp / "out") + "' --sensor '" + value + "'");
    EXPECT_EQ(run.exit_code, 2) << value;
    EXPECT_NE(run.err.find("--sensor expects X,Y,Z (metres) or origin, got '" + value + "'"), std::string::npos)
        << run.err;
    EXPECT_FALSE(fs::exists(tmp / "out"));
  }
  const RunResult missing = runApp("--format 3dtk '" + (tmp / "in") + "' '" + (tmp / "out") + "' --sensor");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("--sensor needs a value"), std::string::npos) << missing.err;
  const RunResult other = runApp("--format cloud '" + (tmp / "in") + "' '" + (tmp / "out") + "' --sensor 0,0,1");
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_NE(other.err.find("--sensor applies to --format 3dtk only"), std::string::npos) << other.err;
}

TEST(ConvertApp, Hannover1ConvertsUnorganizedWithTheScannerAboveTheGround)
{
  REQUIRE_APP();
  const std::string input = kData + "/hannover1_001_065/scans";
  REQUIRE_SAMPLE_DATA(input + "/scan001.3d");
  TempDir tmp;
  const RunResult run = runApp("--format 3dtk '" + input + "' '" + (tmp / "h1") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(countLines(run.out, "unorganized: no scan grid fits"), 65u);
  EXPECT_NE(run.out.find("sensor: estimated 0.000,0.000,1.0"), std::string::npos) << run.out;
  const ScanSequence seq = readSequenceDirectory(tmp / "h1");
  ASSERT_EQ(seq.scan_files.size(), 65u);
  ASSERT_EQ(seq.odometry.size(), 65u);
  EXPECT_LT((seq.odometry[10].matrix() - readUosPose(input + "/scan011.pose").matrix()).cwiseAbs().maxCoeff(), 1e-6);
  for (const std::size_t i : {0, 32, 64}) {
    SCOPED_TRACE(i);
    const auto scan = loadScan(seq.scan_files[i]);
    EXPECT_EQ(scan->height, 1u);
    EXPECT_EQ(countValid(*scan), scan->size());
    // The scanner, found from the beams' convergence (1.095 m when written), stands about 1.1 m
    // above the ground, which lies near z = 0 in this frame.
    EXPECT_GT(scan->sensor_origin_.z(), 1.03f);
    EXPECT_LT(scan->sensor_origin_.z(), 1.15f);
    EXPECT_EQ(scan->sensor_origin_.head<2>().norm(), 0.0f);
  }
  // Every point of scan001.3d is a return (Hannover1 drops its missing ones): all 13725 kept.
  EXPECT_EQ(loadScan(seq.scan_files[0])->size(), 13725u);
}
