#include <pcl_semantic/common/errors.h>
#include <pcl_semantic/io/profile_organizer.h>
#include <pcl_semantic/io/sequence_io.h>

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>
#include <filesystem>
#include <limits>

namespace fs = std::filesystem;
using namespace pcl_semantic;

namespace
{
const std::string kRoomDir = std::string(PCL_SEMANTIC_DATA_DIR) + "/pcl_room_scans";
constexpr double kDeg = M_PI / 180.0;

double
elevationDeg(const pcl::PointXYZ& p)
{
  return std::atan2(p.z, std::hypot(p.x, p.y)) / kDeg;
}

pcl::PointXYZ
polarPoint(double azimuth_deg, double elevation_deg, double range)
{
  const double a = azimuth_deg * kDeg, e = elevation_deg * kDeg;
  return pcl::PointXYZ(float(range * std::cos(e) * std::cos(a)), float(range * std::cos(e) * std::sin(a)),
                       float(range * std::sin(e)));
}

/// Appends beams [first, last] of a top-down profile (top 10°, step 2°) at one azimuth.
void
appendProfile(pcl::PointCloud<pcl::PointXYZ>& cloud, double azimuth_deg, int first, int last)
{
  for (int beam = first; beam <= last; ++beam)
    cloud.push_back(polarPoint(azimuth_deg, 10.0 - 2.0 * beam, 3.0 + 0.1 * beam));
}
} // namespace

TEST(ProfileOrganizer, RoomScan1Is636ProfilesOf181Beams)
{
  const std::string path = kRoomDir + "/room_scan1.pcd";
  REQUIRE_SAMPLE_DATA(path);
  const auto raw = loadScan(path);
  ASSERT_EQ(raw->size(), 112586u);
  const OrganizedProfiles result = organizeProfiles(*raw, ProfileOrganizerOptions(), path);
  const auto& cloud = *result.cloud;
  ASSERT_EQ(cloud.width, 636u);
  ASSERT_EQ(cloud.height, 181u);
  EXPECT_EQ(result.beams.count, 181);
  EXPECT_NEAR(result.beams.top_deg, 85.94, 0.01);
  EXPECT_NEAR(result.beams.elevationOfRowDeg(0), -89.03, 0.01);
  EXPECT_NEAR(result.beams.step_deg, 0.972, 0.001);
  EXPECT_LE(result.unplaced_points, 10u);
  EXPECT_EQ(result.no_return_points, 0u);
  EXPECT_EQ(result.valid_points, 112586u - result.unplaced_points);
  std::size_t finite = 0;
  for (const auto& p : cloud.points)
    finite += std::isfinite(p.x) ? 1 : 0;
  EXPECT_EQ(finite, result.valid_points);
  EXPECT_FALSE(cloud.is_dense);

  for (std::uint32_t i = 0; i < cloud.width; ++i) {
    double column_azimuth = std::numeric_limits<double>::quiet_NaN();
    double last_elevation = -1e9;
    for (std::uint32_t j = 0; j < cloud.height; ++j) {
      const auto& p = cloud.at(i, j);
      if (!std::isfinite(p.x))
        continue;
      // Row j is beam j counted bottom-up: its elevation is the beam's, and grows with j.
      const double elevation = elevationDeg(p);
      ASSERT_NEAR(elevation, result.beams.elevationOfRowDeg(int(j)), 0.1) << "column " << i << " row " << j;
      ASSERT_GT(elevation, last_elevation) << "column " << i << " row " << j;
      last_elevation = elevation;
      if (std::hypot(p.x, p.y) < 0.01)
        continue;
      const double azimuth = std::atan2(p.y, p.x) / kDeg;
      if (std::isnan(column_azimuth))
        column_azimuth = azimuth;
      ASSERT_NEAR(azimuth, column_azimuth, 0.01) << "column " << i << " row " << j;  // one azimuth per column
    }
    EXPECT_FALSE(std::isnan(column_azimuth)) << "column " << i << " is empty";
  }
}

TEST(ProfileOrganizer, RoomScan2HasTheSameLayout)
{
  const std::string path = kRoomDir + "/room_scan2.pcd";
  REQUIRE_SAMPLE_DATA(path);
  const auto raw = loadScan(path);
  const OrganizedProfiles result = organizeProfiles(*raw, ProfileOrganizerOptions(), path);
  EXPECT_EQ(result.cloud->width, 636u);
  EXPECT_EQ(result.cloud->height, 181u);
  EXPECT_LE(result.unplaced_points, 10u);
  EXPECT_EQ(result.valid_points, raw->size() - result.unplaced_points);
}

