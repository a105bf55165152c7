// Inputs found by the fuzz targets in fuzz/ (and by the bad-input app tests) that once crashed
// a reader, kept as regression tests. Each reader must answer bad input with InputError or
// IoError; each case runs in a child process (a death test), so a crash fails only its own test.
// The same files are in fuzz/corpus/, so the fuzzers re-check them first on every run.
#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/pcd_header_check.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/io/uos_reader.h>

#include <pcl/io/pcd_io.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace fs = std::filesystem;
using namespace pcl_semantic;

namespace
{
struct TempDir
{
  fs::path path;
  TempDir()
  {
    std::string pattern = (fs::temp_directory_path() / "fuzz_regressions_XXXXXX").string();
    path = mkdtemp(pattern.data());
  }
  ~TempDir() { fs::remove_all(path); }
  std::string
  write(const std::string& name, const std::string& text) const
  {
    const std::string file = (path / name).string();
    std::ofstream(file, std::ios::binary) << text;
    return file;
  }
};

/// Exit codes of the child: 0 = the documented error, 1 = no error at all, 2 = another exception.
[[noreturn]] void
exitWithOutcome(const std::function<void()>& read)
{
  try {
    read();
  }
  catch (const InputError& e) {
    std::exit(0);
  }
  catch (const IoError& e) {
    std::exit(0);
  }
  catch (const std::exception& e) {
    std::fprintf(stderr, "undocumented exception: %s\n", e.what());
    std::exit(2);
  }
  std::fprintf(stderr, "no error for a bad input\n");
  std::exit(1);
}

#define EXPECT_DOCUMENTED_ERROR(read) \
  EXPECT_EXIT(exitWithOutcome([&] { read; }), ::testing::ExitedWithCode(0), "")

/// 7 points whose fan angles differ by ~4e-8 deg, one at 90 deg, then a second line: the
/// reader took the step from the data and asked for a 2 x 2147434496 grid (68 GB) for them.
const char* const kHugeGrid3d =
    "3000 0 2.195449e-06\n3000 0 4.390898e-06\n3000 0 6.586347e-06\n3000 0 8.781796e-06\n"
    "3000 0 1.097725e-05\n0 0 3000\n3000 0 2.195449e-06\n";
/// The same with a grid of 2 x 2152483648 cells: width * height wraps around in
/// pcl::PointCloud(uint32 width, uint32 height), so the cloud got 10 million points and the
/// reader wrote far beyond them (heap buffer overflow, SEGV).
const char* const kWrappedGrid3d =
    "3000 0 2.189280e-06\n3000 0 4.378560e-06\n3000 0 6.567839e-06\n3000 0 8.757119e-06\n"
    "3000 0 1.094640e-05\n0 0 3000\n3000 0 2.189280e-06\n";
} // namespace

/// Exit codes of the child: 0 = read as an unorganized cloud of all `points` (no grid of the
/// corrupt step's size allocated: that would have thrown bad_alloc or overrun the cloud), 1 = a
/// cloud of another shape, 2 = any exception.
[[noreturn]] void
exitUnorganizedWith(const std::string& path, std::size_t points)
{
  try {
    const UosScan scan = readUosScan(path);
    const bool ok = !scan.organized && scan.cloud->height == 1 && scan.cloud->size() == points &&
                    scan.layout_note.find("no scan grid fits") != std::string::npos;
    if (!ok)
      std::fprintf(stderr, "unexpected cloud %u x %u, note '%s'\n", scan.cloud->width, scan.cloud->height,
                   scan.layout_note.c_str());
    std::exit(ok ? 0 : 1);
  }
  catch (const std::exception& e) {
    std::fprintf(stderr, "exception: %s\n", e.what());
    std::exit(2);
  }
}

// Since issue 23 a scan whose layout cannot be recovered is read unorganized (uos_reader.h), so
// these corrupt fan steps give their 7 points as they are, still without the giant grid.
TEST(FuzzRegressions, UosScanWithTinyFanStepIsReadUnorganizedNotAllocated)
{
  TempDir dir;
  const std::string path = dir.write("huge_grid.3d", kHugeGrid3d);
  EXPECT_EXIT(exitUnorganizedWith(path, 7), ::testing::ExitedWithCode(0), "");
}

