// PCL's own algorithms on pcl_semantic's point type, in a user's pipeline: NaN removal, a
// pass-through crop, index extraction, a voxel grid, a FLANN kd-tree and pcl::IterativeClosestPoint
// on labelled points. Built WITHOUT PCL_NO_PRECOMPILE: the templates PCL's libraries lack for
// PointXYZSemantic come from libpcl_semantic (src/common/pcl_algorithms_for_point_types.cpp).
// usage: example_pcl_pipeline_on_semantic_points LABELLED.pcd
// Prints the points left after each step and ICP's fit of the cloud to a copy moved by 5 cm.
#include <pcl_semantic/common/point_types.h>
#include <pcl_semantic/io/sequence_io.h>

#include <pcl/common/transforms.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/filters/filter.h>
#include <pcl/filters/passthrough.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/registration/icp.h>

#include <iostream>

using Point = pcl_semantic::PointXYZSemantic;
using Cloud = pcl::PointCloud<Point>;

int
main(int argc, char** argv)
{
  if (argc != 2) {
    std::cerr << "usage: example_pcl_pipeline_on_semantic_points LABELLED.pcd\n";
    return 2;
  }
  try {
    const Cloud::Ptr input = pcl_semantic::loadLabelledScan(argv[1]);
    Cloud::Ptr finite(new Cloud), cropped(new Cloud), floor(new Cloud), reduced(new Cloud);
    pcl::Indices kept;
    pcl::removeNaNFromPointCloud(*input, *finite, kept);

    pcl::PassThrough<Point> crop; // within 20 m of the sensor in x
    crop.setInputCloud(finite);
    crop.setFilterFieldName("x");
    crop.setFilterLimits(-20.f, 20.f);
    crop.filter(*cropped);

    pcl::PointIndices::Ptr floor_indices(new pcl::PointIndices);
    for (std::size_t i = 0; i < cropped->size(); ++i)
      if (pcl_semantic::getSemanticLabel((*cropped)[i]) == pcl_semantic::SemanticLabel::Floor)
        floor_indices->indices.push_back(static_cast<int>(i));
    pcl::ExtractIndices<Point> extract;
    extract.setInputCloud(cropped);
    extract.setIndices(floor_indices);
    extract.filter(*floor);

    pcl::VoxelGrid<Point> voxels;
    voxels.setInputCloud(cropped);
    voxels.setLeafSize(0.1f, 0.1f, 0.1f);
    voxels.filter(*reduced);
    if (reduced->size() < 10)
      throw std::runtime_error(std::string(argv[1]) + ": fewer than 10 points after the voxel grid");

    pcl::KdTreeFLANN<Point> flann;
    flann.setInputCloud(reduced);
    pcl::Indices nearest(1);
    std::vector<float> sq_dist(1);
    flann.nearestKSearch((*reduced)[0], 1, nearest, sq_dist);

    Eigen::Affine3f moved = Eigen::Affine3f::Identity();
    moved.translation() << 0.05f, 0.f, 0.f;
    Cloud::Ptr source(new Cloud);
    pcl::transformPointCloud(*reduced, *source, moved);
    pcl::IterativeClosestPoint<Point, Point> icp;
    icp.setInputSource(source);
    icp.setInputTarget(reduced);
    icp.setMaxCorrespondenceDistance(0.3);
    icp.setMaximumIterations(50);
    Cloud aligned;
    icp.align(aligned);
    const Eigen::Vector3f t = icp.getFinalTransformation().topRightCorner<3, 1>();

    std::cout << "points: " << input->size() << " read, " << finite->size() << " finite, " << cropped->size()
              << " cropped, " << floor->size() << " floor, " << reduced->size() << " after the voxel grid\n"
              << "nearest to point 0: " << nearest[0] << " at " << sq_dist[0] << " m^2\n"
              << "ICP: converged " << icp.hasConverged() << ", translation " << t.transpose()
              << " (expected about -0.05 0 0)\n";
    return icp.hasConverged() && std::abs(t.x() + 0.05f) < 0.02f ? 0 : 1;
  }
  catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
