// libFuzzer target: pcl_semantic::loadScan (PCD reading through pcl::PCDReader) on arbitrary
// file contents. Only InputError / IoError may come out; a returned cloud is consistent.
// PCL itself is not instrumented here, so this finds crashes in it but not its silent overflows.
#include "fuzz_input_file.h"

#include <pcl_semantic/io/sequence_io.h>

#include <pcl/console/print.h>

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  static pcl_semantic_fuzz::FuzzInputFile file(".pcd");
  static const bool quiet = [] {  // PCL's own complaints would flood the fuzzer's log
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    return true;
  }();
  (void)quiet;
  const std::string& path = file.write(data, size);
  pcl_semantic_fuzz::expectOnlyDocumentedErrors("loadScan", [&] {
    const auto cloud = pcl_semantic::loadScan(path);
    if (cloud->points.size() != static_cast<std::size_t>(cloud->width) * cloud->height) {
      std::fprintf(stderr, "loadScan: %u x %u cloud with %zu points\n", cloud->width, cloud->height,
                   cloud->points.size());
      std::abort();
    }
  });
  return 0;
}
