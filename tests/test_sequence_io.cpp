// Sequence directories and atomic output: the cases a user's file system produces.
#include <pcl_semantic/io/atomic_file.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <fstream>

using namespace pcl_semantic;
namespace fs = std::filesystem;
using test_support::TempDir;

namespace
{
/// A sequence of `indices` (one-point scans) with odometry for every index.
void
writeSequence(const TempDir& dir, const std::vector<int>& indices)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.push_back(pcl::PointXYZ(1.f, 2.f, 3.f));
  PoseList poses;
  for (const int i : indices) {
    saveScan(dir / scanFileName(i), cloud);
    poses.emplace_back(i, Eigen::Isometry3d::Identity());
  }
  writeTumPoses(dir / "odometry.txt", poses);
}

template <typename Error>
std::string
messageOf(const std::function<void()>& f)
{
  try {
    f();
  }
  catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}
} // namespace

TEST(SequenceDirectory, ListsScansInIndexOrderWithTheirPoses)
{
  TempDir dir("pcl_semantic_seq");
  writeSequence(dir, {3, 0, 12});
  const ScanSequence seq = readSequenceDirectory(dir.path.string());
  EXPECT_EQ(seq.indices, (std::vector<int>{0, 3, 12}));
  ASSERT_EQ(seq.scan_files.size(), 3u);
  EXPECT_EQ(fs::path(seq.scan_files[2]).filename(), "scan012.pcd");
  EXPECT_EQ(seq.odometry.size(), 3u);
  EXPECT_TRUE(seq.groundtruth.empty());
}

TEST(SequenceDirectory, AScanNameThatIsADirectoryIsAnError)
{
  TempDir dir("pcl_semantic_seq");
  writeSequence(dir, {0, 2});
  fs::create_directories(dir / "scan001.pcd");
  const std::string message = messageOf<IoError>([&] { readSequenceDirectory(dir.path.string()); });
  EXPECT_NE(message.find("scan001.pcd: not a regular file"), std::string::npos) << message;
}

TEST(SequenceDirectory, TwoNamesForOneIndexAreAnError)
{
  TempDir dir("pcl_semantic_seq");
  writeSequence(dir, {0, 1});
  fs::copy_file(dir / "scan001.pcd", dir / "scan1.pcd");
  const std::string message = messageOf<InputError>([&] { readSequenceDirectory(dir.path.string()); });
  EXPECT_NE(message.find("two scans with index 1"), std::string::npos) << message;
}

TEST(SequenceDirectory, AnIndexBeyondIntIsAnInputErrorNotACrash)
{
  TempDir dir("pcl_semantic_seq");
  writeSequence(dir, {0});
  saveScan(dir / "scan0000000000002.pcd", pcl::PointCloud<pcl::PointXYZ>(1, 1)); // zeros do not count
  std::ofstream(dir / "scan99999999999.pcd") << "x";
  const std::string message = messageOf<InputError>([&] { readSequenceDirectory(dir.path.string()); });
  EXPECT_NE(message.find("scan99999999999.pcd: scan index too large"), std::string::npos) << message;
  fs::remove(dir / "scan99999999999.pcd");
  writeTumPoses(dir / "odometry.txt", {{0, Eigen::Isometry3d::Identity()}, {2, Eigen::Isometry3d::Identity()}});
  EXPECT_EQ(readSequenceDirectory(dir.path.string()).indices, (std::vector<int>{0, 2}));
}

TEST(AtomicOutput, SaysWhenTheOutputDirectoryIsAFile)
{
  TempDir dir("pcl_semantic_out");
  std::ofstream(dir / "file") << "x";
  const auto write = [](const std::string& tmp) { return static_cast<bool>(std::ofstream(tmp) << "data"); };
  const std::string message =
      messageOf<IoError>([&] { writeFileAtomically(dir / "file/out.txt", write); });
  EXPECT_NE(message.find("is not a directory"), std::string::npos) << message;
  const std::string missing =
      messageOf<IoError>([&] { writeFileAtomically(dir / "nowhere/out.txt", write); });
  EXPECT_NE(missing.find("does not exist"), std::string::npos) << missing;
  EXPECT_FALSE(fs::exists(dir / "nowhere"));
}
