#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/simulation/scan_simulator.h>
#include <pcl_semantic/registration/semantic_correspondence_estimation.h>
#include <pcl_semantic/mapping/trajectory_error.h>

#include <pcl/common/transforms.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/impl/icp.hpp> // pcl::IterativeClosestPoint for our point type
#include <gtest/gtest.h>

using namespace pcl_semantic;
using Cloud = pcl::PointCloud<PointXYZSemantic>;
using Estimation = SemanticCorrespondenceEstimation<PointXYZSemantic>;

namespace
{
Cloud::Ptr
labelled(const pcl::PointCloud<pcl::PointXYZ>::Ptr& scan)
{
  GradientClassifier<pcl::PointXYZ, PointXYZSemantic> c;
  c.setInputCloud(scan);
  Cloud::Ptr out(new Cloud);
  c.filter(*out);
  return out;
}
} // namespace

TEST(SemanticCorrespondenceEstimation, PairsOnlyEqualLabelsWithinTheDistance)
{
  ScanSimulator sim(Scene::byName("arena"), ScannerModel());
  const auto path = sim.groundTruthPath(2, 3);
  const auto target = labelled(sim.simulate(path[0], 1).cloud);
  Cloud::Ptr source(new Cloud);
  pcl::transformPointCloud(*labelled(sim.simulate(path[1], 2).cloud), *source,
                           (path[0].inverse() * path[1]).matrix().cast<float>());
  Estimation ce;
  ce.setInputSource(source);
  ce.setInputTarget(target);
  pcl::Correspondences pairs;
  ce.determineCorrespondences(pairs, 0.1);
  ASSERT_GT(pairs.size(), 10000u);
  for (const auto& c : pairs) {
    ASSERT_EQ((*source)[c.index_query].label, (*target)[c.index_match].label);
    ASSERT_NE((*source)[c.index_query].label, 4u);
    ASSERT_LE(c.distance, 0.1f * 0.1f);
  }
  pcl::Correspondences mutual;
  ce.determineReciprocalCorrespondences(mutual, 0.1);
  EXPECT_GT(mutual.size(), 0u);
  EXPECT_LT(mutual.size(), pairs.size());
}

TEST(SemanticCorrespondenceEstimation, DropsIntoPclsIterativeClosestPoint)
{
  ScanSimulator sim(Scene::byName("arena"), ScannerModel());
  const auto path = sim.groundTruthPath(2, 5);
  const auto target = labelled(sim.simulate(path[0], 1).cloud);
  const auto source = labelled(sim.simulate(path[1], 2).cloud);
  const Eigen::Isometry3d truth = path[0].inverse() * path[1];
  Eigen::Isometry3d error = Eigen::Isometry3d::Identity();
  error.translation() << 0.05, -0.04, 0.0;
  error.linear() = Eigen::AngleAxisd(1.5 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  double dt[2], dr[2];
  for (int with_labels = 0; with_labels < 2; ++with_labels) {
    Estimation::Ptr estimation(new Estimation());
    if (with_labels)
      estimation->setLabelSource(source); // PCL's ICP drops the labels of its moved copy
    pcl::IterativeClosestPoint<PointXYZSemantic, PointXYZSemantic> icp;
    icp.setCorrespondenceEstimation(estimation);
    icp.setMaxCorrespondenceDistance(0.15);
    icp.setMaximumIterations(100);
    icp.setTransformationEpsilon(1e-10);
    icp.setInputSource(source);
    icp.setInputTarget(target);
    Cloud aligned;
    icp.align(aligned, (truth * error).matrix().cast<float>());
    const Eigen::Isometry3d diff = truth.inverse() * Eigen::Isometry3d(icp.getFinalTransformation().cast<double>());
    dt[with_labels] = diff.translation().norm();
    dr[with_labels] = rotationAngleDeg(diff.rotation());
  }
  EXPECT_LT(dt[1], 0.03);
  EXPECT_LT(dr[1], 0.3);
  EXPECT_GT(dt[0], dt[1]); // without the label source every label reads 0 inside PCL's loop
}

TEST(SemanticCorrespondenceEstimation, ReciprocalPairsFollowASourceMovedInPlace)
{
  ScanSimulator sim(Scene::byName("arena"), ScannerModel());
  const auto path = sim.groundTruthPath(2, 3);
  const auto target = labelled(sim.simulate(path[0], 1).cloud);
  Cloud::Ptr source(new Cloud);
  pcl::transformPointCloud(*labelled(sim.simulate(path[1], 2).cloud), *source,
                           (path[0].inverse() * path[1]).matrix().cast<float>());
  Estimation ce;
  ce.setInputSource(source);
  ce.setInputTarget(target);
  pcl::Correspondences first;
  ce.determineReciprocalCorrespondences(first, 0.1);
  ASSERT_GT(first.size(), 1000u);

  // As pcl::IterativeClosestPoint does: move the same cloud in place, set it again.
  Eigen::Affine3f shift(Eigen::AngleAxisf(0.02f, Eigen::Vector3f::UnitZ()));
  shift.translation() << 0.04f, -0.03f, 0.f;
  pcl::transformPointCloud(*source, *source, shift);
  ce.setInputSource(source);
  pcl::Correspondences moved;
  ce.determineReciprocalCorrespondences(moved, 0.1);

  Estimation fresh;
  fresh.setInputSource(source);
  fresh.setInputTarget(target);
  pcl::Correspondences expected;
  fresh.determineReciprocalCorrespondences(expected, 0.1);
  ASSERT_EQ(moved.size(), expected.size()) << "the source forest is stale";
  for (std::size_t i = 0; i < moved.size(); ++i) {
    EXPECT_EQ(moved[i].index_query, expected[i].index_query);
    EXPECT_EQ(moved[i].index_match, expected[i].index_match);
  }
  EXPECT_NE(moved.size(), first.size());
}

TEST(SemanticCorrespondenceEstimation, ReciprocalPairsUseTheLabelSource)
{
  ScanSimulator sim(Scene::byName("arena"), ScannerModel());
  const auto path = sim.groundTruthPath(2, 3);
  const auto target = labelled(sim.simulate(path[0], 1).cloud);
  Cloud::Ptr source(new Cloud);
  pcl::transformPointCloud(*labelled(sim.simulate(path[1], 2).cloud), *source,
                           (path[0].inverse() * path[1]).matrix().cast<float>());
  // PCL's moved copy: coordinates without labels.
  Cloud::Ptr unlabelled(new Cloud(*source));
  for (auto& p : *unlabelled)
    p.label = 0;
  Estimation with_labels, reference;
  with_labels.setLabelSource(source);
  with_labels.setInputSource(unlabelled);
  with_labels.setInputTarget(target);
  reference.setInputSource(source);
  reference.setInputTarget(target);
  pcl::Correspondences pairs, expected;
  with_labels.determineReciprocalCorrespondences(pairs, 0.1);
  reference.determineReciprocalCorrespondences(expected, 0.1);
  ASSERT_GT(expected.size(), 1000u);
  EXPECT_EQ(pairs.size(), expected.size());
}

TEST(SemanticCorrespondenceEstimation, NeedsSourceAndTarget)
{
  Estimation ce;
  pcl::Correspondences pairs;
  EXPECT_THROW(ce.determineCorrespondences(pairs), InputError);
}
