#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/mapping/adaptive_threshold.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace pcl_semantic;

namespace
{
Eigen::Isometry3d
deviation(double x, double yaw_deg)
{
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  d.translation() = Eigen::Vector3d(x, 0, 0);
  d.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return d;
}
} // namespace

TEST(AdaptiveThreshold, ModelErrorIsTranslationPlusTheChordOfTheRotationAtTheRange)
{
  EXPECT_DOUBLE_EQ(AdaptiveThreshold::modelError(deviation(0.3, 0), 10.0), 0.3);
  // δ = ‖Δt‖ + 2 r sin(θ/2): 2° at 10 m moves a point by 0.349 m.
  EXPECT_NEAR(AdaptiveThreshold::modelError(deviation(0.1, 2), 10.0), 0.1 + 20 * std::sin(M_PI / 180), 1e-12);
}

TEST(AdaptiveThreshold, StartsAtThePriorAndFollowsTheDeviationsAboveTheMinimumMotion)
{
  AdaptiveThreshold threshold(1.0 / 3.0, 0.1);
  EXPECT_DOUBLE_EQ(threshold.sigma(), 1.0 / 3.0);
  EXPECT_EQ(threshold.samples(), 1u);
  threshold.addDeviation(deviation(0.05, 0), 5.0); // below min_motion: a robot standing still
  EXPECT_EQ(threshold.samples(), 1u);
  threshold.addDeviation(deviation(0.5, 0), 5.0);
  EXPECT_EQ(threshold.samples(), 2u);
  EXPECT_NEAR(threshold.sigma(), std::sqrt((1.0 / 9.0 + 0.25) / 2), 1e-12); // σ = sqrt(Σδ²/N)
  for (int i = 0; i < 100; ++i)
    threshold.addDeviation(deviation(0.2, 0), 5.0);
  EXPECT_NEAR(threshold.sigma(), 0.2, 0.01) << "the prior fades as predictions are seen";
  EXPECT_THROW(AdaptiveThreshold(0.0, 0.1), InputError);
  EXPECT_THROW(AdaptiveThreshold(NAN, 0.1), InputError);
  EXPECT_THROW(AdaptiveThreshold(0.3, -1), InputError);
}
