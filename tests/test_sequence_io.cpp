// Sequence directories, TUM pose files and atomic output: the cases a user's file system
// produces.
#include <pcl_semantic/io/detail/atomic_file.h>
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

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

TEST(SequenceDirectory, ASequenceWithoutOdometryIsAcceptedWithNone)
{
  TempDir dir("pcl_semantic_seq");
  writeSequence(dir, {0, 1, 2});
  fs::remove(dir / "odometry.txt");
  const ScanSequence seq = readSequenceDirectory(dir.path.string());
  EXPECT_EQ(seq.indices, (std::vector<int>{0, 1, 2}));
  EXPECT_FALSE(seq.hasOdometry());
  EXPECT_TRUE(seq.odometry.empty()) << "no odometry is not identity odometry";
  EXPECT_TRUE(seq.groundtruth.empty());
  // A pose file there must still be right: a directory of that name is named in the error.
  fs::create_directories(dir / "odometry.txt");
  const std::string message = messageOf<IoError>([&] { readSequenceDirectory(dir.path.string()); });
  EXPECT_NE(message.find("odometry.txt: not a regular file"), std::string::npos) << message;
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

// ---- TUM pose files: scan indices or timestamps ------------------------------------------

namespace
{
std::string
writeText(const TempDir& dir, const std::string& name, const std::string& text)
{
  std::ofstream(dir / name) << text;
  return dir / name;
}
} // namespace

TEST(TumPoseFile, AnIndexFileIsMatchedByIndex)
{
  TempDir dir("pcl_semantic_tum");
  const std::string path = writeText(dir, "index.txt", "# index tx ty tz qx qy qz qw\n"
                                                       "5 5 0 0 0 0 0 1\n0 0 0 0 0 0 0 1\n2 2 0 0 0 0 0 1\n");
  const TumPoseFile file = readTumPoseFile(path);
  EXPECT_FALSE(file.by_order);
  ASSERT_EQ(file.poses.size(), 3u);
  EXPECT_EQ(file.poses[0].first, 5);
  EXPECT_EQ(readTumPoses(path).size(), 3u);
  const auto poses = matchPosesToScans(file, path, {0, 2, 5});
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_DOUBLE_EQ(poses[0].translation().x(), 0.0);
  EXPECT_DOUBLE_EQ(poses[1].translation().x(), 2.0);
  EXPECT_DOUBLE_EQ(poses[2].translation().x(), 5.0);
  const std::string missing = messageOf<InputError>([&] { matchPosesToScans(file, path, {0, 1}); });
  EXPECT_NE(missing.find(path + ": no pose for scan 1"), std::string::npos) << missing;
  // A repeated index is still an error, naming the line.
  const std::string twice = writeText(dir, "twice.txt", "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n");
  const std::string message = messageOf<InputError>([&] { readTumPoseFile(twice); });
  EXPECT_NE(message.find(twice + ":3: scan index 1 appears twice"), std::string::npos) << message;
}

TEST(TumPoseFile, TimestampsAreAcceptedAndMatchedByOrder)
{
  TempDir dir("pcl_semantic_tum");
  // As the TUM RGB-D benchmark writes them: seconds with a fraction, not scan numbers.
  const std::string path = writeText(dir, "stamped.txt", "# timestamp tx ty tz qx qy qz qw\n"
                                                         "1305031102.175304 1 0 0 0 0 0 1\n"
                                                         "1305031102.211214 2 0 0 0 0 0 1\n"
                                                         "1305031102.275326 3 0 0 0 0 0.7071068 0.7071068\n");
  const TumPoseFile file = readTumPoseFile(path);
  EXPECT_TRUE(file.by_order);
  ASSERT_EQ(file.poses.size(), 3u);
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(file.poses[k].first, k) << "ordered files are indexed by line position";
  // Line k belongs to the k-th scan, whatever the scans' numbers.
  const auto poses = matchPosesToScans(file, path, {4, 7, 30});
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_DOUBLE_EQ(poses[0].translation().x(), 1.0);
  EXPECT_DOUBLE_EQ(poses[2].translation().x(), 3.0);
  EXPECT_NEAR(Eigen::AngleAxisd(poses[2].rotation()).angle(), M_PI / 2, 1e-6);
  // Without indices the match is only sound with one pose per scan.
  const std::string count = messageOf<InputError>([&] { matchPosesToScans(file, path, {0, 1}); });
  EXPECT_NE(count.find(path + ": 3 poses without scan indices"), std::string::npos) << count;
  // The index-only reader refuses such a file instead of inventing indices, naming it.
  const std::string refused = messageOf<InputError>([&] { readTumPoses(path); });
  EXPECT_NE(refused.find(path + ": first column is not a scan index"), std::string::npos) << refused;
  EXPECT_NE(byOrderNote(path).find(path), std::string::npos);
}

TEST(TumPoseFile, OneFirstColumnThatIsNoIndexMakesTheFileOrdered)
{
  TempDir dir("pcl_semantic_tum");
  for (const std::string text : {"0 0 0 0 0 0 0 1\n1.5 0 0 0 0 0 0 1\n", "-1 0 0 0 0 0 0 1\n",
                                 "1317384588915777000 0 0 0 0 0 0 1\n", "0.5 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n"}) {
    const std::string path = writeText(dir, "mixed.txt", text);
    const TumPoseFile file = readTumPoseFile(path);
    EXPECT_TRUE(file.by_order) << text;
    EXPECT_EQ(matchPosesToScans(file, path, std::vector<int>(file.poses.size(), 0)).size(), file.poses.size());
  }
  // Malformed lines stay errors in either kind of file.
  for (const std::string text : {"0.5 0 0 0 0 0 0 0\n", "0.5 nan 0 0 0 0 0 1\n", "0.5 0 0 0 0 0 0\n"}) {
    const std::string path = writeText(dir, "bad.txt", text);
    EXPECT_THROW(readTumPoseFile(path), InputError) << text;
  }
}

// ---- output directories written as a whole ------------------------------------------------

namespace
{
bool
isTestOutput(const std::string& name)
{
  return name == "a.txt" || name == "b.txt" || name == "c.txt";
}

void
writeFiles(const std::string& dir, const std::map<std::string, std::string>& files)
{
  fs::create_directories(dir);
  for (const auto& [name, text] : files)
    std::ofstream(fs::path(dir) / name) << text;
}

/// Every entry of `dir` with its content.
std::map<std::string, std::string>
contentsOf(const std::string& dir)
{
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::directory_iterator(dir))
    files[entry.path().filename().string()] = test_support::slurp(entry.path().string());
  return files;
}

/// The names in `dir`: the test directory holds nothing but what the test put there.
std::vector<std::string>
namesIn(const std::string& dir)
{
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}
} // namespace

