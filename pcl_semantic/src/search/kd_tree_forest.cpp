/// Explicit instantiations of KdTreeForest for the labelled point types (PCL convention).
#include <pcl_semantic/search/kd_tree_forest.h>
#include <pcl_semantic/search/impl/kd_tree_forest.hpp>
#include <pcl_semantic/common/detail/point_type_lists.h>

#define PCL_INSTANTIATE_KdTreeForest(T) template class pcl_semantic::KdTreeForest<T>;
PCL_INSTANTIATE(KdTreeForest, PCL_SEMANTIC_LABELLED_POINT_TYPES)
