// Registration from the identity (no guess) on the shared real pairs, with the defaults a user
// gets: DistanceSchedule::withoutGuess() in the library, pcl_semantic_register without --guess.
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/io/kitti_reader.h>
#include <pcl_semantic/io/sequence_io.h>
#include <pcl_semantic/mapping/trajectory_error.h>
#include <pcl_semantic/registration/paper_preset.h>
#include <pcl_semantic/registration/semantic_icp.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <fstream>
#include <sstream>

using namespace pcl_semantic;
using Cloud = pcl::PointCloud<PointXYZSemantic>;

namespace
{
const std::string kKitti = std::string(PCL_SEMANTIC_DATA_DIR) + "/kitti00_frames_94_95";
const std::string kEth = std::string(PCL_SEMANTIC_DATA_DIR) + "/eth_apartment";

/// Tr (Velodyne -> cam0) from KITTI's calib.txt, the line "Tr: 12 numbers".
Eigen::Isometry3d
readTr(const std::string& path)
{
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("Tr:", 0) != 0)
      continue;
    std::istringstream numbers(line.substr(3));
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (int i = 0; i < 12; ++i)
      numbers >> m(i / 4, i % 4);
    Eigen::Isometry3d tr(m);
    tr.linear() = Eigen::Quaterniond(tr.rotation()).normalized().toRotationMatrix();
    return tr;
  }
  ADD_FAILURE() << path << ": no Tr line";
  return Eigen::Isometry3d::Identity();
}

/// Ground truth frame 95 -> frame 94 in the Velodyne frame: T_velo = Tr⁻¹ · T_cam · Tr.
Eigen::Matrix4d
kittiTruth()
{
  const PoseList camera = readKittiPoses(kKitti + "/poses.txt"); // lines 0, 1 = frames 94, 95
  const Eigen::Isometry3d tr = readTr(kKitti + "/calib.txt");
  const Eigen::Isometry3d velo94 = tr.inverse() * camera.at(0).second * tr;
  const Eigen::Isometry3d velo95 = tr.inverse() * camera.at(1).second * tr;
  return (velo94.inverse() * velo95).matrix();
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
organizedSweep(const std::string& bin)
{
  return organizeVelodyne(*readKittiBin(bin), VelodyneOrganizerOptions(), bin).cloud;
}

Cloud::Ptr
classify(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& scan)
{
  GradientClassifier<pcl::PointXYZ, PointXYZSemantic> classifier;
  classifier.setInputCloud(scan);
  Cloud::Ptr labelled(new Cloud);
  classifier.filter(*labelled);
  return labelled;
}

void
errors(const Eigen::Matrix4d& t, const Eigen::Matrix4d& reference, double& dt, double& dr_deg)
{
  dt = (t.topRightCorner<3, 1>() - reference.topRightCorner<3, 1>()).norm();
  dr_deg = rotationAngleDeg(reference.topLeftCorner<3, 3>().transpose() * t.topLeftCorner<3, 3>());
}

/// The 4x4 transform pcl_semantic_register prints after "transform (source -> target):".
Eigen::Matrix4d
printedTransform(const std::string& out)
{
  std::istringstream in(out.substr(out.find("transform (source -> target):") + 29));
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i)
    in >> m(i / 4, i % 4);
  return m;
}

/// libpointmatcher's ICP result for cloud_1 -> cloud_0 (SOURCE.txt), not ground truth.
Eigen::Matrix4d
ethReference()
{
  Eigen::Matrix4d m;
  m << 0.993552, -0.113149, 0.00713103, 0.60831, 0.113181, 0.993565, -0.00425984, -0.00387758, -0.00660312,
      0.00503951, 0.999965, 0.0107267, 0, 0, 0, 1;
  Eigen::Isometry3d pose(m);
  pose.linear() = Eigen::Quaterniond(pose.rotation()).normalized().toRotationMatrix();
  return pose.matrix();
}
} // namespace

