// libFuzzer target: pcl_semantic::readTumPoses on arbitrary pose file contents. Returned poses
// must be finite and rigid, with unique non-negative indices.
#include "fuzz_input_file.h"

#include <pcl_semantic/io/tum_pose_file.h>

#include <set>

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  static pcl_semantic_fuzz::FuzzInputFile file(".txt");
  const std::string& path = file.write(data, size);
  pcl_semantic_fuzz::expectOnlyDocumentedErrors("readTumPoses", [&] {
    const pcl_semantic::PoseList poses = pcl_semantic::readTumPoses(path);
    std::set<int> indices;
    for (const auto& [index, pose] : poses) {
      const Eigen::Matrix3d r = pose.linear();
      if (index < 0 || !indices.insert(index).second || !pose.matrix().allFinite() ||
          !(r * r.transpose()).isIdentity(1e-6)) {
        std::fprintf(stderr, "readTumPoses: returned a bad pose for index %d\n", index);
        std::abort();
      }
    }
  });
  return 0;
}
