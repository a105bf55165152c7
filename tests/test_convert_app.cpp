// End-to-end tests of pcl_semantic_convert: real 3DTK and room scans, a synthetic KITTI sweep,
// pose files (with scan indices or timestamps), natural input order, errors leaving nothing
// behind, and bad flags.
#include <pcl_semantic/io/sequence_io.h>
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
  if (!fs::exists(input + "/scan000.3d"))
    GTEST_SKIP() << "3DTK samples not found in " << input;
  TempDir tmp;
  const std::string out = tmp / "seq";
  const RunResult run = runApp("--format 3dtk '" + input + "' '" + out + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(countLines(run.out, "226 x 360"), 3u) << run.out;
  EXPECT_NE(run.out.find("scan000.pcd <- " + input + "/scan000.3d: 226 x 360, 79879 valid points"), std::string::npos)
      << run.out;

  const ScanSequence seq = readSequenceDirectory(out);
  ASSERT_EQ(seq.indices, (std::vector<int>{0, 1, 2}));
  const auto scan0 = loadScan(seq.scan_files[0]);
  EXPECT_EQ(scan0->width, 226u);
  EXPECT_EQ(scan0->height, 360u);
  EXPECT_EQ(countValid(*scan0), 81360u - 1481u);  // all but the max-range points
  EXPECT_NEAR(scan0->at(100, 90).x, 0.944822, 1e-6);  // the hand-converted point of test_uos_reader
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

TEST(ConvertApp, RoomScansBecomeASequenceWithIdentityOrGivenPoses)
{
  REQUIRE_APP();
  const std::string input = kData + "/pcl_room_scans";
  if (!fs::exists(input + "/room_scan1.pcd"))
    GTEST_SKIP() << "room scans not found in " << input;
  TempDir tmp;
  const RunResult run = runApp("--format profiles '" + input + "' '" + (tmp / "seq") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("room_scan1.pcd: 636 x 181, 112586 valid points"), std::string::npos) << run.out;
  const ScanSequence seq = readSequenceDirectory(tmp / "seq");
  ASSERT_EQ(seq.scan_files.size(), 2u);
  for (const auto& file : seq.scan_files) {
    const auto cloud = loadScan(file);
    EXPECT_EQ(cloud->width, 636u);
    EXPECT_EQ(cloud->height, 181u);
  }
  EXPECT_TRUE(seq.odometry[1].isApprox(Eigen::Isometry3d::Identity()));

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
  const ScanSequence seq = readSequenceDirectory(tmp / "seq");
  ASSERT_EQ(seq.scan_files.size(), 2u);
  const auto cloud = loadScan(seq.scan_files[0]);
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