TEST(AtomicOutput, ADirectoryAppearsWhole)
{
  TempDir dir("pcl_semantic_out");
  const std::string target = dir / "deep/er/out";
  writeDirectoryAtomically(target, isTestOutput, [&](const std::string& tmp) {
    EXPECT_FALSE(fs::exists(target)) << "nothing at the target before the commit";
    EXPECT_EQ(fs::path(tmp).parent_path(), fs::path(dir / "deep/er")) << "beside the target";
    writeFiles(tmp, {{"a.txt", "new a"}, {"b.txt", "new b"}});
  });
  EXPECT_EQ(contentsOf(target), (std::map<std::string, std::string>{{"a.txt", "new a"}, {"b.txt", "new b"}}));
  EXPECT_EQ(namesIn(dir / "deep/er"), (std::vector<std::string>{"out"})) << "no temporary left";
}

TEST(AtomicOutput, AnOlderSetIsReplacedCompletely)
{
  TempDir dir("pcl_semantic_out");
  const std::string target = dir / "out";
  // Including what a killed writeFileAtomically leaves (".c.txt.tmp123"): also ours to replace.
  writeFiles(target, {{"a.txt", "old a"}, {"b.txt", "old b"}, {"c.txt", "old c"}, {".c.txt.tmp123", "half"}});
  writeDirectoryAtomically(target + "/", isTestOutput, [&](const std::string& tmp) {
    EXPECT_EQ(contentsOf(target).size(), 4u) << "the old set stays until the new one is complete";
    writeFiles(tmp, {{"a.txt", "new a"}});
  });
  EXPECT_EQ(contentsOf(target), (std::map<std::string, std::string>{{"a.txt", "new a"}})) << "no stale file";
  EXPECT_EQ(namesIn(dir.path.string()), (std::vector<std::string>{"out"}));
}

