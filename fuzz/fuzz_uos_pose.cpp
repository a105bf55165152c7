// libFuzzer target: pcl_semantic::readUosPose on arbitrary .pose file contents. A pose that is
// returned must be finite with an orthonormal rotation.
#include "fuzz_input_file.h"

#include <pcl_semantic/io/uos_reader.h>

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  static pcl_semantic_fuzz::FuzzInputFile file(".pose");
  const std::string& path = file.write(data, size);
  pcl_semantic_fuzz::expectOnlyDocumentedErrors("readUosPose", [&] {
    const Eigen::Isometry3d pose = pcl_semantic::readUosPose(path);
    const Eigen::Matrix3d r = pose.linear();
    if (!pose.matrix().allFinite() || !(r * r.transpose()).isIdentity(1e-6)) {
      std::fprintf(stderr, "readUosPose: returned a non-finite or non-rigid pose\n");
      std::abort();
    }
  });
  return 0;
}
