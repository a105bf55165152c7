// Register two labelled scans with the semantic ICP (a pcl::Registration: same calls as
// pcl::IterativeClosestPoint).  usage: example_register_two_scans SOURCE.pcd TARGET.pcd
#include <pcl_semantic/registration/semantic_icp.h>
#include <pcl_semantic/io/sequence_io.h>

#include <iostream>

int
main(int argc, char** argv)
{
  if (argc != 3) {
    std::cerr << "usage: example_register_two_scans SOURCE_labelled.pcd TARGET_labelled.pcd\n";
    return 2;
  }
  try {
    pcl_semantic::SemanticIterativeClosestPoint<pcl_semantic::PointXYZSemantic> icp;
    icp.setInputSource(pcl_semantic::loadLabelledScan(argv[1]));
    icp.setInputTarget(pcl_semantic::loadLabelledScan(argv[2]));
    pcl::PointCloud<pcl_semantic::PointXYZSemantic> aligned;
    icp.align(aligned); // identity guess; pass your odometry as the second argument
    const auto& result = icp.getResult();
    std::cout << icp.getFinalTransformation() << "\nconverged " << icp.hasConverged() << ", "
              << result.iterations << " iterations, RMS " << result.rms << " m\n";
  }
  catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
