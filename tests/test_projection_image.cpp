// ProjectionImage: pictures framed on the data.
#include <pcl_semantic/visualization/projection_image.h>

#include <gtest/gtest.h>

using namespace pcl_semantic;

TEST(ProjectionImage, AFewStrayFarPointsDoNotShrinkTheMapIntoACorner)
{
  pcl::PointCloud<PointXYZSemantic> cloud;
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j)
      cloud.push_back(PointXYZSemantic(0.1f * i, 0.1f * j, 0.f, 1)); // a 10 m x 10 m floor
  for (int k = 0; k < 5; ++k)
    cloud.push_back(PointXYZSemantic(800.f + k, -600.f, 0.f, 2)); // specks far out
  ProjectionImage top(cloud, ProjectionImage::View::Top, 0.02, 1600);
  // About the floor's 10 m plus margins at 2 cm a pixel, not 800 m squeezed into 1600 pixels.
  EXPECT_GT(top.width(), 500);
  EXPECT_LT(top.width(), 600);
  top.drawLabelled(cloud);
  EXPECT_EQ(top.countDrawn(), 10000u) << "every floor point its own pixel at 2 cm, the specks left out";

  // Without strays the frame is the same: the stray points were only left out.
  pcl::PointCloud<PointXYZSemantic> floor;
  floor.insert(floor.end(), cloud.begin(), cloud.end() - 5);
  EXPECT_NEAR(ProjectionImage(floor).width(), top.width(), 2);
}

TEST(ProjectionImage, ASmallCloudKeepsEveryPointInTheFrame)
{
  pcl::PointCloud<PointXYZSemantic> cloud;
  cloud.push_back(PointXYZSemantic(0.f, 0.f, 0.f, 1));
  cloud.push_back(PointXYZSemantic(4.f, 2.f, 0.f, 1));
  ProjectionImage top(cloud);
  top.drawLabelled(cloud);
  EXPECT_EQ(top.countDrawn(), 2u);
}
