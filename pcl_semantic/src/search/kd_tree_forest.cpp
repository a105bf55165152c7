/// Explicit instantiations of KdTreeForest for the labelled point types (PCL convention).
#include <pcl_semantic/search/kd_tree_forest.h>
#include <pcl_semantic/search/impl/kd_tree_forest.hpp>

PCL_SEMANTIC_INSTANTIATE_KdTreeForest(pcl_semantic::PointXYZSemantic)
PCL_SEMANTIC_INSTANTIATE_KdTreeForest(pcl::PointXYZL)
PCL_SEMANTIC_INSTANTIATE_KdTreeForest(pcl::PointXYZRGBL)
