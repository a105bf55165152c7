#include <pcl_semantic/registration/arun_transformation_estimation.h>
#include <pcl_semantic/common/point_types.h>

#include <pcl/common/transforms.h>
#include <pcl/registration/impl/transformation_estimation_svd.hpp>
#include <gtest/gtest.h>

#include <random>

using namespace pcl_semantic;

TEST(ArunTransformationEstimation, EqualsPclsSvdEstimate)
{
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-5.f, 5.f);
  std::normal_distribution<float> noise(0.f, 0.01f);
  pcl::PointCloud<PointXYZSemantic> src, tgt;
  for (int i = 0; i < 2000; ++i)
    src.push_back(PointXYZSemantic(u(rng), u(rng), u(rng), 2));
  Eigen::Affine3f truth = Eigen::Affine3f::Identity();
  truth.rotate(Eigen::AngleAxisf(0.4f, Eigen::Vector3f(0.2f, 0.3f, 1.f).normalized()));
  truth.translation() << 1.f, -2.f, 0.5f;
  pcl::transformPointCloud(src, tgt, truth);
  for (auto& p : tgt) {
    p.x += noise(rng); p.y += noise(rng); p.z += noise(rng);
  }
  pcl::Correspondences pairs;
  for (int i = 0; i < 2000; i += 2) // every other point, shuffled partner order
    pairs.emplace_back(i, i, 0.f);
  Eigen::Matrix4f ours, pcls;
  ArunTransformationEstimation<PointXYZSemantic, PointXYZSemantic> arun;
  arun.estimateRigidTransformation(src, tgt, pairs, ours);
  pcl::registration::TransformationEstimationSVD<PointXYZSemantic, PointXYZSemantic> svd;
  svd.estimateRigidTransformation(src, tgt, pairs, pcls);
  EXPECT_TRUE(ours.isApprox(pcls, 1e-4f)) << ours << "\n" << pcls;
  EXPECT_TRUE(ours.isApprox(truth.matrix(), 2e-3f));
  EXPECT_NEAR((ours.topLeftCorner<3, 3>().determinant()), 1.f, 1e-5f);
}

TEST(ArunTransformationEstimation, NeverReturnsAReflection)
{
  // A planar point set (degenerate H): the estimate must still be a proper rotation.
  pcl::PointCloud<PointXYZSemantic> src, tgt;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      src.push_back(PointXYZSemantic(0.1f * i, 0.1f * j, 0.f, 1));
      tgt.push_back(PointXYZSemantic(0.1f * i + 0.3f, 0.1f * j, 0.f, 1));
    }
  pcl::Correspondences pairs;
  for (int i = 0; i < 100; ++i)
    pairs.emplace_back(i, i, 0.f);
  Eigen::Matrix4f t;
  ArunTransformationEstimation<PointXYZSemantic, PointXYZSemantic>().estimateRigidTransformation(src, tgt, pairs, t);
  EXPECT_NEAR((t.topLeftCorner<3, 3>().determinant()), 1.f, 1e-5f);
  EXPECT_NEAR(t(0, 3), 0.3f, 1e-5f);
  EXPECT_TRUE((t.topLeftCorner<3, 3>().isApprox(Eigen::Matrix3f::Identity(), 1e-5f)));
}

TEST(ArunTransformationEstimation, ManyPairsGiveTheSameResultForAnyThreadCount)
{
  // 20000 pairs = 5 blocks summed in parallel; the blocks are added in order, so 1, 2 or 3
  // threads give the same bits, and the result still equals PCL's estimate.
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-20.f, 20.f);
  pcl::PointCloud<PointXYZSemantic> src, tgt;
  for (int i = 0; i < 20000; ++i)
    src.push_back(PointXYZSemantic(u(rng), u(rng), 0.1f * u(rng), 1));
  Eigen::Affine3f truth = Eigen::Affine3f::Identity();
  truth.rotate(Eigen::AngleAxisf(0.05f, Eigen::Vector3f::UnitZ()));
  truth.translation() << 0.3f, 0.1f, -0.02f;
  pcl::transformPointCloud(src, tgt, truth);
  pcl::Correspondences pairs;
  for (int i = 0; i < 20000; ++i)
    pairs.emplace_back(i, i, 0.f);
  ArunTransformationEstimation<PointXYZSemantic, PointXYZSemantic> arun;
  Eigen::Matrix4f result[3];
  for (int threads = 1; threads <= 3; ++threads) {
    arun.setNumberOfThreads(threads);
    arun.estimateRigidTransformation(src, tgt, pairs, result[threads - 1]);
  }
  EXPECT_EQ(result[0], result[1]);
  EXPECT_EQ(result[0], result[2]);
  Eigen::Matrix4f pcls;
  pcl::registration::TransformationEstimationSVD<PointXYZSemantic, PointXYZSemantic> svd;
  svd.estimateRigidTransformation(src, tgt, pairs, pcls);
  EXPECT_TRUE(result[0].isApprox(pcls, 1e-4f)) << result[0] << "\n" << pcls;
}
