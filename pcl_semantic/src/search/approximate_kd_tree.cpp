/// Explicit instantiations of ApproximateKdTree for the common point types (PCL convention), so
/// users of these types do not compile the templates.
#include <pcl_semantic/search/approximate_kd_tree.h>
#include <pcl_semantic/search/impl/approximate_kd_tree.hpp>

// PCL's own libraries instantiate pcl::search::KdTree / pcl::KdTreeFLANN for its XYZ types but
// not for PointXYZSemantic: our base class needs them.
#include <pcl/kdtree/impl/kdtree_flann.hpp>
#include <pcl/search/impl/kdtree.hpp>
#include <pcl_semantic/common/detail/point_type_lists.h>

PCL_INSTANTIATE(KdTreeFLANN, PCL_SEMANTIC_OWN_POINT_TYPES)
PCL_INSTANTIATE(KdTree, PCL_SEMANTIC_OWN_POINT_TYPES)

#define PCL_INSTANTIATE_ApproximateKdTree(T) template class pcl_semantic::ApproximateKdTree<T>;
PCL_INSTANTIATE(ApproximateKdTree, PCL_SEMANTIC_XYZ_POINT_TYPES)
