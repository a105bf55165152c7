/// Explicit instantiations of ApproximateKdTree for the common point types (PCL convention), so
/// users of these types do not compile the templates.
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/search/impl/approximate_kd_tree.hpp>

// PCL's own libraries instantiate pcl::search::KdTree / pcl::KdTreeFLANN for its XYZ types but
// not for PointXYZSemantic: our base class needs them.
#include <pcl/kdtree/impl/kdtree_flann.hpp>
#include <pcl/search/impl/kdtree.hpp>

template class pcl::KdTreeFLANN<pcl_semantic::PointXYZSemantic>;
template class pcl::search::KdTree<pcl_semantic::PointXYZSemantic>;

PCL_SEMANTIC_INSTANTIATE_ApproximateKdTree(pcl::PointXYZ)
PCL_SEMANTIC_INSTANTIATE_ApproximateKdTree(pcl_semantic::PointXYZSemantic)
PCL_SEMANTIC_INSTANTIATE_ApproximateKdTree(pcl::PointXYZL)
PCL_SEMANTIC_INSTANTIATE_ApproximateKdTree(pcl::PointXYZRGBL)
