// libFuzzer target: pcl_semantic::readTumPoseFile on arbitrary pose file contents. Returned
// poses must be finite and rigid, with unique non-negative indices (line positions 0, 1, ...
// in an ordered file), and matching them to as many scans must give one pose per scan.
#include "fuzz_input_file.h"

#include <pcl_semantic/io/tum_pose_file.h>

#include <set>
#include <vector>

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  static pcl_semantic_fuzz::FuzzInputFile file(".txt");
  const std::string& path = file.write(data, size);
  pcl_semantic_fuzz::expectOnlyDocumentedErrors("readTumPoseFile", [&] {
    const pcl_semantic::TumPoseFile tum = pcl_semantic::readTumPoseFile(path);
    std::set<int> indices;
    std::vector<int> scans;
    for (std::size_t k = 0; k < tum.poses.size(); ++k) {
      const auto& [index, pose] = tum.poses[k];
      const Eigen::Matrix3d r = pose.linear();
      if (index < 0 || !indices.insert(index).second || (tum.by_order && index != static_cast<int>(k)) ||
          !pose.matrix().allFinite() || !(r * r.transpose()).isIdentity(1e-6)) {
        std::fprintf(stderr, "readTumPoseFile: returned a bad pose for index %d\n", index);
        std::abort();
      }
      scans.push_back(index);
    }
    if (pcl_semantic::matchPosesToScans(tum, path, scans).size() != scans.size()) {
      std::fprintf(stderr, "matchPosesToScans: not one pose per scan\n");
      std::abort();
    }
  });
  return 0;
}