TEST(FuzzRegressions, UosScanWhoseGridOverflows32BitsIsReadUnorganized)
{
  TempDir dir;
  const std::string path = dir.write("wrapped_grid.3d", kWrappedGrid3d);
  EXPECT_EXIT(exitUnorganizedWith(path, 7), ::testing::ExitedWithCode(0), "");
}

TEST(FuzzRegressions, PcdWithoutHeaderIsAnIoError)
{
  // pcl::PCDReader::read dereferences past its buffer for a file without a PCD header (SEGV in
  // libpcl_io 1.13); loadScan must not hand such a file to it.
  TempDir dir;
  const std::string path = dir.write("no_header.pcd", "this is not a point cloud\n1 2 3\n");
  EXPECT_DOCUMENTED_ERROR(loadScan(path));
  EXPECT_DOCUMENTED_ERROR(loadLabelledScan(path));
}

TEST(FuzzRegressions, ZeroBytePcdIsAnIoError)
{
  // The first input fuzz_load_scan tried (an interrupted copy leaves the same): SEGV in
  // pcl::PCDReader::read like the file without a header.
  TempDir dir;
  const std::string path = dir.write("zero_bytes.pcd", "");
  EXPECT_DOCUMENTED_ERROR(loadScan(path));
  EXPECT_DOCUMENTED_ERROR(loadLabelledScan(path));
}

TEST(FuzzRegressions, PcdWithGarbledFieldsIsRefusedBeforePclAllocates)
{
  // fuzz_load_scan: a garbled FIELDS line and no valid WIDTH / POINTS made PCL 1.13's
  // PCDReader::readHeader ask for a 1.2 TB buffer (ASan: allocation-size-too-big).
  const std::string path =
      std::string(PCL_SEMANTIC_FUZZ_CORPUS_DIR) + "/load_scan/garbled_fields_huge_allocation.pcd";
  ASSERT_TRUE(fs::exists(path));
  EXPECT_DOCUMENTED_ERROR(loadScan(path));
  EXPECT_DOCUMENTED_ERROR(loadLabelledScan(path));
}

namespace
{
/// checkPcdHeader's reason for refusing `path` ("" when it accepts the file).
std::string
headerProblem(const std::string& path)
{
  try {
    checkPcdHeader(path);
  }
  catch (const IoError& e) {
    return e.what();
  }
  return "";
}

const std::string kXyz = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
} // namespace

