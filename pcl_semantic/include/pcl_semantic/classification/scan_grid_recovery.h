#pragma once
/// \file scan_grid_recovery.h
/// Recovers the organized layout (profiles × beams) of a single scan stored unorganized in
/// any order (shuffled, NaNs dropped), from the directions of its points alone.
///
/// A scanner measures along a fixed set of directions: a multi-beam lidar has rings of equal
/// elevation, a yawing 2D scanner (the paper's) beams of equal elevation and profiles of equal
/// azimuth. Seen from the sensor, the elevations atan2(h, r) of such a scan (h along the up
/// axis, r the distance from it) form tight clusters, one per beam, far apart compared with
/// their width. Seen from any other point, or after resampling (voxel grid, merging), they do
/// not. The recovery:
///  1. beams: elevations sorted and split where consecutive values differ by more than
///     `angular_tolerance`; accepted if there are ≥ 2 clusters, the median cluster holds
///     ≥ `min_points_per_beam` points, and every cluster is narrower than a quarter of the
///     distance to its neighbours (edge to edge). Row 0 = the lowest beam;
///  2. profiles: azimuths atan2 in the plane normal to the up axis, clustered the same way
///     (round the circle). If they pass the same test each cluster is a profile (a yawing
///     scanner, or a lidar whose rings fire at common azimuths); otherwise (rings fire at
///     their own azimuths) the columns are M equal azimuth bins, M = round(2π / median step
///     between azimuth-consecutive points of a ring), a taken bin giving way to the neighbour
///     bin the azimuth is nearer to, if free;
///  3. points on the up axis (closer to it than angular_tolerance as seen from the sensor:
///     no azimuth; a yawing scanner's nadir and zenith beams) get a row of their own below
///     (above) the beams, one per profile, if there are no more of them than profiles: they
///     end every profile at one spot, so any order is right;
///  4. accepted if at least `min_placed_fraction` of the off-axis points found a cell of their
///     own. Points so near the sensor that float rounding of their coordinates blurs their
///     direction by more than a quarter of the tolerance stay unplaced.
///
/// The grid is expressed in the sensor frame with the up axis as +z (a rotation taking `up`
/// to +z about the sensor), so GradientClassifier's organized path applies to it unchanged.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_semantic
{
struct ScanGridOptions
{
  /// Directions of one beam / one profile agree to this (radians; default 0.01°, the
  /// azimuth unit of common lidars, far above float rounding of a direction, ~1e-5°).
  double angular_tolerance = 0.01 * 3.14159265358979323846 / 180.0;
  /// Median points per beam (and per discrete profile) below which there is no scan pattern.
  int min_points_per_beam = 8;
  /// Share of the off-axis points that must find a cell of their own.
  double min_placed_fraction = 0.99;
};

struct RecoveredScanGrid
{
  bool found = false;
  std::string reason;                    ///< why not, when not found
  pcl::PointCloud<pcl::PointXYZ> cloud;  ///< width = profiles, height = beams, NaN = empty cell
  std::vector<int> cell_source;          ///< per cell: index of its point in the input, or -1
  std::vector<int> unplaced;             ///< input indices without a cell
  int beams = 0;
  int profiles = 0;
  bool discrete_profiles = false;        ///< profiles are azimuth clusters, not bins
};

/// Recovers the grid of `points` (all finite) as seen from `origin` with unit axis `up` (see
/// the file comment). Never throws for data; returns found = false with a reason instead.
RecoveredScanGrid
recoverScanGrid(const pcl::PointCloud<pcl::PointXYZ>& points, const Eigen::Vector3f& origin,
                const Eigen::Vector3f& up, const ScanGridOptions& options = ScanGridOptions());
} // namespace pcl_semantic