TEST(ProfileOrganizer, SyntheticBreaksByElevationAndAzimuthWithGivenBeams)
{
  pcl::PointCloud<pcl::PointXYZ> raw;
  appendProfile(raw, 0.0, 0, 9);   // profile 0: all 10 beams
  appendProfile(raw, 0.0, 0, 4);   // profile 1: same azimuth (breaks: beam falls back), top half
  appendProfile(raw, 1.2, 6, 9);   // profile 2: beam still grows, only the azimuth reveals the break
  raw.push_back(pcl::PointXYZ(std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f));  // no return
  appendProfile(raw, 2.4, 0, 3);   // profile 3
  raw.push_back(polarPoint(2.4, 10.0 - 2.0 * 3, 3.0));  // beam 3 again: collides, unplaced
  raw.push_back(polarPoint(2.4, 10.0 - 2.0 * 12, 3.0)); // beam 12 of 10: outside, unplaced
  ProfileOrganizerOptions options;
  options.beams = BeamElevations{10.0, 2.0, 10};
  const OrganizedProfiles result = organizeProfiles(raw, options);
  const auto& cloud = *result.cloud;
  ASSERT_EQ(cloud.width, 4u);
  ASSERT_EQ(cloud.height, 10u);
  EXPECT_EQ(result.valid_points, 10u + 5u + 4u + 4u);
  EXPECT_EQ(result.unplaced_points, 2u);
  EXPECT_EQ(result.no_return_points, 1u);
  // Profile 1 holds beams 0..4 = rows 9..5; rows 0..4 are NaN.
  for (int row = 0; row < 10; ++row) {
    EXPECT_EQ(std::isfinite(cloud.at(1, row).x), row >= 5) << "row " << row;
    EXPECT_EQ(std::isfinite(cloud.at(2, row).x), row <= 3) << "row " << row;
    EXPECT_TRUE(std::isfinite(cloud.at(0, row).x));
  }
  // Row 0 is the lowest beam (-8°), row 9 the top (10°).
  EXPECT_NEAR(elevationDeg(cloud.at(0, 0)), -8.0, 1e-4);
  EXPECT_NEAR(elevationDeg(cloud.at(0, 9)), 10.0, 1e-4);
  EXPECT_NEAR(std::atan2(cloud.at(2, 0).y, cloud.at(2, 0).x) / kDeg, 1.2, 1e-4);
  // The kept point of the collision is the first one (range 3.3 m for beam 3).
  EXPECT_NEAR(cloud.at(3, 6).getVector3fMap().norm(), 3.3, 1e-5);
}

TEST(ProfileOrganizer, EstimatesBeamsFromTheData)
{
  pcl::PointCloud<pcl::PointXYZ> raw;
  for (int k = 0; k < 5; ++k) {
    appendProfile(raw, 1.5 * k, 0, 3);
    appendProfile(raw, 1.5 * k, 5, 9);  // beam 4 missing: a double step, not the typical one
  }
  const BeamElevations beams = estimateBeamElevations(raw);
  EXPECT_EQ(beams.count, 10);
  EXPECT_NEAR(beams.top_deg, 10.0, 1e-4);
  EXPECT_NEAR(beams.step_deg, 2.0, 1e-4);
  const OrganizedProfiles result = organizeProfiles(raw);
  EXPECT_EQ(result.cloud->width, 5u);
  EXPECT_EQ(result.cloud->height, 10u);
  EXPECT_EQ(result.valid_points, raw.size());
  EXPECT_TRUE(std::isnan(result.cloud->at(2, 9 - 4).x));  // beam 4 -> row 5, NaN
}

TEST(ProfileOrganizer, BadInputIsRejectedNamingIt)
{
  pcl::PointCloud<pcl::PointXYZ> empty;
  EXPECT_THROW(organizeProfiles(empty, {}, "empty.pcd"), InputError);
  try {
    organizeProfiles(empty, {}, "empty.pcd");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty.pcd"), std::string::npos);
  }
  pcl::PointCloud<pcl::PointXYZ> only_nan;
  only_nan.push_back(pcl::PointXYZ(std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f));
  only_nan.push_back(pcl::PointXYZ(0.f, 0.f, 0.f));
  EXPECT_THROW(organizeProfiles(only_nan), InputError);
  pcl::PointCloud<pcl::PointXYZ> raw;
  appendProfile(raw, 0.0, 0, 9);
  ProfileOrganizerOptions options;
  options.beams = BeamElevations{10.0, 0.0, 10};
  EXPECT_THROW(organizeProfiles(raw, options), InputError);
  options.beams = BeamElevations{10.0, 2.0, 1};
  EXPECT_THROW(organizeProfiles(raw, options), InputError);
}
