#pragma once
/// \file kitti_reader.h
/// KITTI Velodyne HDL-64E sweeps: reading .bin files, organizing a sweep into a 64-row range
/// image, and reading KITTI's 3x4 pose files.
///
/// A .bin sweep is a flat array of float32 records (x, y, z, reflectance), metres, Velodyne
/// frame (x forward, y left, z up), points in firing order: laser by laser ("rings"), each
/// ring one revolution, and no ring index stored.
///
/// organizeVelodyne() recovers the rings from the point order: the rotation phase of each
/// point is measured, in the direction the head turns (found from the data), from a fixed
/// cut: the azimuth of the sweep's first point, where the sweep was cut. A new ring starts
/// where that phase wraps around, i.e. falls back by more than `wrap_threshold_deg`. Lasers
/// do not start exactly at the cut: the elevation check then moves the few points fired just
/// before the cut (a ring starting early) or just past it (a ring ending late) to the
/// neighbouring ring whose median elevation they match. Rings are then sorted by median
/// elevation, so row 0 = lowest ring whatever the file order. Columns are azimuth bins
/// (a point whose bin is taken goes to the neighbouring bin its azimuth is nearer, if free):
///
///     column = floor((atan2(y, x) + 180°) / 360° * azimuth_bins)
///
/// so column 0 looks backwards (-x), column azimuth_bins/2 forwards (+x), and the column index
/// grows counter-clockwise seen from above. Layout: width = azimuth_bins, height = rings,
/// point (column c, row r) = cloud.at(c, r); empty cells are NaN.

#include <pcl_semantic/io/tum_pose_file.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// Reads a KITTI .bin sweep (reflectance goes to `intensity`). Throws IoError (missing file, a
/// directory, unreadable, size not a multiple of 16 bytes) or InputError (no points, a
/// non-finite value: names the file and the point index).
pcl::PointCloud<pcl::PointXYZI>::Ptr
readKittiBin(const std::string& path);

struct VelodyneOrganizerOptions
{
  int rings = 64;  ///< lasers of the sensor (HDL-64E); a different count found is an error
  /// Columns of the range image. Default 2048: the HDL-64E at KITTI's 10 Hz fires each laser
  /// about 2000-2080 times per revolution (0.17-0.18°), so one bin holds about one return; it
  /// is also the usual KITTI range-image width (e.g. RangeNet++).
  int azimuth_bins = 2048;
  /// A fall of the rotation phase by more than this (degrees) starts a new ring; rings may
  /// miss up to 360° minus this in returns at their end without merging with the next ring.
  double wrap_threshold_deg = 90.0;
  /// How far (degrees of rotation) on either side of the cut the elevation check looks for
  /// points that belong to the neighbouring ring.
  double boundary_search_deg = 5.0;
  /// Points closer than this to the vertical axis (metres) have no trustworthy azimuth.
  double min_horizontal_range = 0.05;
};

struct OrganizedVelodyne
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;  ///< width = azimuth_bins, height = rings, NaN = empty
  std::vector<double> ring_elevation_deg;     ///< median elevation of each row (row 0 = lowest)
  std::vector<int> row_of_point;      ///< per input point: its row, or -1 (skipped / unplaced)
  std::vector<int> column_of_point;   ///< per input point: its column, or -1
  bool clockwise = true;              ///< rotation seen from above, from the point order
  std::size_t valid_points = 0;       ///< points placed in the range image
  std::size_t unplaced_points = 0;    ///< bin and its nearer neighbour both taken
  std::size_t neighbour_bin_points = 0;  ///< placed one bin off because their own bin was taken
  std::size_t skipped_points = 0;     ///< non-finite or on the vertical axis
  std::size_t boundary_corrections = 0;  ///< points moved to a neighbouring ring by the elevation check
};

/// Organizes a sweep in firing order (see the file comment). Throws InputError (naming
/// `name`) if the sweep is empty, the options are invalid, or the number of rings found
/// differs from options.rings.
OrganizedVelodyne
organizeVelodyne(const pcl::PointCloud<pcl::PointXYZI>& sweep,
                 const VelodyneOrganizerOptions& options = VelodyneOrganizerOptions(),
                 const std::string& name = "sweep");

/// Reads a KITTI pose file: one line per scan, 12 numbers, the row-major 3x4 matrix [R | t]
/// of scan i (i = line number from 0, blank and '#' lines skipped) in the map frame. Taken as
/// the pose of the scan's SENSOR (Velodyne) frame. Note: KITTI's odometry ground truth
/// (poses/NN.txt) gives the left camera's poses (camera frame x right, y down, z forward);
/// convert those with the calibration Tr (Velodyne -> camera) as Tr^-1 * P * Tr first.
/// R is re-orthonormalized. Throws IoError (cannot open) or InputError (naming file and line:
/// not 12 finite numbers, R not a rotation).
PoseList
readKittiPoses(const std::string& path);

/// Reads `Tr` from a KITTI odometry calib.txt (lines "KEY: 12 numbers"; `Tr_velo_to_cam` is
/// accepted too): the row-major 3x4 rigid transform Velodyne -> left camera (cam0),
/// p_cam = Tr p_velo. R is re-orthonormalized. Throws IoError (cannot open) or InputError
/// (naming the file: no Tr line, not 12 finite numbers, not a rotation).
Eigen::Isometry3d
readKittiVelodyneToCamera(const std::string& calib_path);

/// KITTI's ground truth gives P_k, the pose of cam0 of frame k in cam0 of frame 0. The pose
/// of the Velodyne of frame k in the Velodyne frame of frame 0 is
///
///     T_velo_k = Tr^-1 · P_k · Tr
///
/// (p_velo_k -> Tr -> cam0_k -> P_k -> cam0_0 -> Tr^-1 -> velo_0). Indices are kept.
PoseList
cameraPosesToVelodyne(const PoseList& camera_poses, const Eigen::Isometry3d& velodyne_to_camera);
} // namespace pcl_semantic
