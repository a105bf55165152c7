#include <pcl_semantic/io/tum_pose_file.h>
#include <pcl_semantic/io/atomic_file.h>
#include <pcl_semantic/common/errors.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

namespace pcl_semantic
{
PoseList
readTumPoses(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
    throw IoError(path + ": cannot open pose file");
  PoseList poses;
  std::set<int> seen;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#')
      continue;
    std::istringstream fields(line);
    double index, tx, ty, tz, qx, qy, qz, qw;
    std::string extra;
    if (!(fields >> index >> tx >> ty >> tz >> qx >> qy >> qz >> qw) || (fields >> extra))
      throw InputError(path + ":" + std::to_string(line_no) +
                       ": expected 'index tx ty tz qx qy qz qw'");
    for (double v : {index, tx, ty, tz, qx, qy, qz, qw})
      if (!std::isfinite(v))
        throw InputError(path + ":" + std::to_string(line_no) + ": non-finite value");
    if (index != std::floor(index) || index < 0 || index > 1e9)
      throw InputError(path + ":" + std::to_string(line_no) + ": index must be a non-negative integer");
    Eigen::Quaterniond q(qw, qx, qy, qz);
    if (q.norm() < 1e-6)
      throw InputError(path + ":" + std::to_string(line_no) + ": zero quaternion");
    const int idx = static_cast<int>(index);
    if (!seen.insert(idx).second)
      throw InputError(path + ":" + std::to_string(line_no) + ": scan index " +
                       std::to_string(idx) + " appears twice");
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = q.normalized().toRotationMatrix();
    pose.translation() = Eigen::Vector3d(tx, ty, tz);
    poses.emplace_back(idx, pose);
  }
  if (in.bad())
    throw IoError(path + ": read error");
  return poses;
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
