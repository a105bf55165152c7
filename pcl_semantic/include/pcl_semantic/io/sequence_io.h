#pragma once
/// \file sequence_io.h
/// .pcd scan files and sequence directories.
///
/// A sequence directory holds `scan000.pcd, scan001.pcd, ...` (organized pcl::PointXYZ,
/// sensor frame, NaN = no return) and, where known, `odometry.txt` (TUM, initial pose guesses;
/// without it the mapper predicts the poses), `groundtruth.txt` (TUM) and `scanNNN_labels.pcd`
/// (PointXYZSemantic ground truth). Pose files have scan indices or timestamps in the first
/// column (timestamps are matched by order).

#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/io/tum_pose_file.h>

#include <pcl/point_cloud.h>
#include <string>
#include <vector>

namespace pcl_semantic
{
struct ScanSequence
{
  std::string directory;
  std::vector<int> indices;             ///< scan numbers, ascending (NNN of scanNNN.pcd)
  std::vector<std::string> scan_files;  ///< full paths, same order as indices
  std::vector<Eigen::Isometry3d> odometry;     ///< one per scan, or empty if there is no odometry.txt
  std::vector<Eigen::Isometry3d> groundtruth;  ///< one per scan, or empty if not known
  /// A pose file has timestamps, not scan indices, in its first column: its poses were matched
  /// to the scans by order (tools say so; see byOrderNote in tum_pose_file.h).
  bool poses_by_order = false;

  bool
  hasOdometry() const { return !odometry.empty(); }
};

/// File name of scan `index` in a sequence directory: "scan%03d.pcd".
std::string
scanFileName(int index);
/// File name of the ground-truth labels of scan `index`: "scan%03d_labels.pcd".
std::string
labelFileName(int index);

/// Lists a sequence directory and reads its pose files (odometry.txt and groundtruth.txt are
/// both optional). Throws IoError / InputError when the directory is missing, holds no scans, a
/// scanNNN.pcd is not a regular file, two names give the same index (scan1.pcd and
/// scan001.pcd), a pose file is not a regular file, or a pose file misses a scan.
ScanSequence
readSequenceDirectory(const std::string& directory);

/// Loads a .pcd file (any PCD encoding). Throws IoError if missing, a directory, or corrupt;
/// InputError if it holds no points.
pcl::PointCloud<pcl::PointXYZ>::Ptr
loadScan(const std::string& path);
pcl::PointCloud<PointXYZSemantic>::Ptr
loadLabelledScan(const std::string& path);

/// Saves binary .pcd atomically (complete or absent).
void
saveScan(const std::string& path, const pcl::PointCloud<pcl::PointXYZ>& cloud);
void
saveLabelledScan(const std::string& path, const pcl::PointCloud<PointXYZSemantic>& cloud);
} // namespace pcl_semantic
