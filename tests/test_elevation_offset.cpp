#include <pcl_semantic/filters/elevation_offset.h>
#include <pcl_semantic/mapping/scan_mapper.h>
#include <pcl_semantic/mapping/trajectory_error.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <pcl/common/transforms.h>

#include <cmath>

using namespace pcl_semantic;

namespace
{
constexpr double kDeg = M_PI / 180.0;

std::vector<SimulatedScan>
arenaScans(int n)
{
  return ScanSimulator(Scene::byName("arena"), ScannerModel()).simulateSequence(n, 7);
}

/// The scan as a scanner whose elevation angles all read `offset` too high would give it.
ElevationOffset::Cloud::Ptr
withOffset(const ElevationOffset::Cloud& scan, double offset)
{
  ElevationOffset::Cloud::Ptr out(new ElevationOffset::Cloud);
  ElevationOffset::apply(scan, -offset, *out);
  return out;
}

double
pitchErrorDeg(const std::vector<Eigen::Isometry3d>& poses, const std::vector<SimulatedScan>& scans)
{
  // Largest pitch of a registered step against the true step.
  double worst = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const Eigen::Isometry3d step = poses[i - 1].inverse() * poses[i];
    const Eigen::Isometry3d truth = scans[i - 1].groundtruth_pose.inverse() * scans[i].groundtruth_pose;
    const Eigen::Matrix3d error = (truth.inverse() * step).rotation();
    worst = std::max(worst, std::abs(std::asin(std::clamp(-error(2, 0), -1.0, 1.0))) / kDeg);
  }
  return worst;
}
} // namespace

TEST(ElevationOffset, AFlatSimulatedFloorIsNotCorrected)
{
  std::vector<ElevationOffset::Cloud::ConstPtr> sample;
  for (const auto& s : arenaScans(4))
    sample.push_back(s.cloud);
  const ElevationOffset::Estimate e = ElevationOffset::estimate(sample);
  EXPECT_EQ(e.fitted, 4u) << e.note;
  EXPECT_LT(std::abs(e.median_cone), 0.001) << e.note;
  EXPECT_FALSE(e.applied) << e.note;
  EXPECT_EQ(e.offset, 0.0);
  EXPECT_NE(e.note.find("not corrected"), std::string::npos) << e.note;
}

TEST(ElevationOffset, TheOffsetOfEveryElevationIsFoundAndTakenOut)
{
  const auto scans = arenaScans(4);
  std::vector<ElevationOffset::Cloud::ConstPtr> sample;
  for (const auto& s : scans)
    sample.push_back(withOffset(*s.cloud, 0.8 * kDeg));
  const ElevationOffset::Estimate e = ElevationOffset::estimate(sample);
  ASSERT_TRUE(e.applied) << e.note;
  EXPECT_NEAR(e.offset / kDeg, 0.8, 0.08) << e.note;
  EXPECT_NE(e.note.find("corrected (every point turned"), std::string::npos) << e.note;
  // apply() undoes the offset: every point back where the true scanner saw it.
  ElevationOffset::Cloud restored;
  ElevationOffset::apply(*sample[0], 0.8 * kDeg, restored);
  ASSERT_EQ(restored.size(), scans[0].cloud->size());
  double worst = 0.0;
  std::size_t worst_index = 0;
  for (std::size_t i = 0; i < restored.size(); ++i)
    if (std::isfinite(restored[i].x) && std::hypot((*scans[0].cloud)[i].x, (*scans[0].cloud)[i].y) > 0.05) // beams at the zenith or nadir turn across the axis
    {
      const double d = (restored[i].getVector3fMap() - (*scans[0].cloud)[i].getVector3fMap()).norm();
      if (d > worst) { worst = d; worst_index = i; }
    }
  EXPECT_LT(worst, 1e-4) << worst_index << ": " << (*scans[0].cloud)[worst_index] << " -> " << restored[worst_index];
}

TEST(ElevationOffset, ATiltedSensorIsNotTakenForACone)
{
  // A carried sensor tilts: its floor rises on one side and falls on the other.
  std::vector<ElevationOffset::Cloud::ConstPtr> sample;
  int i = 0;
  for (const auto& s : arenaScans(4)) {
    const Eigen::Affine3f tilt(Eigen::AngleAxisf(float((i % 2 ? 6.0 : -4.0) * kDeg), Eigen::Vector3f(1, 1, 0).normalized()));
    ElevationOffset::Cloud::Ptr tilted(new ElevationOffset::Cloud);
    pcl::transformPointCloud(*s.cloud, *tilted, tilt);
    tilted->sensor_origin_ = s.cloud->sensor_origin_;
    sample.push_back(tilted);
    ++i;
  }
  const ElevationOffset::Estimate e = ElevationOffset::estimate(sample);
  EXPECT_EQ(e.fitted, 4u) << e.note;
  EXPECT_FALSE(e.applied) << e.note;
}

TEST(ElevationOffset, NoFloorSaysSoAndChangesNothing)
{
  ElevationOffset::Cloud::Ptr empty(new ElevationOffset::Cloud);
  const ElevationOffset::Estimate e = ElevationOffset::estimate({empty, nullptr});
  EXPECT_FALSE(e.applied);
  EXPECT_EQ(e.fitted, 0u);
  EXPECT_NE(e.note.find("not estimated"), std::string::npos) << e.note;
  ElevationOffset::Cloud out;
  ElevationOffset::apply(*empty, 0.01, out);
  EXPECT_TRUE(out.empty());
}

TEST(ElevationOffset, TheMapperWithTheEstimatedOffsetRegistersStepsWithoutPitch)
{
  // Scans whose elevations read 0.8° high, from odometry: each step pitches to fit the cones;
  // with the estimated offset taken out the steps are as good as the true scans'.
  const auto scans = arenaScans(5);
  std::vector<ElevationOffset::Cloud::ConstPtr> distorted;
  for (const auto& s : scans)
    distorted.push_back(withOffset(*s.cloud, 0.8 * kDeg));
  const auto run = [&](double offset) {
    ScanMapper mapper;
    ScanMapper::Options options;
    options.elevation_offset = offset;
    mapper.setOptions(options);
    for (std::size_t i = 0; i < scans.size(); ++i)
      mapper.addScan(distorted[i], scans[i].odometry_pose);
    return pitchErrorDeg(mapper.getPoses(), scans);
  };
  const double estimated = ElevationOffset::estimate(distorted).offset;
  const double uncorrected = run(0.0), corrected = run(estimated);
  EXPECT_GT(uncorrected, 0.1);
  EXPECT_LT(corrected, 0.05);
  EXPECT_LT(corrected, uncorrected / 3);
}