TEST(AtomicOutput, AFailedFillLeavesTheOlderSetAndNoTemporary)
{
  TempDir dir("pcl_semantic_out");
  const std::string target = dir / "out";
  const std::map<std::string, std::string> old = {{"a.txt", "old a"}, {"b.txt", "old b"}};
  writeFiles(target, old);
  const std::string message = messageOf<IoError>([&] {
    writeDirectoryAtomically(target, isTestOutput, [&](const std::string& tmp) {
      writeFiles(tmp, {{"a.txt", "new a"}});
      throw IoError(tmp + "/b.txt: could not be written: disk full");
    });
  });
  EXPECT_EQ(message, target + "/b.txt: could not be written: disk full") << "names the output, not the temporary";
  EXPECT_EQ(contentsOf(target), old);
  EXPECT_EQ(namesIn(dir.path.string()), (std::vector<std::string>{"out"}));
  {
    AtomicDirectory interrupted(target, isTestOutput); // destroyed without commit()
    writeFiles(interrupted.path(), {{"a.txt", "new a"}});
  }
  EXPECT_EQ(contentsOf(target), old);
  EXPECT_EQ(namesIn(dir.path.string()), (std::vector<std::string>{"out"}));
  // Parents made for a run that then fails are removed again.
  EXPECT_THROW(writeDirectoryAtomically(dir / "new/parent/out", isTestOutput,
                                        [](const std::string&) { throw InputError("bad scan"); }),
               InputError);
  EXPECT_FALSE(fs::exists(dir / "new"));
}

TEST(AtomicOutput, ADirectoryHoldingOtherFilesIsNeverReplaced)
{
  TempDir dir("pcl_semantic_out");
  const std::string target = dir / "out";
  writeFiles(target, {{"a.txt", "old a"}, {"thesis.tex", "months of work"}});
  bool filled = false;
  const std::string message = messageOf<IoError>([&] {
    writeDirectoryAtomically(target, isTestOutput, [&](const std::string&) { filled = true; });
  });
  EXPECT_NE(message.find(target + ": holds 'thesis.tex'"), std::string::npos) << message;
  EXPECT_FALSE(filled) << "refused before any work";
  EXPECT_EQ(contentsOf(target).size(), 2u);
  std::ofstream(dir / "file") << "x";
  const std::string file = messageOf<IoError>([&] { AtomicDirectory(dir / "file", isTestOutput); });
  EXPECT_NE(file.find("exists and is not a directory"), std::string::npos) << file;
  const std::string under = messageOf<IoError>([&] { AtomicDirectory(dir / "file/out", isTestOutput); });
  EXPECT_NE(under.find(dir / "file/out"), std::string::npos) << under;
}

TEST(AtomicOutput, ALinkToTheOutputDirectoryStaysALink)
{
  TempDir dir("pcl_semantic_out");
  writeFiles(dir / "real", {{"a.txt", "old a"}, {"b.txt", "old b"}});
  fs::create_directory_symlink(dir / "real", dir / "link");
  writeDirectoryAtomically(dir / "link", isTestOutput,
                           [&](const std::string& tmp) { writeFiles(tmp, {{"b.txt", "new b"}}); });
  EXPECT_TRUE(fs::is_symlink(dir / "link"));
  EXPECT_EQ(contentsOf(dir / "link"), (std::map<std::string, std::string>{{"b.txt", "new b"}}));
}

TEST(SequenceDirectory, OdometryWithTimestampsIsMatchedByOrderAndSaysSo)
{
  TempDir dir("pcl_semantic_seq");
  writeSequence(dir, {0, 1, 2});
  // Real timestamps in the first column: pose line k belongs to the k-th scan.
  std::ofstream(dir / "odometry.txt") << "1700000000.10 0 0 0 0 0 0 1\n"
                                         "1700000000.20 1 0 0 0 0 0 1\n"
                                         "1700000000.30 2 0 0 0 0 0 1\n";
  const ScanSequence seq = readSequenceDirectory(dir.path.string());
  EXPECT_TRUE(seq.poses_by_order);
  ASSERT_EQ(seq.odometry.size(), 3u);
  EXPECT_DOUBLE_EQ(seq.odometry[2].translation().x(), 2.0);
  // One pose too few cannot be matched by order.
  std::ofstream(dir / "odometry.txt") << "1700000000.10 0 0 0 0 0 0 1\n1700000000.20 1 0 0 0 0 0 1\n";
  EXPECT_THROW(readSequenceDirectory(dir.path.string()), InputError);
  // An index file is not "by order".
  writeSequence(dir, {0, 1, 2});
  EXPECT_FALSE(readSequenceDirectory(dir.path.string()).poses_by_order);
}
