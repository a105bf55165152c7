// Make an existing pcl::IterativeClosestPoint faster by one line: plug in the approximate
// kd-tree as its target search method.  usage: example_faster_pcl_icp SOURCE.pcd TARGET.pcd
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/io/sequence_io.h>

#include <pcl/registration/icp.h>

#include <iostream>

int
main(int argc, char** argv)
{
  if (argc != 3) {
    std::cerr << "usage: example_faster_pcl_icp SOURCE.pcd TARGET.pcd\n";
    return 2;
  }
  try {
    pcl::PointCloud<pcl::PointXYZ>::Ptr source(new pcl::PointCloud<pcl::PointXYZ>);
    pcl::PointCloud<pcl::PointXYZ>::Ptr target(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : *pcl_semantic::loadScan(argv[1]))
      if (std::isfinite(p.x)) source->push_back(p);
    for (const auto& p : *pcl_semantic::loadScan(argv[2]))
      if (std::isfinite(p.x)) target->push_back(p);
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    icp.setSearchMethodTarget(pcl_semantic::ApproximateKdTree<pcl::PointXYZ>::Ptr(
        new pcl_semantic::ApproximateKdTree<pcl::PointXYZ>())); // the one line
    icp.setMaxCorrespondenceDistance(0.15);
    icp.setMaximumIterations(50);
    icp.setInputSource(source);
    icp.setInputTarget(target);
    pcl::PointCloud<pcl::PointXYZ> aligned;
    icp.align(aligned);
    std::cout << icp.getFinalTransformation() << "\nconverged " << icp.hasConverged() << "\n";
  }
  catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
