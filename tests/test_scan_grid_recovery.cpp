// recoverScanGrid: the profiles × beams layout of a single scan from its point directions, and
// no layout where there is none (resampled, seen from elsewhere, merged).
#include <pcl_semantic/classification/scan_grid_recovery.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include <pcl/filters/voxel_grid.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace pcl_semantic;

namespace
{
pcl::PointCloud<pcl::PointXYZ>
shuffledValidPoints(const pcl::PointCloud<pcl::PointXYZ>& scan, std::uint32_t seed = 9)
{
  pcl::PointCloud<pcl::PointXYZ> points;
  for (const auto& p : scan)
    if (std::isfinite(p.x))
      points.push_back(p);
  std::shuffle(points.begin(), points.end(), std::mt19937(seed));
  return points;
}
} // namespace

TEST(ScanGridRecovery, AYawingScanGetsItsProfilesAndBeamsBack)
{
  ScanSimulator sim; // corridor, the paper's yawing scanner: 240 profiles × 181 beams
  const SimulatedScan scan = sim.simulateSequence(1, 3)[0];
  const auto points = shuffledValidPoints(*scan.cloud);
  const RecoveredScanGrid grid = recoverScanGrid(points, Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitZ());
  ASSERT_TRUE(grid.found) << grid.reason;
  EXPECT_TRUE(grid.discrete_profiles);
  EXPECT_EQ(grid.profiles, 240);
  EXPECT_EQ(grid.beams, 181); // 179 off the axis, the nadir and zenith rows
  EXPECT_EQ(grid.cloud.width, 240u);
  EXPECT_EQ(grid.cloud.height, 181u);
  // A few hits on the robot's mount so close that the range noise turned them round land on
  // a taken cell.
  EXPECT_LE(grid.unplaced.size(), points.size() / 100);
  // Each cell holds the point it came from; rows grow upwards.
  std::size_t placed = 0;
  for (std::size_t cell = 0; cell < grid.cell_source.size(); ++cell)
    if (grid.cell_source[cell] >= 0) {
      ++placed;
      ASSERT_NEAR(grid.cloud[cell].getVector3fMap().norm(), points[grid.cell_source[cell]].getVector3fMap().norm(), 1e-4);
    }
  EXPECT_EQ(placed + grid.unplaced.size(), points.size());
  const auto& low = grid.cloud.at(10, 1);
  const auto& high = grid.cloud.at(10, 179);
  EXPECT_LT(std::atan2(low.z, std::hypot(low.x, low.y)), std::atan2(high.z, std::hypot(high.x, high.y)));
}

TEST(ScanGridRecovery, RingsFiringAtTheirOwnAzimuthsGetAzimuthBins)
{
  // 16 rings 2° apart; each ring fires 900 times per turn with its own phase.
  pcl::PointCloud<pcl::PointXYZ> sweep;
  for (int ring = 0; ring < 16; ++ring) {
    const double el = (-15.0 + 2.0 * ring) * M_PI / 180.0;
    for (int k = 0; k < 900; ++k) {
      const double az = (k + 0.37 * ring) * 2.0 * M_PI / 900.0;
      const double range = 8.0 + std::sin(3 * az);
      sweep.push_back(pcl::PointXYZ(range * std::cos(el) * std::cos(az), range * std::cos(el) * std::sin(az),
                                    range * std::sin(el)));
    }
  }
  std::shuffle(sweep.begin(), sweep.end(), std::mt19937(4));
  const RecoveredScanGrid grid = recoverScanGrid(sweep, Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitZ());
  ASSERT_TRUE(grid.found) << grid.reason;
  EXPECT_FALSE(grid.discrete_profiles);
  EXPECT_EQ(grid.beams, 16);
  EXPECT_EQ(grid.profiles, 900);
  EXPECT_LE(grid.unplaced.size(), sweep.size() / 100);
}

TEST(ScanGridRecovery, AnUpAxisOtherThanZ)
{
  ScanSimulator sim;
  const SimulatedScan scan = sim.simulateSequence(1, 3)[0];
  auto points = shuffledValidPoints(*scan.cloud);
  const Eigen::Matrix3f rotation = Eigen::AngleAxisf(0.9f, Eigen::Vector3f(1, -2, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3f origin(3, 4, 5);
  for (auto& p : points)
    p.getVector3fMap() = rotation * p.getVector3fMap() + origin;
  const RecoveredScanGrid grid = recoverScanGrid(points, origin, rotation * Eigen::Vector3f::UnitZ());
  ASSERT_TRUE(grid.found) << grid.reason;
  EXPECT_EQ(grid.profiles, 240);
  // 7 m from the frame's origin, float coordinates blur the directions of the robot hits
  // within a few decimetres of the sensor; the beams that see farther are all there.
  int beams_beyond = 2; // nadir and zenith
  for (unsigned j = 1; j + 1 < scan.cloud->height; ++j) {
    float farthest = 0.0f;
    for (unsigned i = 0; i < scan.cloud->width; ++i)
      if (std::isfinite(scan.cloud->at(i, j).x))
        farthest = std::max(farthest, scan.cloud->at(i, j).getVector3fMap().norm());
    beams_beyond += farthest > 0.3f;
  }
  EXPECT_GE(grid.beams, beams_beyond);
  EXPECT_LE(grid.beams, 181);
}

TEST(ScanGridRecovery, NoGridInResampledMovedOrMergedClouds)
{
  ScanSimulator sim;
  const auto sequence = sim.simulateSequence(2, 3);
  const auto points = shuffledValidPoints(*sequence[0].cloud);

  pcl::VoxelGrid<pcl::PointXYZ> voxel;
  voxel.setLeafSize(0.05f, 0.05f, 0.05f);
  voxel.setInputCloud(points.makeShared());
  pcl::PointCloud<pcl::PointXYZ> filtered;
  voxel.filter(filtered);
  RecoveredScanGrid grid = recoverScanGrid(filtered, Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitZ());
  EXPECT_FALSE(grid.found);
  EXPECT_FALSE(grid.reason.empty());

  // Seen from 0.6 m away the beams no longer share elevations.
  grid = recoverScanGrid(points, Eigen::Vector3f(0.6f, 0, 0), Eigen::Vector3f::UnitZ());
  EXPECT_FALSE(grid.found);

  // Two scans in one frame: the second one's directions are not the first one's.
  pcl::PointCloud<pcl::PointXYZ> merged = points;
  const Eigen::Isometry3f relative =
      (sequence[0].groundtruth_pose.inverse() * sequence[1].groundtruth_pose).cast<float>();
  for (const auto& p : *sequence[1].cloud)
    if (std::isfinite(p.x)) {
      merged.push_back(p);
      merged.back().getVector3fMap() = relative * p.getVector3fMap();
    }
  grid = recoverScanGrid(merged, Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitZ());
  EXPECT_FALSE(grid.found);

  // Too few points for a pattern.
  pcl::PointCloud<pcl::PointXYZ> few;
  few.push_back(pcl::PointXYZ(1, 0, 0));
  few.push_back(pcl::PointXYZ(0, 1, 1));
  EXPECT_FALSE(recoverScanGrid(few, Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitZ()).found);
  EXPECT_FALSE(recoverScanGrid(pcl::PointCloud<pcl::PointXYZ>(), Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitZ()).found);
}
