#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/io/detail/atomic_file.h>
#include <pcl_semantic/common/errors.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

namespace pcl_semantic
{
namespace
{
/// One pose line: its number in the file, the first column, the pose.
struct TumLine
{
  int line_no;
  double first;
  Eigen::Isometry3d pose;
};

/// A scan index as this library writes them: a whole number in 0..1e9.
bool
isIndex(double first)
{
  return first == std::floor(first) && first >= 0 && first <= 1e9;
}

std::vector<TumLine>
readTumLines(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
    throw IoError(path + ": cannot open pose file");
  std::vector<TumLine> lines;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#')
      continue;
    const std::string where = path + ":" + std::to_string(line_no);
    std::istringstream fields(line);
    double stamp, tx, ty, tz, qx, qy, qz, qw;
    std::string extra;
    if (!(fields >> stamp >> tx >> ty >> tz >> qx >> qy >> qz >> qw) || (fields >> extra))
      throw InputError(where + ": expected 'index tx ty tz qx qy qz qw' (or 'timestamp tx ...')");
    for (double v : {stamp, tx, ty, tz, qx, qy, qz, qw})
      if (!std::isfinite(v))
        throw InputError(where + ": non-finite value");
    Eigen::Quaterniond q(qw, qx, qy, qz);
    if (q.norm() < 1e-6)
      throw InputError(where + ": zero quaternion");
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = q.normalized().toRotationMatrix();
    pose.translation() = Eigen::Vector3d(tx, ty, tz);
    lines.push_back({line_no, stamp, pose});
  }
  if (in.bad())
    throw IoError(path + ": read error");
  return lines;
}
} // namespace

TumPoseFile
readTumPoseFile(const std::string& path)
{
  const std::vector<TumLine> lines = readTumLines(path);
  TumPoseFile file;
  // One kind per file: a single timestamp among indices makes every first column suspect.
  for (const TumLine& l : lines)
    file.by_order |= !isIndex(l.first);
  std::set<int> seen;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (file.by_order) {
      file.poses.emplace_back(static_cast<int>(k), lines[k].pose);
      continue;
    }
    const int index = static_cast<int>(lines[k].first);
    if (!seen.insert(index).second)
      throw InputError(path + ":" + std::to_string(lines[k].line_no) + ": scan index " +
                       std::to_string(index) + " appears twice");
    file.poses.emplace_back(index, lines[k].pose);
  }
  return file;
}

PoseList
readTumPoses(const std::string& path)
{
  TumPoseFile file = readTumPoseFile(path);
  if (file.by_order)
    throw InputError(path + ": first column is not a scan index (timestamps?); this reader "
                            "needs 'index tx ty tz qx qy qz qw' lines");
  return std::move(file.poses);
}

std::vector<Eigen::Isometry3d>
matchPosesToScans(const TumPoseFile& file, const std::string& path,
                  const std::vector<int>& scan_indices)
{
  std::vector<Eigen::Isometry3d> poses;
  if (file.by_order) {
    if (file.poses.size() != scan_indices.size())
      throw InputError(path + ": " + std::to_string(file.poses.size()) +
                       " poses without scan indices (matched by order) for " +
                       std::to_string(scan_indices.size()) + " scans; such a file needs one pose per scan");
    for (const auto& entry : file.poses)
      poses.push_back(entry.second);
    return poses;
  }
  const std::map<int, Eigen::Isometry3d> by_index(file.poses.begin(), file.poses.end());
  for (const int index : scan_indices) {
    const auto it = by_index.find(index);
    if (it == by_index.end())
      throw InputError(path + ": no pose for scan " + std::to_string(index));
    poses.push_back(it->second);
  }
  return poses;
}

std::string
byOrderNote(const std::string& path)
{
  return path + ": first column is not a scan index (timestamps?), so pose line k is used for the k-th scan";
}

std::string
formatTumLine(int index, const Eigen::Isometry3d& pose)
{
  const Eigen::Quaterniond q(pose.rotation());
  const Eigen::Vector3d t = pose.translation();
  std::ostringstream out;
  out << index << std::setprecision(9) << ' ' << t.x() << ' ' << t.y() << ' ' << t.z() << ' '
      << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w();
  return out.str();
}

void
writeTumPoses(const std::string& path, const PoseList& poses)
{
  writeFileAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp);
    if (!out)
      return false;
    out << "# index tx ty tz qx qy qz qw  (pose of the scan's sensor frame in the map frame)\n";
    for (const auto& [index, pose] : poses)
      out << formatTumLine(index, pose) << '\n';
    out.flush();
    return static_cast<bool>(out);
  });
}
} // namespace pcl_semantic
