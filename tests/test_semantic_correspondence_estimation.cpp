#include <pcl_semantic/errors.h>
#include <pcl_semantic/gradient_classifier.h>
#include <pcl_semantic/scan_simulator.h>
#include <pcl_semantic/semantic_correspondence_estimation.h>
#include <pcl_semantic/trajectory_error.h>

#include <pcl/common/transforms.h>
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

TEST(SemanticCorrespondenceEstimation, NeedsSourceAndTarget)
{
  Estimation ce;
  pcl::Correspondences pairs;
  EXPECT_THROW(ce.determineCorrespondences(pairs), InputError);
}
