// libFuzzer target: pcl_semantic::readUosScan on arbitrary .3d file contents.
// Besides "no crash, no sanitizer report, only InputError/IoError", a cloud that is returned
// must be consistent: organized as width x height, and every finite point came from the file.
#include "fuzz_input_file.h"

#include <pcl_semantic/io/uos_reader.h>

#include <cmath>

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  static pcl_semantic_fuzz::FuzzInputFile file(".3d");
  const std::string& path = file.write(data, size);
  pcl_semantic_fuzz::expectOnlyDocumentedErrors("readUosScan", [&] {
    const pcl_semantic::UosScan scan = pcl_semantic::readUosScan(path);
    const auto& cloud = *scan.cloud;
    std::size_t finite = 0;
    for (const auto& p : cloud.points)
      finite += std::isfinite(p.x) ? 1 : 0;
    if (cloud.points.size() != static_cast<std::size_t>(cloud.width) * cloud.height || finite > scan.raw_points) {
      std::fprintf(stderr, "readUosScan: inconsistent cloud (%u x %u, %zu points, %zu finite of %zu raw)\n",
                   cloud.width, cloud.height, cloud.points.size(), finite, scan.raw_points);
      std::abort();
    }
  });
  return 0;
}