TEST(FuzzRegressions, PcdHeadersThatWouldMisleadPclAreRefusedWithTheReason)
{
  TempDir dir;
  std::string compressed_block(8, '\0'); // compressed 4 bytes, unpacks to 12: POINTS 100 need 1200
  compressed_block[0] = 4;
  compressed_block[4] = 12;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {kXyz + "WIDTH 300000000\nHEIGHT 1\nPOINTS 300000000\nDATA binary\n1234", "cannot fit in a file"},
      {kXyz + "WIDTH 1000\nHEIGHT 1\nPOINTS 1000\nDATA ascii\n1 2 3\n", "need more data than the file holds"},
      {kXyz + "WIDTH 100\nHEIGHT 1\nPOINTS 100\nDATA binary\n" + std::string(1199, 'a'), "need 1200 data bytes"},
      {kXyz + "WIDTH 100\nHEIGHT 1\nPOINTS 100\nDATA binary_compressed\n" + compressed_block + "abcd",
       "unpacks to 12 bytes, POINTS need 1200"},
      {kXyz + "WIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n1 2 3\n", "is not POINTS = 3"},
      {"FIELDS x y z\nSIZE 4 3 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n", "SIZE of field 2"},
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 99999999\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n", "COUNT of field 3"},
      // PCL reads keys by prefix: "POINTSX" would size its buffer a second time.
      {kXyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nPOINTSX 300000000\nDATA ascii\n1 2 3\n", "garbled header key 'POINTSX'"},
      // PCL parses the first line after DATA as a header line too.
      {kXyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\nPOINTS 30000000\n" + std::string(12, 'a'), "after DATA"},
      // PCL sizes its buffer with the point size known at the POINTS line.
      {"FIELDS x y z\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nSIZE 8 8 8\nTYPE F F F\nDATA ascii\n1 2 3\n", "SIZE after POINTS"},
      {kXyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nPOINTS 1\nDATA ascii\n1 2 3\n", "repeated POINTS"},
      {kXyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\n1 2 3\n", "unknown header line '1' before DATA"},
      {kXyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA text\n1 2 3\n", "DATA must be"},
      // Without TYPE PCL reads every field as a 4-byte float: SIZE 8 1 1 overran its buffer.
      {"FIELDS x y z\nSIZE 8 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n", "no TYPE line"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string path = dir.write("case" + std::to_string(i) + ".pcd", cases[i].first);
    const std::string problem = headerProblem(path);
    EXPECT_NE(problem.find("not a readable .pcd file ("), std::string::npos) << "case " << i << ": " << problem;
    EXPECT_NE(problem.find(cases[i].second), std::string::npos) << "case " << i << ": " << problem;
    EXPECT_DOCUMENTED_ERROR(loadScan(path)) << "case " << i;
  }
}

TEST(FuzzRegressions, TheHeaderCheckAcceptsWhatPclReads)
{
  // Every encoding PCL writes and the older or looser headers PCL's reader takes: no COUNT,
  // no HEIGHT, neither WIDTH nor HEIGHT, COLUMNS, lower-case types, indented comments, CRLF
  // line ends.
  TempDir dir;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (int i = 0; i < 100; ++i)
    cloud.push_back(pcl::PointXYZ(float(i), 0.5f * i, 1.f));
  const std::string ascii = (dir.path / "a.pcd").string(), binary = (dir.path / "b.pcd").string(),
                    compressed = (dir.path / "c.pcd").string();
  pcl::io::savePCDFileASCII(ascii, cloud);
  pcl::io::savePCDFileBinary(binary, cloud);
  pcl::io::savePCDFileBinaryCompressed(compressed, cloud);
  for (const auto& path : {ascii, binary, compressed}) {
    EXPECT_EQ(headerProblem(path), "") << path;
    EXPECT_EQ(loadScan(path)->size(), 100u) << path;
  }

  const std::vector<std::string> loose = {
      "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n",
      "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n",
      "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n",
      "COLUMNS x y z\nSIZE 4 4 4\nTYPE f f f\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n",
      "  # a comment\n  # another\nVERSION .7\n" + kXyz + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n",
      "VERSION 0.7\r\nFIELDS x y z\r\nSIZE 4 4 4\r\nTYPE F F F\r\nCOUNT 1 1 1\r\nWIDTH 2\r\nHEIGHT 1\r\n"
      "VIEWPOINT 0 0 0 1 0 0 0\r\nPOINTS 2\r\nDATA ascii\r\n1 2 3\r\n4 5 6\r\n"};
  for (std::size_t i = 0; i < loose.size(); ++i) {
    const std::string path = dir.write("loose" + std::to_string(i) + ".pcd", loose[i]);
    EXPECT_EQ(headerProblem(path), "") << "loose header " << i;
    EXPECT_EQ(loadScan(path)->size(), 2u) << "loose header " << i;
  }
}

TEST(FuzzRegressions, TheHeaderCheckAcceptsTheRealRoomScan)
{
  // A real binary_compressed scan, written by another tool than ours.
  const std::string room = std::string(PCL_SEMANTIC_DATA_DIR) + "/pcl_room_scans/room_scan1.pcd";
  REQUIRE_SAMPLE_DATA(room);
  EXPECT_EQ(headerProblem(room), "");
  EXPECT_EQ(loadScan(room)->size(), 112586u);
}

TEST(FuzzRegressions, PoseFilesThatAreDirectoriesAreErrors)
{
  TempDir dir;
  const std::string path = (dir.path / "poses.txt").string();
  fs::create_directories(path);
  EXPECT_DOCUMENTED_ERROR(readTumPoses(path));
  EXPECT_DOCUMENTED_ERROR(readUosPose(path));
}

TEST(FuzzRegressions, PcdWithOneByteXyzFieldsIsRefusedNotOverread)
{
  // fuzz_load_scan (CI, fresh clone at 8953793): FIELDS x y z with SIZE 8 1 1 and no TYPE.
  // pcl::fromPCLPointCloud2<PointXYZ> copied 4 bytes from each 1-byte field, past the end of
  // the data (heap-buffer-overflow under ASan; without ASan it reads garbage silently).
  const std::string path =
      std::string(PCL_SEMANTIC_FUZZ_CORPUS_DIR) + "/load_scan/one_byte_fields_heap_overflow.pcd";
  ASSERT_TRUE(fs::exists(path));
  EXPECT_DOCUMENTED_ERROR(loadScan(path));
  EXPECT_DOCUMENTED_ERROR(loadLabelledScan(path));
}

namespace
{
/// The error loadScan gives for `path`, "" if it loads.
std::string
loadProblem(const std::string& path)
{
  try {
    loadScan(path);
  }
  catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
} // namespace

TEST(FuzzRegressions, PcdCoordinatesOfEveryNumericTypeAreReadNotZeroed)
{
  // x/y/z as doubles loaded as zeros before (and were then labelled "artefact", exit 0).
  TempDir dir;
  const std::vector<std::string> types = {"SIZE 8 8 8\nTYPE F F F", "SIZE 2 2 2\nTYPE I I I",
                                          "SIZE 1 1 1\nTYPE U U U", "SIZE 4 4 4\nTYPE I I I",
                                          "SIZE 8 8 8\nTYPE I I I", "SIZE 4 8 2\nTYPE F F U"};
  for (std::size_t i = 0; i < types.size(); ++i) {
    const std::string path = dir.write("t" + std::to_string(i) + ".pcd",
        "FIELDS x y z\n" + types[i] + "\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n");
    const auto cloud = loadScan(path);
    ASSERT_EQ(cloud->size(), 2u) << types[i];
    EXPECT_EQ((*cloud)[1].x, 4.f) << types[i];
    EXPECT_EQ((*cloud)[1].y, 5.f) << types[i];
    EXPECT_EQ((*cloud)[1].z, 6.f) << types[i];
  }
  // binary doubles with extra fields around them
  pcl::PointCloud<pcl::PointXYZ> ref;
  ref.push_back(pcl::PointXYZ(1.5f, -2.25f, 3.f));
  std::string binary = "FIELDS intensity x y z\nSIZE 4 8 8 8\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                       "VIEWPOINT 1 2 3 1 0 0 0\nPOINTS 1\nDATA binary\n";
  const float intensity = 7.f;
  const double xyz[3] = {1.5, -2.25, 3.0};
  binary.append(reinterpret_cast<const char*>(&intensity), 4);
  binary.append(reinterpret_cast<const char*>(xyz), 24);
  const auto cloud = loadScan(dir.write("binary.pcd", binary));
  ASSERT_EQ(cloud->size(), 1u);
  EXPECT_EQ((*cloud)[0].x, 1.5f);
  EXPECT_EQ((*cloud)[0].y, -2.25f);
  EXPECT_EQ((*cloud)[0].z, 3.f);
  EXPECT_EQ(cloud->sensor_origin_.head<3>(), Eigen::Vector3f(1, 2, 3)); // VIEWPOINT kept
}

TEST(FuzzRegressions, PcdWithoutCoordinatesOrLabelsIsRefusedByName)
{
  TempDir dir;
  const std::string no_z = dir.write("no_z.pcd",
      "FIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n");
  EXPECT_NE(loadProblem(no_z).find("no_z.pcd: has no 'z' field"), std::string::npos) << loadProblem(no_z);
  const std::string xyz = dir.write("xyz.pcd", kXyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  try {
    loadLabelledScan(xyz);
    ADD_FAILURE() << "a cloud without labels loaded as labelled";
  }
  catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("has no 'label' field"), std::string::npos) << e.what();
  }
  const std::string bad_label = dir.write("bad_label.pcd", "FIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F F\n"
      "COUNT 1 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 -1\n");
  EXPECT_THROW(loadLabelledScan(bad_label), InputError);
}
