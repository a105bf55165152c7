#pragma once
/// \file profile_organizer.h
/// Recovers the organized layout of a yawing profile scan that was stored unorganized in its
/// raw order (e.g. PCL's room_scan1/2.pcd: a 181-beam vertical profiler turned 360°, missing
/// returns dropped, each profile recorded from the top beam down).
///
/// A profile ends where the beam index stops descending (the elevation jumps back up) or the
/// azimuth atan2(y, x) changes by more than a threshold. Each point gets its beam index from
/// its elevation atan2(z, hypot(x, y)):
///
///     beam = round((top - elevation) / step),   row = count - 1 - beam
///
/// so row 0 is the LOWEST beam (project convention) and column i is the i-th profile of the
/// file. Beams without a return are NaN. A point that lands on an occupied cell or outside the
/// beam range is counted as unplaced (room_scan1: 0 of 112586).
///
/// Profiles that repeat an azimuth (the room scans record each azimuth twice) are kept as
/// separate columns: the layout is the raw one, nothing is merged or dropped.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstddef>
#include <optional>
#include <string>

namespace pcl_semantic
{
/// Elevation angles of the beams of one profile: equally spaced, top beam first.
struct BeamElevations
{
  double top_deg = 0.0;   ///< elevation of the highest beam
  double step_deg = 0.0;  ///< elevation decrease from one beam to the next (> 0)
  int count = 0;          ///< number of beams = cloud height

  /// Elevation of organized row `row` (row 0 = lowest beam).
  double
  elevationOfRowDeg(int row) const { return top_deg - step_deg * (count - 1 - row); }
};

struct ProfileOrganizerOptions
{
  /// Beam geometry; unset = estimateBeamElevations() on the input.
  std::optional<BeamElevations> beams;
  /// A change of azimuth larger than this (degrees) between consecutive points starts a new
  /// profile. The room scans advance 0.8-1.4° between azimuths; points of one profile agree
  /// to 1e-4°.
  double azimuth_break_deg = 0.3;
  /// Azimuth is not trusted for points closer than this to the vertical axis (metres).
  double min_horizontal_range = 0.01;
};

struct OrganizedProfiles
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;  ///< width = profiles, height = beams, NaN = no return
  BeamElevations beams;                       ///< the geometry used
  std::size_t valid_points = 0;               ///< finite points in the organized cloud
  std::size_t unplaced_points = 0;            ///< finite input points that found no free cell
  std::size_t no_return_points = 0;           ///< NaN/inf or exactly (0,0,0) input points (skipped)
};

/// Estimates the beam geometry from a raw profile-ordered cloud: top/bottom = highest/lowest
/// elevation seen, step = median elevation decrease between consecutive points, refined so
/// that (top - bottom) is a whole number of steps. Throws InputError (naming `name`) if the
/// cloud has fewer than two finite points or no descending elevations.
BeamElevations
estimateBeamElevations(const pcl::PointCloud<pcl::PointXYZ>& raw, const std::string& name = "point cloud");

/// Organizes a raw profile-ordered cloud (see the file comment). Throws InputError (naming
/// `name`) on an empty cloud, no finite points, or invalid beam parameters.
OrganizedProfiles
organizeProfiles(const pcl::PointCloud<pcl::PointXYZ>& raw,
                 const ProfileOrganizerOptions& options = ProfileOrganizerOptions(),
                 const std::string& name = "point cloud");
} // namespace pcl_semantic
