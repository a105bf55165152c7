#pragma once
/// \file tum_pose_file.h
/// Pose files in the TUM trajectory format: one line per pose, `first tx ty tz qx qy qz qw`,
/// the pose of a scan's sensor frame in the map frame (metres, unit quaternion).
/// Lines starting with '#' and blank lines are ignored.
///
/// The first column is either a scan index (the files this library writes: whole numbers
/// 0..1e9, each once) or, in trajectories from elsewhere, a timestamp. A file in which any
/// first column is not such an index is an *ordered* file: its k-th pose line belongs to the
/// k-th scan, whatever the number in front.

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// An ordered list of (scan index, pose).
using PoseList = std::vector<std::pair<int, Eigen::Isometry3d>>;

/// What a TUM file holds.
struct TumPoseFile
{
  /// Index files: (first column, pose). Ordered files: (0-based line position among the pose
  /// lines, pose).
  PoseList poses;
  /// True if the first column is not a scan index (e.g. timestamps): poses are matched to
  /// scans by order. Tools say so when they use such a file.
  bool by_order = false;
};

/// Reads a TUM pose file of either kind. Throws IoError if the file cannot be opened,
/// InputError (naming file and line) on a malformed line, a non-finite value, a zero
/// quaternion, or a repeated index in an index file.
TumPoseFile
readTumPoseFile(const std::string& path);

/// Reads an index file (as written by writeTumPoses). Throws as readTumPoseFile, and
/// InputError naming the file if its first column is not a scan index (an ordered file: use
/// readTumPoseFile and matchPosesToScans).
PoseList
readTumPoses(const std::string& path);

/// One pose per scan of `scan_indices` (in that order): by index for an index file (extra
/// poses are ignored), by order for an ordered file (which must then hold exactly one pose per
/// scan, or the match would be a guess). InputError names `path` and the scan without a pose.
std::vector<Eigen::Isometry3d>
matchPosesToScans(const TumPoseFile& file, const std::string& path,
                  const std::vector<int>& scan_indices);

/// The one-line note a tool prints when it matches the poses of `path` by order.
std::string
byOrderNote(const std::string& path);

/// Writes poses atomically (see atomic_file.h) with full float precision.
void
writeTumPoses(const std::string& path, const PoseList& poses);

/// Formats one pose as a TUM line (without newline).
std::string
formatTumLine(int index, const Eigen::Isometry3d& pose);
} // namespace pcl_semantic