TEST(RegistrationWithoutGuess, TheKittiPairFromTheIdentityLandsOnGroundTruth)
{
  REQUIRE_SAMPLE_DATA(kKitti + "/velodyne/000095.bin");
  const auto source = classify(organizedSweep(kKitti + "/velodyne/000095.bin"));
  const auto target = classify(organizedSweep(kKitti + "/velodyne/000094.bin"));
  SemanticIterativeClosestPoint<PointXYZSemantic> icp;
  icp.setMaxDistanceSchedule(DistanceSchedule::withoutGuess(icp.getErrorMetric()).steps());
  icp.setInputSource(source);
  icp.setInputTarget(target);
  Cloud aligned;
  icp.align(aligned); // from the identity: the car moved 0.47 m
  double dt, dr;
  errors(icp.getFinalTransformation().cast<double>(), kittiTruth(), dt, dr);
  RecordProperty("translation_error_cm", std::to_string(dt * 100));
  RecordProperty("rotation_error_deg", std::to_string(dr));
  EXPECT_TRUE(icp.hasConverged()) << icp.getResult().stop_reason;
  EXPECT_LT(dt, 0.015);
  EXPECT_LT(dr, 0.1);

  // The paper's schedule from the same identity does not reach it: the prior is what matters.
  SemanticIterativeClosestPoint<PointXYZSemantic> paper;
  setPaperPreset(paper);
  paper.setInputSource(source);
  paper.setInputTarget(target);
  paper.align(aligned);
  errors(paper.getFinalTransformation().cast<double>(), kittiTruth(), dt, dr);
  EXPECT_GT(dt, 0.1);

  // Capped early: not converged, and it says where and why.
  icp.setMaximumIterations(3);
  icp.align(aligned);
  EXPECT_FALSE(icp.hasConverged());
  EXPECT_EQ(icp.getResult().stop, StopReason::IterationCap);
  EXPECT_EQ(icp.getResult().stop_reason.rfind("iteration cap (3 iterations) before the last d_max: at step 1 of 3 "
                                              "(d_max 1 m), the final 0.25 m was never used", 0), 0u)
      << icp.getResult().stop_reason;
}

TEST(RegistrationWithoutGuess, TheRegisterToolDefaultsConvergeOnKittiAndSayWhyWhenCapped)
{
  REQUIRE_SAMPLE_DATA(kKitti + "/velodyne/000094.bin");
  test_support::TempDir dir("pcl_semantic_kitti_register");
  saveScan(dir / "94.pcd", *organizedSweep(kKitti + "/velodyne/000094.bin"));
  saveScan(dir / "95.pcd", *organizedSweep(kKitti + "/velodyne/000095.bin"));
  auto run = test_support::runTool("register", {dir / "95.pcd", dir / "94.pcd", "--out", dir / "aligned.pcd"});
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("converged: yes (converged)"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("d_max schedule (no --guess): 0:1,5:0.5,10:0.25"), std::string::npos) << run.out;
  double dt, dr;
  errors(printedTransform(run.out), kittiTruth(), dt, dr);
  EXPECT_LT(dt, 0.015) << run.out;
  EXPECT_LT(dr, 0.1) << run.out;
  EXPECT_NE(run.out.find("metric: point-to-plane"), std::string::npos) << run.out;

  // The paper's metric from the identity: its own no-guess schedule, down to 0.05 m.
  run = test_support::runTool("register", {dir / "95.pcd", dir / "94.pcd", "--out", dir / "aligned.pcd", "--metric",
                                           "point-to-point"});
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("d_max schedule (no --guess): 0:1,5:0.5,10:0.25,15:0.125,20:0.05"), std::string::npos) << run.out;
  errors(printedTransform(run.out), kittiTruth(), dt, dr);
  EXPECT_LT(dt, 0.015) << run.out;
  run = test_support::runTool("register", {dir / "95.pcd", dir / "94.pcd", "--metric", "plane"});
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_NE(run.err.find("--metric"), std::string::npos) << run.err;
  run = test_support::runTool("register", {dir / "95.pcd", dir / "94.pcd", "--paper", "--metric", "point-to-plane"});
  EXPECT_EQ(run.exit_code, 2) << run.err;

  std::ofstream(dir / "cap.conf") << "max_iterations = 3\n";
  run = test_support::runTool(
      "register", {dir / "95.pcd", dir / "94.pcd", "--out", dir / "aligned.pcd", "--config", dir / "cap.conf"});
  EXPECT_EQ(run.exit_code, 3) << "not converged";
  EXPECT_NE(run.out.find("converged: no (iteration cap (3 iterations) before the last d_max: at step 1 of 3"),
            std::string::npos) << run.out;
}

TEST(RegistrationWithoutGuess, TheEthPairFromTheIdentityMeetsTheReference)
{
  REQUIRE_SAMPLE_DATA(kEth + "/cloud_1.pcd");
  const auto source = classify(loadScan(kEth + "/cloud_1.pcd")); // unorganized, sub-sampled
  const auto target = classify(loadScan(kEth + "/cloud_0.pcd"));
  SemanticIterativeClosestPoint<PointXYZSemantic> icp;
  icp.setMaxDistanceSchedule(DistanceSchedule::withoutGuess(icp.getErrorMetric()).steps());
  icp.setInputSource(source);
  icp.setInputTarget(target);
  Cloud aligned;
  icp.align(aligned); // the second view was taken 0.6 m and 6.5° from the first
  double dt, dr;
  errors(icp.getFinalTransformation().cast<double>(), ethReference(), dt, dr);
  RecordProperty("translation_difference_cm", std::to_string(dt * 100));
  RecordProperty("rotation_difference_deg", std::to_string(dr));
  EXPECT_LT(dt, 0.03) << icp.getResult().stop_reason;
  EXPECT_LT(dr, 1.0);
}
