#pragma once
/// \file tum_pose_file.h
/// Pose files in the TUM trajectory format: one line per scan, `index tx ty tz qx qy qz qw`,
/// the pose of the scan's sensor frame in the map frame (metres, unit quaternion).
/// Lines starting with '#' and blank lines are ignored.

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

namespace pcl_semantic
{
/// An ordered list of (scan index, pose).
using PoseList = std::vector<std::pair<int, Eigen::Isometry3d>>;

/// Reads a TUM pose file. Throws IoError if the file cannot be opened, InputError (naming file
/// and line) on a malformed line, a non-finite value, a zero quaternion or a repeated index.
PoseList
readTumPoses(const std::string& path);

/// Writes poses atomically (see atomic_file.h) with full float precision.
void
writeTumPoses(const std::string& path, const PoseList& poses);

/// Formats one pose as a TUM line (without newline).
std::string
formatTumLine(int index, const Eigen::Isometry3d& pose);
} // namespace pcl_semantic
