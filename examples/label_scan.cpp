// Label an organized scan with the paper's gradient rule and save it for pcl_viewer.
// usage: example_label_scan IN.pcd OUT.pcd
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/io/sequence_io.h>

#include <iostream>

int
main(int argc, char** argv)
{
  if (argc != 3) {
    std::cerr << "usage: example_label_scan IN.pcd OUT.pcd\n";
    return 2;
  }
  try {
    pcl_semantic::GradientClassifier<pcl::PointXYZ, pcl_semantic::PointXYZSemantic> classifier;
    classifier.setInputCloud(pcl_semantic::loadScan(argv[1]));
    classifier.setTau(20.0 * M_PI / 180.0); // the paper's tau
    pcl::PointCloud<pcl_semantic::PointXYZSemantic> labelled;
    classifier.filter(labelled);
    pcl_semantic::saveLabelledScan(argv[2], labelled);
    std::cout << "floor " << classifier.getLabelCounts()[1] << ", object " << classifier.getLabelCounts()[2]
              << ", ceiling " << classifier.getLabelCounts()[3] << "\n";
  }
  catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
