#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/filters/label_preserving_reduction.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace pcl_semantic;
using Cloud = LabelPreservingReduction::Cloud;

namespace
{
constexpr std::uint32_t kObject = static_cast<std::uint32_t>(SemanticLabel::Object);

/// A 3 x 3 organized patch of a wall at x ≈ 5 m; the centre (column 1, row 1) stands 0.1 m
/// proud (a range spike). `gap_in_column`: its column neighbours are missing, so only a
/// median along the row can reach it; else its row neighbours are.
Cloud::Ptr
spikedPatch(bool gap_in_column)
{
  Cloud::Ptr cloud(new Cloud);
  cloud->width = 3;
  cloud->height = 3;
  cloud->resize(9);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::uint32_t row = 0; row < 3; ++row)
    for (std::uint32_t col = 0; col < 3; ++col) {
      const bool centre = row == 1 && col == 1;
      const bool missing = gap_in_column ? col == 1 && row != 1 : row == 1 && col != 1;
      cloud->at(col, row) = missing ? PointXYZSemantic(nan, nan, nan, kObject)
                                    : PointXYZSemantic(centre ? 5.1f : 5.f, 0.05f * col, 0.05f * row, kObject);
    }
  return cloud;
}

/// The centre's range after the median alone (voxel size 0: every usable point is kept, in order).
float
centreRange(const Cloud::Ptr& patch, ProfileAxis axis)
{
  LabelPreservingReduction reduction;
  reduction.setVoxelSize(0.0);
  reduction.setProfileAxis(axis);
  reduction.setInputCloud(patch);
  Cloud out;
  reduction.filter(out);
  EXPECT_EQ(out.size(), 7u);
  return out[3].getVector3fMap().norm(); // rows 0 and 1 before it: 2 + 1 usable points
}
} // namespace

TEST(LabelPreservingReduction, ColumnsAreTheDefaultProfileAxis)
{
  EXPECT_EQ(LabelPreservingReduction().getProfileAxis(), ProfileAxis::Columns);
}

TEST(LabelPreservingReduction, TheMedianRunsAlongTheChosenProfiles)
{
  const float spike = Eigen::Vector3f(5.1f, 0.05f, 0.05f).norm();
  // Row neighbours (5, 0, 0.05) and (5, 0.1, 0.05), column neighbours (5, 0.05, 0) and
  // (5, 0.05, 0.1): the median of the three ranges is the farther neighbour's.
  const float row_median = Eigen::Vector3f(5.f, 0.1f, 0.05f).norm();
  const float column_median = Eigen::Vector3f(5.f, 0.05f, 0.1f).norm();
  ASSERT_GT(spike - row_median, 0.09f);

  // Column neighbours missing: the rows' median reaches the spike, the columns' does not.
  EXPECT_FLOAT_EQ(centreRange(spikedPatch(true), ProfileAxis::Rows), row_median);
  EXPECT_FLOAT_EQ(centreRange(spikedPatch(true), ProfileAxis::Columns), spike);
  // Row neighbours missing: the other way round.
  EXPECT_FLOAT_EQ(centreRange(spikedPatch(false), ProfileAxis::Columns), column_median);
  EXPECT_FLOAT_EQ(centreRange(spikedPatch(false), ProfileAxis::Rows), spike);
}

TEST(LabelPreservingReduction, ShortProfilesAreLeftAlone)
{
  // 2 rows: a column profile is too short for a window of 3, a row profile is not.
  Cloud::Ptr cloud(new Cloud);
  cloud->width = 3;
  cloud->height = 2;
  cloud->resize(6);
  for (std::uint32_t i = 0; i < 6; ++i)
    (*cloud)[i] = PointXYZSemantic(i == 1 ? 5.1f : 5.f, 0.05f * (i % 3), 0.05f * (i / 3), kObject);
  LabelPreservingReduction reduction;
  reduction.setVoxelSize(0.0);
  reduction.setInputCloud(cloud);
  Cloud columns, rows;
  reduction.filter(columns);
  reduction.setProfileAxis(ProfileAxis::Rows);
  reduction.filter(rows);
  EXPECT_FLOAT_EQ(columns[1].x, 5.1f);
  EXPECT_LT(rows[1].x, 5.01f);
}

TEST(LabelPreservingReduction, KeepsPclsFilterContract)
{
  LabelPreservingReduction reduction;
  Cloud out;
  EXPECT_THROW(reduction.filter(out), InputError); // no input
  reduction.setInputCloud(Cloud::Ptr(new Cloud));
  EXPECT_THROW(reduction.filter(out), InputError); // empty input

  // Unorganized, two labels in one voxel: the output takes the input's header and sensor pose.
  Cloud::Ptr cloud(new Cloud);
  cloud->push_back(PointXYZSemantic(0.01f, 0.01f, 0.01f, kObject));
  cloud->push_back(PointXYZSemantic(0.03f, 0.01f, 0.01f, kObject));
  cloud->push_back(PointXYZSemantic(0.05f, 0.01f, 0.01f, static_cast<std::uint32_t>(SemanticLabel::Floor)));
  cloud->push_back(PointXYZSemantic(5.f, 5.f, 5.f, kObject));
  cloud->header.frame_id = "scan";
  cloud->sensor_origin_ = Eigen::Vector4f(1, 2, 3, 0);
  reduction.setInputCloud(cloud);
  reduction.setVoxelSize(0.1);
  reduction.filter(out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_FLOAT_EQ(out[0].x, 0.02f); // the object centroid, where its first point was
  EXPECT_EQ(out[1].label, static_cast<std::uint32_t>(SemanticLabel::Floor));
  EXPECT_EQ(out.header.frame_id, "scan");
  EXPECT_EQ(out.sensor_origin_, cloud->sensor_origin_);
  EXPECT_TRUE(reduction.getRemovedIndices()->empty());

  // setIndices: only those points, in the order given.
  pcl::IndicesPtr indices(new pcl::Indices{3, 1});
  reduction.setIndices(indices);
  reduction.filter(out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_FLOAT_EQ(out[0].x, 5.f);
  EXPECT_FLOAT_EQ(out[1].x, 0.03f);
  indices->push_back(4);
  EXPECT_THROW(reduction.filter(out), InputError); // outside the input

  // In place (input and output the same cloud), as PCL's filters allow.
  LabelPreservingReduction in_place;
  in_place.setVoxelSize(0.1);
  in_place.setInputCloud(cloud);
  in_place.filter(*cloud);
  EXPECT_EQ(cloud->size(), 3u);
}
