#pragma once
/// \file elevation_offset.h
/// A rotating scanner's elevation offset, estimated from the floor and taken out of its scans.

#include <Eigen/Core>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <string>
#include <vector>

namespace pcl_semantic
{
/// A scanner whose elevation angles are all off by δ (a 2D scanner turned about the vertical,
/// its fan's zero a little off; a tilted mount of a spinning lidar's rings) sees a flat floor
/// as a shallow cone around itself: the floor rises by tan δ per metre of horizontal range, in
/// every direction. A tilt of the robot raises it on one side only; a cone cannot come from a
/// pose. Two such scans a step d apart disagree by up to d·tan δ on their common floor, and a
/// floor-dominated match answers with a pitch: Hannover1's floor rises about 1 cm per metre
/// (estimate() there: 0.58°) in most of its 65 scans, and its registered steps pitched by
/// −0.43° on average (3DTK's ICP, matching 10 cm voxels and walls point to point, −0.04°), so
/// the map climbed metres (docs/bench/step_bias.md).
///
/// estimate() fits each sample scan's floor (sensor frame, about the scan's VIEWPOINT) as
/// z = a·x + b·y + c + k·r, r the horizontal range: the tilt (a, b) is the pose's, k the cone's;
/// δ = atan of the median k, kept only when the scans agree on it (see Estimate::applied).
/// apply() turns every point about the sensor, in its vertical plane, by −δ.
class ElevationOffset
{
public:
  using Cloud = pcl::PointCloud<pcl::PointXYZ>;

  /// One scan's floor fit.
  struct FloorFit
  {
    bool found = false;
    double cone = 0.0;          ///< k: floor rise per metre of horizontal range
    std::size_t points = 0;     ///< floor points the fit used
  };

  struct Estimate
  {
    double offset = 0.0;        ///< δ (rad) apply() takes out; 0 when not applied
    double median_cone = 0.0;   ///< median k over the scans with a floor fit
    double agreement = 0.0;     ///< share of those scans whose k has the median's sign and is over kMinCone
    std::size_t scans = 0;      ///< sample scans given
    std::size_t fitted = 0;     ///< of them with a floor fit
    bool applied = false;       ///< |median k| ≥ kMinCone, agreement ≥ kMinAgreement, ≥ 2 fits
    std::string note;           ///< one line for the user: what was found and done
  };

  /// Cones below this (0.15°) are not corrected: flat simulated floors fit to 0.001, and a
  /// carried lidar's (lidar_walk_060_119) to 0.002 at most in its typical scans.
  static constexpr double kMinCone = 0.0026;
  /// Share of the fitted scans that must show the cone (same sign, over kMinCone).
  static constexpr double kMinAgreement = 0.75;

  /// The floor of one scan: points 1.5–15 m from the sensor's vertical axis, below it.
  static FloorFit fitFloor(const Cloud& scan);
  /// δ from sample scans spread over a sequence (the map tool takes up to 16).
  static Estimate estimate(const std::vector<Cloud::ConstPtr>& scans);
  /// `scan` with every point turned about the sensor (VIEWPOINT) by −offset in the vertical
  /// plane through it; offset 0 copies. Non-finite points stay as they are.
  static void apply(const Cloud& scan, double offset, Cloud& out);
};
} // namespace pcl_semantic
