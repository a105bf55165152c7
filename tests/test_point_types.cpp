#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/io/tum_pose_file.h>

#include <pcl/common/transforms.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/filters/impl/voxel_grid.hpp> // custom point type: PCL convention, compile the template
#include <pcl/io/pcd_io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

using namespace pcl_semantic;
namespace fs = std::filesystem;

namespace
{
pcl::PointCloud<PointXYZSemantic>
sampleCloud()
{
  pcl::PointCloud<PointXYZSemantic> cloud(4, 2);
  for (std::uint32_t i = 0; i < cloud.size(); ++i) {
    cloud[i] = PointXYZSemantic(0.1f * i, -0.2f * i, 0.3f + i, 0);
    setSemanticLabel(cloud[i], static_cast<SemanticLabel>(i % kNumLabels));
  }
  return cloud;
}

fs::path
tempDir(const std::string& name)
{
  const fs::path dir = fs::temp_directory_path() / ("pcl_semantic_test_" + name + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}
} // namespace

TEST(PointTypes, LabelHelperSetsThePaperColours)
{
  PointXYZSemantic p;
  EXPECT_EQ(p.label, 0u);
  setSemanticLabel(p, SemanticLabel::Floor);
  EXPECT_EQ(p.label, 1u);
  EXPECT_EQ(int(p.r), 0); EXPECT_EQ(int(p.g), 0); EXPECT_EQ(int(p.b), 255);
  setSemanticLabel(p, SemanticLabel::Object);
  EXPECT_EQ(int(p.r), 255); EXPECT_EQ(int(p.g), 255); EXPECT_EQ(int(p.b), 0);
  setSemanticLabel(p, SemanticLabel::Ceiling);
  EXPECT_EQ(int(p.r), 255); EXPECT_EQ(int(p.g), 0); EXPECT_EQ(int(p.b), 0);
  setSemanticLabel(p, SemanticLabel::Artefact);
  EXPECT_EQ(int(p.r), 0); EXPECT_EQ(int(p.g), 255); EXPECT_EQ(int(p.b), 0);
  pcl::PointXYZL l;
  setSemanticLabel(l, SemanticLabel::Ceiling); // types without colour get the label only
  EXPECT_EQ(l.label, 3u);
  EXPECT_STREQ(labelName(2), "object");
  EXPECT_STREQ(labelName(9), "invalid");
}

TEST(PointTypes, RoundTripsThroughBinaryAndAsciiPcd)
{
  const auto dir = tempDir("pcd");
  const auto cloud = sampleCloud();
  for (bool binary : {true, false}) {
    const std::string path = (dir / (binary ? "b.pcd" : "a.pcd")).string();
    ASSERT_EQ(pcl::io::savePCDFile(path, cloud, binary), 0);
    pcl::PointCloud<PointXYZSemantic> back;
    ASSERT_EQ(pcl::io::loadPCDFile(path, back), 0);
    ASSERT_EQ(back.width, cloud.width);
    ASSERT_EQ(back.height, cloud.height);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      EXPECT_FLOAT_EQ(back[i].x, cloud[i].x);
      EXPECT_FLOAT_EQ(back[i].z, cloud[i].z);
      EXPECT_EQ(back[i].label, cloud[i].label);
      EXPECT_EQ(back[i].rgba & 0xFFFFFF, cloud[i].rgba & 0xFFFFFF);
    }
  }
  // The file declares the fields pcl_viewer needs for label colours.
  std::ifstream in((dir / "a.pcd").string());
  std::string header((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(header.find("FIELDS x y z rgb label"), std::string::npos);
  fs::remove_all(dir);
}

TEST(PointTypes, WorksWithTemplatedPclAlgorithms)
{
  auto cloud = sampleCloud().makeShared();
  pcl::PointCloud<PointXYZSemantic> moved;
  Eigen::Affine3f t = Eigen::Affine3f::Identity();
  t.translation() << 1, 2, 3;
  pcl::transformPointCloud(*cloud, moved, t);
  EXPECT_FLOAT_EQ(moved[3].x, cloud->at(3).x + 1);
  EXPECT_EQ(moved[3].label, cloud->at(3).label);

  pcl::KdTreeFLANN<PointXYZSemantic> tree;
  tree.setInputCloud(cloud);
  pcl::Indices idx;
  std::vector<float> d;
  ASSERT_EQ(tree.nearestKSearch(cloud->at(5), 1, idx, d), 1);
  EXPECT_EQ(idx[0], 5);

  pcl::VoxelGrid<PointXYZSemantic> grid;
  grid.setInputCloud(cloud);
  grid.setLeafSize(10.f, 10.f, 10.f);
  pcl::PointCloud<PointXYZSemantic> reduced;
  grid.filter(reduced);
  EXPECT_EQ(reduced.size(), 2u); // y = 0 and y < 0 fall into two 10 m cells
}

TEST(SequenceIo, SavesAtomicallyAndReportsBadFiles)
{
  const auto dir = tempDir("seq");
  EXPECT_THROW(loadScan((dir / "missing.pcd").string()), IoError);
  EXPECT_THROW(loadScan(dir.string()), IoError); // a directory
  {
    std::ofstream bad((dir / "corrupt.pcd").string());
    bad << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 10\n"
           "HEIGHT 1\nPOINTS 10\nDATA binary\n\x01\x02";
  }
  EXPECT_THROW(loadScan((dir / "corrupt.pcd").string()), IoError);
  EXPECT_THROW(saveScan((dir / "no_such_dir" / "x.pcd").string(), pcl::PointCloud<pcl::PointXYZ>(2, 2)), IoError);
  EXPECT_FALSE(fs::exists(dir / "no_such_dir" / "x.pcd"));
  fs::remove_all(dir);
}

TEST(TumPoseFile, RoundTripsAndRejectsMalformedLines)
{
  const auto dir = tempDir("tum");
  PoseList poses;
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() << 1.5, -2.25, 0.125;
  p.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  poses.emplace_back(0, Eigen::Isometry3d::Identity());
  poses.emplace_back(7, p);
  const std::string path = (dir / "poses.txt").string();
  writeTumPoses(path, poses);
  const auto back = readTumPoses(path);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].first, 7);
  EXPECT_TRUE(back[1].second.isApprox(p, 1e-7));
  for (const std::string bad : {"1 2 3\n", "0 0 0 0 0 0 0 0\n", "0 nan 0 0 0 0 0 1\n", "0 0 0 0 0 0 0 1\n0 0 0 0 0 0 0 1\n",
                                "0 0 0 0 0 0 0 1 9\n"}) {
    std::ofstream((dir / "bad.txt").string()) << bad;
    EXPECT_THROW(readTumPoses((dir / "bad.txt").string()), InputError) << bad;
  }
  EXPECT_THROW(readTumPoses((dir / "missing.txt").string()), IoError);
  fs::remove_all(dir);
}
